//! Sky light on the objects: sky occlusion against the path-traced truth, its CPU twin's
//! conventions, and the hard cases.

#[path = "../common/mod.rs"]
mod common;

use common::cases::{cuboid, open_box, Case, Object};

use daylit::cpu::path::PathSettings;
use daylit::cpu::CpuRenderer;
use daylit::profile::Profiler;
use daylit::renderer::frame::images::FrameImages;
use daylit::renderer::shadows::truth::SunSampling;
use daylit::renderer::GpuRenderer;
use daylit::scene::description::SkyLightMode;
use daylit::scene::{Aov, Scene};
use glam::Vec3;

use common::sky_light_scene as default_scene;

fn direct(scene: &Scene) -> FrameImages {
    let f = CpuRenderer::new(scene).render(scene, &[Aov::Depth], &mut Profiler::default());
    assert!(f.find_non_finite().is_none());
    f
}

/// The sun and the sky at the first surface, no interreflection: what `occluded` models.
fn truth(scene: &Scene, spp: u32) -> (FrameImages, f64) {
    let settings =
        PathSettings { samples_per_pixel: spp, max_bounces: Some(0), seed: spp as u64, sun: SunSampling::Point };
    let (f, noise) = CpuRenderer::new(scene)
        .path_trace(scene, &[Aov::Depth], settings, &|| {}, &mut Profiler::default())
        .expect("not interrupted");
    (f, noise.relative)
}

use common::images::relative_error;

#[test]
fn occluded_sky_light_is_much_closer_to_the_truth_than_unoccluded_on_the_default_scene() {
    let unoccluded = default_scene(96, 54, SkyLightMode::Unoccluded);
    let occluded = default_scene(96, 54, SkyLightMode::Occluded);
    let (reference, noise) = truth(&unoccluded, 1024);
    let e_unoccluded = relative_error(&direct(&unoccluded), &reference);
    let e_occluded = relative_error(&direct(&occluded), &reference);
    eprintln!(
        "mean relative error against the path-traced direct light (its noise {:.4}): unoccluded {e_unoccluded:.4}, occluded {e_occluded:.4}",
        noise
    );
    assert!(noise < 0.02, "the truth's own noise {noise}");
    assert!(e_occluded < e_unoccluded / 3.0, "occluded {e_occluded} against unoccluded {e_unoccluded}");
}

#[test]
fn gpu_occlusion_and_shading_agree_with_the_cpu_twin_and_the_transfer_is_reused() {
    let (instance, device) = common::gpu();
    {
        let scene = default_scene(96, 54, SkyLightMode::Occluded);
        let mut r = GpuRenderer::new(device, &scene).unwrap();
        r.captures.sky_transfer = true;
        let gpu = r.render(&scene, &[Aov::Depth], 1, &mut Profiler::default()).unwrap();
        assert!(gpu.find_non_finite().is_none());
        let transfer = gpu.sky_transfer.clone().expect("captured");
        // One twin for every render of this geometry: its visibility does not depend on the sky.
        let twin_renderer = CpuRenderer::new(&scene);
        let twin_frame = |s: &Scene| twin_renderer.render(s, &[Aov::Depth], &mut Profiler::default());
        let cpu = &twin_renderer.sky_light().expect("occluded mode traces visibility").visibility;
        assert_eq!(transfer.len(), cpu.len());
        // Both trace the same rays against the same triangles with the same test; the two BVHs
        // and the two f32 direction computations may still differ by a rounding step, so a ray
        // grazing an edge could go either way. Allowed: one element side in a thousand, by at
        // most four rays. (Measured: none; elements are inset from their triangles' edges so
        // that no ray starts in another face's plane.)
        let words = daylit::renderer::sky_light::occlusion::twin::words_per_side(scene.file.sky_light.rays);
        let rays_apart =
            |e: usize| (0..words).map(|w| (transfer[e * words + w] ^ cpu[e * words + w]).count_ones()).sum::<u32>();
        let sides = cpu.len() / words;
        let differing = (0..sides).filter(|&e| rays_apart(e) > 0).count();
        let max = (0..sides).map(rays_apart).max().unwrap_or(0);
        eprintln!("{differing} of {sides} element sides see the sky through other rays (worst {max} rays)");
        assert!(differing as f64 <= 0.002 * sides as f64, "{differing} of {sides}");
        assert!(max <= 4, "worst: {max} rays apart");
        // The shaded images agree as the backends do for unoccluded light.
        let err = relative_error(&gpu, &twin_frame(&scene));
        eprintln!("GPU against CPU twin, occluded: mean relative error {err:.5}");
        assert!(err < 2e-3, "{err}");
        // The second frame reuses the transfer: the pass is not run, and the image is the same.
        let explain = daylit::graph::explain(&r.compile(&scene, &[Aov::Depth]));
        assert!(explain.contains("reused    sky-occlusion"), "{explain}");
        let again = r.render(&scene, &[Aov::Depth], 1, &mut Profiler::default()).unwrap();
        assert_eq!(again.hdr, gpu.hdr, "a reused transfer shades the same");
        // A new sun only redoes the per-element irradiance.
        let mut evening = scene.clone();
        evening.set_sun_direction(Vec3::new(-0.8, 0.3, 0.2));
        let explain = daylit::graph::explain(&r.compile(&evening, &[Aov::Depth]));
        assert!(explain.contains("reused    sky-occlusion") && explain.contains("scheduled sky-element-irradiance"));
        let moved = r.render(&evening, &[Aov::Depth], 1, &mut Profiler::default()).unwrap();
        let err = relative_error(&moved, &twin_frame(&evening));
        assert!(err < 2e-3, "after the sun moved: {err}");
    }
    common::assert_no_validation_messages(&instance);
}

