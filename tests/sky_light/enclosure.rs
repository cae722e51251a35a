//! Sky light inside an enclosure: a white 2 m box of zero-thickness walls standing on the
//! ground, open towards the camera, lit by the sky alone (sun below the horizon). Per surface
//! group (floor inside, back wall, side walls, ceiling) `occluded` is held to the path tracer's
//! direct light and `radiosity` to its full light (issue 23: within 5% on every group).
//!
//! Measured on the CPU twin (64x48, 512 spp, truth noise 1.2%), against the path tracer:
//! - `occluded`: floor +3.8%, back wall +0.2%, side walls +2.6% (ceiling: no direct sky, 0 on
//!   both);
//! - `radiosity`: floor +1.9%, back wall +0.1%, side walls +0.0%, ceiling -0.4%.
//!
//! Before the estimators of `sky_light::occlusion::twin` (which say why) `occluded` was +61%
//! on the back wall and +58% on the side walls, `radiosity` +17% to +41%: the occluded sky
//! subtracted the blocked rays' SH sky from the open sky, which left on a wall the share of the
//! sky that SH9 smooths below the horizon, and radiosity took its sky and its bounce from
//! different rays.
//!
//! The GPU is held to the twin in the same box from 32 to 1024 rays, on a 6 m ground.
//!
//! The ground here is graded as `[ground]` makes it. On a two-triangle ground the floor inside
//! was +107%: a triangle is cut into at most 32 steps per edge (`elements::MAX_STEPS`), so the
//! floor's elements were 2 m wide and lit by the open sky beside the box. An imported scene
//! with a large ground triangle has that too.

#[path = "../common/mod.rs"]
mod common;

use common::cases::{cuboid, Case, Object};
use daylit::cpu::path::PathSettings;
use daylit::cpu::CpuRenderer;
use daylit::profile::Profiler;
use daylit::renderer::frame::images::FrameImages;
use daylit::renderer::shadows::truth::SunSampling;
use daylit::scene::description::SkyLightMode;
use daylit::scene::geometry::ground_grid;
use daylit::scene::{Aov, Scene};
use glam::Vec3;

/// The box: 2 m cube on the ground with its +Z side (towards the camera) and its bottom (the
/// ground is the floor) left out; single-sided triangles, no thickness.
fn scene(mode: SkyLightMode) -> Scene {
    scene_with_ground(mode, 60.0)
}

fn scene_with_ground(mode: SkyLightMode, ground_m: f32) -> Scene {
    let mut case = Case::new([0.6, 1.3, 5.5], [0.0, 0.9, 0.0], Vec3::new(0.3, -0.2, 0.2));
    case.size = (64, 48);
    case.vfov_deg = 45.0;
    let mut walls = cuboid(Vec3::new(-1.0, 0.0, -1.0), Vec3::splat(2.0));
    // append_box writes -Z, +Z, -Y, +Y, -X, +X, two triangles each: drop +Z and -Y.
    walls.indices.drain(6..18);
    walls.albedo.iter_mut().for_each(|a| *a = Vec3::ONE);
    case.objects.push(Object::caster("box", walls));
    // The ground as `[ground]` makes it: a grid as fine as the elements near the box (a
    // two-triangle ground would give the floor inside elements 2 m wide, lit by the open sky
    // beside the box).
    case.ground = None;
    let focus = Some((Vec3::new(-1.0, 0.0, -1.0), Vec3::new(1.0, 2.0, 1.0)));
    let ground = ground_grid(ground_m, Vec3::splat(0.3), focus, 0.25);
    case.objects.push(Object { receives: true, casts: false, ..Object::caster("ground", ground) });
    let mut scene = case.scene();
    scene.file.sky_light.mode = mode;
    scene.file.sky_light.patch_size_m = 0.25;
    scene
}

fn path_trace(scene: &Scene, bounces: Option<u32>, spp: u32) -> FrameImages {
    let settings = PathSettings { samples_per_pixel: spp, max_bounces: bounces, seed: 3, sun: SunSampling::Point };
    let aovs = [Aov::Depth, Aov::Normal];
    let (f, noise) = CpuRenderer::new(scene)
        .path_trace(scene, &aovs, settings, &|| {}, &mut Profiler::default())
        .expect("not interrupted");
    eprintln!("path tracer ({bounces:?} bounces, {spp} spp): noise {:.4}", noise.relative);
    f
}

