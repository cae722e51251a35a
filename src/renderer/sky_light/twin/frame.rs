//! The CPU twin of sky occlusion: the same elements, BVH, visibility and links as the GPU
//! passes (`sky_light::twin`), and the per-pixel interpolation the ambient pass does.

use glam::Vec3;
use rayon::prelude::*;

use crate::raycast::SurfaceSample;
use crate::renderer::sky_light::occlusion::twin as occlusion;
use crate::renderer::sky_light::occlusion::twin::Estimator;
use crate::renderer::sky_light::radiosity::culling::twin as culling;
use crate::renderer::sky_light::radiosity::twin as radiosity;
use crate::renderer::sky_light::twin::{self, elements, SkyGeometry};
use crate::scene::description::SkyLightMode;
use crate::scene::Scene;

pub struct CpuSkyLight {
    pub geometry: std::sync::Arc<SkyGeometry>,
    /// Which of each side's `rays` rays see the sky and which meet a surface, front sides then
    /// back sides, `occlusion::words_per_side` words each.
    pub visibility: Vec<u32>,
    /// Radiosity's links (`bounce_rays` per element side), in that mode.
    pub links: Option<Vec<radiosity::Link>>,
    /// The scene's triangle corners, three per triangle (the link lookup).
    corners: Vec<u32>,
}

/// Per frame: each element side's occluded sky irradiance, and the bounce radiance arriving
/// at it (radiosity only), with the solve's residuals.
pub struct SkyLightFrame {
    pub sky: Vec<Vec3>,
    pub bounce: Option<radiosity::Solution>,
    /// Radiosity caster culling's flags per element side (`radiosity-culled`).
    pub culling: Option<Vec<u32>>,
}

impl CpuSkyLight {
    /// Traces the elements' rays through the sky light's own BVH, walked as the GPU walks it
    /// with the same ray-triangle test, so that both find the same hits.
    pub fn new(scene: &Scene) -> Self {
        let geometry = twin::sky_geometry(scene);
        let (occluder, tracer) = (&geometry.bvh, &geometry.bvh);
        let settings = &scene.file.sky_light;
        let links =
            settings.mode.radiosity().then(|| radiosity::links(tracer, &geometry.elements, settings.bounce_rays));
        let (elements, frame) = (&geometry.elements.elements, twin::enu_frame(scene));
        let visibility = occlusion::visibilities(occluder, elements, settings.rays, frame, links.is_some());
        let corners = geometry.elements.corners.clone();
        CpuSkyLight { geometry, visibility, links, corners }
    }

    /// This frame's sky irradiance per element and, with radiosity, the bounce solved to the
    /// tolerance (gathered, with `radiosity-culled`, where the mask of what `pixels` see
    /// needs it).
    pub fn frame(&self, scene: &Scene, pixels: &[SurfaceSample]) -> SkyLightFrame {
        let tracer = &self.geometry.bvh;
        let (sky, hit_fraction) = self.irradiance(scene);
        let settings = &scene.file.sky_light;
        let e = &self.geometry.elements;
        let culling = match (&self.links, settings.mode) {
            (Some(links), SkyLightMode::RadiosityCulled) => Some(self.culling_flags(scene, links, pixels)),
            _ => None,
        };
        let bounce = self.links.as_ref().map(|links| {
            let l = &scene.lighting;
            let sources = radiosity::sources(tracer, e, &sky, l.sun_direction.0, l.sun_colour, l.sun_above_horizon());
            let solve = radiosity::SolveSettings { max_iterations: settings.iterations, tolerance: settings.tolerance };
            let solved = radiosity::Solved { links, rays: settings.bounce_rays, hit_fraction: &hit_fraction };
            radiosity::solve(&solved, e, &self.corners, &sources, culling.as_deref(), None, solve)
        });
        SkyLightFrame { sky, bounce, culling }
    }

    /// Radiosity caster culling's flags for the scene's mask and what the pixels see.
    pub fn culling_flags(&self, scene: &Scene, links: &[radiosity::Link], pixels: &[SurfaceSample]) -> Vec<u32> {
        let seen: Vec<culling::SeenSurface> = pixels
            .iter()
            .filter(|s| s.hit)
            .map(|s| culling::SeenSurface {
                triangle: s.triangle,
                u: s.barycentric[0],
                v: s.barycentric[1],
                back: s.back,
            })
            .collect();
        let g = &scene.geometry;
        let inputs = culling::CullingInputs {
            geometry: g,
            view: culling::CullingView::new(&scene.camera.frustum(), scene.camera.position),
            object_bounds: g.objects.iter().map(|o| g.object_bounds(o)).collect(),
            pixels: &seen,
            links,
            rays: scene.file.sky_light.bounce_rays,
        };
        culling::mask(&self.geometry.elements, scene.file.sky_light.mask, &inputs)
    }

    /// Each element side's occluded sky irradiance under the scene's current sky, and the
    /// fraction of its rays that meet a surface (`occlusion::twin` says how and why).
    pub fn irradiance(&self, scene: &Scene) -> (Vec<Vec3>, Vec<f32>) {
        let l = &scene.lighting;
        let frame = twin::enu_frame(scene);
        let sky = |enu: Vec3| l.sky.radiance(enu.as_dvec3()).as_vec3();
        let elements = &self.geometry.elements.elements;
        let count = elements.len() as u32;
        let rays = scene.file.sky_light.rays;
        let w = occlusion::words_per_side(rays);
        let estimator = if self.links.is_some() { Estimator::MonteCarlo } else { Estimator::VisibleShare };
        (0..2 * count)
            .into_par_iter()
            .map(|k| {
                let (_, n) = occlusion::side_of(&elements[(k % count) as usize], k / count);
                let words = &self.visibility[k as usize * w..(k as usize + 1) * w];
                occlusion::irradiance(n, k, rays, frame, &l.sky_sh, &sky, words, estimator)
            })
            .unzip()
    }

    /// A per-element quantity at a surface sample, interpolated over its element cell.
    pub fn at(&self, per_element: &[Vec3], s: &SurfaceSample) -> Vec3 {
        let t = s.triangle as usize;
        let idx = &self.corners[t * 3..t * 3 + 3];
        let (cell, weights) = elements::cell(
            s.barycentric[0],
            s.barycentric[1],
            self.geometry.elements.grids[t],
            [idx[0], idx[1], idx[2]],
        );
        let side = if s.back { self.geometry.elements.count() } else { 0 };
        cell.iter().zip(weights).map(|(&e, w)| per_element[side + e as usize] * w).sum()
    }
}
