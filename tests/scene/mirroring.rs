//! A mirrored instance renders as the mirror image of the plain one (the winding turns with a
//! negative determinant), on the GPU and in the CPU twin; `[[object]] scale` takes
//! `[sx, sy, sz]` with negative factors.

#[path = "../common/mod.rs"]
mod common;

use common::cases::{cuboid, Case, Object};
use daylit::cpu::CpuRenderer;
use daylit::profile::Profiler;
use daylit::renderer::frame::images::FrameImages;
use daylit::renderer::shadows::truth::SunSampling;
use daylit::renderer::GpuRenderer;
use daylit::scene::Scene;
use glam::{Mat4, Vec3};

/// An L of two boxes right of the symmetry plane x = 0: not symmetric itself, so its mirror
/// image differs from it.
fn scene(mirror: bool) -> Scene {
    let mut case = Case::new([0.0, 3.0, 9.0], [0.0, 0.7, 0.0], Vec3::new(0.0, 0.8, 0.6));
    case.size = (96, 64);
    let m = if mirror { Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0)) } else { Mat4::IDENTITY };
    for (name, mesh) in [
        ("upright", cuboid(Vec3::new(0.4, 0.0, -0.5), Vec3::new(0.6, 2.0, 0.6))),
        ("arm", cuboid(Vec3::new(1.0, 0.0, -0.5), Vec3::new(1.4, 0.5, 0.6))),
    ] {
        let mut o = Object::caster(name, mesh);
        o.transform = m;
        case.objects.push(o);
    }
    case.scene()
}

/// Mean relative difference of luminance between `a` and `b` mirrored left to right.
fn mirror_difference(a: &FrameImages, b: &FrameImages) -> f64 {
    let (w, h) = (a.width as usize, a.height as usize);
    let mut sum = 0.0;
    for y in 0..h {
        for x in 0..w {
            let (p, q) =
                (common::images::luminance(&a.hdr[y * w + x]), common::images::luminance(&b.hdr[y * w + w - 1 - x]));
            sum += (p - q).abs() / p.abs().max(q.abs()).max(1e-6);
        }
    }
    sum / (w * h) as f64
}

fn lit_fraction_of_objects(f: &FrameImages, plain: &FrameImages) -> f64 {
    // Pixels that differ from the background of the plain render (the objects and shadows).
    f.hdr.iter().zip(&plain.hdr).filter(|(a, b)| (a[0] - b[0]).abs() > 1e-3).count() as f64 / f.hdr.len() as f64
}

#[test]
fn a_mirrored_instance_renders_as_the_mirror_image_of_the_plain_one() {
    let (plain, mirrored) = (scene(false), scene(true));
    // Every triangle of a mirrored box still faces out of it.
    let g = &mirrored.geometry;
    for (t, tri) in g.indices.chunks_exact(3).enumerate().skip(2) {
        let centroid: Vec3 = tri.iter().map(|&i| Vec3::from(g.vertices[i as usize].position)).sum::<Vec3>() / 3.0;
        let n = Vec3::from_slice(&g.face_normals[t][..3]);
        // The boxes' centres, mirrored: object 1 is the upright, object 2 the arm (0 the ground).
        let inside = match g.triangle_object[t] {
            1 => Vec3::new(-0.7, 1.0, -0.2),
            _ => Vec3::new(-1.7, 0.25, -0.2),
        };
        assert!(n.dot(centroid - inside) > 0.0, "triangle {t} faces into its box: {n} at {centroid}");
    }
    let cpu = |s: &Scene| CpuRenderer::new(s).render_with(s, &[], SunSampling::Point, &mut Profiler::default());
    let (cp, cm) = (cpu(&plain), cpu(&mirrored));
    let d = mirror_difference(&cp, &cm);
    assert!(d <= 0.01, "CPU twin: mirrored render differs from the plain one's mirror image by {:.2}%", 100.0 * d);
    // It really is a different image: not symmetric itself.
    assert!(lit_fraction_of_objects(&cm, &cp) > 0.02, "the mirror image differs from the plain render");

    let (instance, device) = common::gpu();
    let gpu = |s: &Scene| {
        let mut r = GpuRenderer::new(device.clone(), s).unwrap();
        r.render(s, &[], 1, &mut Profiler::default()).unwrap()
    };
    let (gp, gm) = (gpu(&plain), gpu(&mirrored));
    let d = mirror_difference(&gp, &gm);
    assert!(d <= 0.01, "GPU: mirrored render differs from the plain one's mirror image by {:.2}%", 100.0 * d);
    drop(device);
    common::assert_no_validation_messages(&instance);
}

#[test]
fn scale_takes_per_axis_factors_and_refuses_zero_and_a_negative_uniform_factor() {
    let scene = |scale: &str| {
        let text = format!(
            "[site]\nlatitude = 48.0\nlongitude = 11.0\n[time]\nutc = \"2024-06-21T10:00:00Z\"\n[camera]\nposition = [6.0, 3.0, 6.0]\ntarget = [0.0, 0.5, 0.0]\n[[object]]\ngenerate = {{ shape = \"sphere\", triangles = 200 }}\nscale = {scale}\n"
        );
        let no_files = |_: &std::path::Path,
                        _: &daylit::scene::gltf::NodeFilter|
         -> Result<daylit::scene::geometry::MeshData, daylit::scene::gltf::GltfError> {
            Err(daylit::scene::gltf::GltfError::File("none".into()))
        };
        Scene::from_toml_with(std::path::Path::new("mirror.toml"), &text, &no_files)
            .map(|_| ())
            .map_err(|e| e.to_string())
    };
    assert!(scene("2.0").is_ok());
    assert!(scene("[-1.0, 1.0, 2.0]").is_ok());
    let e = scene("[1.0, 0.0, 1.0]").unwrap_err();
    assert!(e.contains("at least 1e-6"), "{e}");
    let e = scene("-1.0").unwrap_err();
    assert!(e.contains("to mirror, give [sx, sy, sz]"), "{e}");
    let e = scene("\"big\"").unwrap_err();
    assert!(e.contains("scale is a positive number or [sx, sy, sz]"), "{e}");
}
