//! Compressed and sparse glTF geometry: `KHR_mesh_quantization` (normalised and integer
//! positions and normals, scaled back by the node) and sparse accessors load as the float mesh
//! they encode, and render with its depth.

#[path = "../common/mod.rs"]
mod common;

use base64::Engine as _;
use common::cases::{Case, Object};
use daylit::cpu::CpuRenderer;
use daylit::profile::Profiler;
use daylit::renderer::shadows::truth::SunSampling;
use daylit::scene::geometry::MeshData;
use daylit::scene::gltf::load_gltf;
use daylit::scene::Aov;
use glam::{Mat4, Vec3};
use serde_json::{json, Value};

/// A small pyramid: four base corners and an apex, every coordinate a multiple of 1/4 in 0..1.
const POSITIONS: [[f32; 3]; 5] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 0.0, 1.0], [0.0, 0.0, 1.0], [0.5, 0.75, 0.5]];
const INDICES: [u16; 12] = [0, 4, 1, 1, 4, 2, 2, 4, 3, 3, 4, 0];

fn uri(b: &[u8]) -> String {
    format!("data:application/octet-stream;base64,{}", base64::engine::general_purpose::STANDARD.encode(b))
}

fn pad4(b: &mut Vec<u8>) {
    while !b.len().is_multiple_of(4) {
        b.push(0);
    }
}

/// The pyramid with positions stored as `component` (5126 float, 5122 normalised i16, 5121
/// plain u8 scaled back by the node), its indices after them.
fn pyramid(component: u32) -> Value {
    let mut b = Vec::new();
    let (stride, normalized, scale) = match component {
        5126 => {
            POSITIONS.iter().flatten().for_each(|c| b.extend(c.to_le_bytes()));
            (12, false, 1.0)
        }
        5122 => {
            for p in POSITIONS {
                p.iter().for_each(|c| b.extend(((c * 32767.0).round() as i16).to_le_bytes()));
                b.extend([0, 0]); // each element aligned to 4 bytes
            }
            (8, true, 1.0)
        }
        _ => {
            for p in POSITIONS {
                p.iter().for_each(|c| b.push((c * 4.0) as u8));
                b.push(0);
            }
            (4, false, 0.25)
        }
    };
    let positions_len = b.len();
    INDICES.iter().for_each(|i| b.extend(i.to_le_bytes()));
    pad4(&mut b);
    let mut doc = json!({
        "asset": { "version": "2.0" },
        "scene": 0,
        "scenes": [{ "nodes": [0] }],
        "nodes": [{ "mesh": 0, "scale": [scale, scale, scale] }],
        "meshes": [{ "primitives": [{ "attributes": { "POSITION": 0 }, "indices": 1 }] }],
        "accessors": [
            { "bufferView": 0, "componentType": component, "normalized": normalized, "count": 5, "type": "VEC3" },
            { "bufferView": 1, "componentType": 5123, "count": 12, "type": "SCALAR" }
        ],
        "bufferViews": [
            { "buffer": 0, "byteOffset": 0, "byteLength": positions_len, "byteStride": stride },
            { "buffer": 0, "byteOffset": positions_len, "byteLength": 24 }
        ],
        "buffers": [{ "byteLength": b.len(), "uri": uri(&b) }]
    });
    if component != 5126 {
        doc["extensionsUsed"] = json!(["KHR_mesh_quantization"]);
        doc["extensionsRequired"] = json!(["KHR_mesh_quantization"]);
    }
    doc
}

fn load(name: &str, doc: &Value) -> Result<MeshData, String> {
    let dir = common::temp_dir(&format!("gltf-compressed-{name}"));
    let path = dir.join(name);
    std::fs::write(&path, doc.to_string()).unwrap();
    load_gltf(&path).map_err(|e| e.to_string())
}

fn assert_same_positions(a: &MeshData, b: &MeshData, tolerance: f32) {
    assert_eq!(a.positions.len(), b.positions.len());
    for (p, q) in a.positions.iter().zip(&b.positions) {
        assert!((*p - *q).abs().max_element() <= tolerance, "{p} against {q}");
    }
}

