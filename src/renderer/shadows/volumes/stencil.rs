//! The stencil half of shadow volumes: the volume geometry drawn with indirect draws into the
//! G-buffer's stencil (two-sided increment/decrement with wrap, depth tested against the
//! G-buffer, never written), then the stencil copied out for `volume-resolve`.
//!
//! Depth-pass (camera outside the volume): a face in front of the surface that faces the
//! camera enters a volume (+1), one facing away leaves it (-1). Depth-fail (Carmack's reverse):
//! faces behind the surface, leaving +1 and entering -1. Either way the count is the number of
//! volumes that hold the surface point; a caster uses one or the other, and the counts add.

use std::sync::Arc;

use ash::vk;
use bytemuck::{Pod, Zeroable};

use crate::gpu::pipeline::{Blend, GraphicsDesc, Pipeline};
use crate::gpu::shaders;
use crate::graph::{Access, Effect, GraphBuilder, ResourceId};
use crate::renderer::frame::context::RecordCtx;
use crate::renderer::frame::pipeline_cache::PipelineCache;
use crate::renderer::gbuffer;
use crate::scene::Scene;

/// Mirrors the push constants of `src/renderer/shadows/volumes/resolve.comp`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct VolumeResolveConstants {
    pub sun_direction: [f32; 4],
    pub size: [u32; 4],
}

/// Mirrors the push constants of `src/renderer/shadows/volumes/sides.vert`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct VolumeSidesConstants {
    pub view_projection: [[f32; 4]; 4],
}

/// Mirrors the push constants of `src/renderer/shadows/volumes/caps.vert`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct VolumeCapsConstants {
    pub view_projection: [[f32; 4]; 4],
    pub to_sun: [f32; 4],
    /// x: 1 for dark caps.
    pub flags: [u32; 4],
}

fn op(pass: vk::StencilOp, depth_fail: vk::StencilOp) -> vk::StencilOpState {
    vk::StencilOpState {
        fail_op: vk::StencilOp::KEEP,
        pass_op: pass,
        depth_fail_op: depth_fail,
        compare_op: vk::CompareOp::ALWAYS,
        compare_mask: 0xFF,
        write_mask: 0xFF,
        reference: 0,
    }
}

/// (front, back) stencil state of depth-pass counting.
pub fn depth_pass() -> (vk::StencilOpState, vk::StencilOpState) {
    use vk::StencilOp as S;
    (op(S::INCREMENT_AND_WRAP, S::KEEP), op(S::DECREMENT_AND_WRAP, S::KEEP))
}

/// (front, back) stencil state of depth-fail counting.
pub fn depth_fail() -> (vk::StencilOpState, vk::StencilOpState) {
    use vk::StencilOp as S;
    (op(S::KEEP, S::DECREMENT_AND_WRAP), op(S::KEEP, S::INCREMENT_AND_WRAP))
}

/// The buffers the draws read.
pub struct Lists {
    pub quads: ResourceId,
    pub positions: ResourceId,
    pub near_caps: ResourceId,
    pub dark_caps: ResourceId,
    pub states: ResourceId,
    pub draw_args: ResourceId,
}

/// Byte offsets of the draws in `volume-draw-args` (see `volume_draw_args.comp`).
const SIDES_PASS: u64 = 0;
const SIDES_FAIL: u64 = 16;
const NEAR_CAPS: u64 = 32;
const DARK_CAPS_PASS: u64 = 52;
const DARK_CAPS_FAIL: u64 = 72;

/// The stencil draws' pipelines: side quads and caps, counted by depth-pass or depth-fail.
struct StencilPipelines {
    sides_pass: Arc<Pipeline>,
    sides_fail: Arc<Pipeline>,
    caps_pass: Arc<Pipeline>,
    caps_fail: Arc<Pipeline>,
}

impl StencilPipelines {
    fn get(pipes: &PipelineCache) -> Option<Self> {
        let stencil = |name, vertex, (front, back)| {
            let desc = GraphicsDesc {
                colour_formats: &[],
                depth_format: Some(gbuffer::DEPTH_FORMAT),
                depth_compare: vk::CompareOp::GREATER,
                depth_write: false,
                stencil: Some((front, back)),
                cull_mode: vk::CullModeFlags::NONE,
                vertex_stride: 16,
                blend: Blend::Replace,
                dynamic_stencil_reference: false,
            };
            pipes.graphics(name, vertex, None, &desc)
        };
        Some(Self {
            sides_pass: stencil("volume-sides-depth-pass", shaders::SHADOWS_VOLUMES_SIDES_VERT, depth_pass())?,
            sides_fail: stencil("volume-sides-depth-fail", shaders::SHADOWS_VOLUMES_SIDES_VERT, depth_fail())?,
            caps_pass: stencil("volume-caps-depth-pass", shaders::SHADOWS_VOLUMES_CAPS_VERT, depth_pass())?,
            caps_fail: stencil("volume-caps-depth-fail", shaders::SHADOWS_VOLUMES_CAPS_VERT, depth_fail())?,
        })
    }
}

