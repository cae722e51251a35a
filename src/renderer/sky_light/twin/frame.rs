//! The CPU twin of sky occlusion: the same elements, BVH and transfer as the GPU passes
//! (`sky_light::twin`), and the per-pixel interpolation the ambient pass does.

use glam::Vec3;
use rayon::prelude::*;

use crate::raycast::SurfaceSample;
use crate::renderer::sky_light::occlusion::twin as occlusion;
use crate::renderer::sky_light::radiosity::culling::twin as culling;
use crate::renderer::sky_light::radiosity::twin as radiosity;
use crate::renderer::sky_light::twin::{self, elements, SkyGeometry};
use crate::scene::description::SkyLightMode;
use crate::scene::Scene;

pub struct CpuSkyLight {
    pub geometry: std::sync::Arc<SkyGeometry>,
    /// Front sides, then back sides.
    pub transfers: Vec<[f32; 9]>,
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
    /// Traces the elements' rays through the twin's own BVH (`occluder`), which finds the
    /// same hits as the GPU's flat BVH with the same ray-triangle test.
    pub fn new(scene: &Scene, occluder: &impl occlusion::Occluder, tracer: &impl radiosity::Tracer) -> Self {
        let geometry = twin::sky_geometry(scene);
        let settings = &scene.file.sky_light;
        let transfers =
            occlusion::transfers(occluder, &geometry.elements.elements, settings.rays, twin::enu_frame(scene));
        let links =
            settings.mode.radiosity().then(|| radiosity::links(tracer, &geometry.elements, settings.bounce_rays));
        CpuSkyLight { geometry, transfers, links, corners: scene.geometry.indices.clone() }
    }

    /// This frame's sky irradiance per element and, with radiosity, the bounce solved to the
    /// tolerance (gathered, with `radiosity-culled`, where the mask of what `pixels` see
    /// needs it).
    pub fn frame(&self, scene: &Scene, tracer: &impl radiosity::Tracer, pixels: &[SurfaceSample]) -> SkyLightFrame {
        let sky = self.irradiance(scene);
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
            radiosity::solve(links, settings.bounce_rays, e, &self.corners, &sources, culling.as_deref(), None, solve)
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

    /// Each element's occluded sky irradiance under the scene's current sky.
    pub fn irradiance(&self, scene: &Scene) -> Vec<Vec3> {
        let sh = &scene.lighting.sky_sh;
        self.transfers.par_iter().map(|t| occlusion::irradiance(t, sh)).collect()
    }

    /// A per-element quantity at a surface sample, interpolated over its element cell.
    pub fn at(&self, per_element: &[Vec3], scene: &Scene, s: &SurfaceSample) -> Vec3 {
        let t = s.triangle as usize;
        let idx = &scene.geometry.indices[t * 3..t * 3 + 3];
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
