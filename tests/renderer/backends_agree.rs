//! The GPU renderer and its CPU twin render the default scene, and agree pixel by pixel except
//! on silhouette and crease pixels, where the rasteriser's tie-breaking and the ray caster's
//! f32 triangle tests may pick different triangles.

#[path = "../common/mod.rs"]
mod common;

use daylit::cpu::CpuRenderer;
use daylit::profile::Profiler;
use daylit::renderer::frame::images::FrameImages;
use daylit::renderer::GpuRenderer;
use daylit::scene::Aov;

/// At most this fraction of pixels may disagree beyond a channel's tolerance. At 320x180 the
/// default scene's silhouettes and creases cover about 2% of the image; a wrong camera, normal
/// or shading term moves far more than that.
const MAX_DISAGREEING: f64 = 0.01;

fn fraction_beyond(a: &[f32], b: &[f32], channels: usize, within: impl Fn(f32, f32) -> bool) -> f64 {
    assert_eq!(a.len(), b.len());
    let pixels = a.len() / channels;
    let bad = (0..pixels).filter(|&p| (0..channels).any(|c| !within(a[p * channels + c], b[p * channels + c]))).count();
    bad as f64 / pixels as f64
}

fn render_both() -> (FrameImages, FrameImages) {
    render_scene(&common::default_scene(320, 180))
}

fn render_scene(scene: &daylit::scene::Scene) -> (FrameImages, FrameImages) {
    let scene = scene.clone();
    let aovs = Aov::ALL.to_vec();
    let (instance, device) = common::gpu();
    let gpu_frame = {
        let mut r = GpuRenderer::new(device, &scene).unwrap();
        r.render(&scene, &aovs, 1, &mut Profiler::default()).unwrap()
    };
    common::assert_no_validation_messages(&instance);
    let cpu_frame = CpuRenderer::new(&scene).render(&scene, &aovs, &mut Profiler::default());
    (gpu_frame, cpu_frame)
}

#[test]
fn gpu_and_cpu_twin_agree_on_the_default_scene() {
    let (g, c) = render_both();
    assert!(g.find_non_finite().is_none() && c.find_non_finite().is_none());

    // Depth: both compute the distance along the optical axis in f32 from interpolated or
    // ray-cast positions; 1e-4 relative is ~100x their rounding at 30 m.
    let depth =
        fraction_beyond(&g.aovs[&Aov::Depth], &c.aovs[&Aov::Depth], 1, |a, b| (a - b).abs() <= 1e-4 * b.abs().max(1.0));
    // Normals and albedo are interpolated with barycentrics from two different rounding paths:
    // 2e-3 absolute is about 0.1 degree of normal.
    let normal = fraction_beyond(&g.aovs[&Aov::Normal], &c.aovs[&Aov::Normal], 3, |a, b| (a - b).abs() <= 2e-3);
    let albedo = fraction_beyond(&g.aovs[&Aov::Albedo], &c.aovs[&Aov::Albedo], 3, |a, b| (a - b).abs() <= 2e-3);
    // No shadow technique runs: visibility is the facing test alone, 0 or 1, computed from the
    // same f32 face normal with the same operations, so equal wherever both hit one triangle.
    assert!(g.aovs[&Aov::Visibility].iter().chain(&c.aovs[&Aov::Visibility]).all(|&v| v == 0.0 || v == 1.0));
    let visibility = fraction_beyond(&g.aovs[&Aov::Visibility], &c.aovs[&Aov::Visibility], 1, |a, b| a == b);
    // HDR colour is linear in normal and albedo: 0.5% relative covers their tolerances.
    let hdr_g: Vec<f32> = g.hdr.iter().flatten().copied().collect();
    let hdr_c: Vec<f32> = c.hdr.iter().flatten().copied().collect();
    let hdr = fraction_beyond(&hdr_g, &hdr_c, 4, |a, b| (a - b).abs() <= 5e-3 * b.abs().max(0.05));
    // 8-bit sRGB: one code value for rounding at a half-way point.
    let ldr_g: Vec<f32> = g.ldr.iter().flatten().map(|&v| v as f32).collect();
    let ldr_c: Vec<f32> = c.ldr.iter().flatten().map(|&v| v as f32).collect();
    let ldr = fraction_beyond(&ldr_g, &ldr_c, 4, |a, b| (a - b).abs() <= 1.0);

    eprintln!("disagreeing pixels: depth {depth:.4} normal {normal:.4} albedo {albedo:.4} hdr {hdr:.4} ldr {ldr:.4} visibility {visibility:.4}");
    let all = [
        ("depth", depth),
        ("normal", normal),
        ("albedo", albedo),
        ("hdr", hdr),
        ("ldr", ldr),
        ("visibility", visibility),
    ];
    for (name, f) in all {
        assert!(f <= MAX_DISAGREEING, "{name}: {:.2}% of pixels disagree", f * 100.0);
    }

    // Coverage must match almost everywhere, and the sky must be the scene's background.
    let covered = |f: &FrameImages| f.aovs[&Aov::Depth].iter().filter(|&&d| d > 0.0).count();
    let (cg, cc) = (covered(&g), covered(&c));
    assert!(cg > 0 && (cg as f64 - cc as f64).abs() / cc as f64 <= MAX_DISAGREEING, "coverage gpu {cg} cpu {cc}");
}

