//! AR's composition on the GPU (`renderer::ar::frame`): both renderings in one frame graph and
//! the composition as its passes, held to the CPU twin (`ar::composite::composite_frame`) on
//! frames of daylit's test clip, on lavapipe under full validation. The composited 8-bit image
//! agrees within one code value, the exposure within 1e-5 relative, the pixel counts exactly;
//! the renderings in the shared graph equal those of two separate renderers (1e-5 relative);
//! and the graph shares the sky and the G-buffer between them and reads back nothing but the
//! composition; a window's frame reads back nothing at all.

#[path = "../common/mod.rs"]
mod common;

use daylit::ar::composite::{composite_frame, ExposureMode, PixelKind, Rendering};
use daylit::ar::source::{FrameSource, TestSource};
use daylit::graph::Effect;
use daylit::profile::Profiler;
use daylit::renderer::ar::clip::TestClip;
use daylit::renderer::ar::frame::{self, CameraFrame, FrameOutput, WindowOutput};
use daylit::renderer::ar::view::camera_from_pose;
use daylit::renderer::ar::{with_objects, DifferentialRenderer};
use daylit::renderer::effect_policy;
use daylit::scene::{Aov, Scene};

fn relative(a: f32, b: f32) -> f32 {
    (a - b).abs() / a.abs().max(b.abs()).max(1e-6)
}

#[test]
fn the_gpu_composition_equals_its_cpu_twin() {
    let (instance, device) = common::gpu();
    {
        let (scene, _, board, to_scene, k) = common::ar::default_scene();
        // Neither a whole number of the shaders' runs of 16 pixels nor of their texels of four.
        let (w, h) = (318usize, 238usize);
        let k = daylit::renderer::ar::view::scale_intrinsics(&k, (640.0, 480.0), w as u32, h as u32);
        let clip = TestClip::new(&device, &scene, board).unwrap();
        let mut source = TestSource::with_renderer(k, Box::new(clip), w, h, 2);
        let mut differential = DifferentialRenderer::new(&device, &scene).unwrap();
        let mut profiler = Profiler::default();
        let modes = [ExposureMode::Estimate { fallback: 0.5 }, ExposureMode::Locked(scene.lighting.exposure_scale)];
        for mode in modes {
            let frame = source.next_frame().unwrap().unwrap();
            let camera = camera_from_pose(&frame.truth.unwrap(), &k, to_scene, w as u32, h as u32);
            let input = CameraFrame { rgb: &frame.rgb, exposure: mode, lens: None };
            let gpu = differential.render_composited(camera, input, true, &mut profiler).unwrap();
            let c = gpu.composition.as_ref().expect("the frame's composition");
            let captured = gpu.without.as_ref().expect("the captured inputs");
            let without_depth = captured.real_depth();
            let with = Rendering { hdr: &gpu.hdr, depth: &gpu.aovs[&Aov::Depth] };
            let without = Rendering { hdr: &captured.hdr, depth: &without_depth };
            let cpu = composite_frame(&frame.rgb, with, without, mode).unwrap();

            let count = |k: PixelKind| cpu.kinds.iter().filter(|&&x| x == k).count() as u32;
            assert_eq!(c.state.real_pixels, count(PixelKind::Real), "{mode:?}");
            assert_eq!(c.state.object_pixels, count(PixelKind::Object), "{mode:?}");
            assert!(count(PixelKind::Object) > 100 && count(PixelKind::Real) > 10_000, "the box and ground in view");
            assert_eq!(c.state.estimated == 1, cpu.exposure_estimated, "{mode:?}");
            assert!(
                relative(c.exposure(), cpu.exposure) <= 1e-5,
                "{mode:?}: {} against {}",
                c.exposure(),
                cpu.exposure
            );
            let rgb = c.rgb();
            assert_eq!(rgb.len(), cpu.rgb.len());
            let worst = rgb.iter().zip(&cpu.rgb).map(|(a, b)| a.abs_diff(*b)).max().unwrap();
            let differ = rgb.iter().zip(&cpu.rgb).filter(|(a, b)| a != b).count();
            assert!(worst <= 1, "{mode:?}: a channel {worst} codes from the twin");
            assert!(differ * 1000 <= rgb.len(), "{mode:?}: {differ} channels a code apart");
            // The shadow made it in: some real pixels were darkened.
            let darkened = (0..w * h)
                .filter(|&i| cpu.kinds[i] == PixelKind::Real && rgb[3 * i + 1] + 8 < frame.rgb[3 * i + 1])
                .count();
            assert!(darkened > 100, "{mode:?}: {darkened} shadowed pixels");

            // The shared graph's renderings are the separate renderers' (the same sun and sky;
            // the second lights the first's G-buffer): the first everywhere, the second on the
            // real surfaces, where the composition reads it. The two scenes grade their ground
            // grids around different objects, so a few pixels on shadow edges may differ.
            let separate = differential.render(camera, &mut profiler).unwrap();
            let off = |shared: &[[f32; 4]], alone: &[[f32; 4]], pixel: &dyn Fn(usize) -> bool| {
                let mut offs: Vec<f32> = (0..shared.len())
                    .filter(|&i| pixel(i))
                    .map(|i| (0..3).map(|c| relative(shared[i][c], alone[i][c])).fold(0.0f32, f32::max))
                    .collect();
                offs.sort_by(f32::total_cmp);
                (offs[offs.len() * 999 / 1000], offs.len())
            };
            let (with_off, _) = off(&gpu.hdr, &separate.with.hdr, &|_| true);
            assert!(with_off <= 1e-5, "with: the shared graph's HDR is {with_off} (relative) from its own renderer's");
            let (without_off, real) = off(&captured.hdr, &separate.without.hdr, &|i| without_depth[i] > 0.0);
            assert!(real > 10_000, "{real} real pixels");
            assert!(without_off <= 1e-5, "without: 99.9% of real pixels within {without_off} of its own renderer's");
            // The second rendering lit the first's G-buffer: the virtual box is marked in it.
            let marked = captured.normal_w.iter().filter(|&&w| w > 1.5).count();
            assert_eq!(marked as u32, c.state.object_pixels, "the virtual box's pixels are the marked ones");
        }
    }
    drop(device);
    common::assert_no_validation_messages(&instance);
}

