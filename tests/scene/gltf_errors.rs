//! Hostile glTF and GLB files: each ends in an error naming the file and what is wrong in it,
//! never a panic. The files are built here from one good triangle mesh, broken one way each;
//! and a mesh without normals, which glTF says must be flat shaded.

use std::path::{Path, PathBuf};

use base64::Engine as _;
use daylit::scene::gltf::load_gltf;
use serde_json::{json, Value};

/// Three vertices and one triangle: positions (36 bytes), then u16 indices (6 bytes + 2 pad).
fn buffer() -> Vec<u8> {
    let mut b = Vec::new();
    for v in [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0] {
        b.extend(v.to_le_bytes());
    }
    for i in [0u16, 1, 2, 0] {
        b.extend(i.to_le_bytes());
    }
    b
}

fn data_uri(bytes: &[u8]) -> String {
    format!("data:application/octet-stream;base64,{}", base64::engine::general_purpose::STANDARD.encode(bytes))
}

fn good() -> Value {
    json!({
        "asset": { "version": "2.0" },
        "scene": 0,
        "scenes": [{ "nodes": [0] }],
        "nodes": [{ "mesh": 0 }],
        "meshes": [{ "primitives": [{ "attributes": { "POSITION": 0 }, "indices": 1 }] }],
        "accessors": [
            { "bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0] },
            { "bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR" }
        ],
        "bufferViews": [
            { "buffer": 0, "byteOffset": 0, "byteLength": 36 },
            { "buffer": 0, "byteOffset": 36, "byteLength": 6 }
        ],
        "buffers": [{ "byteLength": 44, "uri": data_uri(&buffer()) }]
    })
}

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("daylit-gltf-errors-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write(name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir().join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

/// Loads `doc` as `name` and returns the error, checking it names the file.
fn error_of(name: &str, doc: &Value) -> String {
    let path = write(name, doc.to_string().as_bytes());
    error_of_path(&path)
}

fn error_of_path(path: &Path) -> String {
    let e = load_gltf(path).map(|m| m.indices.len()).expect_err("the file should be rejected");
    // Every refusal of a file says which file.
    assert!(matches!(e, daylit::scene::gltf::GltfError::In { .. }), "{e:?}");
    let e = e.to_string();
    assert!(e.contains(path.to_str().unwrap()), "the message should name the file: {e}");
    e
}

fn glb(json: &[u8], bin: &[u8]) -> Vec<u8> {
    let pad = |mut v: Vec<u8>, with: u8| {
        while !v.len().is_multiple_of(4) {
            v.push(with);
        }
        v
    };
    let (json, bin) = (pad(json.to_vec(), b' '), pad(bin.to_vec(), 0));
    let mut body = Vec::new();
    body.extend((json.len() as u32).to_le_bytes());
    body.extend(0x4E4F534Au32.to_le_bytes());
    body.extend(&json);
    body.extend((bin.len() as u32).to_le_bytes());
    body.extend(0x004E4942u32.to_le_bytes());
    body.extend(&bin);
    let mut out = b"glTF".to_vec();
    out.extend(2u32.to_le_bytes());
    out.extend((12 + body.len() as u32).to_le_bytes());
    out.extend(body);
    out
}

fn good_glb() -> Vec<u8> {
    let mut doc = good();
    doc["buffers"][0].as_object_mut().unwrap().remove("uri");
    glb(doc.to_string().as_bytes(), &buffer())
}

#[test]
fn the_good_files_load_as_text_and_as_glb() {
    let m = load_gltf(&write("good.gltf", good().to_string().as_bytes())).unwrap();
    assert_eq!(m.indices, vec![0, 1, 2]);
    let m = load_gltf(&write("good.glb", &good_glb())).unwrap();
    assert_eq!(m.positions.len(), 3);
}

/// A roof of two triangles meeting at the x axis at a right angle: ABC faces +z, BAD faces +y.
fn roof(with_normals: bool) -> Value {
    let mut b = Vec::new();
    let positions = [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for v in positions.iter().flatten() {
        b.extend(v.to_le_bytes());
    }
    for i in [0u16, 1, 2, 1, 0, 3] {
        b.extend(i.to_le_bytes());
    }
    // Smooth normals, as a file would give them: the shared edge halfway between the faces.
    let h = std::f32::consts::FRAC_1_SQRT_2;
    for n in [[0.0f32, h, h], [0.0, h, h], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]].iter().flatten() {
        b.extend(n.to_le_bytes());
    }
    let mut attributes = json!({ "POSITION": 0 });
    if with_normals {
        attributes["NORMAL"] = json!(2);
    }
    json!({
        "asset": { "version": "2.0" },
        "scene": 0,
        "scenes": [{ "nodes": [0] }],
        "nodes": [{ "mesh": 0 }],
        "meshes": [{ "primitives": [{ "attributes": attributes, "indices": 1 }] }],
        "accessors": [
            { "bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 1] },
            { "bufferView": 1, "componentType": 5123, "count": 6, "type": "SCALAR" },
            { "bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC3" }
        ],
        "bufferViews": [
            { "buffer": 0, "byteOffset": 0, "byteLength": 48 },
            { "buffer": 0, "byteOffset": 48, "byteLength": 12 },
            { "buffer": 0, "byteOffset": 60, "byteLength": 48 }
        ],
        "buffers": [{ "byteLength": 108, "uri": data_uri(&b) }]
    })
}

#[test]
fn a_mesh_without_normals_is_flat_shaded_and_one_with_normals_keeps_them() {
    let flat = load_gltf(&write("roof-flat.gltf", roof(false).to_string().as_bytes())).unwrap();
    // Each triangle has corners of its own, all with its face normal.
    assert_eq!(flat.positions.len(), 6);
    assert_eq!(flat.indices, (0..6).collect::<Vec<u32>>());
    let (z, y) = (glam::Vec3::Z, glam::Vec3::Y);
    for (k, n) in flat.normals.iter().enumerate() {
        let face = if k < 3 { z } else { y };
        assert!((*n - face).length() < 1e-6, "corner {k}: {n} is not the face normal {face}");
    }
    assert_eq!(flat.positions[3..6], [glam::Vec3::X, glam::Vec3::ZERO, glam::Vec3::Z]);
    // The file's own normals are used as given, on the shared vertices.
    let smooth = load_gltf(&write("roof-smooth.gltf", roof(true).to_string().as_bytes())).unwrap();
    assert_eq!(smooth.positions.len(), 4);
    assert!((smooth.normals[0] - glam::Vec3::new(0.0, 1.0, 1.0).normalize()).length() < 1e-6);
}

#[test]
fn malformed_json_names_line_and_column() {
    let e = error_of_path(&write("malformed.gltf", b"{ \"asset\": { \"version\": \"2.0\" }, \"meshes\": [ {"));
    assert!(e.contains("invalid glTF JSON") && e.contains("line 1 column"), "{e}");
}

#[test]
fn position_naming_a_missing_accessor_is_named() {
    // The case that made the gltf crate's validation panic.
    let mut doc = good();
    doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(5);
    let e = error_of("bad_position_accessor.gltf", &doc);
    assert!(e.contains("POSITION") && e.contains("accessor 5 does not exist") && e.contains("2 accessors"), "{e}");
    doc["accessors"] = json!([]);
    let e = error_of("no_accessors.gltf", &doc);
    assert!(e.contains("accessor 5 does not exist (the file has 0 accessors)"), "{e}");
}

#[test]
fn bad_buffer_view_and_buffer_indices_are_named() {
    let mut doc = good();
    doc["accessors"][0]["bufferView"] = json!(9);
    let e = error_of("bad_view.gltf", &doc);
    assert!(e.contains("accessors[0].bufferView 9 does not exist"), "{e}");
    let mut doc = good();
    doc["bufferViews"][1]["buffer"] = json!(3);
    let e = error_of("bad_buffer.gltf", &doc);
    assert!(e.contains("bufferViews[1].buffer 3 does not exist"), "{e}");
    let mut doc = good();
    doc["nodes"][0]["mesh"] = json!(2);
    assert!(error_of("bad_mesh.gltf", &doc).contains("mesh 2 does not exist"));
    let mut doc = good();
    doc["scenes"][0]["nodes"] = json!([7]);
    assert!(error_of("bad_node.gltf", &doc).contains("node 7 does not exist"));
    let mut doc = good();
    doc["meshes"][0]["primitives"][0]["material"] = json!(0);
    assert!(error_of("bad_material.gltf", &doc).contains("material 0 does not exist"));
}

#[test]
fn wrong_component_types_are_named_with_what_was_expected() {
    let mut doc = good();
    doc["accessors"][0]["componentType"] = json!(5121);
    let e = error_of("u8_positions.gltf", &doc);
    assert!(e.contains("POSITION") && e.contains("UNSIGNED_BYTE") && e.contains("expected VEC3 of FLOAT"), "{e}");
    let mut doc = good();
    doc["accessors"][1]["componentType"] = json!(5126);
    let e = error_of("float_indices.gltf", &doc);
    assert!(e.contains("indices") && e.contains("FLOAT (5126)"), "{e}");
    let mut doc = good();
    doc["accessors"][0]["componentType"] = json!(1234);
    let e = error_of("unknown_component.gltf", &doc);
    assert!(e.contains("componentType"), "{e}");
    let mut doc = good();
    doc["accessors"][0]["type"] = json!("VEC2");
    assert!(error_of("vec2_positions.gltf", &doc).contains("is VEC2 of FLOAT"));
}

#[test]
fn out_of_range_offsets_and_counts_are_named() {
    let mut doc = good();
    doc["accessors"][0]["byteOffset"] = json!(8);
    let e = error_of("offset_past_view.gltf", &doc);
    assert!(e.contains("accessors[0]") && e.contains("past the view's 36 bytes"), "{e}");
    let mut doc = good();
    doc["bufferViews"][0]["byteLength"] = json!(4000);
    let e = error_of("view_past_buffer.gltf", &doc);
    assert!(e.contains("bufferViews[0]") && e.contains("runs past buffer 0"), "{e}");
    let mut doc = good();
    doc["accessors"][0]["count"] = json!(4_000_000_000u64);
    let e = error_of("billions_of_vertices.gltf", &doc);
    assert!(e.contains("count 4000000000") && e.contains("elements daylit reads"), "{e}");
    let mut doc = good();
    doc["accessors"][1]["count"] = json!(3_000_000_000u64);
    assert!(error_of("billions_of_indices.gltf", &doc).contains("count 3000000000"));
    let mut doc = good();
    doc["bufferViews"][0]["byteOffset"] = json!(u64::MAX);
    assert!(error_of("overflowing_offset.gltf", &doc).contains("runs past buffer 0"));
    let mut doc = good();
    doc["bufferViews"][0]["byteStride"] = json!(4);
    assert!(error_of("short_stride.gltf", &doc).contains("byteStride 4"));
    let mut doc = good();
    doc["accessors"][1]["byteOffset"] = json!(1);
    assert!(error_of("misaligned.gltf", &doc).contains("not a multiple of the component size 2"));
}

#[test]
fn an_index_past_the_vertices_is_named() {
    let mut b = buffer();
    b[36..38].copy_from_slice(&9u16.to_le_bytes());
    let mut doc = good();
    doc["buffers"][0]["uri"] = json!(data_uri(&b));
    let e = error_of("index_past_vertices.gltf", &doc);
    assert!(e.contains("index 9 is past the 3 vertices"), "{e}");
    let mut doc = good();
    doc["accessors"][1]["count"] = json!(2);
    doc["bufferViews"][1]["byteLength"] = json!(4);
    assert!(error_of("two_indices.gltf", &doc).contains("2 indices is not a whole number of triangles"));
}

#[test]
fn truncated_glb_chunks_are_named() {
    let file = good_glb();
    for cut in [3, 10, 20, file.len() - 10] {
        let e = error_of_path(&write(&format!("truncated_{cut}.glb"), &file[..cut]));
        assert!(e.contains("GLB") || e.contains("invalid glTF JSON"), "cut at {cut}: {e}");
    }
    let e = error_of_path(&write("truncated_mid.glb", &file[..file.len() - 10]));
    assert!(e.contains("truncated"), "{e}");
    let mut lying = file.clone();
    lying[12..16].copy_from_slice(&100_000u32.to_le_bytes());
    assert!(error_of_path(&write("lying_chunk.glb", &lying)).contains("run past the end"));
    let mut v3 = file.clone();
    v3[4] = 3;
    assert!(error_of_path(&write("version3.glb", &v3)).contains("version 3, expected 2"));
}

#[test]
fn missing_short_and_huge_buffers_are_named() {
    let mut doc = good();
    doc["buffers"][0]["uri"] = json!("nowhere.bin");
    let e = error_of("missing_buffer.gltf", &doc);
    assert!(e.contains("buffers[0]") && e.contains("nowhere.bin"), "{e}");
    let mut doc = good();
    doc["buffers"][0]["byteLength"] = json!(400);
    assert!(error_of("short_buffer.gltf", &doc).contains("byteLength is 400 but the data holds only 44 bytes"));
    let mut doc = good();
    doc["buffers"][0]["byteLength"] = json!(1u64 << 40);
    let e = error_of("huge_buffer.gltf", &doc);
    assert!(e.contains("buffers[0]") && e.contains("larger than"), "{e}");
    let mut doc = good();
    doc["buffers"][0].as_object_mut().unwrap().remove("uri");
    assert!(error_of("no_uri_no_glb.gltf", &doc).contains("no GLB binary chunk"));
    let mut doc = good();
    doc["buffers"][0]["uri"] = json!("data:application/octet-stream;base64,@@@@");
    assert!(error_of("bad_base64.gltf", &doc).contains("invalid base64"));
}

#[test]
fn non_finite_positions_are_named_with_the_vertex() {
    for (name, v) in [("nan", f32::NAN), ("inf", f32::INFINITY)] {
        let mut b = buffer();
        b[12..16].copy_from_slice(&v.to_le_bytes());
        let mut doc = good();
        doc["buffers"][0]["uri"] = json!(data_uri(&b));
        let e = error_of(&format!("{name}_position.gltf"), &doc);
        assert!(e.contains("vertex 1 has a non-finite position"), "{e}");
    }
}

#[test]
fn zero_triangles_and_cyclic_nodes_are_errors() {
    let mut doc = good();
    doc["meshes"][0]["primitives"][0]["mode"] = json!(0);
    let e = error_of("points_only.gltf", &doc);
    assert!(e.contains("no triangles"), "{e}");
    let mut doc = good();
    doc["nodes"] = json!([{ "mesh": 0, "children": [1] }, { "children": [0] }]);
    assert!(error_of("cycle.gltf", &doc).contains("cycle"));
    let mut doc = good();
    doc["scenes"] = json!([]);
    assert!(error_of("no_scene.gltf", &doc).contains("scene 0 does not exist"));
    let mut doc = good();
    doc["extensionsRequired"] = json!(["KHR_draco_mesh_compression"]);
    assert!(error_of("draco.gltf", &doc).contains("KHR_draco_mesh_compression"));
}

#[test]
fn an_instancing_bomb_is_refused_before_it_is_built() {
    // 30 levels of nodes that each reference the next twice: 2^30 instances of one triangle.
    let mut doc = good();
    let mut nodes: Vec<Value> = (0..30).map(|i| json!({ "children": [i + 1, i + 1] })).collect();
    nodes.push(json!({ "mesh": 0 }));
    doc["nodes"] = json!(nodes);
    let e = error_of("bomb.gltf", &doc);
    assert!(e.contains("more than"), "{e}");
}

#[test]
fn a_non_finite_transform_is_named() {
    let mut doc = good();
    doc["nodes"][0]["rotation"] = json!([0.0, 0.0, 0.0, 0.0]);
    assert!(error_of("zero_quaternion.gltf", &doc).contains("nodes[0]: rotation"));
    let mut doc = good();
    doc["nodes"][0]["matrix"] = json!([1e38, 0, 0, 0, 0, 1e38, 0, 0, 0, 0, 1e38, 0, 0, 0, 0, 1]);
    // Finite, but it puts a vertex 1e38 m away: the scene refuses it when it places the object.
    write("huge_scale.gltf", doc.to_string().as_bytes());
    let scene = dir().join("huge.toml");
    let text = "[site]\nlatitude = 1.5\nlongitude = 103.6\n[time]\nutc = \"2011-05-14T02:16:00Z\"\n\
                [[object]]\nname = \"giant\"\ngltf = \"huge_scale.gltf\"\n\
                [camera]\nposition = [10.0, 5.0, 10.0]\ntarget = [0.0, 0.0, 0.0]\n";
    std::fs::write(&scene, text).unwrap();
    let e = daylit::scene::Scene::load(&scene).map(|_| ()).unwrap_err().to_string();
    assert!(e.contains("huge.toml") && e.contains("object 'giant'") && e.contains("of the origin"), "{e}");
}

/// Each triangle's winding normal, in a loaded mesh.
fn winding_normals(m: &daylit::scene::geometry::MeshData) -> Vec<glam::Vec3> {
    m.indices
        .chunks_exact(3)
        .map(|t| {
            let [a, b, c] = [t[0], t[1], t[2]].map(|i| m.positions[i as usize]);
            (b - a).cross(c - a).normalize()
        })
        .collect()
}

#[test]
fn a_mirroring_node_flips_the_winding_so_triangles_face_their_normals() {
    for with_normals in [false, true] {
        for (scale, mirrored) in [([1.0, 1.0, 1.0], false), ([-1.0, 1.0, 1.0], true), ([1.0, -2.0, -1.0], false)] {
            let mut doc = roof(with_normals);
            doc["nodes"][0]["scale"] = json!(scale);
            let m = load_gltf(&write("roof-mirror.gltf", doc.to_string().as_bytes())).unwrap();
            let plain = load_gltf(&write("roof-plain.gltf", roof(with_normals).to_string().as_bytes())).unwrap();
            for (k, w) in winding_normals(&m).iter().enumerate() {
                // Every corner's normal lies on the side the winding faces.
                for &i in &m.indices[3 * k..3 * k + 3] {
                    let n = m.normals[i as usize];
                    assert!(w.dot(n) > 0.0, "scale {scale:?}: triangle {k} faces {w}, its corner's normal is {n}");
                }
            }
            // A mirror reverses the order of each triangle's corners, nothing else.
            let (first, first_plain) = (&m.indices[..3], &plain.indices[..3]);
            if mirrored {
                assert_eq!([first[0], first[2], first[1]], [first_plain[0], first_plain[1], first_plain[2]]);
            } else {
                assert_eq!(first, first_plain, "scale {scale:?} (determinant > 0) keeps the winding");
            }
        }
    }
}

/// Three roofs under named nodes: "Building" with a child "Chimney", and "SkyBox".
fn named_nodes() -> Value {
    let mut doc = roof(true);
    doc["scenes"] = json!([{ "nodes": [0, 2] }]);
    doc["nodes"] = json!([
        { "name": "Building", "mesh": 0, "children": [1] },
        { "name": "Chimney", "mesh": 0, "translation": [0.0, 2.0, 0.0] },
        { "name": "SkyBox", "mesh": 0, "scale": [50.0, 50.0, 50.0] }
    ]);
    doc
}

fn with_nodes(filter: daylit::scene::gltf::NodeFilter) -> Result<daylit::scene::geometry::MeshData, String> {
    let path = write("named-nodes.gltf", named_nodes().to_string().as_bytes());
    daylit::scene::gltf::load_gltf_nodes(&path, &filter).map_err(|e| e.to_string())
}

#[test]
fn nodes_are_chosen_and_left_out_by_name_with_their_subtrees() {
    use daylit::scene::gltf::NodeFilter;
    let triangles = |f: NodeFilter| with_nodes(f).unwrap().indices.len() / 3;
    let names = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    assert_eq!(triangles(NodeFilter::default()), 6, "three roofs of two triangles");
    let no_sky = NodeFilter { include: None, exclude: names(&["SkyBox"]) };
    assert_eq!(triangles(no_sky.clone()), 4);
    assert!(with_nodes(no_sky).unwrap().positions.iter().all(|p| p.max_element() <= 3.0), "the sky box is gone");
    // A chosen node brings its children; an excluded child goes with its subtree.
    assert_eq!(triangles(NodeFilter { include: Some(names(&["Building"])), exclude: vec![] }), 4);
    assert_eq!(triangles(NodeFilter { include: Some(names(&["Building"])), exclude: names(&["Chimney"]) }), 2);
    assert_eq!(triangles(NodeFilter { include: Some(names(&["Chimney"])), exclude: vec![] }), 2);
    // A name the file does not have is an error that lists the names it has.
    let e = with_nodes(NodeFilter { include: None, exclude: names(&["Skybox"]) }).unwrap_err();
    assert!(e.contains("no node is named 'Skybox'") && e.contains("'SkyBox'") && e.contains("'Building'"), "{e}");
    let e = with_nodes(NodeFilter { include: Some(names(&["SkyBox"])), exclude: names(&["SkyBox"]) }).unwrap_err();
    assert!(e.contains("no triangles (after the node selection)"), "{e}");
}

#[test]
fn a_scene_object_takes_nodes_and_exclude_nodes() {
    let dir = dir();
    write("named-nodes.gltf", named_nodes().to_string().as_bytes());
    let scene = |keys: &str| {
        let text = format!(
            "[site]\nlatitude = 48.0\nlongitude = 11.0\n[time]\nutc = \"2024-06-21T10:00:00Z\"\n[camera]\nposition = [6.0, 3.0, 6.0]\ntarget = [0.0, 0.5, 0.0]\n[[object]]\ngltf = \"named-nodes.gltf\"\n{keys}\n"
        );
        let path = dir.join("nodes.toml");
        std::fs::write(&path, text).unwrap();
        daylit::scene::Scene::load(&path).map_err(|e| e.to_string())
    };
    assert_eq!(scene("").unwrap().geometry.triangle_count(), 6);
    assert_eq!(scene("exclude_nodes = [\"SkyBox\"]").unwrap().geometry.triangle_count(), 4);
    assert_eq!(scene("nodes = [\"Chimney\"]").unwrap().geometry.triangle_count(), 2);
    let e = scene("exclude_nodes = [\"Sky\"]").unwrap_err();
    assert!(e.contains("object 1 (named-nodes.gltf)") && e.contains("no node is named 'Sky'"), "{e}");
}
