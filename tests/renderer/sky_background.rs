//! `sky-background` as a graphics pass against the compute pass it replaced: the same sky on
//! the pixels the G-buffer left empty (the LUT filtered by the sampler against the LUT filtered
//! by hand), black under the geometry, and the passes the graph schedules for each.

#[path = "../common/mod.rs"]
mod common;

use daylit::profile::Profiler;
use daylit::renderer::GpuRenderer;
use daylit::scene::description::{SkyBackgroundMode, SkyLutMode};
use daylit::scene::{Aov, Scene, ShadowTechnique};

/// The HDR image (shadows off) and the depth AOV: the sky is on the pixels without depth.
fn sky_only(scene: &Scene, mode: SkyBackgroundMode) -> (Vec<[f32; 4]>, Vec<f32>) {
    let mut scene = scene.clone();
    scene.file.sky.background_pass = mode;
    scene.file.shadows.technique = ShadowTechnique::None;
    let (instance, device) = common::gpu();
    let frame = {
        let mut r = GpuRenderer::new(device, &scene).unwrap();
        r.render(&scene, &[Aov::Depth], 1, &mut Profiler::default()).unwrap()
    };
    common::assert_no_validation_messages(&instance);
    (frame.hdr, frame.aovs[&Aov::Depth].clone())
}

#[test]
fn the_raster_sky_equals_the_compute_sky_on_sky_pixels_with_and_without_the_lut() {
    for lut in [SkyLutMode::On, SkyLutMode::Off] {
        let mut scene = common::default_scene(96, 54);
        scene.file.sky.lut = lut;
        scene.relight();
        let (raster, depth) = sky_only(&scene, SkyBackgroundMode::Raster);
        let (compute, _) = sky_only(&scene, SkyBackgroundMode::Compute);
        let sky_pixels = depth.iter().filter(|d| **d <= 0.0).count();
        assert!(sky_pixels > depth.len() / 10 && sky_pixels < depth.len(), "{sky_pixels} of {}", depth.len());
        let mut worst = 0f32;
        for (p, (r, c)) in raster.iter().zip(&compute).enumerate() {
            assert!(r.iter().all(|v| v.is_finite()), "pixel {p}: {r:?}");
            if depth[p] > 0.0 {
                continue; // surfaces: sky light and sun added on top of the background's zero
            }
            assert!(c[0] + c[1] + c[2] > 0.0, "the sky is lit at pixel {p}");
            for ch in 0..3 {
                worst = worst.max((r[ch] - c[ch]).abs() / c[ch].abs().max(1e-6));
            }
        }
        eprintln!("LUT {lut:?}: raster against compute sky, worst relative {worst:.2e} over {sky_pixels} pixels");
        // Without the LUT both evaluate the same f32 model at the same pixel centre. With it, a
        // GPU's filter weights have 8 fractional bits, which moves a texel pair's blend by at
        // most 1/512 of their difference (under 1e-4 of the radiance at the default size);
        // lavapipe filters in f32.
        let tolerance = if lut == SkyLutMode::On { 1e-3 } else { 1e-5 };
        assert!(worst <= tolerance, "LUT {lut:?}: {worst}");
    }
}

#[test]
fn the_graph_draws_the_sky_with_the_depth_test_and_samples_the_lut_as_an_image() {
    let scene = common::default_scene(96, 54);
    let text = daylit::graph::explain(&daylit::renderer::compile_for_explain(&scene, &[]));
    let scheduled = |text: &str, name: &str| text.lines().any(|l| l.starts_with("scheduled") && l.contains(name));
    assert!(scheduled(&text, "sky-background") && text.contains("raster: sky pixels only"), "{text}");
    assert!(scheduled(&text, "sky-lut-texture"), "{text}");
    let mut compute = scene.clone();
    compute.file.sky.background_pass = SkyBackgroundMode::Compute;
    let text = daylit::graph::explain(&daylit::renderer::compile_for_explain(&compute, &[]));
    assert!(scheduled(&text, "sky-background") && text.contains("compute: [sky] background_pass"), "{text}");
    // (The tone map is a raster pass either way: only the sky's is asked about.)
    assert!(!text.contains("sky-lut-texture") && !text.contains("raster: sky pixels only"), "{text}");
}
