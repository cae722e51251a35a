//! `sky-background` as a graphics pass: a full-screen triangle at the far plane, depth-tested
//! against the G-buffer's depth so that only the pixels it left empty run the fragment shader.
//! The sky-view LUT is read as an image through the bilinear sampler (`sky-lut-texture` copies
//! the kept LUT buffer into it each frame: 512 KiB at the default size); the sun disc stays
//! analytic. `[sky] background_pass = "compute"` keeps the compute pass over every pixel.

use std::sync::Arc;

use ash::vk;

use crate::gpu::pipeline::{Blend, Bound, GraphicsDesc};
use crate::gpu::shaders;
use crate::graph::{Access, Effect, GraphBuilder, ResourceId};
use crate::renderer::frame::context::RecordCtx;
use crate::renderer::frame::copy;
use crate::renderer::frame::formats::HDR_FORMAT;
use crate::renderer::frame::pipeline_cache::PipelineCache;
use crate::renderer::gbuffer::{self, Gbuffer};
use crate::renderer::sky::ViewConstants;
use crate::scene::Scene;

/// The LUT's texels as the sampler reads them: the buffer's vec4s, copied unconverted.
pub const LUT_TEXTURE_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;

/// Whether the raster pass can run here: without a LUT always; with one, where the device
/// filters the LUT's format linearly (optional in Vulkan for 32-bit floats). Without a device
/// (graphs compiled for `--explain` and tests) it is assumed.
pub fn raster_possible(pipes: Option<&Arc<PipelineCache>>, lut: bool) -> bool {
    !lut || pipes.is_none_or(|p| p.device.filters_linearly(LUT_TEXTURE_FORMAT))
}

/// Declares `sky-lut-texture` (with a LUT) and the raster `sky-background`, which clears `hdr`
/// and paints the sky where the G-buffer drew nothing.
pub fn add_raster(
    g: &mut GraphBuilder<RecordCtx>,
    scene: &Scene,
    pipes: Option<&Arc<PipelineCache>>,
    gb: &Gbuffer,
    hdr: ResourceId,
    params: ResourceId,
    lut: Option<ResourceId>,
) {
    let texture = lut.map(|lut| add_lut_texture(g, scene, lut));
    let view = ViewConstants::new(scene);
    let (w, h) = (view.size[0], view.size[1]);
    let depth = gb.depth;
    let mut pass = g
        .pass("sky-background", Effect::Sky)
        .reads(depth, Access::DepthTest)
        .reads(params, Access::FragmentUniform)
        .writes(hdr, Access::ColorAttachmentWrite)
        .note("raster: sky pixels only");
    if let Some(t) = texture {
        pass = pass.reads(t, Access::FragmentSampled);
    }
    let desc = GraphicsDesc {
        colour_formats: &[HDR_FORMAT],
        depth_format: Some(gbuffer::DEPTH_FORMAT),
        // The triangle lies at depth 0, what the G-buffer clears to (reversed Z): equal only
        // where nothing was drawn.
        depth_compare: vk::CompareOp::EQUAL,
        depth_write: false,
        stencil: None,
        cull_mode: vk::CullModeFlags::NONE,
        vertex_stride: 0,
        blend: Blend::Replace,
        dynamic_stencil_reference: false,
    };
    let fragment = if texture.is_some() { shaders::SKY_BACKGROUND_LUT_FRAG } else { shaders::SKY_BACKGROUND_FRAG };
    let name = if texture.is_some() { "sky-background-lut" } else { "sky-background" };
    let Some(pipes) = pipes else { return };
    let pipeline = pipes.graphics(name, shaders::SKY_FULLSCREEN_VERT, Some(fragment), &desc);
    let sampler = match texture {
        Some(_) => pipes.linear_sampler(),
        None => None,
    };
    let Some(pipeline) = pipeline else { return };
    if texture.is_some() && sampler.is_none() {
        return;
    }
    pass.record(move |ctx| {
        let extent = vk::Extent2D { width: w, height: h };
        let mut bindings = vec![(0, ctx.bound(params, Access::FragmentUniform))];
        if let (Some(t), Some(s)) = (texture, &sampler) {
            bindings.push((1, ctx.bound(t, Access::FragmentSampled)));
            bindings.push((2, Bound::Sampler(s.raw)));
        }
        // Alpha 1 everywhere, as the compute pass writes it over covered pixels too.
        ctx.begin_over_depth(&[(hdr, [0.0, 0.0, 0.0, 1.0])], depth, extent);
        ctx.draw_fullscreen_and_end_rendering(&pipeline, &bindings, &view);
    });
}

/// The kept LUT buffer copied into an image the sampler can filter.
fn add_lut_texture(g: &mut GraphBuilder<RecordCtx>, scene: &Scene, lut: ResourceId) -> ResourceId {
    let [lw, lh] = scene.file.sky.lut_size;
    let texture = g.image("sky-lut-texture", lw, lh, LUT_TEXTURE_FORMAT);
    let what = format!("{lw}x{lh} LUT buffer to a sampled image");
    copy::add_buffer_to_image(g, "sky-lut-texture", Effect::Sky, (lut, texture), what);
    texture
}
