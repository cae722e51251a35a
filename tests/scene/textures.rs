//! Base-colour textures: a box whose faces sample six regions of one atlas shows each face's
//! texture colour in the `albedo` AOV, decoded from sRGB, on the GPU and in the CPU twin,
//! which sample the same texels at the same level of detail.

#[path = "../common/mod.rs"]
mod common;

use common::cases::{Case, Object};
use common::gltf_assets::{self, srgb, BOX_COLOURS};
use daylit::cpu::CpuRenderer;
use daylit::profile::Profiler;
use daylit::renderer::frame::images::FrameImages;
use daylit::renderer::GpuRenderer;
use daylit::scene::{Aov, Scene};
use glam::Vec3;

fn box_scene() -> Scene {
    let mesh = gltf_assets::load("textured-box", "box.gltf", &gltf_assets::textured_box([-0.5, 0.0, -0.5], 1.0));
    assert_eq!((mesh.materials.len(), mesh.textures.len()), (1, 1), "one material, one texture");
    assert!(mesh.textures[0].levels.len() == 7, "64x32 down to 1x1 is 7 levels");
    let mut case = Case::new([2.2, 2.0, 2.6], [0.0, 0.5, 0.0], Vec3::new(0.3, 0.9, 0.4));
    case.size = (96, 72);
    case.ground = None;
    case.objects.push(Object::caster("box", mesh));
    case.scene()
}

/// Which face (index into `BOX_COLOURS`) a normal belongs to.
fn face_of(n: Vec3) -> Option<usize> {
    let axes = [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z];
    axes.iter().position(|a| a.dot(n) > 0.999)
}

/// Per face: how many face-interior pixels (all eight neighbours on the same face) the frame
/// has, and the largest relative error of their albedo against the face's texture colour.
fn albedo_errors(f: &FrameImages) -> [(usize, f32); 6] {
    let (w, h) = (f.width as usize, f.height as usize);
    let (albedo, normal) = (&f.aovs[&Aov::Albedo], &f.aovs[&Aov::Normal]);
    let face = |x: usize, y: usize| {
        let i = 3 * (y * w + x);
        face_of(Vec3::new(normal[i], normal[i + 1], normal[i + 2]))
    };
    let mut out = [(0usize, 0.0f32); 6];
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            let Some(k) = face(x, y) else { continue };
            if (0..9).any(|d| face(x + d % 3 - 1, y + d / 3 - 1) != Some(k)) {
                continue;
            }
            let expected = Vec3::from(BOX_COLOURS[k].map(srgb));
            let i = 3 * (y * w + x);
            let got = Vec3::new(albedo[i], albedo[i + 1], albedo[i + 2]);
            let error = ((got - expected).abs() / expected).max_element();
            out[k] = (out[k].0 + 1, out[k].1.max(error));
        }
    }
    out
}

fn assert_faces_match(which: &str, f: &FrameImages) {
    let errors = albedo_errors(f);
    // The camera sees +X, +Y and +Z.
    for k in [0, 2, 4] {
        let (pixels, worst) = errors[k];
        assert!(pixels >= 40, "{which}: face {k} has only {pixels} interior pixels");
        assert!(worst <= 0.01, "{which}: face {k}'s albedo is {:.2}% off its texture's colour", 100.0 * worst);
    }
    assert!([1, 3, 5].iter().all(|&k| errors[k].0 == 0), "{which}: a hidden face is seen: {errors:?}");
}

#[test]
fn each_face_of_a_textured_box_shows_its_texture_colour_on_gpu_and_cpu() {
    let scene = box_scene();
    let aovs = [Aov::Albedo, Aov::Normal];
    let cpu = CpuRenderer::new(&scene).render(&scene, &aovs, &mut Profiler::default());
    assert_faces_match("CPU twin", &cpu);
    let (instance, device) = common::gpu();
    {
        let mut r = GpuRenderer::new(device.clone(), &scene).unwrap();
        let gpu = r.render(&scene, &aovs, 1, &mut Profiler::default()).unwrap();
        assert_faces_match("GPU", &gpu);
        // Pixel by pixel, the two agree wherever both see the box (edges may differ by a pixel).
        let (a, b) = (&gpu.aovs[&Aov::Albedo], &cpu.aovs[&Aov::Albedo]);
        let close =
            a.chunks(3).zip(b.chunks(3)).filter(|(p, q)| p.iter().zip(*q).all(|(x, y)| (x - y).abs() <= 0.01)).count();
        let fraction = close as f64 / (a.len() / 3) as f64;
        assert!(fraction >= 0.98, "GPU and CPU albedo agree on {:.1}% of pixels", 100.0 * fraction);
    }
    drop(device);
    common::assert_no_validation_messages(&instance);
}

