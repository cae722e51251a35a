//! The CPU twin: the same frame as the GPU renderer, made by casting one ray per pixel centre
//! through a BVH (obvhs' compressed wide BVH), shaded with `crate::shading`. Its visibility is
//! ray traced (`renderer::shadows::truth`): the ground truth every shadow technique is measured against.

pub mod path;

use std::collections::BTreeMap;

use glam::Vec3;
use rayon::prelude::*;

use crate::profile::Profiler;
use crate::raycast::{Footprint, SceneRays};
use crate::renderer::frame::images;
use crate::renderer::frame::images::FrameImages;
use crate::renderer::shadows::truth;
use crate::renderer::sky_light::twin::frame::CpuSkyLight;
use crate::scene::description::SkyLightMode;
use crate::scene::{Aov, Scene};
use crate::shading;
use crate::sky::sh;

pub use crate::raycast::SurfaceSample;

pub struct CpuRenderer {
    /// The scene's triangles in a BVH: what primary, shadow and sky rays are cast against.
    rays: SceneRays,
    /// Sky occlusion's elements and transfers, when the scene's sky light mode uses them.
    sky_light: Option<CpuSkyLight>,
}

/// The CPU twin casts its rays through the scene's BVH.
impl std::ops::Deref for CpuRenderer {
    type Target = SceneRays;
    fn deref(&self) -> &SceneRays {
        &self.rays
    }
}

impl CpuRenderer {
    pub fn new(scene: &Scene) -> Self {
        let mut twin = Self { rays: SceneRays::new(scene), sky_light: None };
        if scene.file.sky_light.mode != SkyLightMode::Unoccluded {
            // The sky light's rays (occlusion, links, the sources' shadow rays) go through its
            // own BVH, the one the GPU walks, with its ray-triangle test: the scene's wide BVH
            // let rays slip past a wall 0.1 mm from where they started (a floor element at the
            // wall's foot saw 40% more sky than the GPU's, and the GPU's half-blocked share was
            // the right one).
            twin.sky_light = Some(CpuSkyLight::new(scene));
        }
        twin
    }

    /// Sky occlusion's elements and transfers, in the modes that use them.
    pub fn sky_light(&self) -> Option<&CpuSkyLight> {
        self.sky_light.as_ref()
    }

    fn sample(&self, scene: &Scene, px: u32, py: u32) -> SurfaceSample {
        let cam = &scene.camera;
        let dir = cam.primary_ray(px, py);
        // The rasteriser clips at the near plane: surfaces closer along the optical axis than
        // `near` are not seen, so the twin starts its rays there too.
        let t_near = (cam.near / dir.as_dvec3().dot(cam.forward)) as f32;
        let footprint = Footprint::Pixel { angle: cam.pixel_angle() };
        let mut s = self.surface(scene, cam.position.as_vec3(), dir, t_near, footprint);
        if s.hit {
            s.depth = cam.view_depth(s.position);
        }
        s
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
        let sky_frame = self.sky_light.as_ref().map(|s| profiler.cpu("cpu sky light", |_| s.frame(scene, &samples)));
        // The bounce light each pixel reflects (radiosity): the `indirect` AOV.
        let indirect: Vec<Vec3> = profiler.cpu("cpu indirect", |_| match (&self.sky_light, &sky_frame) {
            (Some(sky), Some(f)) if f.bounce.is_some() => {
                let g = &f.bounce.as_ref().expect("checked").g;
                samples.par_iter().map(|s| if s.hit { s.albedo * sky.at(g, s) } else { Vec3::ZERO }).collect()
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
                            (sky.at(&f.sky, s), f.bounce.as_ref().map_or(Vec3::ZERO, |b| sky.at(&b.g, s)))
                        }
                        _ => (sh::irradiance(&l.sky_sh, l.scene_to_enu(s.normal)).as_vec3(), Vec3::ZERO),
                    };
                    let mut c = shading::ambient_term(s.albedo, e / std::f32::consts::PI + bounce) + s.emission;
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
            hsm_statistics: None,
            sky_transfer: None,
            sky_lut: None,
            radiosity: sky_frame.as_ref().and_then(|f| {
                f.bounce.as_ref().map(|b| images::RadiosityReport {
                    residuals: b.residuals.clone(),
                    totals: b.totals.clone(),
                    converged: b.converged,
                    culling: f
                        .culling
                        .as_deref()
                        .map(crate::renderer::sky_light::radiosity::culling::twin::CullingCounts::of),
                })
            }),
            culling_flags: sky_frame.as_ref().and_then(|f| f.culling.clone()),
            sun_visibility: None,
            composition: None,
            without: None,
            presented: None,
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
