//! The overlay pass (`renderer::overlay`) against its CPU twin (`GlyphAtlas::draw`): text laid
//! out over a patterned image, drawn by the pass from the kept atlas and by the twin from the
//! same quads, on lavapipe under full validation. Every channel within one code value (the
//! GPU's blend rounds where the twin rounds once).

#[path = "../common/mod.rs"]
mod common;

use ash::vk;
use daylit::graph::{Effect, GraphBuilder};
use daylit::overlay::GlyphAtlas;
use daylit::profile::Profiler;
use daylit::renderer::frame::context::RecordCtx;
use daylit::renderer::frame::executor::Job;
use daylit::renderer::frame::{copy, readback};
use daylit::renderer::{overlay, GpuRenderer};
use daylit::scene::Scene;

#[test]
fn the_overlay_pass_draws_what_its_twin_draws() {
    let (instance, device) = common::gpu();
    {
        let scene = Scene::load(&common::repo_path("assets/scenes/default.toml")).unwrap();
        let mut renderer = GpuRenderer::new(device.clone(), &scene).unwrap();
        let atlas = GlyphAtlas::new(13.0).unwrap();
        renderer.keep_overlay_atlas(&atlas).unwrap();
        let (w, h) = (200u32, 90u32);
        // A pattern every channel of which differs, so a swapped or misplaced texel shows.
        let under: Vec<u8> = (0..w * h)
            .flat_map(|i| {
                let (x, y) = (i % w, i / w);
                [(x * 255 / w) as u8, (y * 255 / h) as u8, ((x + 3 * y) % 256) as u8, 255]
            })
            .collect();
        let lines: Vec<String> =
            ["frame 16.7 ms", "render 3.8 (GPU 46.1)  composite 0.0", "a line longer than the image is wide, clipped"]
                .iter()
                .map(|l| l.to_string())
                .collect();
        let quads = atlas.layout(&lines, (6, 9), (w, h));
        assert!(quads.iter().filter(|q| q.is_glyph()).count() > 40);

        let mut g = GraphBuilder::<RecordCtx>::default();
        let upload = g.import_buffer("pattern-upload", under.len() as u64);
        let target = g.image("target", w, h, vk::Format::R8G8B8A8_UNORM);
        copy::add_buffer_to_image(&mut g, "pattern", Effect::Composition, (upload, target), "the pattern".into());
        let pipes = renderer.shared_pipelines();
        let text = overlay::add(
            &mut g,
            Some(&pipes),
            (target, vk::Format::R8G8B8A8_UNORM, (w, h)),
            &quads,
            (atlas.width, 4 * atlas.words().len() as u64),
        );
        let rb = readback::add(
            &mut g,
            "target",
            target,
            readback::into(|_, bytes, _, f| {
                f.ldr = bytes.chunks_exact(4).map(|p| [p[0], p[1], p[2], p[3]]).collect();
                Ok(())
            }),
        );
        let mut uploads = vec![(upload, under.clone())];
        uploads.extend(text.uploads);
        let job = Job { graph: g, readbacks: vec![rb], uploads, imports: Vec::new(), kept: text.kept };
        let frame = renderer.run_job(&scene, job, &mut Profiler::default()).unwrap();
        let gpu: Vec<u8> = frame.ldr.iter().flatten().copied().collect();

        let mut cpu = under.clone();
        atlas.draw(&mut cpu, w, h, &quads);
        assert_eq!(gpu.len(), cpu.len());
        let worst = gpu.iter().zip(&cpu).map(|(a, b)| a.abs_diff(*b)).max().unwrap();
        assert!(worst <= 1, "the pass and its twin differ by {worst} codes");
        let changed = cpu.iter().zip(&under).filter(|(a, b)| a != b).count();
        assert!(changed > 2000, "the text and its box changed {changed} channels");
        // Under the box the pattern keeps 0.4 of itself (at most 102): a brighter pixel is text.
        let [x0, y0, x1, y1] = quads[0].rect.map(|v| v as u32);
        let in_box = (y0..y1).flat_map(|y| (x0..x1).map(move |x| (y * w + x) as usize));
        let lit = in_box.filter(|&i| gpu[4 * i..4 * i + 3].iter().all(|&c| c >= 200)).count();
        assert!(lit > 100, "glyphs are drawn white ({lit} pixels)");
        // Outside the box, the image is as it was.
        let far = 4 * ((h - 1) * w + (w - 1)) as usize;
        assert_eq!(gpu[far..far + 4], under[far..far + 4]);
    }
    drop(device);
    common::assert_no_validation_messages(&instance);
}