/// A floor 8 m square under a texture of random colours repeated 4 times, seen at a slant:
/// its pixels span level 0 to level 5 or so, so a twin that chose another level (or filtered
/// between levels differently) would disagree on most of them.
fn noisy_floor() -> Scene {
    let t = gltf_assets::Triangles {
        positions: vec![[-4.0, 0.0, 4.0], [4.0, 0.0, 4.0], [4.0, 0.0, -4.0], [-4.0, 0.0, -4.0]],
        normals: vec![[0.0, 1.0, 0.0]; 4],
        uvs: vec![[0.0, 4.0], [4.0, 4.0], [4.0, 0.0], [0.0, 0.0]],
        indices: vec![0, 1, 2, 0, 2, 3],
    };
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 24) as u8
    };
    let texels: Vec<[u8; 4]> = (0..128 * 128).map(|_| [next(), next(), next(), 255]).collect();
    let image = gltf_assets::png(128, 128, |x, y| texels[(y * 128 + x) as usize]);
    let doc =
        gltf_assets::document(&t, serde_json::json!({ "pbrMetallicRoughness": {} }), &image, serde_json::json!({}));
    let mesh = gltf_assets::load("noisy-floor", "floor.gltf", &doc);
    let mut case = Case::new([0.0, 1.2, 4.5], [0.0, 0.0, -1.0], Vec3::new(0.3, 0.9, 0.4));
    case.size = (96, 72);
    case.ground = None;
    case.objects.push(Object::caster("floor", mesh));
    case.scene()
}

#[test]
fn gpu_and_cpu_sample_the_same_mip_levels_of_a_minified_texture() {
    let scene = noisy_floor();
    let lods: Vec<f32> = {
        let g = &scene.geometry;
        g.uv_density_log2.clone()
    };
    // 4 texture repeats over 8 m: half a texture coordinate a metre (with 128 texels a side,
    // 2^6 texels a metre).
    assert!(lods.iter().all(|d| (d + 1.0).abs() < 1e-4), "got {lods:?}");
    let aovs = [Aov::Albedo];
    let cpu = CpuRenderer::new(&scene).render(&scene, &aovs, &mut Profiler::default());
    let (instance, device) = common::gpu();
    {
        let mut r = GpuRenderer::new(device.clone(), &scene).unwrap();
        let gpu = r.render(&scene, &aovs, 1, &mut Profiler::default()).unwrap();
        let (a, b) = (&gpu.aovs[&Aov::Albedo], &cpu.aovs[&Aov::Albedo]);
        let seen = b.chunks(3).filter(|p| p.iter().any(|c| *c > 0.0)).count();
        assert!(seen > a.len() / 3 / 2, "the floor fills most of the frame ({seen} pixels)");
        let close = a
            .chunks(3)
            .zip(b.chunks(3))
            .filter(|(p, q)| p.iter().zip(*q).all(|(x, y)| (x - y).abs() <= 0.01 * y.max(0.05)))
            .count();
        let fraction = close as f64 / (a.len() / 3) as f64;
        assert!(fraction >= 0.97, "GPU and CPU albedo agree within 1% on {:.1}% of pixels", 100.0 * fraction);
    }
    drop(device);
    common::assert_no_validation_messages(&instance);
}

/// The textured box's document with its first texture info and texture replaced.
fn with_texture_info(info: serde_json::Value, texture: serde_json::Value) -> serde_json::Value {
    let mut doc = gltf_assets::textured_box([0.0; 3], 1.0);
    doc["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"] = info;
    doc["textures"][0] = texture;
    doc
}