pub fn add_draws(
    g: &mut GraphBuilder<RecordCtx>,
    scene: &Scene,
    pipes: Option<&Arc<PipelineCache>>,
    depth: ResourceId,
    l: Lists,
) {
    let pass = g
        .pass("volume-stencil", Effect::Shadows)
        .reads(l.quads, Access::VertexBuffer)
        .reads(l.positions, Access::VertexBuffer)
        .reads(l.near_caps, Access::IndexBuffer)
        .reads(l.dark_caps, Access::IndexBuffer)
        .reads(l.states, Access::VertexStorageRead)
        .reads(l.draw_args, Access::IndirectArgs)
        .writes(depth, Access::StencilCount);
    let Some(v) = pipes.and_then(|p| StencilPipelines::get(p)) else { return };
    let (w, h) = (scene.camera.width, scene.camera.height);
    let view_projection = scene.camera.view_projection().to_cols_array_2d();
    let to_sun = scene.lighting.sun_direction.0.extend(0.0).to_array();
    pass.record(move |ctx| {
        let d = ctx.device.clone();
        let cmd = ctx.cmd;
        let extent = vk::Extent2D { width: w, height: h };
        let (attachment, attachment_stencil) = ctx.stencil_counting(depth);
        let info = vk::RenderingInfo::default()
            .render_area(extent.into())
            .layer_count(1)
            .depth_attachment(&attachment)
            .stencil_attachment(&attachment_stencil);
        let (quads, positions, args) = (ctx.buffer(l.quads), ctx.buffer(l.positions), ctx.buffer(l.draw_args));
        let (near, dark) = (ctx.buffer(l.near_caps), ctx.buffer(l.dark_caps));
        let states = ctx.storage(l.states);
        let sides = VolumeSidesConstants { view_projection };
        let caps = |dark: bool| VolumeCapsConstants { view_projection, to_sun, flags: [dark as u32, 0, 0, 0] };
        // The attachment is in the layout the graph put it in; every buffer was written by an
        // earlier pass the graph ordered before this one (indirect arguments included).
        ctx.begin_rendering(&info, extent);
        let mut result = Ok(());
        for (pipeline, offset) in [(&v.sides_pass, SIDES_PASS), (&v.sides_fail, SIDES_FAIL)] {
            result = result.and_then(|_| pipeline.bind(cmd, &[], &sides));
            if result.is_ok() {
                // SAFETY: bound above; the arguments hold a VkDrawIndirectCommand at `offset`.
                unsafe {
                    d.raw.cmd_bind_vertex_buffers(cmd, 0, &[quads], &[0]);
                    d.raw.cmd_draw_indirect(cmd, args, offset, 1, 16);
                }
            }
        }
        let cap_draws = [
            (&v.caps_fail, near, NEAR_CAPS, false),
            (&v.caps_pass, dark, DARK_CAPS_PASS, true),
            (&v.caps_fail, dark, DARK_CAPS_FAIL, true),
        ];
        for (pipeline, indices, offset, is_dark) in cap_draws {
            result = result.and_then(|_| pipeline.bind(cmd, &[(0, states)], &caps(is_dark)));
            if result.is_ok() {
                // SAFETY: as above, with a VkDrawIndexedIndirectCommand at `offset`.
                unsafe {
                    d.raw.cmd_bind_vertex_buffers(cmd, 0, &[positions], &[0]);
                    d.raw.cmd_bind_index_buffer(cmd, indices, 0, vk::IndexType::UINT32);
                    d.raw.cmd_draw_indexed_indirect(cmd, args, offset, 1, 20);
                }
            }
        }
        // SAFETY: rendering began above.
        unsafe { d.raw.cmd_end_rendering(cmd) };
        ctx.fail(result);
    });
}

/// Copies the stencil aspect (one byte per pixel, rows packed) into `values`.
pub fn add_readout(g: &mut GraphBuilder<RecordCtx>, scene: &Scene, depth: ResourceId, values: ResourceId) {
    let (w, h) = (scene.camera.width, scene.camera.height);
    g.pass("stencil-readout", Effect::Shadows)
        .reads(depth, Access::TransferRead)
        .writes(values, Access::TransferWrite)
        .record(move |ctx| {
            let region = vk::BufferImageCopy::default()
                .image_subresource(
                    vk::ImageSubresourceLayers::default().aspect_mask(vk::ImageAspectFlags::STENCIL).layer_count(1),
                )
                .image_extent(vk::Extent3D { width: w, height: h, depth: 1 });
            // SAFETY: the graph put the image in TRANSFER_SRC_OPTIMAL; the buffer holds w x h bytes.
            unsafe {
                ctx.device.raw.cmd_copy_image_to_buffer(
                    ctx.cmd,
                    ctx.image(depth).raw,
                    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                    ctx.buffer(values),
                    &[region],
                )
            };
        });
}