#[test]
fn quantized_positions_load_as_the_float_mesh_and_render_with_its_depth() {
    let float = load("float.gltf", &pyramid(5126)).unwrap();
    let short = load("i16.gltf", &pyramid(5122)).unwrap();
    let byte = load("u8.gltf", &pyramid(5121)).unwrap();
    assert_same_positions(&float, &short, 1.0 / 32767.0);
    assert_same_positions(&float, &byte, 1e-6);
    assert_eq!(float.indices, short.indices);

    // Integer positions without the extension are refused, naming it.
    let mut undeclared = pyramid(5122);
    undeclared.as_object_mut().unwrap().remove("extensionsUsed");
    undeclared.as_object_mut().unwrap().remove("extensionsRequired");
    let e = load("undeclared.gltf", &undeclared).unwrap_err();
    assert!(e.contains("KHR_mesh_quantization"), "{e}");

    // The same depth from the camera, pixel by pixel (CPU twin, the exact ray caster).
    let depth = |mesh: &MeshData| {
        let mut case = Case::new([2.5, 2.0, 3.0], [0.5, 0.3, 0.5], Vec3::new(0.3, 0.8, 0.5));
        case.size = (64, 48);
        let mut o = Object::caster("pyramid", mesh.clone());
        o.transform = Mat4::IDENTITY;
        case.objects.push(o);
        let s = case.scene();
        CpuRenderer::new(&s).render_with(&s, &[Aov::Depth], SunSampling::Point, &mut Profiler::default()).aovs
            [&Aov::Depth]
            .clone()
    };
    let (d_float, d_short) = (depth(&float), depth(&short));
    let on_pyramid = d_float.iter().zip(&d_short).filter(|(a, _)| a.is_finite() && **a < 10.0).count();
    assert!(on_pyramid > 100, "the pyramid covers pixels ({on_pyramid})");
    for (k, (a, b)) in d_float.iter().zip(&d_short).enumerate() {
        assert!((a - b).abs() <= 1e-3 * a.abs().max(1.0), "pixel {k}: depth {a} against {b}");
    }
}

/// The pyramid's positions as a sparse accessor: `base` float positions (or none: zeros), with
/// the apex and corner 2 substituted.
fn sparse_pyramid(with_base: bool, indices: [u16; 2]) -> Value {
    let mut b = Vec::new();
    let mut base = POSITIONS;
    base[2] = [9.0, 9.0, 9.0];
    base[4] = [0.0, 0.0, 0.0];
    base.iter().flatten().for_each(|c| b.extend(c.to_le_bytes())); // 60 bytes
    INDICES.iter().for_each(|i| b.extend(i.to_le_bytes())); // 24
    indices.iter().for_each(|i| b.extend(i.to_le_bytes())); // 4
    [POSITIONS[2], POSITIONS[4]].iter().flatten().for_each(|c| b.extend(c.to_le_bytes())); // 24
    let mut positions = json!({
        "componentType": 5126, "count": 5, "type": "VEC3",
        "sparse": {
            "count": 2,
            "indices": { "bufferView": 2, "componentType": 5123 },
            "values": { "bufferView": 3 }
        }
    });
    if with_base {
        positions["bufferView"] = json!(0);
    }
    json!({
        "asset": { "version": "2.0" },
        "scene": 0,
        "scenes": [{ "nodes": [0] }],
        "nodes": [{ "mesh": 0 }],
        "meshes": [{ "primitives": [{ "attributes": { "POSITION": 0 }, "indices": 1 }] }],
        "accessors": [positions, { "bufferView": 1, "componentType": 5123, "count": 12, "type": "SCALAR" }],
        "bufferViews": [
            { "buffer": 0, "byteOffset": 0, "byteLength": 60 },
            { "buffer": 0, "byteOffset": 60, "byteLength": 24 },
            { "buffer": 0, "byteOffset": 84, "byteLength": 4 },
            { "buffer": 0, "byteOffset": 88, "byteLength": 24 }
        ],
        "buffers": [{ "byteLength": b.len(), "uri": uri(&b) }]
    })
}