/// Loads `doc` from memory, returning the mesh (or the error) and the warnings.
fn load_with_warnings(doc: &serde_json::Value) -> (Result<daylit::scene::geometry::MeshData, String>, Vec<String>) {
    let mut warnings = Vec::new();
    let files = daylit::scene::gltf::container::NoFiles;
    let mesh = daylit::scene::gltf::load_gltf_bytes(doc.to_string().as_bytes(), &files, &mut |w| warnings.push(w));
    (mesh.map_err(|e| e.to_string()), warnings)
}

#[test]
fn texture_coordinates_take_their_set_and_the_texture_transform() {
    let plain = gltf_assets::load("uv-plain", "box.gltf", &gltf_assets::textured_box([0.0; 3], 1.0));
    // Offset, scale and a quarter turn: u' = cos·sx·u + sin·sy·v + ox, v' = -sin·sx·u + cos·sy·v + oy.
    let transform =
        serde_json::json!({ "offset": [0.5, 0.25], "scale": [2.0, 3.0], "rotation": std::f64::consts::FRAC_PI_2 });
    let info = serde_json::json!({ "index": 0, "extensions": { "KHR_texture_transform": transform } });
    let doc = with_texture_info(info, serde_json::json!({ "source": 0, "sampler": 0 }));
    let (moved, warnings) = load_with_warnings(&doc);
    let moved = moved.unwrap();
    assert!(warnings.is_empty(), "{warnings:?}");
    for (a, b) in plain.uvs.iter().zip(&moved.uvs) {
        let expected = glam::Vec2::new(3.0 * a.y + 0.5, -2.0 * a.x + 0.25);
        assert!((*b - expected).length() < 1e-5, "{a} -> {b}, expected {expected}");
    }
    // A texCoord set the primitive does not have is named.
    let doc = with_texture_info(serde_json::json!({ "index": 0, "texCoord": 1 }), serde_json::json!({ "source": 0 }));
    let e = load_with_warnings(&doc).0.unwrap_err();
    assert!(e.contains("TEXCOORD_1") && e.contains("meshes[0].primitives[0]"), "{e}");
}

#[test]
fn webp_images_load_through_ext_texture_webp() {
    let image = image::RgbaImage::from_fn(4, 2, |x, y| image::Rgba([40 * x as u8, 100 * y as u8, 200, 255]));
    let mut webp = std::io::Cursor::new(Vec::new());
    image.write_to(&mut webp, image::ImageFormat::WebP).unwrap();
    let mut doc = gltf_assets::textured_box([0.0; 3], 1.0);
    doc["images"][0] = serde_json::json!({ "uri": gltf_assets::data_uri("image/webp", webp.get_ref()) });
    // Only the extension names the image, as a WebP-only file does.
    doc["textures"][0] = serde_json::json!({ "sampler": 0, "extensions": { "EXT_texture_webp": { "source": 0 } } });
    doc["extensionsUsed"] = serde_json::json!(["EXT_texture_webp"]);
    doc["extensionsRequired"] = serde_json::json!(["EXT_texture_webp"]);
    let (mesh, warnings) = load_with_warnings(&doc);
    let mesh = mesh.unwrap_or_else(|e| panic!("{e}"));
    assert!(warnings.is_empty(), "{warnings:?}");
    let level = &mesh.textures[0].levels[0];
    assert_eq!((level.width, level.height), (4, 2));
    assert_eq!(level.texels[5].to_le_bytes(), [40, 100, 200, 255], "lossless WebP keeps texel (1, 1)");
}

