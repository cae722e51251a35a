//! Sky occlusion and radiosity rays respect alpha masks: the ground under a canopy whose
//! texture's alpha is a checkerboard sees as much sky as under the checkerboard cut as
//! geometry, far more than under the same canopy solid, and the GPU's BVH rays (alpha tested in
//! `bvh.glsl`) agree with the CPU twin's.

#[path = "../common/mod.rs"]
mod common;

use common::cases::{Case, Object};
use common::gltf_assets;
use daylit::cpu::CpuRenderer;
use daylit::profile::Profiler;
use daylit::renderer::frame::images::FrameImages;
use daylit::renderer::GpuRenderer;
use daylit::scene::description::SkyLightMode;
use daylit::scene::material::AlphaMode;
use daylit::scene::{object_transform, Aov, Scene};
use glam::Vec3;

#[derive(Clone, Copy, PartialEq, Debug)]
enum Canopy {
    Masked,
    Cut,
    Solid,
}

/// A 2 m square canopy 1 m above the ground, lit by a constant sky only (the sun below the
/// horizon), seen from the side so that the ground under it is in view.
fn scene(canopy: Canopy, mode: SkyLightMode) -> Scene {
    let min = [-1.0, -1.0, 0.0];
    let mesh = match canopy {
        Canopy::Cut => gltf_assets::checker_geometry(min, 2.0, 2.0, 4),
        _ => {
            let mut m = gltf_assets::load("sky-alpha", "canopy.gltf", &gltf_assets::checker_quad(min, 2.0, 2.0, 4, 4));
            if canopy == Canopy::Solid {
                m.materials[0].alpha = AlphaMode::Opaque;
            }
            m
        }
    };
    let mut case = Case::new([0.0, 0.6, 3.5], [0.0, 0.2, 0.0], Vec3::new(0.2, -0.4, 0.3));
    case.size = (64, 48);
    case.ground = Some(8.0);
    let mut o = Object::caster("canopy", mesh);
    // Turned flat (about x) and lifted: the quad's plane becomes y = 1.
    o.transform = object_transform([0.0, 1.0, 0.0], [-90.0, 0.0, 0.0], [1.0; 3]);
    case.objects.push(o);
    let mut s = case.scene();
    s.file.sky.model = daylit::sky::model::SkyModel::Constant;
    s.file.sky.background = [1.0, 1.0, 1.0];
    s.file.sky_light.mode = mode;
    s.file.sky_light.patch_size_m = 0.25;
    s.set_sun_direction(Vec3::new(0.2, -0.4, 0.3));
    s
}

/// The mean HDR over the ground pixels under the middle of the canopy.
fn under(f: &FrameImages, s: &Scene) -> f32 {
    let (w, h) = (f.width, f.height);
    let depth = &f.aovs[&Aov::Depth];
    let cam = &s.camera;
    let (mut sum, mut n) = (0.0, 0);
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) as usize;
            let dir = cam.primary_ray(x, y);
            let p = cam.position.as_vec3() + dir * depth[i] / dir.dot(cam.forward.as_vec3());
            if depth[i] > 0.0 && p.y.abs() < 0.01 && p.x.abs() < 0.6 && p.z.abs() < 0.6 {
                sum += common::images::luminance(&f.hdr[i]) as f32;
                n += 1;
            }
        }
    }
    assert!(n >= 20, "{n} ground pixels under the canopy");
    sum / n as f32
}

#[test]
fn sky_rays_see_through_the_holes_of_a_masked_canopy_on_gpu_and_cpu() {
    let (instance, device) = common::gpu();
    for mode in [SkyLightMode::Occluded, SkyLightMode::Radiosity] {
        let mut light = Vec::new();
        for canopy in [Canopy::Masked, Canopy::Cut, Canopy::Solid] {
            let s = scene(canopy, mode);
            let aovs = [Aov::Depth];
            let cpu = CpuRenderer::new(&s).render(&s, &aovs, &mut Profiler::default());
            let gpu = {
                let mut r = GpuRenderer::new(device.clone(), &s).unwrap();
                r.render(&s, &aovs, 1, &mut Profiler::default()).unwrap()
            };
            let error = common::images::relative_error(&gpu, &cpu);
            let (g, c) = (under(&gpu, &s), under(&cpu, &s));
            eprintln!("{mode:?} {canopy:?}: under the canopy GPU {g:.4}, CPU {c:.4}; frame GPU against CPU {error:.5}");
            assert!(error < 2e-3, "{mode:?} {canopy:?}: GPU against CPU twin {error}");
            light.push(c);
        }
        let (masked, cut, solid) = (light[0], light[1], light[2]);
        assert!((masked - cut).abs() <= 0.03 * cut, "{mode:?}: masked {masked} against cut {cut}");
        assert!(masked > 1.3 * solid, "{mode:?}: the holes let sky through: masked {masked}, solid {solid}");
    }
    drop(device);
    common::assert_no_validation_messages(&instance);
}