/// GPU and CPU twin of a case in occluded mode: no NaN or Inf in the image or any AOV, no
/// validation message, and the two agree.
fn gpu_matches_twin(scene: &Scene, what: &str) -> (FrameImages, FrameImages) {
    let (instance, device) = common::gpu();
    let aovs = [Aov::Depth, Aov::Normal, Aov::Albedo, Aov::Visibility];
    let gpu = {
        let mut r = GpuRenderer::new(device, scene).unwrap();
        r.render(scene, &aovs, 1, &mut Profiler::default()).unwrap()
    };
    common::assert_no_validation_messages(&instance);
    let cpu = CpuRenderer::new(scene).render(scene, &aovs, &mut Profiler::default());
    for f in [&gpu, &cpu] {
        assert!(f.find_non_finite().is_none(), "{what}: NaN or Inf in {:?}", f.find_non_finite());
    }
    let err = relative_error(&gpu, &cpu);
    eprintln!("{what}: GPU against CPU twin {err:.5}");
    assert!(err < 2e-3, "{what}: GPU against CPU twin {err}");
    (gpu, cpu)
}

#[test]
fn hard_cases_stay_finite_and_the_twins_agree() {
    // Sun below the horizon: sky light only.
    let mut night = default_scene(64, 36, SkyLightMode::Occluded);
    night.set_sun(daylit::sun::SunPosition::from_elevation_azimuth(-4.0, 80.0));
    gpu_matches_twin(&night, "sun 4 deg below the horizon");
    night.file.sky_light.mode = SkyLightMode::Radiosity;
    let (gpu, _) = gpu_matches_twin(&night, "sun below the horizon, radiosity");
    let report = gpu.radiosity.expect("radiosity reports its residual");
    let r = &report.residuals;
    assert!(report.converged && r.windows(2).all(|w| w[1] < w[0]), "sky only still converges: {r:?}");
    assert!(r.last().unwrap() <= &(1e-4 * report.totals.last().unwrap()), "{report:?}");
    night.file.sky_light.mode = SkyLightMode::RadiosityCulled;
    let (gpu, _) = gpu_matches_twin(&night, "sun below the horizon, radiosity-culled");
    assert!(gpu.radiosity.expect("radiosity reports its residual").converged);
    // Overcast.
    let mut overcast = default_scene(64, 36, SkyLightMode::Occluded);
    overcast.file.sky.turbidity = 10.0;
    overcast.set_sun_direction(overcast.lighting.sun_direction.0);
    gpu_matches_twin(&overcast, "turbidity 10");
    // Albedo 0 and 1 everywhere.
    for albedo in [0.0f32, 1.0] {
        let mut s = default_scene(64, 36, SkyLightMode::Occluded);
        let mut g = s.geometry.clone();
        g.vertices.iter_mut().for_each(|v| v.albedo = [albedo; 3]);
        s.set_geometry(g);
        gpu_matches_twin(&s, &format!("albedo {albedo}"));
    }
}