/// `camera-undistort` against `Distortion::undistort_image` on a frame of the test clip
/// filmed through a lens (barrel, tangential), and the composition of the frame it undistorted
/// against the twin's composition of the twin's undistorted frame.
#[test]
fn the_gpu_undistortion_equals_its_cpu_twin() {
    use daylit::ar::calibration::Distortion;
    use daylit::renderer::ar::frame::CameraLens;
    let (instance, device) = common::gpu();
    {
        let (scene, _, board, to_scene, k) = common::ar::default_scene();
        let (w, h) = (320usize, 240usize);
        let k = daylit::renderer::ar::view::scale_intrinsics(&k, (640.0, 480.0), w as u32, h as u32);
        let clip = TestClip::new(&device, &scene, board).unwrap();
        let distortion = Distortion { k1: -0.21, k2: 0.06, p1: 0.0012, p2: -0.0008, k3: -0.004 };
        let filmed = daylit::ar::source::filmed_through(Box::new(clip), distortion);
        let mut source = TestSource::with_renderer(k, filmed, w, h, 1);
        let mut differential = DifferentialRenderer::new(&device, &scene).unwrap();
        let frame = source.next_frame().unwrap().unwrap();
        let camera = camera_from_pose(&frame.truth.unwrap(), &k, to_scene, w as u32, h as u32);
        let mode = ExposureMode::Estimate { fallback: 0.5 };
        let input = CameraFrame { rgb: &frame.rgb, exposure: mode, lens: Some(CameraLens { distortion, k }) };
        let gpu = differential.render_composited(camera, input, true, &mut Profiler::default()).unwrap();
        let c = gpu.composition.as_ref().unwrap();

        let twin = distortion.undistort_image(&frame.rgb, w, h, &k);
        assert_eq!(c.camera.len(), twin.len());
        let worst = c.camera.iter().zip(&twin).map(|(a, b)| a.abs_diff(*b)).max().unwrap();
        let differ = c.camera.iter().zip(&twin).filter(|(a, b)| a != b).count();
        assert!(worst <= 1 && differ * 1000 <= twin.len(), "undistorted: {differ} channels apart, worst {worst}");
        let moved = twin.iter().zip(&frame.rgb).filter(|(a, b)| a.abs_diff(**b) > 8).count();
        assert!(moved * 20 > twin.len(), "the lens moved the picture ({moved} channels)");
        let black = (0..w * h).filter(|&i| twin[3 * i..3 * i + 3] == [0, 0, 0]).count();
        assert_eq!(black, (0..w * h).filter(|&i| c.camera[3 * i..3 * i + 3] == [0, 0, 0]).count());

        let captured = gpu.without.as_ref().unwrap();
        let without_depth = captured.real_depth();
        let with = Rendering { hdr: &gpu.hdr, depth: &gpu.aovs[&Aov::Depth] };
        let without = Rendering { hdr: &captured.hdr, depth: &without_depth };
        let cpu = composite_frame(&twin, with, without, mode).unwrap();
        let rgb = c.rgb();
        let worst = rgb.iter().zip(&cpu.rgb).map(|(a, b)| a.abs_diff(*b)).max().unwrap();
        let differ = rgb.iter().zip(&cpu.rgb).filter(|(a, b)| a != b).count();
        assert!(worst <= 2 && differ * 500 <= rgb.len(), "composited: {differ} channels apart, worst {worst}");
        assert!(relative(c.exposure(), cpu.exposure) <= 1e-4, "{} against {}", c.exposure(), cpu.exposure);
    }
    drop(device);
    common::assert_no_validation_messages(&instance);
}