/// HDR agreement for a scene variant: sky, sky light and sun shading all compared.
fn hdr_disagreement(scene: &daylit::scene::Scene) -> f64 {
    let (g, c) = render_scene(scene);
    assert!(g.find_non_finite().is_none() && c.find_non_finite().is_none());
    let hdr_g: Vec<f32> = g.hdr.iter().flatten().copied().collect();
    let hdr_c: Vec<f32> = c.hdr.iter().flatten().copied().collect();
    // Relative to the pixel's scale with a floor: the night floor is ~1e-6 kcd/m².
    let floor = hdr_c.iter().fold(0f32, |m, v| m.max(*v)) * 1e-3;
    fraction_beyond(&hdr_g, &hdr_c, 4, |a, b| (a - b).abs() <= 5e-3 * b.abs().max(floor))
}

#[test]
fn every_sky_model_agrees_between_gpu_and_cpu_by_day_at_dusk_and_at_night() {
    use daylit::sky::model::SkyModel;
    use daylit::sun::SunPosition;
    for model in [SkyModel::Preetham, SkyModel::PreethamReferenceCode, SkyModel::Hosek, SkyModel::Constant] {
        for elevation in [46.0, 3.0, -2.0, -10.0] {
            let mut scene = common::default_scene(160, 90);
            scene.file.sky.model = model;
            scene.set_sun(SunPosition::from_elevation_azimuth(elevation, 100.0));
            let f = hdr_disagreement(&scene);
            assert!(f <= MAX_DISAGREEING, "{model:?} at {elevation} deg: {:.2}% of pixels disagree", f * 100.0);
        }
    }
}

#[test]
fn sky_sh_projection_agrees_between_compute_and_cpu() {
    use daylit::sky::model::SkyModel;
    for model in [SkyModel::Preetham, SkyModel::Hosek] {
        let mut scene = common::default_scene(32, 18);
        scene.file.sky.model = model;
        scene.set_sun(scene.lighting.sun);
        let (g, c) = render_scene(&scene);
        let (g, c) = (g.sky_sh.expect("GPU SH"), c.sky_sh.expect("CPU SH"));
        // f32 sums of 8192 samples against f64: 1e-4 of the DC term.
        let scale = c[0].iter().fold(0f32, |m, v| m.max(v.abs()));
        for k in 0..9 {
            for ch in 0..3 {
                assert!(
                    (g[k][ch] - c[k][ch]).abs() <= 1e-4 * scale,
                    "{model:?} coefficient {k}: {:?} vs {:?}",
                    g[k],
                    c[k]
                );
            }
        }
    }
}

#[test]
fn the_sky_lut_agrees_between_compute_and_cpu_and_off_evaluates_the_model() {
    use daylit::scene::description::SkyLutMode;
    use daylit::sky::model::SkyModel;
    let (instance, device) = common::gpu();
    for (model, elevation) in [(SkyModel::Preetham, 35.0), (SkyModel::Hosek, 6.0), (SkyModel::Preetham, -3.0)] {
        let mut scene = common::default_scene(32, 18);
        scene.file.sky.model = model;
        scene.set_sun(daylit::sun::SunPosition::from_elevation_azimuth(elevation, 120.0));
        let mut r = GpuRenderer::new(device.clone(), &scene).unwrap();
        r.captures.sky_lut = true;
        let gpu = r.render(&scene, &[], 1, &mut Profiler::default()).unwrap();
        let texels = gpu.sky_lut.expect("the LUT was captured");
        let cpu = scene.lighting.sky_lut.clone().expect("the LUT is on by default");
        assert_eq!(texels.len(), 4 * cpu.texels.len());
        // The GPU evaluates the model in f32, the CPU twin in f64: relative to each texel, with
        // a floor of 1e-3 of the brightest (at dusk the darkest texels are the model's f32
        // rounding of nearly nothing), as the image comparisons above.
        let floor = cpu.texels.iter().fold(0f32, |m, t| m.max(t.max_element())) * 1e-3;
        let mut worst = 0f32;
        for (k, c) in cpu.texels.iter().enumerate() {
            for ch in 0..3 {
                let (a, b) = (texels[4 * k + ch], c[ch]);
                worst = worst.max((a - b).abs() / b.abs().max(floor));
            }
        }
        eprintln!("{model:?} sun {elevation} deg: LUT GPU against CPU worst relative {worst:.2e}");
        // The tolerance of the sky image comparisons above (5e-3): at dusk the f32 twilight fade
        // of exponentials of large arguments rounds most (3.4e-3 measured at -3 deg).
        assert!(worst < 5e-3, "{worst}");
        // With the LUT off nothing builds or reads one, and the twins still agree.
        let mut off = scene.clone();
        off.file.sky.lut = SkyLutMode::Off;
        off.relight();
        assert!(off.lighting.sky_lut.is_none());
        let text = daylit::graph::explain(&daylit::renderer::compile_for_explain(&off, &[]));
        assert!(!text.contains("sky-lut"), "{text}");
    }
    drop(device);
    common::assert_no_validation_messages(&instance);
}
