//! The CPU twin of sky occlusion: the same elements, BVH and transfer as the GPU passes
//! (`skylight`), and the per-pixel interpolation the ambient pass does.

use glam::Vec3;
use rayon::prelude::*;

use super::SurfaceSample;
use crate::scene::Scene;
use crate::skylight::{self, elements, occlusion, SkyGeometry};

pub struct CpuSkyLight {
    pub geometry: std::sync::Arc<SkyGeometry>,
    /// Front sides, then back sides.
    pub transfers: Vec<[f32; 9]>,
}

impl CpuSkyLight {
    /// Traces the elements' rays through the twin's own BVH (`occluder`), which finds the
    /// same hits as the GPU's flat BVH with the same ray-triangle test.
    pub fn new(scene: &Scene, occluder: &impl occlusion::Occluder) -> Self {
        let geometry = scene.sky_geometry();
        let rays = scene.file.sky_light.rays;
        let transfers = occlusion::transfers(occluder, &geometry.elements.elements, rays, skylight::enu_frame(scene));
        CpuSkyLight { geometry, transfers }
    }

    /// Each element's occluded sky irradiance under the scene's current sky.
    pub fn irradiance(&self, scene: &Scene) -> Vec<Vec3> {
        let sh = &scene.lighting.sky_sh;
        self.transfers.par_iter().map(|t| occlusion::irradiance(t, sh)).collect()
    }

    /// The irradiance at a surface sample, interpolated over its element cell.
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
