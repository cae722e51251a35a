//! A flat binary BVH over the scene's triangles that a compute shader and the CPU twin
//! traverse the same way (`src/renderer/sky_light/bvh.glsl` mirrors `Bvh::occluded`), so that sky
//! occlusion computed on either agrees ray for ray. The CPU twin's own wide BVH (obvhs) is
//! faster on the CPU but has no GPU counterpart.
//!
//! Layout: nodes depth first; an interior node's left child follows it, its right child is at
//! `right_or_first`; a leaf (count > 0) holds triangles `right_or_first..+count` of
//! `triangles`, stored in leaf order as three corners each.

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

use crate::renderer::sky_light::twin::bvh_alpha::BvhAlpha;

/// Mirrors `BvhNode` in `src/renderer/sky_light/bvh.glsl` (std430: 32 bytes).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct BvhNode {
    pub min: [f32; 3],
    pub right_or_first: u32,
    pub max: [f32; 3],
    pub count: u32,
}

/// A triangle's corners (w unused), 48 bytes.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct BvhTriangle {
    pub v0: [f32; 4],
    pub v1: [f32; 4],
    pub v2: [f32; 4],
}

#[derive(Debug, Clone, Default)]
pub struct Bvh {
    pub nodes: Vec<BvhNode>,
    pub triangles: Vec<BvhTriangle>,
    /// Per triangle in leaf order: its index in the scene, with CASTS set where its object
    /// casts shadows.
    pub ids: Vec<u32>,
    /// The alpha test of alpha-tested triangles, when the scene has any.
    pub alpha: Option<BvhAlpha>,
}

/// The flag in `Bvh::ids` of triangles that cast shadows.
pub const CASTS: u32 = 1 << 31;

/// Triangles per leaf at most.
const LEAF_SIZE: usize = 4;
/// The build never goes deeper than this; the traversal stack holds MAX_DEPTH + 1 nodes.
pub const MAX_DEPTH: usize = 48;

impl Bvh {
    /// Builds over the triangles (a, b, c) given; degenerate ones are kept (they never hit).
    /// `casts[i]`: whether triangle i occludes the sun.
    pub fn build(triangles: &[[Vec3; 3]], casts: &[bool]) -> Self {
        let mut order: Vec<u32> = (0..triangles.len() as u32).collect();
        let centroids: Vec<Vec3> = triangles.iter().map(|t| (t[0] + t[1] + t[2]) / 3.0).collect();
        let mut bvh = Bvh::default();
        if !triangles.is_empty() {
            bvh.node(triangles, &centroids, &mut order, 0, 0);
        }
        bvh.ids =
            order.iter().map(|&i| i | if casts.get(i as usize).copied().unwrap_or(true) { CASTS } else { 0 }).collect();
        bvh.triangles = order
            .iter()
            .map(|&i| {
                let [a, b, c] = triangles[i as usize];
                BvhTriangle { v0: a.extend(0.0).to_array(), v1: b.extend(0.0).to_array(), v2: c.extend(0.0).to_array() }
            })
            .collect();
        bvh
    }

    /// Builds the node over `order[first..first + len]` (recursively), splitting at the median
    /// centroid along the longest axis of the centroids' bounds.
    fn node(&mut self, tris: &[[Vec3; 3]], centroids: &[Vec3], order: &mut [u32], first: usize, depth: usize) {
        let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        let (mut clo, mut chi) = (lo, hi);
        for &i in order.iter() {
            for v in tris[i as usize] {
                lo = lo.min(v);
                hi = hi.max(v);
            }
            clo = clo.min(centroids[i as usize]);
            chi = chi.max(centroids[i as usize]);
        }
        let index = self.nodes.len();
        self.nodes.push(BvhNode { min: lo.to_array(), right_or_first: first as u32, max: hi.to_array(), count: 0 });
        let extent = chi - clo;
        if order.len() <= LEAF_SIZE || depth + 1 >= MAX_DEPTH || extent.max_element() <= 0.0 {
            self.nodes[index].count = order.len() as u32;
            return;
        }
        let axis = if extent.x >= extent.y && extent.x >= extent.z {
            0
        } else if extent.y >= extent.z {
            1
        } else {
            2
        };
        let mid = order.len() / 2;
        order.select_nth_unstable_by(mid, |a, b| {
            centroids[*a as usize][axis].total_cmp(&centroids[*b as usize][axis]).then(a.cmp(b))
        });
        let (left, right) = order.split_at_mut(mid);
        self.node(tris, centroids, left, first, depth + 1);
        self.nodes[index].right_or_first = self.nodes.len() as u32;
        self.node(tris, centroids, right, first + mid, depth + 1);
    }

