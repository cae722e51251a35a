//! The CPU twin of sky occlusion: the same elements, BVH and transfer as the GPU passes
//! (`skylight`), and the per-pixel interpolation the ambient pass does.

use glam::Vec3;
use rayon::prelude::*;

use super::SurfaceSample;
use crate::scene::description::SkyLightMode;
use crate::scene::Scene;
use crate::skylight::{self, elements, occlusion, radiosity, SkyGeometry};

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
}

impl CpuSkyLight {
    /// Traces the elements' rays through the twin's own BVH (`occluder`), which finds the
    /// same hits as the GPU's flat BVH with the same ray-triangle test.
    pub fn new(scene: &Scene, occluder: &impl occlusion::Occluder, tracer: &impl radiosity::Tracer) -> Self {
        let geometry = scene.sky_geometry();
        let settings = &scene.file.sky_light;
        let transfers =
            occlusion::transfers(occluder, &geometry.elements.elements, settings.rays, skylight::enu_frame(scene));
        let links = (settings.mode == SkyLightMode::Radiosity)
            .then(|| radiosity::links(tracer, &geometry.elements, settings.bounce_rays));
        CpuSkyLight { geometry, transfers, links, corners: scene.geometry.indices.clone() }
    }

    /// This frame's sky irradiance per element and, with radiosity, the solved bounce.
    pub fn frame(&self, scene: &Scene, tracer: &impl radiosity::Tracer) -> SkyLightFrame {
        let sky = self.irradiance(scene);
        let bounce = self.links.as_ref().map(|links| {
            let l = &scene.lighting;
            let e = &self.geometry.elements;
            let sources = radiosity::sources(tracer, e, &sky, l.sun_direction.0, l.sun_colour, l.sun_above_horizon());
            let settings = &scene.file.sky_light;
            radiosity::solve(links, settings.bounce_rays, e, &self.corners, &sources, settings.iterations)
        });
        SkyLightFrame { sky, bounce }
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
