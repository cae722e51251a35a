//! The path-traced light truth (`--gi path`): exact where the answer is known in closed form,
//! deterministic for a seed, honest about its own noise, unbiased under Russian roulette, and
//! bounded by its sources when nothing absorbs.

#[path = "../common/mod.rs"]
mod common;

use common::cases::{cuboid, open_box, Case, Object};
use daylit::cpu::path::{PathNoise, PathSettings};
use daylit::cpu::CpuRenderer;
use daylit::profile::Profiler;
use daylit::renderer::frame::images::FrameImages;
use daylit::renderer::shadows::truth::SunSampling;
use daylit::scene::{Aov, Scene};
use daylit::sky::model::SkyModel;
use glam::Vec3;

/// The constant sky's radiance (renderer units) in every test that uses it.
const SKY: [f32; 3] = [0.8, 1.0, 1.3];

fn constant_sky(case: &Case) -> Scene {
    let mut scene = case.scene();
    scene.file.sky.model = SkyModel::Constant;
    scene.file.sky.background = SKY;
    // Rebuild the lighting from the edited file.
    scene.set_sun_direction(case.to_sun);
    scene
}

fn trace(scene: &Scene, settings: PathSettings) -> (FrameImages, PathNoise) {
    let cpu = CpuRenderer::new(scene);
    let (frame, noise) =
        cpu.path_trace(scene, &[Aov::Depth], settings, &|| {}, &mut Profiler::default()).expect("not interrupted");
    assert!(frame.find_non_finite().is_none(), "path tracing wrote NaN or Inf");
    assert!(noise.per_pixel.iter().all(|s| s.is_finite() && *s >= 0.0));
    (frame, noise)
}

fn settings(spp: u32, bounces: Option<u32>, seed: u64) -> PathSettings {
    PathSettings { samples_per_pixel: spp, max_bounces: bounces, seed, sun: SunSampling::Point }
}

fn rgb(p: &[f32; 4]) -> Vec3 {
    Vec3::new(p[0], p[1], p[2])
}

fn luminance(c: Vec3) -> f64 {
    (0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z) as f64
}

/// Indices of the pixels that see a surface.
fn surface_pixels(frame: &FrameImages) -> Vec<usize> {
    let depth = &frame.aovs[&Aov::Depth];
    (0..depth.len()).filter(|&i| depth[i] > 0.0).collect()
}

/// Mean luminance of the surface pixels and its standard error (pixels are independent).
fn mean_and_error(frame: &FrameImages, noise: &PathNoise, pixels: &[usize]) -> (f64, f64) {
    let n = pixels.len() as f64;
    let mean = pixels.iter().map(|&i| luminance(rgb(&frame.hdr[i]))).sum::<f64>() / n;
    let se = pixels.iter().map(|&i| (noise.per_pixel[i] as f64).powi(2)).sum::<f64>().sqrt() / n;
    (mean, se)
}

#[test]
fn open_ground_under_a_constant_sky_is_albedo_times_sky_plus_the_sun() {
    // Lambertian ground of albedo 0.3 under a sky of constant radiance L over the upper
    // hemisphere: the sky gives exactly ρ·L (E = πL, times ρ/π), whatever the sample, and the
    // unoccluded point sun ρ·sun_colour·cos θ.
    let mut case = Case::new([0.0, 4.0, 0.1], [0.0, 0.0, 0.0], Vec3::new(0.3, 1.0, -0.2));
    case.ground = Some(400.0);
    case.size = (24, 18);
    let scene = constant_sky(&case);
    let (frame, noise) = trace(&scene, settings(16, None, 1));
    let pixels = surface_pixels(&frame);
    assert_eq!(pixels.len(), frame.hdr.len(), "the camera looks straight at the ground");
    let l = &scene.lighting;
    let cos = l.sun_direction.0.dot(Vec3::Y);
    let expected = 0.3 * Vec3::from(SKY) + 0.3 * l.sun_colour * cos;
    for &i in &pixels {
        let got = rgb(&frame.hdr[i]);
        assert!(
            (got - expected).abs().max_element() <= 1e-5 * expected.max_element(),
            "pixel {i}: {got} against {expected}"
        );
    }
    // No sample differs from another here, so the reported noise is zero.
    assert!(noise.rms < 1e-6, "noise {}", noise.rms);
    // The twin's direct light (SH9 of the same sky) is the same answer for an open ground.
    let direct = CpuRenderer::new(&scene).render(&scene, &[], &mut Profiler::default());
    for &i in &pixels {
        let d = rgb(&direct.hdr[i]);
        assert!((d - expected).abs().max_element() < 2e-3 * expected.max_element(), "{d} against {expected}");
    }
}

/// A corner that bounces light: a box on the ground beside a wall, under the default sky model
/// and sun, so every path can go on for several bounces.
fn corner() -> Case {
    let mut case = Case::new([3.5, 2.0, 3.5], [0.0, 0.6, 0.0], Vec3::new(-0.5, 0.8, 0.4));
    case.size = (32, 24);
    case.objects.push(Object::caster("box", cuboid(Vec3::new(-0.6, 0.0, -0.6), Vec3::new(1.2, 1.2, 1.2))));
    case.objects.push(Object::caster("wall", cuboid(Vec3::new(-2.0, 0.0, -1.2), Vec3::new(4.0, 2.5, 0.2))));
    case
}