    /// Whether the ray hits any triangle at t in (t_min, t_max). Written as the shader does
    /// it: slab tests and Möller-Trumbore in f32, an explicit stack.
    pub fn occluded(&self, origin: Vec3, dir: Vec3, t_min: f32, t_max: f32) -> bool {
        self.occluded_by(origin, dir, t_min, t_max, false)
    }

    /// As `occluded`; with `casters_only`, triangles whose object casts no shadow are passed
    /// through (`bvh_occluded_by` in `bvh.glsl`).
    pub fn occluded_by(&self, origin: Vec3, dir: Vec3, t_min: f32, t_max: f32, casters_only: bool) -> bool {
        let mut found = false;
        let keep = |k: usize| !casters_only || self.ids[k] & CASTS != 0;
        self.walk(origin, dir, t_min, t_max, keep, |_, _| {
            found = true;
            // Any hit will do: end the walk.
            f32::NEG_INFINITY
        });
        found
    }

    /// The closest hit at t > 0 that the alpha test keeps: (leaf-order triangle, t)
    /// (`bvh_closest` in `bvh.glsl`).
    pub fn closest(&self, origin: Vec3, dir: Vec3) -> Option<(usize, f32)> {
        let mut hit = None;
        self.walk(
            origin,
            dir,
            0.0,
            f32::INFINITY,
            |_| true,
            |k, t| {
                hit = Some((k, t));
                // Only nearer hits from here on.
                t
            },
        );
        hit
    }

    /// The depth-first walk both queries make, as `bvh.glsl` writes it: slab tests and
    /// Möller-Trumbore in f32, an explicit stack. Each leaf triangle `keep` takes that the ray
    /// meets at t in (t_min, t_max) and the alpha test covers goes to `hit`, which returns the
    /// new t_max; one at or below t_min ends the walk.
    fn walk(
        &self,
        origin: Vec3,
        dir: Vec3,
        t_min: f32,
        mut t_max: f32,
        keep: impl Fn(usize) -> bool,
        mut hit: impl FnMut(usize, f32) -> f32,
    ) {
        if self.nodes.is_empty() {
            return;
        }
        let inv = Vec3::ONE / dir;
        let mut stack = [0u32; MAX_DEPTH + 1];
        let mut top = 1usize;
        while top > 0 {
            top -= 1;
            let index = stack[top];
            let node = &self.nodes[index as usize];
            if !slab(Vec3::from(node.min), Vec3::from(node.max), origin, inv, t_min, t_max) {
                continue;
            }
            if node.count > 0 {
                let first = node.right_or_first as usize;
                for (k, tri) in self.triangles[first..first + node.count as usize].iter().enumerate() {
                    if !keep(first + k) {
                        continue;
                    }
                    if let Some(t) = intersect(tri, origin, dir) {
                        let corners = [tri.v0, tri.v1, tri.v2].map(|c| Vec3::new(c[0], c[1], c[2]));
                        let covers = || self.alpha.as_ref().is_none_or(|a| a.covers(first + k, corners, origin, dir));
                        if t > t_min && t < t_max && covers() {
                            t_max = hit(first + k, t);
                            if t_max <= t_min {
                                return;
                            }
                        }
                    }
                }
            } else {
                // Both children, the left (next in depth-first order) on top; the depth bound
                // keeps the stack within MAX_DEPTH.
                stack[top] = node.right_or_first;
                stack[top + 1] = index + 1;
                top += 2;
            }
        }
    }