#[test]
fn the_graph_shares_the_sky_and_reads_back_only_the_composition() {
    let scene = Scene::load(&common::repo_path("assets/scenes/ar.toml")).unwrap();
    let proxies = scene.file.ar.as_ref().unwrap().proxies.clone();
    let with = with_objects(&scene, scene.file.objects.iter().chain(&proxies).cloned().collect()).unwrap();
    let without = with_objects(&scene, proxies).unwrap();
    let rgb = vec![128u8; 3 * (scene.camera.width * scene.camera.height) as usize];
    let camera = CameraFrame { rgb: &rgb, exposure: ExposureMode::Estimate { fallback: 1.0 }, lens: None };
    let reuse = Default::default();
    let graph = frame::build(&with, &without, None, (&reuse, &reuse), camera, &FrameOutput::Host { inputs: false })
        .graph
        .compile(&effect_policy(&with));
    let scheduled: Vec<&str> = graph.scheduled.iter().map(|p| p.name.as_str()).collect();
    // The rendering without the virtual objects runs only what differs: its shadows (the
    // proxy's alone) and its sun light, on the first rendering's G-buffer, from its HDR with
    // the sky and the unoccluded sky light in it.
    for shared in ["gbuffer", "sky-lut", "sky-sh", "sky-background", "ambient-light", "sky-lit"] {
        assert!(scheduled.contains(&shared), "{shared} runs once: {scheduled:?}");
        assert!(!scheduled.contains(&format!("without/{shared}").as_str()), "and not again for the second rendering");
    }
    for own in ["sun-shading", "volume-resolve", "without/sun-shading", "without/volume-resolve"] {
        assert!(scheduled.contains(&own), "{own}: {scheduled:?}");
    }
    let explained = frame::sharing(&graph);
    assert!(explained.contains("gbuffer, ") && explained.contains("ambient-light"), "{explained}");
    // Each rendering counts its own shadow volumes: the first's are not given to the second.
    let shared_line = explained.lines().next().unwrap();
    assert!(!shared_line.contains("volume-stencil") && !shared_line.contains("silhouettes"), "{explained}");
    assert!(scheduled.contains(&"composition/ar-composite") && scheduled.contains(&"composition/exposure-select-low"));
    let readbacks: Vec<&str> =
        graph.scheduled.iter().filter(|p| p.effect == Effect::Readback).map(|p| p.name.as_str()).collect();
    assert_eq!(
        readbacks,
        ["composition/readback-composited", "composition/readback-exposure-state"],
        "nothing but the composition and its exposure crosses to the host"
    );
    assert!(!scheduled.iter().any(|p| p.ends_with("tonemap")), "AR shows the camera's sky, not a tone-mapped one");
}