/// A closed room lit only through an opening in its roof, the camera inside, the sun below
/// the horizon: the sky through the slot is the only light.
fn room(offset: Vec3) -> Scene {
    let mut case = Case::new([0.3, 1.0, 0.2], [1.5, 0.3, 1.2], Vec3::new(0.3, -0.2, 0.2));
    case.size = (48, 36);
    case.vfov_deg = 80.0;
    case.ground = None;
    let room = open_box(Vec3::new(-2.0, 0.0, -2.0), Vec3::new(4.0, 2.5, 4.0));
    // A roof over most of the opening: the sky comes in through a 1 m slot.
    let roof = cuboid(Vec3::new(-2.0, 2.5, -2.0), Vec3::new(3.0, 0.1, 4.0));
    case.objects.push(Object::caster("roof", roof).at(offset.as_dvec3().to_array()));
    case.objects.push(Object::caster("room", room).at(offset.as_dvec3().to_array()));
    case.eye += offset.as_dvec3();
    case.target += offset.as_dvec3();
    let mut scene = case.scene();
    scene.file.sky_light.mode = SkyLightMode::Occluded;
    scene.file.sky_light.patch_size_m = 0.25;
    scene
}

#[test]
fn a_room_lit_through_a_slot_gets_the_sky_it_sees_even_10_km_from_the_origin() {
    let scene = room(Vec3::ZERO);
    let (gpu, _) = gpu_matches_twin(&scene, "room lit through a slot");
    let mut open = scene.clone();
    open.file.sky_light.mode = SkyLightMode::Unoccluded;
    let (reference, noise) = truth(&open, 1024);
    let e_open = relative_error(&direct(&open), &reference);
    let e_occluded = relative_error(&gpu, &reference);
    eprintln!("room: unoccluded {e_open:.3}, occluded {e_occluded:.3} (truth noise {noise:.4})");
    // Unoccluded light fills the room with the whole sky; occluded light lets in what the slot
    // shows. (The truth's own noise is high here: few cosine samples find the slot.)
    assert!(e_open > 5.0 * e_occluded && e_occluded < 0.08, "unoccluded {e_open}, occluded {e_occluded}");
    // 10 km out, the same room shades the same.
    let far = room(Vec3::new(10_000.0, 0.0, 7_000.0));
    let (far_gpu, _) = gpu_matches_twin(&far, "room 12 km from the origin");
    let e_far = relative_error(&far_gpu, &gpu);
    eprintln!("room 12 km out against at the origin: {e_far:.4}");
    assert!(e_far < 0.02, "{e_far}");
    // Bounce light in the closed room, culled to what the camera inside sees, far out too.
    let mut culled = far.clone();
    culled.file.sky_light.mode = SkyLightMode::RadiosityCulled;
    let (gpu, _) = gpu_matches_twin(&culled, "room 12 km out, radiosity-culled");
    let report = gpu.radiosity.expect("radiosity reports its residual");
    assert!(report.converged && report.culling.is_some_and(|c| c.gathered > 0), "{report:?}");
}

