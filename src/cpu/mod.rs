//! The CPU twin: the same frame as the GPU renderer, made by casting one ray per pixel centre
//! through a BVH (obvhs' compressed wide BVH), shaded with `crate::shading`. Its visibility is
//! ray traced (`shadow`): the ground truth every shadow technique is measured against.

pub mod path;

use std::collections::BTreeMap;
use std::time::Duration;

use glam::{Vec3, Vec3A};
use obvhs::cwbvh::builder::build_cwbvh_from_tris;
use obvhs::cwbvh::CwBvh;
use obvhs::ray::{Ray, RayHit};
use obvhs::triangle::Triangle;
use obvhs::BvhBuildParams;
use rayon::prelude::*;

use crate::renderer::frame::images::FrameImages;
use crate::profile::Profiler;
use crate::scene::description::SkyLightMode;
use crate::scene::{Aov, Scene};
use crate::renderer::shadows::truth;
use crate::renderer::sky_light::twin::frame::CpuSkyLight;
use crate::shading;
use crate::sky::sh;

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

pub struct CpuRenderer {
    triangles: Vec<Triangle>,
    bvh: CwBvh,
    /// Per triangle: whether it occludes the sun (its object casts shadows).
    casts: Vec<bool>,
    /// Sky occlusion's elements and transfers, when the scene's sky light mode uses them.
    sky_light: Option<CpuSkyLight>,
}

impl crate::renderer::sky_light::radiosity::twin::Tracer for CpuRenderer {
    fn closest(&self, origin: Vec3, dir: Vec3) -> Option<(u32, f32, f32, bool)> {
        let (tri, _, u, v) = self.closest_hit_from(origin, dir, 0.0)?;
        let t = &self.triangles[tri];
        let face = Vec3::from((t.v1 - t.v0).cross(t.v2 - t.v0));
        Some((tri as u32, u, v, face.dot(dir) > 0.0))
    }
    fn shadowed(&self, origin: Vec3, dir: Vec3) -> bool {
        self.occluded(origin, dir, f32::INFINITY)
    }
}

/// The sky's occluder: every triangle of the twin's BVH.
struct AnyTriangle<'a>(&'a CpuRenderer);