/// The surface groups inside the box, by the pixel's normal and where it is.
fn groups(truth: &FrameImages, scene: &Scene) -> Vec<(&'static str, Vec<usize>)> {
    let (depth, normal) = (&truth.aovs[&Aov::Depth], &truth.aovs[&Aov::Normal]);
    let c = &scene.camera;
    let mut out: Vec<(&'static str, Vec<usize>)> =
        ["floor", "back wall", "side walls", "ceiling"].iter().map(|n| (*n, Vec::new())).collect();
    for i in 0..depth.len() {
        if depth[i] <= 0.0 {
            continue;
        }
        let (x, y) = (i as u32 % truth.width, i as u32 / truth.width);
        let ray = c.primary_ray(x, y);
        let p = c.position.as_vec3() + ray * (depth[i] / ray.dot(c.forward.as_vec3()));
        let inside = p.x.abs() < 0.95 && p.z.abs() < 0.95 && p.y < 1.95;
        let n = Vec3::from_slice(&normal[3 * i..3 * i + 3]);
        let k = match () {
            _ if inside && p.y.abs() < 0.02 && n.y > 0.9 => 0,
            _ if n.z > 0.9 && (p.z + 1.0).abs() < 0.02 && p.x.abs() < 0.95 => 1,
            _ if n.x.abs() > 0.9 && (p.x.abs() - 1.0).abs() < 0.02 && p.z.abs() < 0.95 => 2,
            _ if n.y < -0.9 && (p.y - 2.0).abs() < 0.02 => 3,
            _ => continue,
        };
        out[k].1.push(i);
    }
    out
}

fn luminance(p: &[f32; 4]) -> f64 {
    0.2126 * p[0] as f64 + 0.7152 * p[1] as f64 + 0.0722 * p[2] as f64
}

fn mean(f: &FrameImages, pixels: &[usize]) -> f64 {
    pixels.iter().map(|&i| luminance(&f.hdr[i])).sum::<f64>() / pixels.len().max(1) as f64
}

#[test]
fn sky_light_inside_an_open_box_matches_the_path_tracer_on_every_surface_group() {
    let direct = path_trace(&scene(SkyLightMode::Unoccluded), Some(0), 512);
    let full = path_trace(&scene(SkyLightMode::Unoccluded), None, 512);
    let g = groups(&direct, &scene(SkyLightMode::Unoccluded));
    let mut failures = Vec::new();
    for (mode, truth) in [(SkyLightMode::Occluded, &direct), (SkyLightMode::Radiosity, &full)] {
        let s = scene(mode);
        let cpu = CpuRenderer::new(&s).render(&s, &[Aov::Depth], &mut Profiler::default());
        for (name, pixels) in &g {
            assert!(pixels.len() >= 40, "{name}: only {} pixels", pixels.len());
            let (m, t) = (mean(&cpu, pixels), mean(truth, pixels));
            // A group the sky does not reach directly (the ceiling, for the direct light) is held
            // to an absolute bound instead.
            let error = if t > 1e-9 { m / t - 1.0 } else { m };
            eprintln!("{mode:?} {name:<11} {} px: cpu {m:.3e} truth {t:.3e} ({:+.1}%)", pixels.len(), 100.0 * error);
            if error.abs() > 0.05 {
                failures.push(format!("{mode:?} {name}: {:+.1}%", 100.0 * error));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("; "));
}

/// GPU against CPU twin in the box (a 6 m ground, so that it runs in seconds) at the fewest and
/// the most rays: before sky-occlusion took its rays a chunk per dispatch, lavapipe's limit of
/// 65535 loop iterations per invocation (all loops together) cut the rays short past a few
/// hundred, and at 1024 rays the GPU's walls came out +130% against the twin's.
#[test]
fn gpu_and_twin_agree_in_the_box_from_32_to_1024_rays() {
    use daylit::renderer::GpuRenderer;
    let (instance, device) = common::gpu();
    for rays in [32u32, 1024] {
        let mut s = scene_with_ground(SkyLightMode::Occluded, 6.0);
        s.file.sky_light.rays = rays;
        let mut r = GpuRenderer::new(device.clone(), &s).unwrap();
        r.captures.sky_transfer = true;
        let gpu = r.render(&s, &[Aov::Depth], 1, &mut Profiler::default()).unwrap();
        let transfer = gpu.sky_transfer.clone().expect("captured");
        let twin = CpuRenderer::new(&s);
        let cpu = &twin.sky_light().expect("occluded mode traces visibility").visibility;
        assert_eq!(transfer.len(), cpu.len());
        let words = daylit::renderer::sky_light::occlusion::twin::words_per_side(rays);
        let sides = cpu.len() / words;
        let differs = |e: usize| (0..words).any(|w| transfer[e * words + w] != cpu[e * words + w]);
        let differing = (0..sides).filter(|&e| differs(e)).count();
        let cpu_frame = twin.render(&s, &[Aov::Depth, Aov::Normal], &mut Profiler::default());
        let mut line = Vec::new();
        for (name, pixels) in groups(&cpu_frame, &s) {
            let (g, c) = (mean(&gpu, &pixels), mean(&cpu_frame, &pixels));
            // The ceiling gets no direct sky: both are 0 there.
            let error = if c > 1e-9 { g / c - 1.0 } else { g };
            line.push(format!("{name} {:+.2}%", 100.0 * error));
            assert!(error.abs() < 1e-3, "{rays} rays, {name}: GPU {g:.4e} against the twin's {c:.4e}");
        }
        eprintln!(
            "{rays} rays: {differing} of {sides} element sides see the sky through other rays; GPU/twin {}",
            line.join(", ")
        );
        // Both walk the same flat BVH with the same ray-triangle test; a ray that grazes an
        // edge may still go either way with a rounding step of its direction (measured: 0 and 1
        // sides of 9618 at 32 and 1024 rays). Before the twin walked that BVH too, the scene's
        // wide BVH let rays slip past the walls at their foot (32 and 43 sides, the floor -0.4%),
        // and before sky-occlusion took its rays a chunk a dispatch 2557 differed at 1024.
        assert!(differing * 1000 <= sides, "{rays} rays: {differing} of {sides} sides differ");
    }
    drop(device);
    common::assert_no_validation_messages(&instance);
}