/// The window's frame, compiled without a device: composed into the swapchain image by the
/// graph's last passes, the overlay drawn over it, the image left ready to present, and no
/// pass that crosses to the host (item 6 of the issue).
#[test]
fn a_window_frame_reads_nothing_back_and_composes_into_the_swapchain_image() {
    use ash::vk;
    let scene = Scene::load(&common::repo_path("assets/scenes/ar.toml")).unwrap();
    let proxies = scene.file.ar.as_ref().unwrap().proxies.clone();
    let with = with_objects(&scene, scene.file.objects.iter().chain(&proxies).cloned().collect()).unwrap();
    let without = with_objects(&scene, proxies).unwrap();
    let rgb = vec![128u8; 3 * (scene.camera.width * scene.camera.height) as usize];
    let camera = CameraFrame { rgb: &rgb, exposure: ExposureMode::Estimate { fallback: 1.0 }, lens: None };
    let atlas = daylit::overlay::GlyphAtlas::new(14.0).unwrap();
    let (ww, wh) = (scene.camera.width + 160, scene.camera.height);
    let overlay = atlas.layout(&["frame 12.0 ms".to_string(), "H: help".to_string()], (80, 0), (ww, wh));
    let window = WindowOutput {
        width: ww,
        height: wh,
        format: vk::Format::B8G8R8A8_UNORM,
        overlay,
        atlas: (atlas.width, atlas.coverage.len() as u64),
        screenshot: false,
    };
    let reuse = Default::default();
    let fg = frame::build(&with, &without, None, (&reuse, &reuse), camera, &FrameOutput::Window(window.clone()));
    assert!(fg.readbacks.is_empty(), "no host buffer is even declared");
    assert_eq!(fg.kept.len(), 1, "the overlay reads the atlas the renderer keeps");
    let graph = fg.graph.compile(&effect_policy(&with));
    let scheduled: Vec<&str> = graph.scheduled.iter().map(|p| p.name.as_str()).collect();
    assert!(
        !graph.scheduled.iter().any(|p| p.effect == daylit::graph::Effect::Readback),
        "a window frame reads nothing back: {scheduled:?}"
    );
    let window_image = graph.resources.iter().position(|r| r.name == "composition/window").expect("the window's image");
    let writers: Vec<&str> = graph
        .scheduled
        .iter()
        .filter(|p| p.accesses.iter().any(|(r, a)| r.0 as usize == window_image && a.info().writes))
        .map(|p| p.name.as_str())
        .collect();
    assert_eq!(writers, ["composition/ar-composite", "composition/overlay-text"], "composed, then the text over it");
    assert_eq!(scheduled.last(), Some(&"composition/overlay-text"), "nothing runs after the frame is drawn");
    assert!(!scheduled.iter().any(|p| p.ends_with("tonemap") || p.ends_with("readback-composited")));
    assert!(!graph.resources.iter().any(|r| r.name == "composition/composited"), "no intermediate image to copy");
    let last = graph.final_barriers.iter().find(|b| b.resource.0 as usize == window_image).expect("a final barrier");
    assert_eq!(last.new_layout, vk::ImageLayout::PRESENT_SRC_KHR);
    assert_eq!(graph.present_wait_stage, Some(vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT));
    let note = &graph.scheduled.iter().find(|p| p.name == "composition/ar-composite").unwrap().notes[0];
    assert!(note.contains("fitted") && note.contains("at (80, 0)"), "{note}");

    // A screenshot is the one readback a window frame may ask for.
    let shot = WindowOutput { screenshot: true, ..window };
    let camera = CameraFrame { rgb: &rgb, exposure: ExposureMode::Estimate { fallback: 1.0 }, lens: None };
    let graph = frame::build(&with, &without, None, (&reuse, &reuse), camera, &FrameOutput::Window(shot))
        .graph
        .compile(&effect_policy(&with));
    let readbacks: Vec<&str> = graph
        .scheduled
        .iter()
        .filter(|p| p.effect == daylit::graph::Effect::Readback)
        .map(|p| p.name.as_str())
        .collect();
    assert_eq!(readbacks, ["composition/readback-window"]);
}