#[test]
fn bad_materials_are_refused_and_unreadable_images_fall_back_with_a_warning() {
    let mut doc = gltf_assets::textured_box([0.0; 3], 1.0);
    doc["materials"][0]["alphaMode"] = serde_json::json!("CUTOUT");
    let e = load_with_warnings(&doc).0.unwrap_err();
    assert!(e.contains("materials[0].alphaMode 'CUTOUT'"), "{e}");
    let mut doc = gltf_assets::textured_box([0.0; 3], 1.0);
    doc["samplers"][0] = serde_json::json!({ "wrapS": 1234 });
    let e = load_with_warnings(&doc).0.unwrap_err();
    assert!(e.contains("samplers[0]") && e.contains("wrapS 1234"), "{e}");
    let doc = with_texture_info(serde_json::json!({ "index": 0 }), serde_json::json!({ "source": 7 }));
    let e = load_with_warnings(&doc).0.unwrap_err();
    assert!(e.contains("textures[0].source 7 does not exist"), "{e}");
    // An image the loader cannot read leaves the model drawn with its factor, and says which.
    let mut doc = gltf_assets::textured_box([0.0; 3], 1.0);
    doc["images"][0] = serde_json::json!({ "uri": "bark.png" });
    let (mesh, warnings) = load_with_warnings(&doc);
    let mesh = mesh.unwrap();
    assert!(mesh.textures.is_empty() && mesh.materials[0].texture.is_none());
    assert!(
        warnings.len() == 1 && warnings[0].contains("images[0] ('bark.png')") && warnings[0].contains("factor"),
        "{warnings:?}"
    );
    // So does one over the size limit (named with its size), before any texel is decoded.
    let wide = gltf_assets::png(9000, 1, |_, _| [255; 4]);
    let mut doc = gltf_assets::textured_box([0.0; 3], 1.0);
    doc["images"][0] = serde_json::json!({ "uri": gltf_assets::data_uri("image/png", &wide) });
    let (mesh, warnings) = load_with_warnings(&doc);
    assert!(mesh.unwrap().textures.is_empty());
    assert!(warnings.iter().any(|w| w.contains("9000x1") && w.contains("8192")), "{warnings:?}");
}

/// An upright 2 m quad facing the camera under a dim constant sky (the sun below the horizon),
/// its texture white on the left half and black on the right; with `emissive`, its material
/// emits `emissiveFactor` [1, 0.5, 0.25] at strength 2000 through that same texture.
fn glowing_quad(emissive: bool) -> Scene {
    let t = gltf_assets::Triangles {
        positions: vec![[-1.0, 0.5, 0.0], [1.0, 0.5, 0.0], [1.0, 2.5, 0.0], [-1.0, 2.5, 0.0]],
        normals: vec![[0.0, 0.0, 1.0]; 4],
        uvs: vec![[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]],
        indices: vec![0, 1, 2, 0, 2, 3],
    };
    let image = gltf_assets::png(16, 16, |x, _| if x < 8 { [255; 4] } else { [0, 0, 0, 255] });
    let mut material = serde_json::json!({ "pbrMetallicRoughness": {} });
    if emissive {
        material["emissiveFactor"] = serde_json::json!([1.0, 0.5, 0.25]);
        material["emissiveTexture"] = serde_json::json!({ "index": 0 });
        material["extensions"] =
            serde_json::json!({ "KHR_materials_emissive_strength": { "emissiveStrength": 2000.0 } });
    }
    let sampler = serde_json::json!({ "magFilter": 9728, "minFilter": 9728 });
    let doc = gltf_assets::document(&t, material, &image, sampler);
    let mesh = gltf_assets::load("emissive", "quad.gltf", &doc);
    let mut case = Case::new([0.0, 1.5, 4.0], [0.0, 1.5, 0.0], Vec3::new(0.2, -0.3, 0.5));
    case.size = (64, 48);
    case.objects.push(Object::caster("glow", mesh));
    let mut s = case.scene();
    s.file.sky.model = daylit::sky::model::SkyModel::Constant;
    s.file.sky.background = [0.05, 0.05, 0.05];
    s.file.sky.exposure_ev = Some(0.0);
    s.set_sun_direction(Vec3::new(0.2, -0.3, 0.5));
    s
}