#[test]
fn a_seed_is_deterministic_and_the_reported_noise_matches_the_noise_between_seeds() {
    let scene = corner().scene();
    let (a, noise_a) = trace(&scene, settings(32, None, 7));
    let (again, _) = trace(&scene, settings(32, None, 7));
    assert_eq!(a.hdr, again.hdr, "the same seed gives the same image, whatever the threads did");
    let (b, noise_b) = trace(&scene, settings(32, None, 8));
    assert_ne!(a.hdr, b.hdr, "another seed gives another estimate");
    // (a - b)² over the sum of the reported variances averages 1 when the standard errors are
    // right; a noise estimate off by 1.5x either way moves it out of [0.5, 2].
    let pixels: Vec<usize> = surface_pixels(&a).into_iter().filter(|&i| noise_a.per_pixel[i] > 0.0).collect();
    assert!(pixels.len() > 300);
    let ratio = pixels
        .iter()
        .map(|&i| {
            let d = luminance(rgb(&a.hdr[i])) - luminance(rgb(&b.hdr[i]));
            d * d / ((noise_a.per_pixel[i] as f64).powi(2) + (noise_b.per_pixel[i] as f64).powi(2))
        })
        .sum::<f64>()
        / pixels.len() as f64;
    eprintln!(
        "mean squared seed difference over reported variance: {ratio:.3}; relative noise {:.4}",
        noise_a.relative
    );
    assert!((0.5..2.0).contains(&ratio), "reported noise does not describe the estimate: {ratio}");
    // More samples, less noise: four times the samples halve the standard error.
    let (_, noise_4x) = trace(&scene, settings(128, None, 7));
    let shrink = noise_4x.rms / noise_a.rms;
    assert!((0.4..0.6).contains(&shrink), "standard error went from {} to {}", noise_a.rms, noise_4x.rms);
}

#[test]
fn russian_roulette_is_unbiased_and_each_bounce_adds_light() {
    let scene = corner().scene();
    let runs: Vec<(f64, f64)> = [Some(0), Some(1), Some(2), Some(30), None]
        .iter()
        .map(|&bounces| {
            let (frame, noise) = trace(&scene, settings(64, bounces, 3));
            mean_and_error(&frame, &noise, &surface_pixels(&frame))
        })
        .collect();
    eprintln!("mean luminance by bounces 0, 1, 2, 30, unlimited: {runs:?}");
    // Bounce light only adds: the means grow with the bounce cap (0: sun and sky only), each by
    // far more than their noise.
    for w in runs[..3].windows(2) {
        assert!(w[1].0 - w[0].0 > 4.0 * (w[0].1 + w[1].1), "a bounce added no light: {w:?}");
    }
    assert!(runs[3].0 > runs[2].0, "thirty bounces darker than two: {runs:?}");
    // Thirty bounces leave under 0.7^30 of the light, so the capped estimate is the unbiased
    // one's expectation to within noise; Russian roulette must not shift it.
    let (capped, roulette) = (runs[3], runs[4]);
    let se = (capped.1.powi(2) + roulette.1.powi(2)).sqrt();
    assert!((capped.0 - roulette.0).abs() < 4.0 * se, "roulette {roulette:?} against 30 bounces {capped:?}");
}

#[test]
fn white_interior_lit_through_one_opening_is_exactly_as_bright_as_the_sky() {
    // The white furnace: a closed box of albedo 1 open only at the top, the sun below the
    // horizon, a constant sky of radiance L. Every ray that leaves the box leaves upwards and
    // sees L, and nothing absorbs, so L everywhere solves the rendering equation: every
    // surface must come out as bright as the sky, no brighter (energy created) and no darker
    // (energy lost, as a biased bounce cap would).
    let mut case = Case::new([0.0, 1.0, 0.0], [0.9, 0.2, 0.9], Vec3::new(0.2, -0.3, 0.1));
    case.size = (24, 18);
    case.vfov_deg = 70.0;
    case.ground = None;
    let mut room = open_box(Vec3::new(-1.0, 0.0, -1.0), Vec3::new(2.0, 2.0, 2.0));
    room.albedo.iter_mut().for_each(|a| *a = Vec3::ONE);
    case.objects.push(Object::caster("room", room));
    // The camera stands inside, below the opening, looking at a lower corner.
    let scene = constant_sky(&case);
    assert!(!scene.lighting.sun_above_horizon());
    let (frame, noise) = trace(&scene, settings(64, None, 5));
    let pixels = surface_pixels(&frame);
    assert_eq!(pixels.len(), frame.hdr.len(), "the camera sees only the room's walls and floor");
    let sky = Vec3::from(SKY);
    for &i in &pixels {
        // Per channel, within five standard errors of the pixel's luminance (scaled by the
        // sky's bluest channel over its luminance, 1.33).
        let c = rgb(&frame.hdr[i]);
        let slack = 5.0 * 1.33 * noise.per_pixel[i] + 1e-4;
        assert!((c - sky).abs().max_element() <= slack, "pixel {i}: {c} against the sky {sky}");
    }
    let (mean, se) = mean_and_error(&frame, &noise, &pixels);
    eprintln!("white interior: mean luminance {mean:.4} ± {se:.4}, sky {:.4}", luminance(sky));
    assert!((mean - luminance(sky)).abs() < 4.0 * se, "mean {mean} ± {se} against the sky's {}", luminance(sky));
    // Capped at two bounces the same room is visibly darker: the cap loses energy.
    let (capped, capped_noise) = trace(&scene, settings(64, Some(2), 5));
    let (capped_mean, capped_se) = mean_and_error(&capped, &capped_noise, &pixels);
    assert!(luminance(sky) - capped_mean > 4.0 * capped_se, "two bounces {capped_mean} ± {capped_se}");
}
