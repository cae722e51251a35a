//! The white furnace on a box given without normals: an open box of ten triangles whose glTF
//! has no NORMAL (glTF 2.0, 3.7.2.1: such a mesh is flat-shaded), on a ground of albedo 1, under
//! a uniform sky of radiance 1 with the sun below the horizon. Nothing absorbs and everything
//! sees the sky through some path, so the exact radiance of every surface is 1, walls inside
//! and out (issue 23). A smooth normal on the box's shared corners would leak energy through
//! its faces: the box came out 0.65-0.86 that way.

#[path = "../common/mod.rs"]
mod common;

use common::cases::{Case, Object};
use common::gltf_assets;
use daylit::cpu::path::PathSettings;
use daylit::cpu::CpuRenderer;
use daylit::profile::Profiler;
use daylit::renderer::frame::images::FrameImages;
use daylit::renderer::shadows::truth::SunSampling;
use daylit::scene::description::SkyLightMode;
use daylit::scene::geometry::ground_grid;
use daylit::scene::{Aov, Scene};
use daylit::sky::model::SkyModel;
use glam::Vec3;
use serde_json::json;

/// The 2 m box, its eight corners shared by its faces, open towards +Z: ten triangles, no
/// normals, no material (glTF's default: base colour 1).
fn box_without_normals() -> serde_json::Value {
    box_gltf(false)
}

/// The same box; with `smooth`, a NORMAL per shared corner pointing away from the box's centre
/// (an imported smooth mesh: the shading normal leans 55° past every face at its corners).
fn box_gltf(smooth: bool) -> serde_json::Value {
    let corners: Vec<[f32; 3]> = (0..8)
        .map(|i| {
            [
                if i & 1 == 0 { -1.0 } else { 1.0 },
                if i & 2 == 0 { 0.0 } else { 2.0 },
                if i & 4 == 0 { -1.0 } else { 1.0 },
            ]
        })
        .collect();
    // -Z (back), -X, +X, -Y (bottom), +Y (top); each face two triangles.
    let indices: Vec<u32> =
        vec![0, 2, 3, 0, 3, 1, 0, 4, 6, 0, 6, 2, 1, 3, 7, 1, 7, 5, 0, 1, 5, 0, 5, 4, 2, 6, 7, 2, 7, 3];
    let mut bytes: Vec<u8> = corners.iter().flatten().flat_map(|c| c.to_le_bytes()).collect();
    let index_offset = bytes.len();
    bytes.extend(indices.iter().flat_map(|i| i.to_le_bytes()));
    let normal_offset = bytes.len();
    if smooth {
        let normals = corners.iter().map(|c| (Vec3::from(*c) - Vec3::Y).normalize().to_array());
        bytes.extend(normals.flatten().flat_map(|c| c.to_le_bytes()));
    }
    let mut gltf = json!({
        "asset": { "version": "2.0" },
        "scene": 0,
        "scenes": [{ "nodes": [0] }],
        "nodes": [{ "mesh": 0, "name": "box" }],
        "meshes": [{ "primitives": [{ "attributes": { "POSITION": 0 }, "indices": 1 }] }],
        "accessors": [
            { "bufferView": 0, "componentType": 5126, "count": 8, "type": "VEC3", "min": [-1.0, 0.0, -1.0], "max": [1.0, 2.0, 1.0] },
            { "bufferView": 1, "componentType": 5125, "count": indices.len(), "type": "SCALAR" }
        ],
        "bufferViews": [
            { "buffer": 0, "byteOffset": 0, "byteLength": index_offset },
            { "buffer": 0, "byteOffset": index_offset, "byteLength": bytes.len() - index_offset }
        ],
        "buffers": [{ "byteLength": bytes.len(), "uri": gltf_assets::data_uri("application/octet-stream", &bytes) }]
    });
    if smooth {
        gltf["meshes"][0]["primitives"][0]["attributes"]["NORMAL"] = json!(2);
        gltf["accessors"]
            .as_array_mut()
            .unwrap()
            .push(json!({ "bufferView": 2, "componentType": 5126, "count": 8, "type": "VEC3" }));
        gltf["bufferViews"][1]["byteLength"] = json!(normal_offset - index_offset);
        gltf["bufferViews"]
            .as_array_mut()
            .unwrap()
            .push(json!({ "buffer": 0, "byteOffset": normal_offset, "byteLength": bytes.len() - normal_offset }));
    }
    gltf
}

fn furnace(mode: SkyLightMode) -> Scene {
    furnace_with(mode, false)
}

