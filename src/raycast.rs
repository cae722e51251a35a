//! Rays through the scene's triangles: a BVH (obvhs' compressed wide BVH) over every triangle,
//! the closest hit with its surface (what a primary ray sees, the CPU counterpart of a G-buffer
//! texel), and occlusion by casters or by anything. The CPU twin's primary rays, the shadow
//! truth and the sky light's twins all cast through it. Device-free.

use std::time::Duration;

use glam::{Vec3, Vec3A};
use obvhs::cwbvh::builder::build_cwbvh_from_tris;
use obvhs::cwbvh::CwBvh;
use obvhs::ray::{Ray, RayHit};
use obvhs::triangle::Triangle;
use obvhs::BvhBuildParams;

use crate::scene;
use crate::scene::Scene;

/// What a primary ray found: the CPU counterpart of the GPU's G-buffer texel.
#[derive(Debug, Clone, Copy, Default)]
pub struct SurfaceSample {
    pub hit: bool,
    pub position: Vec3,
    pub normal: Vec3,
    /// The triangle's geometric normal on the camera's side (the scene's f32 face normal).
    pub geometric_normal: Vec3,
    /// Whether the surface's object receives shadows.
    pub receives: bool,
    pub albedo: Vec3,
    pub depth: f32,
    /// The primary ray's length to the hit and the hit triangle's longest edge: the scales of
    /// the hit point's rounding error (see `truth::ray_offset`).
    pub ray_length: f32,
    pub triangle_extent: f32,
    /// The hit triangle, the barycentric weights of its corners 1 and 2, and whether the ray
    /// sees its back (against its winding): where the sky light's elements are looked up.
    pub triangle: u32,
    pub barycentric: [f32; 2],
    pub back: bool,
}

/// The scene's triangles in a BVH.
pub struct SceneRays {
    pub triangles: Vec<Triangle>,
    bvh: CwBvh,
    /// Per triangle: whether it occludes the sun (its object casts shadows).
    casts: Vec<bool>,
}