#[test]
fn emissive_materials_add_their_light_on_gpu_and_cpu() {
    let (dark, glowing) = (glowing_quad(false), glowing_quad(true));
    let m = &glowing.geometry.materials.materials[1];
    assert!((Vec3::from(m.emissive) - Vec3::new(2.0, 1.0, 0.5)).length() < 1e-6, "2000 cd/m² is 2 kcd/m²: {m:?}");
    // A scene without emitters schedules no emission pass, and says why.
    let explain = daylit::graph::explain(&daylit::renderer::compile_for_explain(&dark, &[]));
    assert!(explain.contains("emission") && explain.contains("no material emits light"), "{explain}");
    let aovs = [Aov::Albedo, Aov::Depth];
    let (instance, device) = common::gpu();
    let frames = {
        let gpu = |s: &Scene| {
            let mut r = GpuRenderer::new(device.clone(), s).unwrap();
            r.render(s, &aovs, 1, &mut Profiler::default()).unwrap()
        };
        let cpu = |s: &Scene| CpuRenderer::new(s).render(s, &aovs, &mut Profiler::default());
        [("GPU", gpu(&dark), gpu(&glowing)), ("CPU twin", cpu(&dark), cpu(&glowing))]
    };
    drop(device);
    common::assert_no_validation_messages(&instance);
    for (which, dark, glowing) in &frames {
        let (w, h) = (dark.width as usize, dark.height as usize);
        let (mut left, mut right) = (0, 0);
        for y in 0..h {
            for x in 0..w {
                let i = y * w + x;
                // On the quad (4 m from the camera): its texture's albedo, white or black.
                let on_quad = (dark.aovs[&Aov::Depth][i] - 4.0).abs() < 0.01;
                let a = dark.aovs[&Aov::Albedo][3 * i];
                let added = Vec3::from_slice(&glowing.hdr[i][..3]) - Vec3::from_slice(&dark.hdr[i][..3]);
                if on_quad && (a - 1.0).abs() < 1e-3 {
                    left += 1;
                    assert!(
                        (added - Vec3::new(2.0, 1.0, 0.5)).length() < 0.01,
                        "{which}: pixel ({x}, {y}) adds {added}"
                    );
                } else if on_quad && a < 1e-3 {
                    right += 1;
                    assert!(added.length() < 1e-3, "{which}: the black half emits {added} at ({x}, {y})");
                }
            }
        }
        assert!(left > 100 && right > 100, "{which}: {left} white and {right} black quad pixels");
    }
}

#[test]
fn hostile_material_values_end_in_a_mesh_or_an_error_never_a_panic_or_nan() {
    let hostile = [
        serde_json::json!(-1),
        serde_json::json!(1e300),
        serde_json::json!(u64::MAX),
        serde_json::json!("text"),
        serde_json::json!([1e39, -1e39]),
        serde_json::json!({}),
        serde_json::json!(null),
    ];
    let paths: [&[&str]; 12] = [
        &["materials", "0", "alphaMode"],
        &["materials", "0", "alphaCutoff"],
        &["materials", "0", "emissiveFactor"],
        &["materials", "0", "pbrMetallicRoughness", "baseColorFactor"],
        &["materials", "0", "pbrMetallicRoughness", "baseColorTexture", "index"],
        &["materials", "0", "pbrMetallicRoughness", "baseColorTexture", "texCoord"],
        &["materials", "0", "pbrMetallicRoughness", "baseColorTexture", "extensions", "KHR_texture_transform", "scale"],
        &[
            "materials",
            "0",
            "pbrMetallicRoughness",
            "baseColorTexture",
            "extensions",
            "KHR_texture_transform",
            "rotation",
        ],
        &["textures", "0", "source"],
        &["textures", "0", "sampler"],
        &["samplers", "0", "minFilter"],
        &["images", "0", "uri"],
    ];
    for path in paths {
        for value in &hostile {
            let mut doc = gltf_assets::textured_box([0.0; 3], 1.0);
            doc["materials"][0]["emissiveFactor"] = serde_json::json!([1.0, 1.0, 1.0]);
            doc["materials"][0]["extensions"] =
                serde_json::json!({ "KHR_materials_emissive_strength": { "emissiveStrength": 1e300 } });
            let mut at = &mut doc;
            for key in &path[..path.len() - 1] {
                at = match key.parse::<usize>() {
                    Ok(i) => &mut at[i],
                    Err(_) => &mut at[*key],
                };
            }
            at[path[path.len() - 1]] = value.clone();
            let (mesh, _) = load_with_warnings(&doc);
            if let Ok(mesh) = mesh {
                let mut g = daylit::scene::geometry::SceneGeometry::default();
                g.push_object("box", &mesh, glam::Mat4::IDENTITY, true, true);
                let tables = daylit::scene::material::sampling::MaterialTables::new(&g.materials);
                for (v, d) in g.vertices.iter().zip(g.uv_density_log2.iter().cycle()) {
                    let uv = glam::Vec2::from(v.uv);
                    let (c, e) = (tables.sample(v.material, uv, *d), tables.emission(v.material, uv, *d));
                    assert!(c.is_finite() && e.is_finite(), "{path:?} = {value}: sample {c}, emission {e}");
                }
            }
        }
    }
}
