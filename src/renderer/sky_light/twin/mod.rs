//! How the sky's light reaches surfaces beyond the SH irradiance at the normal: receiver
//! elements (`elements`), a BVH both twins trace (`bvh`) and the visible-sky transfer of each
//! element (`occlusion`). Plain math over the scene's geometry; the GPU passes are in
//! `renderer::sky_light`.

pub mod bvh;
pub mod bvh_alpha;
pub mod contacts;
pub mod elements;
pub mod frame;

use glam::Vec3;

use crate::renderer::sky_light::occlusion::twin;
use crate::scene::{Scene, SceneGeometry};
use bvh::Bvh;
use elements::SkyElements;

/// What the sky light derives from the geometry: elements, the per-triangle lookup records and
/// the occluder BVH.
#[derive(Debug)]
pub struct SkyGeometry {
    pub elements: SkyElements,
    pub triangles: Vec<SkyTriangle>,
    pub bvh: Bvh,
}

impl SkyGeometry {
    pub fn build(g: &SceneGeometry, patch_size: f32) -> Self {
        let elements = SkyElements::build(g, patch_size);
        let triangles = sky_triangles(g, &elements);
        SkyGeometry { elements, triangles, bvh: occluder_bvh(g) }
    }
}

/// Every triangle of the scene occludes the sky (the ground too: what lies below the horizon
/// sends no sky light, so the ground only removes the SH's ringing there).
pub fn occluder_bvh(g: &SceneGeometry) -> Bvh {
    let p = |i: u32| Vec3::from(g.vertices[i as usize].position);
    let tris: Vec<[Vec3; 3]> = g.indices.chunks_exact(3).map(|t| [p(t[0]), p(t[1]), p(t[2])]).collect();
    let casts: Vec<bool> = g.triangle_object.iter().map(|&o| g.objects[o as usize].casts_shadows).collect();
    let mut bvh = Bvh::build(&tris, &casts);
    bvh.alpha = bvh_alpha::BvhAlpha::build(g, bvh.ids.iter().map(|id| id & !bvh::CASTS));
    bvh
}

/// Per triangle, what the G-buffer and the ambient pass need to find a pixel's elements:
/// the corners' positions and vertex indices, and the grid. Mirrors `SkyTriangle` in
/// `src/renderer/glsl/sky_triangle.glsl`.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct SkyTriangle {
    pub v0: [f32; 4],
    pub v1: [f32; 4],
    pub v2: [f32; 4],
    /// x, y, z: the corners' elements (`SkyElements::corners`); w: the triangle's object.
    pub corners: [u32; 4],
    /// x: where the triangle's own elements start, y: its grid steps.
    pub grid: [u32; 4],
}

pub fn sky_triangles(g: &SceneGeometry, elements: &SkyElements) -> Vec<SkyTriangle> {
    g.indices
        .chunks_exact(3)
        .zip(elements.corners.chunks_exact(3))
        .zip(&elements.grids)
        .zip(&g.triangle_object)
        .map(|(((t, c), grid), &object)| {
            let corner = |i: u32| {
                let p = g.vertices[i as usize].position;
                [p[0], p[1], p[2], 0.0]
            };
            SkyTriangle {
                v0: corner(t[0]),
                v1: corner(t[1]),
                v2: corner(t[2]),
                corners: [c[0], c[1], c[2], object],
                grid: [grid.offset, grid.steps, 0, 0],
            }
        })
        .collect()
}

/// The east-north-up frame of the scene's sky.
pub fn enu_frame(scene: &Scene) -> twin::EnuFrame {
    let (east, north) = scene.lighting.east_north();
    twin::EnuFrame { east, north }
}

/// The scene's receiver elements and occluder BVH at `[sky_light] patch_size_m`, built once per
/// geometry and patch size.
pub fn sky_geometry(scene: &Scene) -> std::sync::Arc<SkyGeometry> {
    let patch = scene.file.sky_light.patch_size_m as f32;
    scene.derived(u64::from(patch.to_bits()), |s| SkyGeometry::build(&s.geometry, patch))
}