#[test]
fn sparse_accessors_substitute_their_elements_and_bad_ones_are_named() {
    let float = load("float-for-sparse.gltf", &pyramid(5126)).unwrap();
    let sparse = load("sparse.gltf", &sparse_pyramid(true, [2, 4])).unwrap();
    assert_same_positions(&float, &sparse, 0.0);
    // Without a base view the elements start at zero: only the substituted ones move.
    let zeros = load("sparse-zeros.gltf", &sparse_pyramid(false, [2, 4])).unwrap();
    // (Without normals each triangle gets corners of its own: corner k is vertex INDICES[k].)
    for (k, &v) in INDICES.iter().enumerate() {
        let expected = if v == 2 || v == 4 { Vec3::from(POSITIONS[v as usize]) } else { Vec3::ZERO };
        assert_eq!(zeros.positions[k], expected, "corner {k} (vertex {v})");
    }
    let e = load("sparse-order.gltf", &sparse_pyramid(true, [4, 2])).unwrap_err();
    assert!(e.contains("sparse.indices") && e.contains("above the one before it"), "{e}");
    let e = load("sparse-range.gltf", &sparse_pyramid(true, [2, 7])).unwrap_err();
    assert!(e.contains("index 7"), "{e}");
}

/// The pyramid with positions and indices as meshoptimizer streams (`EXT_meshopt_compression`),
/// over a fallback buffer with no data, as gltfpack writes it.
fn meshopt_pyramid(corrupt: bool) -> Value {
    let vertices = meshopt::encoding::encode_vertex_buffer(&POSITIONS).unwrap();
    let indices: Vec<u32> = INDICES.iter().map(|&i| i as u32).collect();
    let triangles = meshopt::encoding::encode_index_buffer(&indices, POSITIONS.len()).unwrap();
    let mut b = vertices.clone();
    pad4(&mut b);
    let triangles_at = b.len();
    b.extend(&triangles);
    if corrupt {
        b[1] ^= 0xff;
        b[2] ^= 0xff;
    }
    let ext = |offset: usize, length: usize, stride: u32, count: u32, mode: &str| {
        json!({ "EXT_meshopt_compression": {
            "buffer": 0, "byteOffset": offset, "byteLength": length, "byteStride": stride, "count": count, "mode": mode
        }})
    };
    json!({
        "asset": { "version": "2.0" },
        "extensionsUsed": ["EXT_meshopt_compression"],
        "extensionsRequired": ["EXT_meshopt_compression"],
        "scene": 0,
        "scenes": [{ "nodes": [0] }],
        "nodes": [{ "mesh": 0 }],
        "meshes": [{ "primitives": [{ "attributes": { "POSITION": 0 }, "indices": 1 }] }],
        "accessors": [
            { "bufferView": 0, "componentType": 5126, "count": 5, "type": "VEC3" },
            { "bufferView": 1, "componentType": 5123, "count": 12, "type": "SCALAR" }
        ],
        "bufferViews": [
            { "buffer": 1, "byteOffset": 0, "byteLength": 60, "byteStride": 12,
              "extensions": ext(0, vertices.len(), 12, 5, "ATTRIBUTES") },
            { "buffer": 1, "byteOffset": 60, "byteLength": 24,
              "extensions": ext(triangles_at, triangles.len(), 2, 12, "TRIANGLES") }
        ],
        "buffers": [
            { "byteLength": b.len(), "uri": uri(&b) },
            { "byteLength": 84, "extensions": { "EXT_meshopt_compression": { "fallback": true } } }
        ]
    })
}

#[test]
fn meshopt_compressed_views_load_as_the_float_mesh() {
    let float = load("float-for-meshopt.gltf", &pyramid(5126)).unwrap();
    let compressed = load("meshopt.gltf", &meshopt_pyramid(false)).unwrap();
    assert_same_positions(&float, &compressed, 0.0);
    assert_eq!(float.indices, compressed.indices);
    // A stream that does not decode is named, never garbage rendered silently.
    let e = load("meshopt-corrupt.gltf", &meshopt_pyramid(true)).unwrap_err();
    assert!(e.contains("bufferViews[0].extensions.EXT_meshopt_compression") && e.contains("does not decode"), "{e}");
}