    /// The barycentrics (of corners 1 and 2) where the ray meets leaf-order triangle `k`'s
    /// plane (`bvh_barycentric` in `bvh.glsl`).
    pub fn barycentric(&self, k: usize, origin: Vec3, dir: Vec3) -> (f32, f32) {
        let t = &self.triangles[k];
        let v0 = Vec3::new(t.v0[0], t.v0[1], t.v0[2]);
        let e1 = Vec3::new(t.v1[0], t.v1[1], t.v1[2]) - v0;
        let e2 = Vec3::new(t.v2[0], t.v2[1], t.v2[2]) - v0;
        let p = dir.cross(e2);
        let inv = 1.0 / e1.dot(p);
        let s = origin - v0;
        let q = s.cross(e1);
        (s.dot(p) * inv, dir.dot(q) * inv)
    }
}

/// Ray against box, with the reciprocal direction (IEEE infinities for axis-parallel rays).
fn slab(lo: Vec3, hi: Vec3, origin: Vec3, inv: Vec3, t_min: f32, t_max: f32) -> bool {
    let a = (lo - origin) * inv;
    let b = (hi - origin) * inv;
    // NaN (0 * inf on a slab's plane) counts as inside, as min/max in GLSL may return either.
    let near = a.min(b);
    let far = a.max(b);
    let t0 = near.x.max(near.y).max(near.z).max(t_min);
    let t1 = far.x.min(far.y).min(far.z).min(t_max);
    t0 <= t1 || t0.is_nan() || t1.is_nan()
}

/// Möller-Trumbore: the ray's t at the triangle, if it hits.
fn intersect(t: &BvhTriangle, origin: Vec3, dir: Vec3) -> Option<f32> {
    let v0 = Vec3::new(t.v0[0], t.v0[1], t.v0[2]);
    let e1 = Vec3::new(t.v1[0], t.v1[1], t.v1[2]) - v0;
    let e2 = Vec3::new(t.v2[0], t.v2[1], t.v2[2]) - v0;
    let p = dir.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-20 {
        return None;
    }
    let inv = 1.0 / det;
    let s = origin - v0;
    let u = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = dir.dot(q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    Some(e2.dot(q) * inv)
}

#[cfg(test)]
mod tests {
    use crate::renderer::sky_light::twin::bvh::*;

    #[test]
    fn agrees_with_brute_force_on_random_rays() {
        let mut seed = 0x1234_5678u32;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 17;
            seed ^= seed << 5;
            seed as f32 / u32::MAX as f32
        };
        let mut tris = Vec::new();
        for _ in 0..500 {
            let c = Vec3::new(next(), next(), next()) * 20.0;
            let d = |n: &mut dyn FnMut() -> f32| (Vec3::new(n(), n(), n()) - 0.5) * 4.0;
            tris.push([c + d(&mut next), c + d(&mut next), c + d(&mut next)]);
        }
        let bvh = Bvh::build(&tris, &[]);
        let all =
            Bvh { nodes: vec![BvhNode { min: [-1e9; 3], right_or_first: 0, max: [1e9; 3], count: 0 }], ..bvh.clone() };
        let mut hits = 0;
        for _ in 0..2000 {
            let o = Vec3::new(next(), next(), next()) * 20.0;
            let d = (Vec3::new(next(), next(), next()) - 0.5).normalize();
            let brute = all.triangles.iter().any(|t| intersect(t, o, d).is_some_and(|t| t > 1e-4 && t < 1e30));
            assert_eq!(bvh.occluded(o, d, 1e-4, 1e30), brute, "ray {o} {d}");
            hits += brute as u32;
        }
        assert!(hits > 200, "the test rays must hit something: {hits}");
        assert!(bvh.nodes.len() < 2 * tris.len() && bvh.triangles.len() == tris.len());
    }
}