#[test]
fn the_graph_says_why_sky_occlusion_does_not_run() {
    let explain = |s: &Scene| daylit::graph::explain(&daylit::renderer::compile_for_explain(s, &[]));
    let unoccluded = default_scene(64, 36, SkyLightMode::Unoccluded);
    assert!(explain(&unoccluded)
        .contains("skipped   sky-occlusion            [sky occlusion] sky_light.mode is \"unoccluded\""));
    // Looking straight up from beside the objects: no surface in view.
    let mut up = default_scene(64, 36, SkyLightMode::Occluded);
    let desc = daylit::scene::description::CameraDesc {
        position: [0.0, 30.0, 0.0],
        target: [0.001, 60.0, 0.0],
        vfov_deg: 30.0,
        intrinsics: None,
        near_m: None,
        gltf_camera: None,
    };
    up.camera = daylit::camera::Camera::from_desc(&desc, 64, 36).unwrap();
    let text = explain(&up);
    assert!(
        text.contains("skipped   sky-occlusion") && text.contains("no surface in view receives sky light"),
        "{text}"
    );
    assert!(explain(&default_scene(64, 36, SkyLightMode::Occluded)).contains("scheduled sky-occlusion"));
}

/// The full truth: every bounce, ended by Russian roulette.
fn full_truth(scene: &Scene, spp: u32) -> (FrameImages, f64) {
    let settings = PathSettings { samples_per_pixel: spp, max_bounces: None, seed: 5, sun: SunSampling::Point };
    let (f, noise) = CpuRenderer::new(scene)
        .path_trace(scene, &[Aov::Depth], settings, &|| {}, &mut Profiler::default())
        .expect("not interrupted");
    (f, noise.relative)
}

#[test]
fn radiosity_error_against_the_full_truth() {
    let unoccluded = default_scene(96, 54, SkyLightMode::Unoccluded);
    let (reference, noise) = full_truth(&unoccluded, 1024);
    let mut errors = Vec::new();
    for mode in
        [SkyLightMode::Unoccluded, SkyLightMode::Occluded, SkyLightMode::Radiosity, SkyLightMode::RadiosityCulled]
    {
        let s = default_scene(96, 54, mode);
        let t = std::time::Instant::now();
        let e = relative_error(&direct(&s), &reference);
        eprintln!("{mode:?}: {e:.4} ({:?})", t.elapsed());
        errors.push(e);
    }
    eprintln!("truth noise {noise:.4}");
    // Radiosity is the mode that approaches the full truth (measured: unoccluded 0.124,
    // occluded 0.126, radiosity 0.015, culled 0.015). `occluded` has no bounce, so against the
    // full truth it is not better than `unoccluded`, whose sky in shadowed places stands in for
    // the missing bounce; it is held to the direct light above. Culling adds at most 5%.
    assert!(errors[2] < errors[1] && errors[2] < errors[0] / 3.0, "{errors:?}");
    assert!(errors[3] <= 1.05 * errors[2], "culled {} against radiosity {}", errors[3], errors[2]);
}

#[test]
fn gpu_radiosity_agrees_with_its_twin_and_its_residual_falls() {
    let (instance, device) = common::gpu();
    {
        let scene = default_scene(96, 54, SkyLightMode::Radiosity);
        let mut r = GpuRenderer::new(device, &scene).unwrap();
        let aovs = [Aov::Depth, Aov::Indirect];
        let gpu = r.render(&scene, &aovs, 1, &mut Profiler::default()).unwrap();
        assert!(gpu.find_non_finite().is_none());
        let cpu = CpuRenderer::new(&scene).render(&scene, &aovs, &mut Profiler::default());
        let err = relative_error(&gpu, &cpu);
        // The `indirect` AOV: the bounce each pixel reflects, the same on both.
        let (gi, ci) = (&gpu.aovs[&Aov::Indirect], &cpu.aovs[&Aov::Indirect]);
        let mean = ci.iter().sum::<f32>() / ci.len() as f32;
        let diff = gi.iter().zip(ci).map(|(a, b)| (a - b).abs()).sum::<f32>() / ci.len() as f32;
        eprintln!("indirect AOV: mean {mean:.4}, mean difference GPU-CPU {diff:.2e}");
        assert!(mean > 0.0 && diff < 2e-3 * mean, "indirect: mean {mean}, difference {diff}");
        let (g, c) = (gpu.radiosity.clone().unwrap().residuals, cpu.radiosity.clone().unwrap().residuals);
        eprintln!("radiosity GPU against CPU twin: {err:.5}; residuals GPU {g:.3?}, CPU {c:.3?}");
        // The links are the same rays through two BVHs: a ray that meets two triangles at one
        // edge may take either, whose elements hold nearly the same radiance; the residuals,
        // sums of each iteration's change, follow within 2%.
        assert!(err < 2e-3, "{err}");
        // Both stop at the first iteration within the tolerance.
        assert_eq!(g.len(), c.len(), "iterations GPU {g:?}, CPU {c:?}");
        assert!(gpu.radiosity.as_ref().unwrap().converged && g.len() < scene.file.sky_light.iterations as usize);
        for (a, b) in g.iter().zip(&c) {
            assert!((a - b).abs() <= 0.02 * b.max(1e-9), "GPU residual {a} against CPU {b}");
        }
        assert!(g.windows(2).all(|w| w[1] < w[0]), "the residual falls every iteration: {g:?}");
        assert!(g.last().unwrap() / g[0] < 1e-3, "{g:?}");
        // The next frame has nothing left to solve: the converged solution is reused.
        r.render(&scene, &aovs, 1, &mut Profiler::default()).unwrap();
        // The second frame reuses the links.
        let explain = daylit::graph::explain(&r.compile(&scene, &[]));
        assert!(explain.contains("reused    radiosity-links"), "{explain}");
        assert!(
            explain.contains("reused    radiosity-gather") && explain.contains("converged in frame 0"),
            "{explain}"
        );
    }
    common::assert_no_validation_messages(&instance);
}