impl crate::renderer::sky_light::occlusion::twin::Occluder for AnyTriangle<'_> {
    fn blocks(&self, origin: Vec3, dir: Vec3) -> bool {
        self.0.occluded_by_any(origin, dir, f32::INFINITY)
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

impl CpuRenderer {
    pub fn new(scene: &Scene) -> Self {
        let g = &scene.geometry;
        let pos = |i: u32| Vec3A::from(g.vertices[i as usize].position);
        let triangles: Vec<Triangle> =
            g.indices.chunks_exact(3).map(|t| Triangle { v0: pos(t[0]), v1: pos(t[1]), v2: pos(t[2]) }).collect();
        let bvh = build_cwbvh_from_tris(&triangles, BvhBuildParams::medium_build(), &mut Duration::default());
        let casts = g.triangle_object.iter().map(|&o| g.objects[o as usize].casts_shadows).collect();
        let mut twin = Self { triangles, bvh, casts, sky_light: None };
        if scene.file.sky_light.mode != SkyLightMode::Unoccluded {
            twin.sky_light = Some(CpuSkyLight::new(scene, &AnyTriangle(&twin), &twin));
        }
        twin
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

    /// Sky occlusion's elements and transfers, in the modes that use them.
    pub fn sky_light(&self) -> Option<&CpuSkyLight> {
        self.sky_light.as_ref()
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

    fn sample(&self, scene: &Scene, px: u32, py: u32) -> SurfaceSample {
        let cam = &scene.camera;
        let dir = cam.primary_ray(px, py);
        // The rasteriser clips at the near plane: surfaces closer along the optical axis than
        // `near` are not seen, so the twin starts its rays there too.
        let t_near = (cam.near / dir.as_dvec3().dot(cam.forward)) as f32;
        let mut s = self.surface(scene, cam.position.as_vec3(), dir, t_near);
        if s.hit {
            s.depth = cam.view_depth(s.position);
        }
        s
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
        let lerp = |f: fn(&crate::scene::Vertex) -> [f32; 3]| {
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

    /// Renders the scene's frame with the point sun's shadow truth. `aovs` says which AOV
    /// planes to fill.
    pub fn render(&self, scene: &Scene, aovs: &[Aov], profiler: &mut Profiler) -> FrameImages {
        self.render_with(scene, aovs, truth::SunSampling::Point, profiler)
    }

    /// Renders with the chosen sun model for the visibility truth.
    pub fn render_with(
        &self,
        scene: &Scene,
        aovs: &[Aov],
        sun: truth::SunSampling,
        profiler: &mut Profiler,
    ) -> FrameImages {
        let (w, h) = (scene.camera.width, scene.camera.height);
        let samples: Vec<SurfaceSample> = profiler.cpu("cpu primary rays", |_| {
            (0..h)
                .into_par_iter()
                .flat_map_iter(|y| (0..w).map(move |x| (x, y)))
                .map(|(x, y)| self.sample(scene, x, y))
                .collect()
        });
        let l = &scene.lighting;
        let sun_on = l.sun_above_horizon();
        let visibility: Vec<f32> = profiler.cpu("cpu shadow rays", |_| {
            let tracer = truth::ShadowTracer::new(self, scene, sun);
            samples.par_iter().enumerate().map(|(i, s)| tracer.visibility(s, i as u64)).collect()
        });
        let sky_frame =
            self.sky_light.as_ref().map(|s| profiler.cpu("cpu sky light", |_| s.frame(scene, self, &samples)));
        // The bounce light each pixel reflects (radiosity): the `indirect` AOV.
        let indirect: Vec<Vec3> = profiler.cpu("cpu indirect", |_| match (&self.sky_light, &sky_frame) {
            (Some(sky), Some(f)) if f.bounce.is_some() => {
                let g = &f.bounce.as_ref().expect("checked").g;
                samples.par_iter().map(|s| if s.hit { s.albedo * sky.at(g, scene, s) } else { Vec3::ZERO }).collect()
            }
            _ => vec![Vec3::ZERO; samples.len()],
        });
        let hdr: Vec<[f32; 4]> = profiler.cpu("cpu shading", |_| {
            samples
                .par_iter()
                .zip(&visibility)
                .enumerate()
                .map(|(i, (s, &v))| {
                    if !s.hit {
                        let ray = scene.camera.primary_ray(i as u32 % w, i as u32 / w);
                        let v = l.scene_to_enu(ray);
                        return l.sky_background(v).as_vec3().extend(1.0).to_array();
                    }
                    let (e, bounce) = match (&self.sky_light, &sky_frame) {
                        (Some(sky), Some(f)) => {
                            (sky.at(&f.sky, scene, s), f.bounce.as_ref().map_or(Vec3::ZERO, |b| sky.at(&b.g, scene, s)))
                        }
                        _ => (sh::irradiance(&l.sky_sh, l.scene_to_enu(s.normal)).as_vec3(), Vec3::ZERO),
                    };
                    let mut c = shading::ambient_term(s.albedo, e / std::f32::consts::PI + bounce);
                    if sun_on {
                        c += shading::sun_term(s.albedo, s.normal, l.sun_direction.0, l.sun_colour, v);
                    }
                    c.extend(1.0).to_array()
                })
                .collect()
        });
        let ldr: Vec<[u8; 4]> = profiler.cpu("cpu tonemap", |_| {
            hdr.par_iter()
                .map(|p| {
                    let [r, g, b] = shading::tonemap(Vec3::new(p[0], p[1], p[2]), l.exposure_scale);
                    [r, g, b, 255]
                })
                .collect()
        });
        let planes = profiler.cpu("cpu aov planes", |_| Self::aov_planes(&samples, &visibility, &indirect, aovs));
        let sky_sh = Some(l.sky_sh.map(|c| c.as_vec3().to_array()));
        FrameImages {
            width: w,
            height: h,
            hdr,
            ldr,
            aovs: planes,
            sky_sh,
            volume_stats: None,
            silhouettes: None,
            shadow_maps: None,
            sky_transfer: None,
            sky_lut: None,
            radiosity: sky_frame.as_ref().and_then(|f| {
                f.bounce.as_ref().map(|b| crate::renderer::frame::images::RadiosityReport {
                    residuals: b.residuals.clone(),
                    totals: b.totals.clone(),
                    converged: b.converged,
                    culling: f.culling.as_deref().map(crate::renderer::sky_light::radiosity::culling::twin::CullingCounts::of),
                })
            }),
            culling_flags: sky_frame.as_ref().and_then(|f| f.culling.clone()),
        }
    }

    fn aov_planes(
        samples: &[SurfaceSample],
        visibility: &[f32],
        indirect: &[Vec3],
        aovs: &[Aov],
    ) -> BTreeMap<Aov, Vec<f32>> {
        let mut planes = BTreeMap::new();
        for &aov in aovs {
            let plane: Vec<f32> = samples
                .iter()
                .zip(visibility)
                .zip(indirect)
                .flat_map(|((s, &v), b)| -> Vec<f32> {
                    match aov {
                        Aov::Depth => vec![if s.hit { s.depth } else { 0.0 }],
                        Aov::Normal => s.normal.to_array().to_vec(),
                        Aov::Albedo => s.albedo.to_array().to_vec(),
                        Aov::Visibility => vec![v],
                        Aov::Indirect => b.to_array().to_vec(),
                    }
                })
                .collect();
            planes.insert(aov, plane);
        }
        planes
    }
}
