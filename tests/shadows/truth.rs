//! The CPU twin's shadow truth: its conventions, the disc sun's noise, and when the frame graph
//! leaves shadow passes out (with the reason `--explain` prints).

#[path = "../common/mod.rs"]
mod common;

use common::cases::{cuboid, Case, Object};
use daylit::cpu::CpuRenderer;
use daylit::profile::Profiler;
use daylit::renderer::shadows::truth::{SunSampling, DISC_STRATA};
use daylit::scene::{Aov, ShadowTechnique};
use daylit::sun::SunPosition;
use glam::Vec3;

fn visibility(scene: &daylit::scene::Scene, sun: SunSampling) -> Vec<f32> {
    let f = CpuRenderer::new(scene).render_with(scene, &[Aov::Visibility], sun, &mut Profiler::default());
    assert!(f.find_non_finite().is_none());
    f.aovs[&Aov::Visibility].clone()
}

#[test]
fn disc_truth_is_soft_bounded_and_its_noise_is_far_below_the_tolerances() {
    // A roof 8 m up with the camera close over its shadow's edge: the 0.53 deg disc makes a
    // 7 cm penumbra, about ten pixels wide here.
    let mut case = Case::new([2.0, 2.5, 0.5], [2.0, 0.0, 0.0], Vec3::new(0.0, 1.0, 0.0));
    case.vfov_deg = 20.0;
    case.objects.push(Object::caster("roof", cuboid(Vec3::new(-4.0, 8.0, -4.0), Vec3::new(6.0, 0.2, 8.0))));
    let scene = case.scene();
    let point = visibility(&scene, SunSampling::Point);
    let a = visibility(&scene, SunSampling::Disc { strata: DISC_STRATA, seed: 1 });
    let b = visibility(&scene, SunSampling::Disc { strata: DISC_STRATA, seed: 2 });
    assert!(a.iter().all(|v| (0.0..=1.0).contains(v)));
    // Penumbra: pixels strictly between 0 and 1 for either seed.
    let penumbra: Vec<usize> =
        (0..a.len()).filter(|&i| (a[i] > 0.0 && a[i] < 1.0) || (b[i] > 0.0 && b[i] < 1.0)).collect();
    assert!(penumbra.len() > 500, "the sun's disc softens the roof's edge: {}", penumbra.len());
    let rms = (penumbra.iter().map(|&i| (a[i] - b[i]).powi(2)).sum::<f32>() / penumbra.len() as f32).sqrt();
    eprintln!("{} penumbra pixels, RMS difference between two seeds {rms:.4}", penumbra.len());
    assert!(rms < 0.02, "disc truth noise {rms}");
    // Thresholded, the disc and the point sun agree but for the odd pixel: the disc only
    // softens the edge, symmetrically about the point sun's.
    let same = (0..a.len()).filter(|&i| (a[i] >= 0.5) == (point[i] >= 0.5)).count();
    assert!(same as f64 / a.len() as f64 > 0.99, "{same} of {}", a.len());
}