#[test]
fn radiosity_conserves_energy_at_albedo_one_and_adds_nothing_at_albedo_zero() {
    // The white room lit through a slot: every bounce stays inside, so the solve converges
    // slowly, but monotonically, and no element side ever gets brighter than the sky.
    let mut white = room(Vec3::ZERO);
    white.file.sky_light.mode = SkyLightMode::Radiosity;
    white.file.sky_light.iterations = 40;
    white.file.sky.model = daylit::sky::model::SkyModel::Constant;
    white.file.sky.background = [0.8, 1.0, 1.3];
    white.set_sun_direction(white.lighting.sun_direction.0);
    let mut g = white.geometry.clone();
    g.vertices.iter_mut().for_each(|v| v.albedo = [1.0; 3]);
    white.set_geometry(g);
    let cpu = CpuRenderer::new(&white);
    let sky = cpu.sky_light().unwrap();
    let frame = sky.frame(&white, &[]);
    let solution = frame.bounce.as_ref().unwrap();
    let r = &solution.residuals;
    assert!(r.windows(2).all(|w| w[1] <= w[0]), "residual must not grow: {r:?}");
    // Nothing emits and nothing absorbs: the exact solution is the sky's radiance everywhere,
    // which the iteration approaches from below. Sky and bounce come from the same link rays, so
    // each element side's B is a mean of what its rays see: no side gets brighter than the sky.
    let brightest = solution.b.iter().map(|b| b.z).fold(0.0f32, f32::max);
    let mean = solution.b.iter().map(|b| b.z).sum::<f32>() / solution.b.len() as f32;
    eprintln!(
        "white room: residual {:.3e} -> {:.3e}, blue of B: mean {mean:.3}, brightest {brightest:.3} (sky 1.3)",
        r[0],
        r.last().unwrap()
    );
    assert!(brightest.is_finite() && brightest <= 1.3 * (1.0 + 1e-5), "brighter than the sky: {brightest}");
    assert!(mean > 0.5 * 1.3, "the bounces fill the room: {mean}");
    let (gpu, _) = gpu_matches_twin(&white, "white room, radiosity");
    assert!(gpu.radiosity.unwrap().residuals.windows(2).all(|w| w[1] <= w[0] * (1.0 + 1e-6)));
    // Black everywhere: radiosity adds nothing to the occluded sky light.
    let mut black = default_scene(64, 36, SkyLightMode::Radiosity);
    let mut g = black.geometry.clone();
    g.vertices.iter_mut().for_each(|v| v.albedo = [0.0; 3]);
    black.set_geometry(g);
    let (gpu, _) = gpu_matches_twin(&black, "albedo 0, radiosity");
    assert!(gpu.radiosity.unwrap().residuals.iter().all(|r| *r == 0.0));
}
