//! Sky light takes the texture's colour: radiosity's elements carry their texture's mean, so
//! the bounce off a wall whose vertices are white but whose texture is red reddens the ground
//! in front of it, on the GPU and in the CPU twin.

#[path = "../common/mod.rs"]
mod common;

use common::cases::{Case, Object};
use common::gltf_assets;
use daylit::cpu::CpuRenderer;
use daylit::profile::Profiler;
use daylit::renderer::frame::images::FrameImages;
use daylit::renderer::GpuRenderer;
use daylit::scene::description::SkyLightMode;
use daylit::scene::{Aov, Scene};
use glam::Vec3;

/// A 3 m by 2 m wall facing +z whose texture is `colour` everywhere, the sun in front of it.
fn wall(colour: [u8; 3]) -> Scene {
    let t = gltf_assets::Triangles {
        positions: vec![[-1.5, 0.0, 0.0], [1.5, 0.0, 0.0], [1.5, 2.0, 0.0], [-1.5, 2.0, 0.0]],
        normals: vec![[0.0, 0.0, 1.0]; 4],
        uvs: vec![[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]],
        indices: vec![0, 1, 2, 0, 2, 3],
    };
    let image = gltf_assets::png(8, 8, |_, _| [colour[0], colour[1], colour[2], 255]);
    let doc =
        gltf_assets::document(&t, serde_json::json!({ "pbrMetallicRoughness": {} }), &image, serde_json::json!({}));
    let mesh = gltf_assets::load("textured-bounce", "wall.gltf", &doc);
    let mut case = Case::new([0.0, 2.2, 4.5], [0.0, 0.3, 0.6], Vec3::new(0.0, 0.6, 0.8));
    case.size = (64, 48);
    case.ground = Some(8.0);
    case.objects.push(Object::caster("wall", mesh));
    let mut scene = case.scene();
    scene.file.sky_light.mode = SkyLightMode::Radiosity;
    scene.file.sky_light.patch_size_m = 0.4;
    scene
}

/// The mean indirect light (rgb) over the ground pixels within a metre in front of the wall.
fn bounce_in_front(f: &FrameImages, scene: &Scene) -> Vec3 {
    let (w, h) = (f.width, f.height);
    let (indirect, depth) = (&f.aovs[&Aov::Indirect], &f.aovs[&Aov::Depth]);
    let (mut sum, mut n) = (Vec3::ZERO, 0);
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) as usize;
            if depth[i] <= 0.0 {
                continue;
            }
            let p = scene.camera.position.as_vec3()
                + scene.camera.primary_ray(x, y) * depth[i]
                    / scene.camera.primary_ray(x, y).dot(scene.camera.forward.as_vec3());
            if p.y.abs() < 0.01 && (0.1..1.0).contains(&p.z) && p.x.abs() < 1.2 {
                sum += Vec3::new(indirect[3 * i], indirect[3 * i + 1], indirect[3 * i + 2]);
                n += 1;
            }
        }
    }
    assert!(n >= 30, "{n} ground pixels in front of the wall");
    sum / n as f32
}

#[test]
fn bounce_light_off_a_red_textured_wall_is_red_on_gpu_and_cpu() {
    let (red, white) = (wall([220, 30, 30]), wall([220, 220, 220]));
    let aovs = [Aov::Indirect, Aov::Depth];
    let cpu = |s: &Scene| CpuRenderer::new(s).render(s, &aovs, &mut Profiler::default());
    let (cr, cw) = (bounce_in_front(&cpu(&red), &red), bounce_in_front(&cpu(&white), &white));
    let (instance, device) = common::gpu();
    let (gr, gw) = {
        let gpu = |s: &Scene| {
            let mut r = GpuRenderer::new(device.clone(), s).unwrap();
            r.render(s, &aovs, 1, &mut Profiler::default()).unwrap()
        };
        (bounce_in_front(&gpu(&red), &red), bounce_in_front(&gpu(&white), &white))
    };
    drop(device);
    common::assert_no_validation_messages(&instance);
    for (which, r, w) in [("CPU twin", cr, cw), ("GPU", gr, gw)] {
        let (rr, wr) = (r.x / r.y, w.x / w.y);
        eprintln!("{which}: indirect in front of the red wall {r} (r/g {rr:.2}), of the white wall {w} (r/g {wr:.2})");
        // The white wall's bounce has the sky's tint; the red one's is redder by far.
        assert!(rr > 1.25 * wr, "{which}: the bounce off the red wall is not red: r/g {rr:.2} against {wr:.2}");
        assert!(r.y < w.y, "{which}: the red texture absorbs green, so less of it bounces");
    }
    // GPU and CPU agree on the bounce.
    assert!((gr - cr).abs().max_element() <= 0.05 * cr.max_element(), "GPU {gr} against CPU {cr}");
}
