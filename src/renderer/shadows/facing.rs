//! `visibility-facing`: the visibility image before any occlusion (1 where the geometric normal
//! faces the sun, 0 where it faces away, 1 on the sky). The frame's visibility when no shadow
//! technique runs; every technique starts from the same test.

use std::sync::Arc;

use bytemuck::{Pod, Zeroable};

use crate::gpu::shaders;
use crate::graph::{Access, Effect, GraphBuilder, ResourceId};
use crate::renderer::frame::compute_pass::{self, Dispatch};
use crate::renderer::frame::context::RecordCtx;
use crate::renderer::frame::pipeline_cache::PipelineCache;
use crate::renderer::gbuffer::Gbuffer;
use crate::scene::Scene;

/// Mirrors the push constants of `src/renderer/shadows/visibility_facing.comp`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct VisibilityFacingConstants {
    pub sun_direction: [f32; 4],
    pub size: [u32; 4],
}

/// The sun as the facing test reads it: xyz towards the sun, w 1 while above the horizon.
pub fn sun_constant(scene: &Scene) -> [f32; 4] {
    let up = if scene.lighting.sun_above_horizon() { 1.0 } else { 0.0 };
    scene.lighting.sun_direction.0.extend(up).to_array()
}

pub fn add(
    g: &mut GraphBuilder<RecordCtx>,
    scene: &Scene,
    pipes: Option<&Arc<PipelineCache>>,
    gb: &Gbuffer,
    visibility: ResourceId,
) {
    let (w, h) = (scene.camera.width, scene.camera.height);
    let constants = VisibilityFacingConstants { sun_direction: sun_constant(scene), size: [w, h, 0, 0] };
    compute_pass::add(
        g,
        "visibility-facing",
        Effect::Visibility,
        pipes.and_then(|p| p.compute("visibility-facing", shaders::SHADOWS_VISIBILITY_FACING_COMP)),
        &[(gb.geometric_normal, Access::ComputeRead), (visibility, Access::ComputeWrite)],
        constants,
        Dispatch::Grid(w, h),
    );
}
