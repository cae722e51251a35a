//! AR's composition on the GPU (`renderer::ar::frame`): both renderings in one frame graph and
//! the composition as its passes, held to the CPU twin (`ar::composite::composite_frame`) on
//! frames of daylit's test clip, on lavapipe under full validation. The composited 8-bit image
//! agrees within one code value, the exposure within 1e-5 relative, the pixel counts exactly;
//! the renderings in the shared graph equal those of two separate renderers (1e-5 relative);
//! and the graph shares the sky between them and reads back nothing but the composition.

#[path = "../common/mod.rs"]
mod common;

use daylit::ar::composite::{composite_frame, ExposureMode, PixelKind, Rendering};
use daylit::ar::source::{FrameSource, TestSource};
use daylit::graph::Effect;
use daylit::profile::Profiler;
use daylit::renderer::ar::clip::TestClip;
use daylit::renderer::ar::frame::{self, CameraFrame};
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
        let (w, h) = (320usize, 240usize);
        let k = daylit::renderer::ar::view::scale_intrinsics(&k, (640.0, 480.0), w as u32, h as u32);
        let clip = TestClip::new(&device, &scene, board).unwrap();
        let mut source = TestSource::with_renderer(k, Box::new(clip), w, h, 2);
        let mut differential = DifferentialRenderer::new(&device, &scene).unwrap();
        let mut profiler = Profiler::default();
        let modes = [ExposureMode::Estimate { fallback: 0.5 }, ExposureMode::Locked(scene.lighting.exposure_scale)];
        for mode in modes {
            let frame = source.next_frame().unwrap().unwrap();
            let camera = camera_from_pose(&frame.truth.unwrap(), &k, to_scene, w as u32, h as u32);
            let input = CameraFrame { rgb: &frame.rgb, exposure: mode };
            let gpu = differential.render_composited(camera, input, true, &mut profiler).unwrap();
            let c = gpu.composition.as_ref().expect("the frame's composition");
            let (without_hdr, without_depth) = gpu.without.as_ref().expect("the captured inputs");
            let with = Rendering { hdr: &gpu.hdr, depth: &gpu.aovs[&Aov::Depth] };
            let without = Rendering { hdr: without_hdr, depth: without_depth };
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

            // The shared graph's renderings are the separate renderers' (the same sun and sky).
            let separate = differential.render(camera, &mut profiler).unwrap();
            for (name, shared, alone) in
                [("with", &gpu.hdr, &separate.with.hdr), ("without", without_hdr, &separate.without.hdr)]
            {
                let off = shared
                    .iter()
                    .zip(alone.iter())
                    .flat_map(|(a, b)| (0..3).map(move |i| relative(a[i], b[i])))
                    .fold(0.0f32, f32::max);
                assert!(off <= 1e-5, "{name}: the shared graph's HDR is {off} (relative) from its own renderer's");
            }
        }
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
    let camera = CameraFrame { rgb: &rgb, exposure: ExposureMode::Estimate { fallback: 1.0 } };
    let reuse = Default::default();
    let graph =
        frame::build(&with, &without, None, (&reuse, &reuse), camera, false).graph.compile(&effect_policy(&with));
    let scheduled: Vec<&str> = graph.scheduled.iter().map(|p| p.name.as_str()).collect();
    for shared in ["sky-lut", "sky-sh"] {
        assert!(scheduled.contains(&shared), "{shared} runs once: {scheduled:?}");
        assert!(!scheduled.contains(&format!("without/{shared}").as_str()), "and not again for the second rendering");
    }
    for each in ["gbuffer", "ambient-light", "sun-shading", "without/gbuffer", "without/ambient-light"] {
        assert!(scheduled.contains(&each), "{each}: {scheduled:?}");
    }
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