fn furnace_with(mode: SkyLightMode, smooth: bool) -> Scene {
    // The ground reaches 10 km out: the sky below the horizon is black, and a 60 m ground let a
    // wall's rays slip past its edge below the horizon (the box came out 2.3% dark). The sun
    // below the horizon; the camera sees the box's outside and, through its opening,
    // its inside.
    let mut case = Case::new([1.3, 1.9, 3.0], [0.0, 0.9, 0.0], Vec3::new(0.3, -0.4, 0.2));
    case.size = (48, 36);
    case.vfov_deg = 60.0;
    case.ground = None;
    let walls = if smooth {
        gltf_assets::load("furnace", "smooth_box.gltf", &box_gltf(true))
    } else {
        gltf_assets::load("furnace", "box.gltf", &box_without_normals())
    };
    assert_eq!(walls.indices.len(), 30);
    assert!(walls.albedo.iter().all(|a| *a == Vec3::ONE), "glTF's default base colour is 1");
    case.objects.push(Object::caster("box", walls));
    let focus = Some((Vec3::new(-1.0, 0.0, -1.0), Vec3::new(1.0, 2.0, 1.0)));
    let ground = ground_grid(20_000.0, Vec3::ONE, focus, 0.25);
    case.objects.push(Object { receives: true, casts: false, ..Object::caster("ground", ground) });
    let mut scene = case.scene();
    scene.file.sky.model = SkyModel::Constant;
    scene.file.sky.background = [1.0; 3];
    scene.file.sky_light.mode = mode;
    scene.file.sky_light.patch_size_m = 0.25;
    scene.set_sun_direction(case.to_sun);
    assert!(!scene.lighting.sun_above_horizon());
    scene
}

/// The pixels that see the box (its walls inside and out), from the depth AOV.
fn box_pixels(frame: &FrameImages, scene: &Scene) -> Vec<usize> {
    let depth = &frame.aovs[&Aov::Depth];
    let c = &scene.camera;
    (0..depth.len())
        .filter(|&i| {
            if depth[i] <= 0.0 {
                return false;
            }
            let ray = c.primary_ray(i as u32 % frame.width, i as u32 / frame.width);
            let p = c.position.as_vec3() + ray * (depth[i] / ray.dot(c.forward.as_vec3()));
            // On the box and off the ground (its floor is the ground, which is white too).
            p.x.abs() < 1.02 && p.z.abs() < 1.02 && p.y > 0.02 && p.y < 2.02
        })
        .collect()
}

fn luminance(p: &[f32; 4]) -> f64 {
    0.2126 * p[0] as f64 + 0.7152 * p[1] as f64 + 0.0722 * p[2] as f64
}

/// Median and 95th percentile of |L / L_sky - 1| over `pixels` (luminance; the sky is 1).
fn errors(frame: &FrameImages, pixels: &[usize]) -> (f64, f64) {
    let mut e: Vec<f64> = pixels.iter().map(|&i| (luminance(&frame.hdr[i]) - 1.0).abs()).collect();
    e.sort_by(f64::total_cmp);
    (e[e.len() / 2], e[(e.len() * 95 / 100).min(e.len() - 1)])
}

#[test]
fn the_path_tracer_gives_the_box_without_normals_the_sky_s_radiance() {
    let scene = furnace(SkyLightMode::Unoccluded);
    let settings = PathSettings { samples_per_pixel: 2048, max_bounces: None, seed: 11, sun: SunSampling::Point };
    let (frame, noise) = CpuRenderer::new(&scene)
        .path_trace(&scene, &[Aov::Depth], settings, &|| {}, &mut Profiler::default())
        .expect("not interrupted");
    assert!(frame.find_non_finite().is_none());
    let pixels = box_pixels(&frame, &scene);
    assert!(pixels.len() > frame.hdr.len() / 5, "the box fills the view: {} pixels", pixels.len());
    let (median, p95) = errors(&frame, &pixels);
    let n = pixels.len() as f64;
    let mean = pixels.iter().map(|&i| luminance(&frame.hdr[i])).sum::<f64>() / n;
    let se = pixels.iter().map(|&i| (noise.per_pixel[i] as f64).powi(2)).sum::<f64>().sqrt() / n;
    eprintln!(
        "path tracer on the furnace box: mean {mean:.4} ± {se:.4}, |L - 1| median {median:.4}, p95 {p95:.4} (noise {:.4})",
        noise.relative
    );
    // No energy lost or made (the mean is the sky's to within its standard error), and every
    // pixel within the bounds (what is left is the estimate's noise).
    assert!((mean - 1.0).abs() < 4.0 * se, "mean {mean} ± {se}");
    assert!(median <= 0.01 && p95 <= 0.03, "median {median}, p95 {p95}");
}

