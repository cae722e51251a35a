//! Radiosity in enclosures of several proportions against the path tracer (issue 35): a 2 m
//! cube and a 4 x 2 x 2 m box open towards the camera, and a courtyard between two long walls;
//! walls and ground of albedo 0.5 and 0.9; under the sky alone (the sun below the horizon) and
//! with the sun. Per surface group (floor, walls, ceiling) radiosity is to be within 2% of the
//! path tracer, on the CPU twin and on the GPU.
//!
//! Measured (64x48, 512 spp, a 20 m ground): every group within 2% on both backends (the GPU
//! equals the twin to 0.01%); the worst are the long box's ceiling and walls with the sun,
//! -1.82% and -1.48% (albedo 0.5 and 0.9), and under the sky alone every group is within 0.9%.
//! Before the elements were split at contacts (`sky_light::twin::contacts`), the cube's floor
//! was +4.45%, its walls +2.42% and the long box's ceiling +2.10% under the sky alone (albedo
//! 0.5). The ground's element on a wall's foot sent its rays from the wall's own plane and saw
//! the open sky outside as much as the box inside. More rays did not help (1024: +4.37%);
//! patches half as large did (+1.34%).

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

#[derive(Clone, Copy, Debug)]
enum Shape {
    Cube,
    Long,
    Courtyard,
}

/// The enclosure's extent: x and z centred on 0, y from 0.
fn size(shape: Shape) -> Vec3 {
    match shape {
        Shape::Cube => Vec3::splat(2.0),
        Shape::Long => Vec3::new(4.0, 2.0, 2.0),
        Shape::Courtyard => Vec3::new(3.0, 4.0, 12.0),
    }
}

fn scene(shape: Shape, albedo: f32, sun: bool, ground_m: f32) -> Scene {
    let s = size(shape);
    let (eye, target) = match shape {
        Shape::Cube => ([0.6, 1.3, 5.5], [0.0, 0.9, 0.0]),
        Shape::Long => ([1.0, 1.3, 7.0], [0.0, 0.9, 0.0]),
        Shape::Courtyard => ([0.3, 3.5, 13.0], [0.0, 1.0, 0.0]),
    };
    // Below the horizon: the sky alone. Above: from the open side, so it reaches inside.
    let to_sun = if sun { Vec3::new(0.35, 0.75, 0.55) } else { Vec3::new(0.3, -0.2, 0.2) };
    let mut case = Case::new(eye, target, to_sun);
    case.size = (64, 48);
    case.vfov_deg = 45.0;
    let mut walls = cuboid(Vec3::new(-0.5 * s.x, 0.0, -0.5 * s.z), s);
    // append_box writes -Z, +Z, -Y, +Y, -X, +X, two triangles each.
    match shape {
        // Drop the +Z side (open towards the camera) and the bottom (the ground is the floor).
        Shape::Cube | Shape::Long => drop(walls.indices.drain(6..18)),
        // Only the two long walls.
        Shape::Courtyard => drop(walls.indices.drain(0..24)),
    }
    walls.albedo.iter_mut().for_each(|a| *a = Vec3::splat(albedo));
    case.objects.push(Object::caster("walls", walls));
    case.ground = None;
    let focus = Some((Vec3::new(-0.5 * s.x, 0.0, -0.5 * s.z), Vec3::new(0.5 * s.x, s.y, 0.5 * s.z)));
    let ground = ground_grid(ground_m, Vec3::splat(albedo), focus, 0.25);
    case.objects.push(Object { receives: true, casts: false, ..Object::caster("ground", ground) });
    let mut scene = case.scene();
    scene.file.sky_light.mode = SkyLightMode::Radiosity;
    scene.file.sky_light.patch_size_m = 0.25;
    scene
}

