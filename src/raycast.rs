//! Rays through the scene's triangles: a BVH (obvhs' compressed wide BVH) over every triangle,
//! the closest hit with its surface (what a primary ray sees, the CPU counterpart of a G-buffer
//! texel), and occlusion by casters or by anything. The CPU twin's primary rays, the shadow
//! truth and the sky light's twins all cast through it. Device-free.

use std::time::Duration;

use glam::{Vec2, Vec3, Vec3A};
use obvhs::cwbvh::builder::build_cwbvh_from_tris;
use obvhs::cwbvh::CwBvh;
use obvhs::ray::{Ray, RayHit};
use obvhs::triangle::Triangle;
use obvhs::BvhBuildParams;

use crate::scene;
use crate::scene::material::sampling::{footprint_lod, MaterialTables};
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
    /// The radiance the surface emits itself (emissive materials).
    pub emission: Vec3,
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
    /// The scene's materials, as the GPU reads them.
    pub materials: MaterialTables,
    /// Per triangle, where its material tests alpha: what the test needs at a hit.
    alpha_tested: Vec<Option<AlphaTriangle>>,
}

/// What a ray's alpha test reads of a triangle: its corners' texture coordinates and alpha,
/// its material and texel density.
#[derive(Debug, Clone, Copy)]
struct AlphaTriangle {
    uv: [Vec2; 3],
    alpha: [f32; 3],
    material: u32,
    density_log2: f32,
}

/// How wide a ray is, for the level of detail its texture lookups use.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Footprint {
    /// A ray of no width (shadow, sky and bounce rays): level 0, magnified.
    Point,
    /// A camera ray through a pixel of this angular size (radians), as the G-buffer's
    /// rasteriser sees it (`sampling::footprint_lod`).
    Pixel { angle: f32 },
}

