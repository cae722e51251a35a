//! Meshes made in code, for scaling tests and benchmarks (`[[object]] generate = { shape =
//! "sphere", triangles = 1000000 }`): a UV sphere (closed, smooth), a noisy terrain (an open
//! height field) and a grid of box buildings (many closed instances). Each comes within a few
//! percent of the triangle count asked for, in a 1 m scale the object's `scale` changes.

use glam::Vec3;
use serde::Deserialize;

use crate::scene::geometry::{smooth_normals, MeshData};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Shape {
    /// A sphere of radius 1 m resting on y = 0.
    Sphere,
    /// A 10 m x 10 m height field around the origin, heights within 0..1 m.
    Terrain,
    /// Boxes of 1 m x 2 m x 1 m on a 2 m grid, centred on the origin.
    Blocks,
    /// One 1 m cube resting on y = 0, centred on the origin in x and z (12 triangles whatever
    /// the count asked for): a box that `scale` sizes, as AR scenes place on the ground.
    Cube,
}

/// `[[object]] generate`: the shape and about how many triangles.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GenerateDesc {
    pub shape: Shape,
    #[serde(deserialize_with = "triangle_count")]
    pub triangles: u32,
    /// Seed of the terrain's noise.
    #[serde(default)]
    pub seed: u32,
}

/// From 12 triangles (one box) to 16 M: what a scene's per-file limit allows with room.
fn triangle_count<'de, D: serde::Deserializer<'de>>(d: D) -> Result<u32, D::Error> {
    let v = u32::deserialize(d)?;
    if !(12..=16_000_000).contains(&v) {
        return Err(serde::de::Error::custom(format!("generate.triangles {v} is outside 12..16000000")));
    }
    Ok(v)
}

pub fn generate(desc: &GenerateDesc, albedo: Vec3) -> MeshData {
    match desc.shape {
        Shape::Sphere => sphere(desc.triangles, albedo),
        Shape::Terrain => terrain(desc.triangles, desc.seed, albedo),
        Shape::Blocks => blocks(desc.triangles, albedo),
        Shape::Cube => {
            let mut mesh = MeshData::default();
            append_box(&mut mesh, Vec3::new(-0.5, 0.0, -0.5), Vec3::ONE, albedo);
            mesh
        }
    }
}

/// A UV sphere: `stacks` bands between two pole vertices, `2 stacks` slices, 4 stacks (stacks
/// - 1) triangles, closed and consistently wound outwards.
pub fn sphere(triangles: u32, albedo: Vec3) -> MeshData {
    let stacks = ((0.5 + 0.5 * (1.0 + triangles as f64).sqrt()).round() as u32).max(2);
    let slices = 2 * stacks;
    let mut positions = vec![Vec3::new(0.0, 2.0, 0.0)];
    for i in 1..stacks {
        let theta = std::f64::consts::PI * i as f64 / stacks as f64;
        for j in 0..slices {
            let phi = std::f64::consts::TAU * j as f64 / slices as f64;
            let p = glam::DVec3::new(theta.sin() * phi.cos(), 1.0 + theta.cos(), theta.sin() * phi.sin());
            positions.push(p.as_vec3());
        }
    }
    positions.push(Vec3::ZERO);
    let ring = |i: u32, j: u32| 1 + (i - 1) * slices + j % slices;
    let south = positions.len() as u32 - 1;
    let mut indices = Vec::with_capacity(triangles as usize + 8);
    for j in 0..slices {
        indices.extend([0, ring(1, j + 1), ring(1, j)]);
        indices.extend([south, ring(stacks - 1, j), ring(stacks - 1, j + 1)]);
    }
    for i in 1..stacks - 1 {
        for j in 0..slices {
            let (a, b, c, d) = (ring(i, j), ring(i, j + 1), ring(i + 1, j), ring(i + 1, j + 1));
            indices.extend([a, b, d, a, d, c]);
        }
    }
    let normals = positions.iter().map(|p| (*p - Vec3::Y).normalize_or(Vec3::Y)).collect();
    let n = positions.len();
    MeshData { positions, normals, albedo: vec![albedo; n], indices, ..MeshData::default() }
}

/// A square height field of `2 n²` triangles, heights from a few octaves of smooth value noise.
pub fn terrain(triangles: u32, seed: u32, albedo: Vec3) -> MeshData {
    let n = ((triangles as f64 / 2.0).sqrt().round() as u32).max(1);
    let size = 10.0f32;
    let mut positions = Vec::with_capacity(((n + 1) * (n + 1)) as usize);
    for z in 0..=n {
        for x in 0..=n {
            let (u, v) = (x as f32 / n as f32, z as f32 / n as f32);
            let h = noise(u * 4.0, v * 4.0, seed) * 0.6
                + noise(u * 16.0, v * 16.0, seed ^ 0x9E37) * 0.3
                + noise(u * 64.0, v * 64.0, seed ^ 0x85EB) * 0.1;
            positions.push(Vec3::new((u - 0.5) * size, h, (v - 0.5) * size));
        }
    }
    let at = |x: u32, z: u32| z * (n + 1) + x;
    let mut indices = Vec::with_capacity((2 * n * n * 3) as usize);
    for z in 0..n {
        for x in 0..n {
            let (a, b, c, d) = (at(x, z), at(x + 1, z), at(x, z + 1), at(x + 1, z + 1));
            // Wound so the surface faces up.
            indices.extend([a, c, b, b, c, d]);
        }
    }
    let normals = smooth_normals(&positions, &indices);
    let count = positions.len();
    MeshData { positions, normals, albedo: vec![albedo; count], indices, ..MeshData::default() }
}

