//! glTF files the tests write themselves: a box whose faces sample six regions of one texture,
//! and an upright quad whose texture's alpha is a checkerboard (with the same checkerboard
//! cut as geometry beside it). Images are PNGs encoded here, embedded as data URIs.

#![allow(dead_code)]

use std::path::PathBuf;

use base64::Engine as _;
use daylit::scene::geometry::MeshData;
use daylit::scene::gltf::load_gltf;
use serde_json::{json, Value};

pub fn data_uri(mime: &str, bytes: &[u8]) -> String {
    format!("data:{mime};base64,{}", base64::engine::general_purpose::STANDARD.encode(bytes))
}

/// An RGBA8 PNG of `width` x `height`, texel (x, y) from `texel`.
pub fn png(width: u32, height: u32, texel: impl Fn(u32, u32) -> [u8; 4]) -> Vec<u8> {
    let image = image::RgbaImage::from_fn(width, height, |x, y| image::Rgba(texel(x, y)));
    let mut out = std::io::Cursor::new(Vec::new());
    image.write_to(&mut out, image::ImageFormat::Png).unwrap();
    out.into_inner()
}

/// sRGB 8-bit to linear, as glTF defines base colour texels.
pub fn srgb(c: u8) -> f32 {
    let c = c as f32 / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// One triangle-list primitive's vertex data.
pub struct Triangles {
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    pub uvs: Vec<[f32; 2]>,
    pub indices: Vec<u32>,
}

/// A one-mesh glTF of `triangles` with one material (`material` JSON) whose base colour
/// texture is `png`; `sampler` is the texture's sampler.
pub fn document(t: &Triangles, material: Value, png: &[u8], sampler: Value) -> Value {
    let mut b: Vec<u8> = Vec::new();
    let mut views = Vec::new();
    let mut view = |b: &mut Vec<u8>, data: Vec<u8>| {
        let offset = b.len();
        b.extend(&data);
        while !b.len().is_multiple_of(4) {
            b.push(0);
        }
        views.push(json!({ "buffer": 0, "byteOffset": offset, "byteLength": data.len() }));
        views.len() - 1
    };
    let floats = |v: &[f32]| v.iter().flat_map(|c| c.to_le_bytes()).collect::<Vec<u8>>();
    let p = view(&mut b, floats(&t.positions.concat()));
    let n = view(&mut b, floats(&t.normals.concat()));
    let uv = view(&mut b, floats(&t.uvs.concat()));
    let ix = view(&mut b, t.indices.iter().flat_map(|i| i.to_le_bytes()).collect());
    let (lo, hi) = t.positions.iter().fold(([f32::MAX; 3], [f32::MIN; 3]), |(lo, hi), p| {
        ([lo[0].min(p[0]), lo[1].min(p[1]), lo[2].min(p[2])], [hi[0].max(p[0]), hi[1].max(p[1]), hi[2].max(p[2])])
    });
    let count = t.positions.len();
    let mut material = material;
    material["pbrMetallicRoughness"]["baseColorTexture"]["index"] = json!(0);
    json!({
        "asset": { "version": "2.0" },
        "scene": 0,
        "scenes": [{ "nodes": [0] }],
        "nodes": [{ "mesh": 0, "name": "textured" }],
        "meshes": [{ "primitives": [{
            "attributes": { "POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2 },
            "indices": 3,
            "material": 0
        }] }],
        "materials": [material],
        "textures": [{ "source": 0, "sampler": 0 }],
        "samplers": [sampler],
        "images": [{ "uri": data_uri("image/png", png) }],
        "accessors": [
            { "bufferView": p, "componentType": 5126, "count": count, "type": "VEC3", "min": lo, "max": hi },
            { "bufferView": n, "componentType": 5126, "count": count, "type": "VEC3" },
            { "bufferView": uv, "componentType": 5126, "count": count, "type": "VEC2" },
            { "bufferView": ix, "componentType": 5125, "count": t.indices.len(), "type": "SCALAR" }
        ],
        "bufferViews": views,
        "buffers": [{ "byteLength": b.len(), "uri": data_uri("application/octet-stream", &b) }]
    })
}

/// Writes `doc` as `name` in a fresh folder and loads it as daylit does.
pub fn load(folder: &str, name: &str, doc: &Value) -> MeshData {
    let path = write(folder, name, doc);
    load_gltf(&path).unwrap_or_else(|e| panic!("{e}"))
}

pub fn write(folder: &str, name: &str, doc: &Value) -> PathBuf {
    // Tests run in parallel: each write gets a folder of its own.
    static WRITES: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = WRITES.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = crate::common::temp_dir(&format!("{folder}-{n}"));
    let path = dir.join(name);
    std::fs::write(&path, doc.to_string()).unwrap();
    path
}

/// The six face colours of `textured_box` (sRGB), one per region of its 4x2 atlas.
pub const BOX_COLOURS: [[u8; 3]; 6] =
    [[200, 40, 40], [40, 180, 60], [50, 70, 210], [230, 200, 40], [190, 60, 200], [60, 200, 210]];
/// Texels per atlas region side.
const REGION: u32 = 16;

/// The unit box at `min`, each face's texture coordinates inside its own atlas region, inset
/// by two texels so that filtering never reaches a neighbour; the faces in the order +X, -X,
/// +Y, -Y, +Z, -Z, coloured `BOX_COLOURS` in that order.
pub fn textured_box(min: [f32; 3], size: f32) -> Value {
    let faces: [([f32; 3], [f32; 3], [f32; 3]); 6] = [
        ([1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]),
        ([-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]),
        ([0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]),
        ([0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
        ([0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
        ([0.0, 0.0, -1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
    ];
    let mut t = Triangles { positions: vec![], normals: vec![], uvs: vec![], indices: vec![] };
    let (w, h) = (4 * REGION, 2 * REGION);
    for (k, (n, right, up)) in faces.iter().enumerate() {
        let centre = [0, 1, 2].map(|i| min[i] + 0.5 * size + 0.5 * size * n[i]);
        let (rx, ry) = ((k as u32 % 4) * REGION, (k as u32 / 4) * REGION);
        let base = t.positions.len() as u32;
        for (a, b) in [(-1.0f32, -1.0f32), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            t.positions.push([0, 1, 2].map(|i| centre[i] + 0.5 * size * (a * right[i] + b * up[i])));
            t.normals.push(*n);
            // The image's rows go down: the face's top (b = 1) is the region's top row.
            let u = (rx as f32 + 2.0 + (REGION as f32 - 4.0) * 0.5 * (a + 1.0)) / w as f32;
            let v = (ry as f32 + 2.0 + (REGION as f32 - 4.0) * 0.5 * (1.0 - b)) / h as f32;
            t.uvs.push([u, v]);
        }
        t.indices.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
    }
    let atlas = png(w, h, |x, y| {
        let k = ((y / REGION) * 4 + x / REGION) as usize;
        let c = BOX_COLOURS.get(k).copied().unwrap_or([255, 255, 255]);
        [c[0], c[1], c[2], 255]
    });
    document(&t, json!({ "pbrMetallicRoughness": {} }), &atlas, json!({}))
}

/// Whether checkerboard cell (i, j) of `cells` x `cells` is solid; cell (0, 0) is the top left.
pub fn solid_cell(i: u32, j: u32) -> bool {
    (i + j).is_multiple_of(2)
}

/// An upright `width` x `height` quad from `min` (its lower left corner, facing +Z) whose
/// texture's alpha is a `cells` x `cells` checkerboard (`solid_cell`), `texels` texels a cell,
/// alpha-masked at 0.5; nearest magnification, so the cut is exactly the cells' edges.
pub fn checker_quad(min: [f32; 3], width: f32, height: f32, cells: u32, texels: u32) -> Value {
    let p = |x: f32, y: f32| [min[0] + x * width, min[1] + y * height, min[2]];
    let t = Triangles {
        positions: vec![p(0.0, 0.0), p(1.0, 0.0), p(1.0, 1.0), p(0.0, 1.0)],
        normals: vec![[0.0, 0.0, 1.0]; 4],
        uvs: vec![[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]],
        indices: vec![0, 1, 2, 0, 2, 3],
    };
    let side = cells * texels;
    let image = png(side, side, |x, y| {
        let a = if solid_cell(x / texels, y / texels) { 255 } else { 0 };
        [180, 180, 180, a]
    });
    let material = json!({ "alphaMode": "MASK", "alphaCutoff": 0.5, "pbrMetallicRoughness": {} });
    let sampler = json!({ "magFilter": 9728, "minFilter": 9986, "wrapS": 33071, "wrapT": 33071 });
    document(&t, material, &image, sampler)
}

/// The same checkerboard as geometry: one quad per solid cell (untextured).
pub fn checker_geometry(min: [f32; 3], width: f32, height: f32, cells: u32) -> MeshData {
    let mut mesh = MeshData::default();
    let (cw, ch) = (width / cells as f32, height / cells as f32);
    for j in 0..cells {
        for i in 0..cells {
            if !solid_cell(i, j) {
                continue;
            }
            // Row j counts down from the top, as the image's rows do.
            let (x0, y1) = (min[0] + i as f32 * cw, min[1] + height - j as f32 * ch);
            let base = mesh.positions.len() as u32;
            for (x, y) in [(x0, y1 - ch), (x0 + cw, y1 - ch), (x0 + cw, y1), (x0, y1)] {
                mesh.positions.push(glam::Vec3::new(x, y, min[2]));
                mesh.normals.push(glam::Vec3::Z);
                mesh.albedo.push(glam::Vec3::splat(0.46));
            }
            mesh.indices.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
        }
    }
    mesh
}