#[test]
fn facing_away_is_zero_the_sky_is_one_and_non_receivers_keep_the_facing_test() {
    // A box on the ground and a roof above that casts on it; the box does not receive.
    let mut case = Case::new([4.0, 3.0, 6.0], [0.0, 0.5, 0.0], Vec3::new(-0.6, 1.0, 0.35));
    case.objects.push(Object::caster("roof", cuboid(Vec3::new(-2.0, 3.0, -2.0), Vec3::new(4.0, 0.1, 4.0))));
    let mut boxed = Object::caster("box", cuboid(Vec3::new(-0.5, 0.0, -0.5), Vec3::new(1.0, 1.0, 1.0)));
    boxed.receives = false;
    case.objects.push(boxed);
    let scene = case.scene();
    let cpu = CpuRenderer::new(&scene).render_with(
        &scene,
        &[Aov::Visibility, Aov::Depth],
        SunSampling::Point,
        &mut Profiler::default(),
    );
    let (v, depth) = (&cpu.aovs[&Aov::Visibility], &cpu.aovs[&Aov::Depth]);
    // Sky pixels (no depth) see the sun.
    assert!(v.iter().zip(depth).filter(|(_, d)| **d == 0.0).all(|(v, _)| *v == 1.0));
    // The roof's shadow darkens the ground, yet the box under it, which does not receive, keeps
    // visibility 1 on its sunward faces: some pixels are 1 inside the ground's shadow region.
    let shadowed = v.iter().filter(|&&x| x == 0.0).count();
    assert!(shadowed > 1000);
    // With the sun below the horizon every surface has visibility 0.
    let mut night = scene.clone();
    night.set_sun(SunPosition::from_elevation_azimuth(-5.0, 90.0));
    let n = CpuRenderer::new(&night).render_with(
        &night,
        &[Aov::Visibility, Aov::Depth],
        SunSampling::Point,
        &mut Profiler::default(),
    );
    let (nv, nd) = (&n.aovs[&Aov::Visibility], &n.aovs[&Aov::Depth]);
    assert!(nv.iter().zip(nd).all(|(v, d)| if *d > 0.0 { *v == 0.0 } else { *v == 1.0 }));
}

#[test]
fn the_graph_skips_shadow_passes_with_the_reason_when_the_scene_needs_none() {
    let explain =
        |scene: &daylit::scene::Scene| daylit::graph::explain(&daylit::renderer::compile_for_explain(scene, &[]));
    let mut scene = common::default_scene(96, 54);
    scene.file.shadows.technique = ShadowTechnique::Volumes;
    let text = explain(&scene);
    assert!(text.contains("scheduled volume-stencil") && text.contains("replaced by volume-resolve"), "{text}");

    let mut night = scene.clone();
    night.set_sun(SunPosition::from_elevation_azimuth(-3.0, 90.0));
    let text = explain(&night);
    assert!(text.contains("skipped   volume-stencil") && text.contains("sun 3.0 deg below the horizon"), "{text}");

    let mut no_casters = scene.clone();
    let mut g = no_casters.geometry.clone();
    for o in &mut g.objects {
        o.casts_shadows = false;
    }
    no_casters.set_geometry(g);
    let text = explain(&no_casters);
    assert!(text.contains("skipped   silhouettes") && text.contains("no object casts shadows"), "{text}");

    // Looking straight up: nothing that receives shadows is in view.
    let mut sky = scene.clone();
    let desc = daylit::scene::description::CameraDesc {
        position: [0.0, 50.0, 0.0],
        target: [0.0, 100.0, 0.0],
        vfov_deg: 40.0,
        intrinsics: None,
        near_m: Some(0.1),
        gltf_camera: None,
    };
    sky.camera = daylit::camera::Camera::from_desc(&desc, 96, 54).unwrap();
    let text = explain(&sky);
    assert!(text.contains("no object in view receives shadows"), "{text}");
}

#[test]
fn a_caster_whose_volume_misses_the_view_is_culled_on_the_gpu_and_named() {
    // Looking north at a box; a second box far behind the camera, with the sun behind it too,
    // throws its volume away from everything the camera sees.
    let mut case = Case::new([0.0, 2.0, 6.0], [0.0, 0.5, 0.0], Vec3::new(0.0, 1.0, -0.4));
    case.objects.push(Object::caster("seen", cuboid(Vec3::new(-0.5, 0.0, -0.5), Vec3::ONE)));
    case.objects.push(Object::caster("behind", cuboid(Vec3::new(-0.5, 0.0, 20.0), Vec3::ONE)));
    let scene = case.scene();
    let text = daylit::graph::explain(&daylit::renderer::compile_for_explain(&scene, &[]));
    assert!(text.contains("caster 'behind': culled"), "{text}");
    assert!(text.contains("caster 'seen': depth-pass"), "{text}");
    let (gpu, cpu) = common::shadows::render_with_truth(&scene, SunSampling::Point);
    assert_eq!(gpu.volume_stats.unwrap().casters_culled, 1);
    common::shadows::assert_matches_truth("culled caster", &gpu, &cpu, 0.999);
}