/// Value noise in 0..1: a hashed lattice, smoothly interpolated.
fn noise(x: f32, y: f32, seed: u32) -> f32 {
    let hash = |i: i32, j: i32| {
        let mut h = (i as u32).wrapping_mul(0x8DA6_B343)
            ^ (j as u32).wrapping_mul(0xD816_3841)
            ^ seed.wrapping_mul(0xCB1A_B31F);
        h ^= h >> 13;
        h = h.wrapping_mul(0x5BD1_E995);
        h ^= h >> 15;
        (h & 0xFFFF) as f32 / 65535.0
    };
    let (i, j) = (x.floor() as i32, y.floor() as i32);
    let (fx, fy) = (x - x.floor(), y - y.floor());
    let s = |t: f32| t * t * (3.0 - 2.0 * t);
    let (sx, sy) = (s(fx), s(fy));
    let top = hash(i, j) * (1.0 - sx) + hash(i + 1, j) * sx;
    let bottom = hash(i, j + 1) * (1.0 - sx) + hash(i + 1, j + 1) * sx;
    top * (1.0 - sy) + bottom * sy
}

/// A grid of closed boxes (12 triangles each), 1 x 2 x 1 m, 2 m apart.
pub fn blocks(triangles: u32, albedo: Vec3) -> MeshData {
    let count = (triangles / 12).max(1);
    let side = (count as f64).sqrt().ceil() as u32;
    let mut mesh = MeshData::default();
    for k in 0..count {
        let (gx, gz) = (k % side, k / side);
        let min = Vec3::new(2.0 * gx as f32 - side as f32, 0.0, 2.0 * gz as f32 - side as f32);
        append_box(&mut mesh, min, Vec3::new(1.0, 2.0, 1.0), albedo);
    }
    mesh
}

/// Appends an axis-aligned box with flat normals (24 vertices), wound outwards.
pub fn append_box(mesh: &mut MeshData, min: Vec3, size: Vec3, albedo: Vec3) {
    let c = |i: u32| min + size * Vec3::new((i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32);
    // Faces as corner indices (counter-clockwise seen from outside) with their normal.
    let faces: [([u32; 4], Vec3); 6] = [
        ([0, 2, 3, 1], Vec3::NEG_Z),
        ([4, 5, 7, 6], Vec3::Z),
        ([0, 1, 5, 4], Vec3::NEG_Y),
        ([2, 6, 7, 3], Vec3::Y),
        ([0, 4, 6, 2], Vec3::NEG_X),
        ([1, 3, 7, 5], Vec3::X),
    ];
    for (corners, normal) in faces {
        let base = mesh.positions.len() as u32;
        for k in corners {
            mesh.positions.push(c(k));
            mesh.normals.push(normal);
            mesh.albedo.push(albedo);
        }
        mesh.indices.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
    }
}

#[cfg(test)]
mod tests {
    use crate::scene::generate::*;

    fn outward(mesh: &MeshData, centre: Vec3) -> bool {
        mesh.indices.chunks_exact(3).all(|t| {
            let [a, b, c] = [t[0], t[1], t[2]].map(|i| mesh.positions[i as usize]);
            let n = (b - a).cross(c - a);
            n.length_squared() == 0.0 || n.dot((a + b + c) / 3.0 - centre) > 0.0
        })
    }

    #[test]
    fn shapes_come_near_the_triangle_count_and_face_outwards() {
        for n in [1000, 2000, 100_000] {
            let s = sphere(n, Vec3::ONE);
            let t = s.indices.len() as u32 / 3;
            assert!((t as f64 / n as f64 - 1.0).abs() < 0.05, "sphere {t} for {n}");
            assert!(outward(&s, Vec3::Y));
            let g = terrain(n, 1, Vec3::ONE);
            assert!((g.indices.len() as f64 / 3.0 / n as f64 - 1.0).abs() < 0.05);
            let b = blocks(n, Vec3::ONE);
            assert!((b.indices.len() as f64 / 3.0 / n as f64 - 1.0).abs() < 0.05);
        }
        let mut one = MeshData::default();
        append_box(&mut one, Vec3::ZERO, Vec3::ONE, Vec3::ONE);
        assert!(outward(&one, Vec3::splat(0.5)));
    }
}