impl Footprint {
    /// The level of detail at a hit `distance` along a unit `dir` on a triangle of geometric
    /// normal `face` and texel density `density_log2`.
    pub fn lod(self, density_log2: f32, distance: f32, dir: Vec3, face: Vec3) -> f32 {
        match self {
            Footprint::Point => f32::NEG_INFINITY,
            Footprint::Pixel { angle } => footprint_lod(density_log2, distance, angle, face.dot(dir)),
        }
    }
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
        let materials = MaterialTables::new(&g.materials);
        let alpha_tested = if g.materials.any_alpha_tested() {
            g.indices
                .chunks_exact(3)
                .enumerate()
                .map(|(i, t)| {
                    let v = [t[0], t[1], t[2]].map(|k| &g.vertices[k as usize]);
                    materials.alpha_tested(v[0].material).then(|| AlphaTriangle {
                        uv: v.map(|v| Vec2::from(v.uv)),
                        alpha: v.map(|v| v.alpha),
                        material: v[0].material,
                        density_log2: g.uv_density_log2[i],
                    })
                })
                .collect()
        } else {
            Vec::new()
        };
        Self { triangles, bvh, casts, materials, alpha_tested }
    }

    /// Whether triangle `index` is there at barycentrics (u, v) (alpha tested at `lod`).
    fn covers(&self, index: usize, u: f32, v: f32, lod: f32) -> bool {
        let Some(Some(a)) = self.alpha_tested.get(index) else { return true };
        let w = 1.0 - u - v;
        let uv = a.uv[0] * w + a.uv[1] * u + a.uv[2] * v;
        let alpha = a.alpha[0] * w + a.alpha[1] * u + a.alpha[2] * v;
        self.materials.covers(a.material, alpha * self.materials.sample(a.material, uv, lod).w)
    }

    /// A hit at (t, u, v) on triangle `index` that the alpha test keeps, for a ray of
    /// `footprint` along `dir`.
    fn kept(&self, index: usize, hit: (f32, f32, f32), dir: Vec3A, footprint: Footprint) -> bool {
        let Some(Some(a)) = self.alpha_tested.get(index) else { return true };
        let (t, u, v) = hit;
        let lod = match footprint {
            Footprint::Point => f32::NEG_INFINITY,
            Footprint::Pixel { .. } => {
                let tri = &self.triangles[index];
                let face = Vec3::from((tri.v1 - tri.v0).cross(tri.v2 - tri.v0)).normalize_or(Vec3::Y);
                let len = dir.length();
                footprint.lod(a.density_log2, t * len, Vec3::from(dir) / len.max(1e-30), face)
            }
        };
        self.covers(index, u, v, lod)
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
                Some(hit) if hit.0 >= r.tmin && hit.0 <= r.tmax && self.kept(index, hit, d, Footprint::Point) => hit.0,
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
        !self.bvh.ray_traverse_miss(ray, |r, id| {
            let index = ids[id] as usize;
            match intersect(&tris[index], r.origin, r.direction) {
                Some(hit) if hit.0 >= r.tmin && hit.0 <= r.tmax && self.kept(index, hit, d, Footprint::Point) => hit.0,
                _ => f32::INFINITY,
            }
        })
    }

    /// Closest hit along a ray: (triangle index, t, u, v).
    pub fn closest_hit(&self, origin: Vec3, dir: Vec3) -> Option<(usize, f32, f32, f32)> {
        self.closest_hit_from(origin, dir, 0.0)
    }

    /// Closest hit at t >= `t_min` (alpha tested as a ray of no width).
    pub fn closest_hit_from(&self, origin: Vec3, dir: Vec3, t_min: f32) -> Option<(usize, f32, f32, f32)> {
        self.closest_hit_seen(origin, dir, t_min, Footprint::Point)
    }

    /// Closest hit at t >= `t_min` that the alpha test keeps for a ray of `footprint`.
    pub fn closest_hit_seen(
        &self,
        origin: Vec3,
        dir: Vec3,
        t_min: f32,
        footprint: Footprint,
    ) -> Option<(usize, f32, f32, f32)> {
        let (o, d) = (Vec3A::from(origin), Vec3A::from(dir));
        let ray = Ray::new(o, d, t_min, f32::INFINITY);
        let mut hit = RayHit::none();
        let tris = &self.triangles;
        let ids = &self.bvh.primitive_indices;
        if self.bvh.ray_traverse(ray, &mut hit, |r, id| {
            let index = ids[id] as usize;
            match intersect(&tris[index], r.origin, r.direction) {
                Some(hit) if hit.0 >= r.tmin && hit.0 <= r.tmax && self.kept(index, hit, d, footprint) => hit.0,
                _ => f32::INFINITY,
            }
        }) {
            let index = ids[hit.primitive_id as usize] as usize;
            let (t, u, v) = intersect(&self.triangles[index], o, d)?;
            return Some((index, t, u, v));
        }
        None
    }

    /// The surface a ray of `footprint` meets first at t >= `t_min`: position, normals on the
    /// ray's side, albedo with its texture (`depth` is left 0: a view depth only means
    /// something for primary rays).
    pub fn surface(&self, scene: &Scene, origin: Vec3, dir: Vec3, t_min: f32, footprint: Footprint) -> SurfaceSample {
        let Some((tri, t, u, v)) = self.closest_hit_seen(origin, dir, t_min, footprint) else {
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
        // The texture at the G-buffer's level of detail: the distance and slope from the
        // point, the scene's face normal (as gbuffer.frag reads them).
        let material = vert(0).material;
        let (texel, emission) = if g.materials.materials[material as usize].is_sampled() {
            let uv = Vec2::from(vert(0).uv) * w + Vec2::from(vert(1).uv) * u + Vec2::from(vert(2).uv) * v;
            let to_point = position - origin;
            let distance = to_point.length();
            let lod = footprint.lod(g.uv_density_log2[tri], distance, to_point / distance.max(1e-30), geometric_normal);
            (self.materials.sample(material, uv, lod).truncate(), self.materials.emission(material, uv, lod))
        } else {
            (Vec3::ONE, Vec3::ZERO)
        };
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
            albedo: lerp(|v| v.albedo) * texel,
            emission,
            depth: 0.0,
            ray_length: t_hit,
            triangle_extent: (t.v1 - t.v0).length().max((t.v2 - t.v1).length()).max((t.v0 - t.v2).length()),
            triangle: tri as u32,
            barycentric: [u, v],
            back,
        }
    }
}