/// Radiosity in the furnace: sky and bounce from the same link rays (`sky_light::occlusion::twin`
/// says why), so every element side's radiance is the mean of what its rays see, 1 here.
/// Measured on the CPU twin: radiosity |L - 1| median 1.6%, 95th percentile 1.9%;
/// radiosity-culled 1.9% and 2.3% (what is left: the solve stops at its 24 iterations inside the
/// white box, where light goes round many times), and no pixel brighter than the sky. Before
/// the elements on the box's foot were split by side (`sky_light::twin::contacts`) it was 1.2%
/// and 1.5%, 1.7% and 2.1%: the floor inside by the walls shared elements with the ground
/// outside, whose light converges at once under the open sky. Before:
/// 61% and 71%. The element budget had coarsened the whole scene until the 2 m box kept its
/// corners alone (now the 20 km ground's largest triangles give up steps first), and the solve
/// stopped after two gathers (its test summed the change over the ground's two million
/// elements, converged after one; now it takes the largest change). Then the inner walls came
/// out +23% while sky and bounce came from different rays.
#[test]
fn radiosity_gives_the_box_without_normals_the_sky_s_radiance() {
    let mut failures = Vec::new();
    for mode in [SkyLightMode::Radiosity, SkyLightMode::RadiosityCulled] {
        let scene = furnace(mode);
        let frame = CpuRenderer::new(&scene).render(&scene, &[Aov::Depth], &mut Profiler::default());
        let (median, p95) = errors(&frame, &box_pixels(&frame, &scene));
        let pixels = box_pixels(&frame, &scene);
        let brightest = pixels.iter().map(|&i| luminance(&frame.hdr[i])).fold(0.0, f64::max);
        eprintln!("{mode:?} on the furnace box: |L - 1| median {median:.4}, p95 {p95:.4}, brightest {brightest:.4}");
        if median > 0.02 || p95 > 0.08 || brightest > 1.0 + 1e-4 {
            failures.push(format!("{mode:?}: median {median:.3}, p95 {p95:.3}, brightest {brightest:.4}"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("; "));
}

/// The rule for shading normals (`sky_light::occlusion::twin`): rays spread about the shading
/// normal, and one that goes into its surface (at or below the geometric normal) brings
/// nothing, in the path tracer, occlusion and radiosity alike. On the box with smooth normals
/// (each leaning 55° past its faces at the corners) in the furnace, no light comes through a
/// surface, so no pixel is brighter than the sky, and radiosity loses what the path tracer
/// loses to the leaning normals.
#[test]
fn shading_normals_that_lean_past_their_faces_let_no_light_through() {
    let truth_scene = furnace_with(SkyLightMode::Unoccluded, true);
    let settings = PathSettings { samples_per_pixel: 512, max_bounces: None, seed: 11, sun: SunSampling::Point };
    let (truth, noise) = CpuRenderer::new(&truth_scene)
        .path_trace(&truth_scene, &[Aov::Depth], settings, &|| {}, &mut Profiler::default())
        .expect("not interrupted");
    let pixels = box_pixels(&truth, &truth_scene);
    let mean = |f: &FrameImages| pixels.iter().map(|&i| luminance(&f.hdr[i])).sum::<f64>() / pixels.len() as f64;
    let brightest = |f: &FrameImages| pixels.iter().map(|&i| luminance(&f.hdr[i])).fold(0.0, f64::max);
    let (t_mean, t_max) = (mean(&truth), brightest(&truth));
    let scene = furnace_with(SkyLightMode::Radiosity, true);
    let twin = CpuRenderer::new(&scene).render(&scene, &[Aov::Depth], &mut Profiler::default());
    let (r_mean, r_max) = (mean(&twin), brightest(&twin));
    eprintln!(
        "smooth box: path tracer mean {t_mean:.4} (noise {:.4}), brightest {t_max:.4}; radiosity mean {r_mean:.4}, brightest {r_max:.4}",
        noise.relative
    );
    assert!(t_mean < 0.97, "the leaning normals lose light in the path tracer: {t_mean}");
    assert!(r_max <= 1.0 + 1e-4, "radiosity brighter than the sky: {r_max}");
    assert!((r_mean / t_mean - 1.0).abs() < 0.05, "radiosity {r_mean} against the path tracer {t_mean}");
}
