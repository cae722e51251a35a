//! Sky light inside an enclosure: a white 2 m box of zero-thickness walls standing on the
//! ground, open towards the camera, lit by the sky alone (sun below the horizon). Per surface
//! group (floor inside, back wall, side walls, ceiling) `occluded` is held to the path tracer's
//! direct light and `radiosity` to its full light (issue 23: within 5% on every group).
//!
//! The comparison with the path tracer is ignored: it fails today, and says by how much.
//! Measured on the CPU twin (64x48, 512 spp, truth noise 1.2%):
//! - `occluded`: floor -0.2%, back wall +61%, side walls +58%.
//! - `radiosity`: floor +17%, walls +35% to +41%, ceiling +28%.
//!
//! The walls' excess comes from the transfer's estimator. It takes the exact open-sky transfer
//! and subtracts the SH sky of the blocked rays above the horizon. There, SH9 holds less than
//! the sky does, because its smoothing moved part of the sky below the horizon, and that part
//! is never subtracted. With most of a wall's sky blocked, what is left is about that moved
//! share. Subtracting the blocked rays below the horizon too overshoots (-29% and -20%).
//!
//! A ratio estimator would fix it: the open transfer times the visible share of the sky over
//! the same rays, which is two transfers per side. That fix, and the one estimator for the
//! sky fraction and the bounce from the same rays that the issue asks for, are not built yet.
//!
//! The GPU is held to the twin in the same box from 32 to 1024 rays (not ignored).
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
#[ignore = "fails today (occluded +59% on the back wall): issue 23, item 3, not built yet"]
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
        let cpu = &twin.sky_light().expect("occluded mode has transfers").transfers;
        assert_eq!(transfer.len(), 9 * cpu.len());
        let worst = |e: usize| (0..9).map(|k| (transfer[9 * e + k] - cpu[e][k]).abs()).fold(0.0f32, f32::max);
        let differing = (0..cpu.len()).filter(|&e| worst(e) > 1e-3).count();
        let cpu_frame = twin.render(&s, &[Aov::Depth, Aov::Normal], &mut Profiler::default());
        let mut line = Vec::new();
        for (name, pixels) in groups(&cpu_frame, &s) {
            let (g, c) = (mean(&gpu, &pixels), mean(&cpu_frame, &pixels));
            // The ceiling gets no direct sky: both are 0 there.
            let error = if c > 1e-9 { g / c - 1.0 } else { g };
            line.push(format!("{name} {:+.2}%", 100.0 * error));
            assert!(error.abs() < 5e-3, "{rays} rays, {name}: GPU {g:.4e} against the twin's {c:.4e}");
        }
        eprintln!(
            "{rays} rays: {differing} of {} element sides differ by more than 1e-3; GPU/twin {}",
            cpu.len(),
            line.join(", ")
        );
        // Rays grazing the seams between walls and floor may go either way in the two f32 BVH
        // walks (measured: 32 and 43 sides of 9618 at 32 and 1024 rays); a cut-short ray set
        // gave 2557 at 1024.
        assert!(differing * 100 <= cpu.len(), "{rays} rays: {differing} of {} sides differ", cpu.len());
    }
    drop(device);
    common::assert_no_validation_messages(&instance);
}
