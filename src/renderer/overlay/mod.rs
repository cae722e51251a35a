//! The text overlay as a pass (`overlay-text`): the frame's quads (`crate::overlay::GlyphAtlas::
//! layout`), uploaded each frame, drawn over the presented image with the glyph atlas the
//! renderer keeps from the start (`GpuRenderer::keep_overlay_atlas`). `GlyphAtlas::draw` is its
//! CPU twin.

use std::sync::Arc;

use ash::vk;
use bytemuck::{Pod, Zeroable};

use crate::gpu::pipeline::{Blend, GraphicsDesc};
use crate::gpu::{shaders, GpuError};
use crate::graph::{Access, Effect, GraphBuilder, ResourceId};
use crate::overlay::{GlyphAtlas, OverlayQuad};
use crate::renderer::frame::context::RecordCtx;
use crate::renderer::frame::pipeline_cache::{presentable_pipeline, PipelineCache};
use crate::renderer::GpuRenderer;

/// The name the atlas is kept under (`GpuRenderer::keep_buffer`).
pub const ATLAS: &str = "overlay-atlas";

/// Mirrors the push constants of `src/renderer/overlay/text.vert` and `text.frag`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct OverlayConstants {
    /// x, y: the target's size in pixels; z: the atlas's width in texels.
    pub size: [u32; 4],
}

/// The overlay over `target` (`format`, `extent`): the buffers it reads (the kept atlas and
/// the frame's quads) for the executor to bind.
pub struct OverlayText {
    pub kept: Vec<(ResourceId, &'static str)>,
    pub uploads: Vec<(ResourceId, Vec<u8>)>,
}

/// Declares `overlay-text` over `target`, drawing `quads` from an atlas of `atlas_size`
/// (width, bytes) kept under `ATLAS`.
pub fn add(
    g: &mut GraphBuilder<RecordCtx>,
    pipes: Option<&Arc<PipelineCache>>,
    (target, format, extent): (ResourceId, vk::Format, (u32, u32)),
    quads: &[OverlayQuad],
    (atlas_width, atlas_bytes): (u32, u64),
) -> OverlayText {
    if quads.is_empty() {
        return OverlayText { kept: Vec::new(), uploads: Vec::new() };
    }
    let bytes: Vec<u8> = bytemuck::cast_slice(quads).to_vec();
    let quad_buffer = g.import_buffer("overlay-quads", bytes.len() as u64);
    let atlas = g.import_buffer(ATLAS, atlas_bytes);
    let glyphs = quads.iter().filter(|q| q.is_glyph()).count();
    let pass = g
        .pass("overlay-text", Effect::Composition)
        .note(format!("{glyphs} glyphs from the kept atlas over a darkened box"))
        .reads(quad_buffer, Access::VertexStorageRead)
        .reads(atlas, Access::FragmentStorageRead)
        .writes(target, Access::ColorAttachmentBlend);
    let Some(name) = presentable_pipeline(pipes, ("overlay-text", "overlay-text-bgra"), format, "the overlay") else {
        return OverlayText { kept: Vec::new(), uploads: Vec::new() };
    };
    let formats = [format];
    let desc = GraphicsDesc::colour_only(&formats, Blend::Over);
    let kept = vec![(atlas, ATLAS)];
    let uploads = vec![(quad_buffer, bytes)];
    let Some(pipeline) =
        pipes.and_then(|p| p.graphics(name, shaders::OVERLAY_TEXT_VERT, Some(shaders::OVERLAY_TEXT_FRAG), &desc))
    else {
        return OverlayText { kept, uploads };
    };
    let constants = OverlayConstants { size: [extent.0, extent.1, atlas_width, 0] };
    let count = quads.len() as u32;
    pass.record(move |ctx| {
        let extent = vk::Extent2D { width: extent.0, height: extent.1 };
        ctx.begin_colour(target, vk::AttachmentLoadOp::LOAD, extent, extent.into());
        let bindings = [(0, ctx.storage(quad_buffer)), (1, ctx.storage(atlas))];
        let bound = pipeline.bind(ctx.cmd, &bindings, &constants);
        // SAFETY: rendering began; the pipeline reads no vertex buffer, its quads from binding 0.
        unsafe {
            if bound.is_ok() {
                ctx.device.raw.cmd_draw(ctx.cmd, 6, count, 0, 0);
            }
            ctx.device.raw.cmd_end_rendering(ctx.cmd);
        }
        ctx.fail(bound);
    });
    OverlayText { kept, uploads }
}

impl GpuRenderer {
    /// Keeps `atlas` on the device for the overlay pass (once: it waits for the frames in
    /// flight).
    pub fn keep_overlay_atlas(&mut self, atlas: &GlyphAtlas) -> Result<(), GpuError> {
        self.keep_buffer(ATLAS, bytemuck::cast_slice(&atlas.words()))
    }
}
