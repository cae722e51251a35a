//! The alpha test of the sky light's BVH rays: a hit on an alpha-tested triangle counts only
//! where the material's alpha (its corners' alpha times the texture's, at level 0: a ray has no
//! width) passes the cutoff, so sky occlusion and radiosity see through foliage as the camera
//! does. `bvh.glsl` does the same with `BVH_ALPHA_BINDING` defined, reading these tables.

use bytemuck::{Pod, Zeroable};
use glam::{Vec2, Vec3};

use crate::scene::material::sampling::MaterialTables;
use crate::scene::SceneGeometry;

/// An alpha-tested triangle's corners' texture coordinates and alpha, and its material.
/// Mirrors `AlphaTriangle` in `bvh.glsl` (std430: 40 bytes).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct AlphaTriangle {
    pub uv: [[f32; 2]; 3],
    pub alpha: [f32; 3],
    pub material: u32,
}

/// A leaf triangle without an alpha test.
pub const OPAQUE: u32 = u32::MAX;

#[derive(Debug, Clone, Default)]
pub struct BvhAlpha {
    /// Per triangle in leaf order: its record in `triangles`, or `OPAQUE`.
    pub index: Vec<u32>,
    pub triangles: Vec<AlphaTriangle>,
    /// The scene's materials, as the GPU reads them.
    pub tables: MaterialTables,
}

impl BvhAlpha {
    /// The records of the scene's alpha-tested triangles for a BVH whose leaves hold the scene
    /// triangles `leaf_triangles` in order; `None` when no material tests alpha.
    pub fn build(g: &SceneGeometry, leaf_triangles: impl ExactSizeIterator<Item = u32>) -> Option<BvhAlpha> {
        if !g.materials.any_alpha_tested() {
            return None;
        }
        let tables = MaterialTables::new(&g.materials);
        let mut out = BvhAlpha { index: Vec::with_capacity(leaf_triangles.len()), triangles: Vec::new(), tables };
        for t in leaf_triangles {
            let t = t as usize;
            let v = [0, 1, 2].map(|k| &g.vertices[g.indices[3 * t + k] as usize]);
            if !out.tables.alpha_tested(v[0].material) {
                out.index.push(OPAQUE);
                continue;
            }
            out.index.push(out.triangles.len() as u32);
            out.triangles.push(AlphaTriangle {
                uv: v.map(|v| v.uv),
                alpha: v.map(|v| v.alpha),
                material: v[0].material,
            });
        }
        Some(out)
    }

    /// Whether leaf triangle `leaf` (corners `tri`) is there where the ray meets it.
    pub fn covers(&self, leaf: usize, tri: [Vec3; 3], origin: Vec3, dir: Vec3) -> bool {
        let Some(&record) = self.index.get(leaf) else { return true };
        if record == OPAQUE {
            return true;
        }
        let a = &self.triangles[record as usize];
        let [u, v] = barycentric(tri, origin, dir);
        let w = 1.0 - u - v;
        let uv = Vec2::from(a.uv[0]) * w + Vec2::from(a.uv[1]) * u + Vec2::from(a.uv[2]) * v;
        let alpha = a.alpha[0] * w + a.alpha[1] * u + a.alpha[2] * v;
        self.tables.covers(a.material, alpha * self.tables.sample(a.material, uv, f32::NEG_INFINITY).w)
    }
}

/// Möller-Trumbore's u, v (weights of corners 1 and 2), as `bvh_barycentric` in bvh.glsl.
fn barycentric(t: [Vec3; 3], origin: Vec3, dir: Vec3) -> [f32; 2] {
    let v0 = t[0];
    let e1 = t[1] - v0;
    let e2 = t[2] - v0;
    let p = dir.cross(e2);
    let inv = 1.0 / e1.dot(p);
    let s = origin - v0;
    let q = s.cross(e1);
    [s.dot(p) * inv, dir.dot(q) * inv]
}