/// Möller-Trumbore returning (t, u, v) with u, v the weights of vertices 1 and 2.
fn intersect(tri: &Triangle, origin: Vec3A, dir: Vec3A) -> Option<(f32, f32, f32)> {
    let e1 = tri.v1 - tri.v0;
    let e2 = tri.v2 - tri.v0;
    let p = dir.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-20 {
        return None;
    }
    let inv = 1.0 / det;
    let s = origin - tri.v0;
    let u = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = dir.dot(q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = e2.dot(q) * inv;
    (t > 0.0).then_some((t, u, v))
}

impl SceneRays {
    pub fn new(scene: &Scene) -> Self {
        let g = &scene.geometry;
        let pos = |i: u32| Vec3A::from(g.vertices[i as usize].position);
        let triangles: Vec<Triangle> =
            g.indices.chunks_exact(3).map(|t| Triangle { v0: pos(t[0]), v1: pos(t[1]), v2: pos(t[2]) }).collect();
        let bvh = build_cwbvh_from_tris(&triangles, BvhBuildParams::medium_build(), &mut Duration::default());
        let casts = g.triangle_object.iter().map(|&o| g.objects[o as usize].casts_shadows).collect();
        Self { triangles, bvh, casts }
    }

    /// Whether anything that casts shadows lies along the ray within `t_max`.
    pub fn occluded(&self, origin: Vec3, dir: Vec3, t_max: f32) -> bool {
        let (o, d) = (Vec3A::from(origin), Vec3A::from(dir));
        let ray = Ray::new(o, d, 0.0, t_max);
        let tris = &self.triangles;
        let ids = &self.bvh.primitive_indices;
        let casts = &self.casts;
        !self.bvh.ray_traverse_miss(ray, |r, id| {
            let index = ids[id] as usize;
            if !casts[index] {
                return f32::INFINITY;
            }
            match intersect(&tris[index], r.origin, r.direction) {
                Some((t, _, _)) if t >= r.tmin && t <= r.tmax => t,
                _ => f32::INFINITY,
            }
        })
    }

    /// Whether any triangle at all (casting shadows or not) lies along the ray.
    pub fn occluded_by_any(&self, origin: Vec3, dir: Vec3, t_max: f32) -> bool {
        let (o, d) = (Vec3A::from(origin), Vec3A::from(dir));
        let ray = Ray::new(o, d, 0.0, t_max);
        let tris = &self.triangles;
        let ids = &self.bvh.primitive_indices;
        !self.bvh.ray_traverse_miss(ray, |r, id| match intersect(&tris[ids[id] as usize], r.origin, r.direction) {
            Some((t, _, _)) if t >= r.tmin && t <= r.tmax => t,
            _ => f32::INFINITY,
        })
    }

    /// Closest hit along a ray: (triangle index, t, u, v).
    pub fn closest_hit(&self, origin: Vec3, dir: Vec3) -> Option<(usize, f32, f32, f32)> {
        self.closest_hit_from(origin, dir, 0.0)
    }

    /// Closest hit at t >= `t_min`.
    pub fn closest_hit_from(&self, origin: Vec3, dir: Vec3, t_min: f32) -> Option<(usize, f32, f32, f32)> {
        let (o, d) = (Vec3A::from(origin), Vec3A::from(dir));
        let ray = Ray::new(o, d, t_min, f32::INFINITY);
        let mut hit = RayHit::none();
        let tris = &self.triangles;
        let ids = &self.bvh.primitive_indices;
        if self.bvh.ray_traverse(ray, &mut hit, |r, id| {
            let tri = &tris[ids[id] as usize];
            match intersect(tri, r.origin, r.direction) {
                Some((t, _, _)) if t >= r.tmin && t <= r.tmax => t,
                _ => f32::INFINITY,
            }
        }) {
            let index = ids[hit.primitive_id as usize] as usize;
            let (t, u, v) = intersect(&self.triangles[index], o, d)?;
            return Some((index, t, u, v));
        }
        None
    }

    /// The surface a ray meets first at t >= `t_min`: position, normals on the ray's side,
    /// albedo (`depth` is left 0: a view depth only means something for primary rays).
    pub fn surface(&self, scene: &Scene, origin: Vec3, dir: Vec3, t_min: f32) -> SurfaceSample {
        let Some((tri, t, u, v)) = self.closest_hit_from(origin, dir, t_min) else {
            return SurfaceSample::default();
        };
        let g = &scene.geometry;
        let idx = &g.indices[tri * 3..tri * 3 + 3];
        let vert = |k: usize| &g.vertices[idx[k] as usize];
        let w = 1.0 - u - v;
        let lerp = |f: fn(&scene::Vertex) -> [f32; 3]| {
            Vec3::from(f(vert(0))) * w + Vec3::from(f(vert(1))) * u + Vec3::from(f(vert(2))) * v
        };
        let (t_hit, position) = (t, origin + dir * t);
        let mut normal = lerp(|v| v.normal).normalize_or(Vec3::Y);
        // Two-sided surfaces: shade the side the ray sees, decided by the face, as the
        // rasteriser's gl_FrontFacing does.
        let t = &self.triangles[tri];
        let face = Vec3::from((t.v1 - t.v0).cross(t.v2 - t.v0));
        let [gx, gy, gz, receives] = g.face_normals[tri];
        let mut geometric_normal = Vec3::new(gx, gy, gz);
        let back = face.dot(dir) > 0.0;
        if back {
            normal = -normal;
            geometric_normal = -geometric_normal;
        }
        SurfaceSample {
            hit: true,
            position,
            normal,
            geometric_normal,
            receives: receives > 0.5,
            albedo: lerp(|v| v.albedo),
            depth: 0.0,
            ray_length: t_hit,
            triangle_extent: (t.v1 - t.v0).length().max((t.v2 - t.v1).length()).max((t.v0 - t.v2).length()),
            triangle: tri as u32,
            barycentric: [u, v],
            back,
        }
    }
}
