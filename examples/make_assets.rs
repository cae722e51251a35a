//! Writes the default scene's glTF models into `assets/models/`. They are the project's own
//! making: a building block, a pole and a torus (the curved thing, and most of the triangles).
//!
//! Run with `cargo run --example make_assets`.

use std::path::Path;

use serde_json::json;

struct Mesh {
    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    indices: Vec<u32>,
}

fn quad(m: &mut Mesh, corners: [[f32; 3]; 4], normal: [f32; 3]) {
    let base = m.positions.len() as u32;
    m.positions.extend(corners);
    m.normals.extend([normal; 4]);
    m.indices.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
}

/// An axis-aligned box from `lo` to `hi`, faces counter-clockwise seen from outside.
fn cuboid(m: &mut Mesh, lo: [f32; 3], hi: [f32; 3]) {
    let [x0, y0, z0] = lo;
    let [x1, y1, z1] = hi;
    quad(m, [[x0, y0, z1], [x1, y0, z1], [x1, y1, z1], [x0, y1, z1]], [0.0, 0.0, 1.0]);
    quad(m, [[x1, y0, z0], [x0, y0, z0], [x0, y1, z0], [x1, y1, z0]], [0.0, 0.0, -1.0]);
    quad(m, [[x1, y0, z1], [x1, y0, z0], [x1, y1, z0], [x1, y1, z1]], [1.0, 0.0, 0.0]);
    quad(m, [[x0, y0, z0], [x0, y0, z1], [x0, y1, z1], [x0, y1, z0]], [-1.0, 0.0, 0.0]);
    quad(m, [[x0, y1, z1], [x1, y1, z1], [x1, y1, z0], [x0, y1, z0]], [0.0, 1.0, 0.0]);
    quad(m, [[x0, y0, z0], [x1, y0, z0], [x1, y0, z1], [x0, y0, z1]], [0.0, -1.0, 0.0]);
}

fn building() -> Mesh {
    let mut m = Mesh { positions: vec![], normals: vec![], indices: vec![] };
    cuboid(&mut m, [-6.0, 0.0, -4.0], [6.0, 9.0, 4.0]);
    // A plant room on the roof and an entrance canopy: overhangs that make shadows worth testing.
    cuboid(&mut m, [-2.0, 9.0, -1.5], [2.0, 11.0, 1.5]);
    cuboid(&mut m, [-2.5, 3.0, 4.0], [2.5, 3.3, 6.0]);
    m
}

fn pole(segments: u32) -> Mesh {
    let (r, h) = (0.12f32, 6.0f32);
    let mut m = Mesh { positions: vec![], normals: vec![], indices: vec![] };
    for i in 0..=segments {
        let a = i as f32 / segments as f32 * std::f32::consts::TAU;
        let (s, c) = a.sin_cos();
        m.positions.push([r * c, 0.0, -r * s]);
        m.positions.push([r * c, h, -r * s]);
        m.normals.push([c, 0.0, -s]);
        m.normals.push([c, 0.0, -s]);
    }
    for i in 0..segments {
        let b = 2 * i;
        m.indices.extend([b, b + 2, b + 3, b, b + 3, b + 1]);
    }
    let centre = m.positions.len() as u32;
    m.positions.push([0.0, h, 0.0]);
    m.normals.push([0.0, 1.0, 0.0]);
    for i in 0..segments {
        let a0 = i as f32 / segments as f32 * std::f32::consts::TAU;
        let a1 = (i + 1) as f32 / segments as f32 * std::f32::consts::TAU;
        let b = m.positions.len() as u32;
        m.positions.push([r * a0.cos(), h, -r * a0.sin()]);
        m.positions.push([r * a1.cos(), h, -r * a1.sin()]);
        m.normals.extend([[0.0, 1.0, 0.0]; 2]);
        m.indices.extend([centre, b, b + 1]);
    }
    m
}

/// A torus lying on the ground: `rings` x `sides` quads.
fn torus(rings: u32, sides: u32, major: f32, minor: f32) -> Mesh {
    let mut m = Mesh { positions: vec![], normals: vec![], indices: vec![] };
    for i in 0..rings {
        let u = i as f32 / rings as f32 * std::f32::consts::TAU;
        for j in 0..sides {
            let v = j as f32 / sides as f32 * std::f32::consts::TAU;
            let n = [v.cos() * u.cos(), v.sin(), -v.cos() * u.sin()];
            let ring = [major * u.cos(), minor, -major * u.sin()];
            m.positions.push([ring[0] + minor * n[0], ring[1] + minor * n[1], ring[2] + minor * n[2]]);
            m.normals.push(n);
        }
    }
    let idx = |i: u32, j: u32| (i % rings) * sides + (j % sides);
    for i in 0..rings {
        for j in 0..sides {
            let (a, b, c, d) = (idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1));
            m.indices.extend([a, b, c, a, c, d]);
        }
    }
    m
}

fn write_gltf(dir: &Path, name: &str, mesh: &Mesh, colour: [f32; 3]) {
    let mut bin: Vec<u8> = Vec::new();
    for p in &mesh.positions {
        p.iter().for_each(|v| bin.extend(v.to_le_bytes()));
    }
    let normals_offset = bin.len();
    for n in &mesh.normals {
        n.iter().for_each(|v| bin.extend(v.to_le_bytes()));
    }
    let indices_offset = bin.len();
    let short = mesh.positions.len() < 65536;
    for &i in &mesh.indices {
        if short {
            bin.extend((i as u16).to_le_bytes());
        } else {
            bin.extend(i.to_le_bytes());
        }
    }
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let mut lo = [f32::MAX; 3];
    let mut hi = [f32::MIN; 3];
    for p in &mesh.positions {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let n = mesh.positions.len();
    let bin_name = format!("{name}.bin");
    let doc = json!({
        "asset": {"version": "2.0", "generator": "daylit examples/make_assets.rs"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0, "name": name}],
        "meshes": [{"name": name, "primitives": [{
            "attributes": {"POSITION": 0, "NORMAL": 1},
            "indices": 2,
            "material": 0
        }]}],
        "materials": [{"name": format!("{name}-material"), "pbrMetallicRoughness": {
            "baseColorFactor": [colour[0], colour[1], colour[2], 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.9
        }}],
        "buffers": [{"uri": bin_name, "byteLength": bin.len()}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": normals_offset, "target": 34962},
            {"buffer": 0, "byteOffset": normals_offset, "byteLength": indices_offset - normals_offset, "target": 34962},
            {"buffer": 0, "byteOffset": indices_offset, "byteLength": mesh.indices.len() * if short { 2 } else { 4 }, "target": 34963}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": n, "type": "VEC3", "min": lo, "max": hi},
            {"bufferView": 1, "componentType": 5126, "count": n, "type": "VEC3"},
            {"bufferView": 2, "componentType": if short { 5123 } else { 5125 }, "count": mesh.indices.len(), "type": "SCALAR"}
        ]
    });
    std::fs::write(dir.join(format!("{name}.gltf")), serde_json::to_string_pretty(&doc).unwrap()).unwrap();
    std::fs::write(dir.join(bin_name), bin).unwrap();
    println!("{name}: {} vertices, {} triangles", n, mesh.indices.len() / 3);
}

fn main() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/models");
    std::fs::create_dir_all(&dir).unwrap();
    write_gltf(&dir, "building", &building(), [0.72, 0.69, 0.62]);
    write_gltf(&dir, "pole", &pole(32), [0.45, 0.46, 0.48]);
    write_gltf(&dir, "torus", &torus(256, 100, 2.0, 0.7), [0.75, 0.32, 0.18]);
}