/// The surface groups inside, by the pixel's normal and where it is.
fn groups(truth: &FrameImages, scene: &Scene, shape: Shape) -> Vec<(&'static str, Vec<usize>)> {
    let (depth, normal) = (&truth.aovs[&Aov::Depth], &truth.aovs[&Aov::Normal]);
    let (c, h) = (&scene.camera, 0.5 * size(shape));
    let mut out: Vec<(&'static str, Vec<usize>)> =
        ["floor", "walls", "ceiling"].iter().map(|n| (*n, Vec::new())).collect();
    for i in 0..depth.len() {
        if depth[i] <= 0.0 {
            continue;
        }
        let (x, y) = (i as u32 % truth.width, i as u32 / truth.width);
        let ray = c.primary_ray(x, y);
        let p = c.position.as_vec3() + ray * (depth[i] / ray.dot(c.forward.as_vec3()));
        let n = Vec3::from_slice(&normal[3 * i..3 * i + 3]);
        let within = |v: f32, half: f32| v.abs() < half - 0.05;
        let k = match () {
            _ if within(p.x, h.x) && within(p.z, h.z) && p.y.abs() < 0.02 && n.y > 0.9 => 0,
            _ if n.z > 0.9 && (p.z + h.z).abs() < 0.02 && within(p.x, h.x) && !matches!(shape, Shape::Courtyard) => 1,
            _ if n.x.abs() > 0.9 && (p.x.abs() - h.x).abs() < 0.02 && within(p.z, h.z) && n.x * p.x < 0.0 => 1,
            _ if n.y < -0.9 && (p.y - 2.0 * h.y).abs() < 0.02 && !matches!(shape, Shape::Courtyard) => 2,
            _ => continue,
        };
        out[k].1.push(i);
    }
    out.retain(|g| !g.1.is_empty());
    out
}

fn luminance(p: &[f32; 4]) -> f64 {
    0.2126 * p[0] as f64 + 0.7152 * p[1] as f64 + 0.0722 * p[2] as f64
}

fn mean(f: &FrameImages, pixels: &[usize]) -> f64 {
    pixels.iter().map(|&i| luminance(&f.hdr[i])).sum::<f64>() / pixels.len().max(1) as f64
}

#[test]
fn radiosity_within_two_percent_of_the_path_tracer_in_enclosures() {
    let (instance, device) = common::gpu();
    let mut failures = Vec::new();
    let mut table = vec!["| enclosure | albedo | light | group | pixels | path tracer | twin | GPU |".to_string()];
    table.push("|---|---:|---|---|---:|---:|---:|---:|".into());
    for shape in [Shape::Cube, Shape::Long, Shape::Courtyard] {
        for albedo in [0.5f32, 0.9] {
            for sun in [false, true] {
                let s = scene(shape, albedo, sun, 20.0);
                let settings =
                    PathSettings { samples_per_pixel: 512, max_bounces: None, seed: 3, sun: SunSampling::Point };
                let (truth, noise) = CpuRenderer::new(&s)
                    .path_trace(&s, &[Aov::Depth, Aov::Normal], settings, &|| {}, &mut Profiler::default())
                    .expect("not interrupted");
                let cpu = CpuRenderer::new(&s).render(&s, &[Aov::Depth], &mut Profiler::default());
                let mut r = daylit::renderer::GpuRenderer::new(device.clone(), &s).unwrap();
                let gpu = r.render(&s, &[Aov::Depth], 1, &mut Profiler::default()).unwrap();
                assert!(gpu.find_non_finite().is_none() && cpu.find_non_finite().is_none());
                let light = if sun { "sky and sun" } else { "sky" };
                for (name, pixels) in groups(&truth, &s, shape) {
                    let t = mean(&truth, &pixels);
                    let (c, g) = (mean(&cpu, &pixels) / t - 1.0, mean(&gpu, &pixels) / t - 1.0);
                    table.push(format!(
                        "| {shape:?} | {albedo} | {light} | {name} | {} | {t:.4e} (noise {:.2}%) | {:+.2}% | {:+.2}% |",
                        pixels.len(),
                        100.0 * noise.relative,
                        100.0 * c,
                        100.0 * g
                    ));
                    if pixels.len() < 30 {
                        failures.push(format!("{shape:?} {albedo} {light} {name}: only {} pixels", pixels.len()));
                    }
                    for (backend, e) in [("twin", c), ("GPU", g)] {
                        if e.abs() > 0.02 {
                            failures.push(format!("{shape:?} {albedo} {light} {name} {backend}: {:+.2}%", 100.0 * e));
                        }
                    }
                }
            }
        }
    }
    eprintln!("{}", table.join("\n"));
    drop(device);
    common::assert_no_validation_messages(&instance);
    assert!(failures.is_empty(), "{}", failures.join("; "));
}
