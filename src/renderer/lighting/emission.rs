//! Emitted light (glTF `emissiveFactor`, `emissiveTexture`, `KHR_materials_emissive_strength`):
//! `emission` draws the scene again where the G-buffer's depth says each triangle is the
//! surface seen and writes its material's emission; `add-emission` adds that to the lit image.
//! Scheduled only when some material emits. The emitted light reaches the camera directly; it
//! does not light other surfaces (radiosity's sources are the sun and sky; the path-traced
//! truth does count it).

use std::sync::Arc;

use ash::vk;
use bytemuck::{Pod, Zeroable};

use crate::gpu::pipeline::{Blend, GraphicsDesc};
use crate::gpu::shaders;
use crate::graph::{Access, Effect, EffectPolicy, GraphBuilder, ResourceId};
use crate::renderer::frame::compute_pass::{self, Dispatch};
use crate::renderer::frame::context::RecordCtx;
use crate::renderer::frame::formats::HDR_FORMAT;
use crate::renderer::frame::pipeline_cache::PipelineCache;
use crate::renderer::gbuffer::{self, Gbuffer, GeometryIds};
use crate::scene::{Scene, Vertex};

/// Mirrors the push constants of `add_emission.comp`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct AddEmissionConstants {
    pub size: [u32; 4],
}

/// Leaves emission out, with the reason, where no material emits.
pub fn policy(scene: &Scene, policy: &mut EffectPolicy) {
    if !scene.geometry.materials.any_emissive() {
        policy.disable(Effect::Emission, "no material emits light");
    }
}

/// Declares `emission` and `add-emission`, which add the emitted light to `hdr`.
pub fn add(
    g: &mut GraphBuilder<RecordCtx>,
    scene: &Scene,
    pipes: Option<&Arc<PipelineCache>>,
    gb: &Gbuffer,
    geo: &GeometryIds,
    hdr: ResourceId,
) {
    let (w, h) = (scene.camera.width, scene.camera.height);
    let emission = g.image("emission", w, h, HDR_FORMAT);
    let (vb, ib, faces, count, depth) = (geo.vertices, geo.indices, geo.face_normals, geo.index_count, gb.depth);
    let mut pass = g
        .pass("emission", Effect::Emission)
        .reads(vb, Access::VertexBuffer)
        .reads(ib, Access::IndexBuffer)
        .reads(faces, Access::FragmentStorageRead)
        .reads(depth, Access::StencilTest)
        .writes(emission, Access::ColorAttachmentWrite);
    let materials = geo.materials;
    if let Some(m) = materials {
        pass = m.read_by(pass, Access::FragmentStorageRead, true);
    }
    let desc = GraphicsDesc {
        colour_formats: &[HDR_FORMAT],
        depth_format: Some(gbuffer::DEPTH_FORMAT),
        depth_compare: vk::CompareOp::EQUAL,
        depth_write: false,
        stencil: None,
        cull_mode: vk::CullModeFlags::NONE,
        vertex_stride: std::mem::size_of::<Vertex>() as u32,
        blend: Blend::Replace,
        dynamic_stencil_reference: false,
    };
    let pipeline =
        pipes.and_then(|p| p.graphics("emission", shaders::GBUFFER_VERT, Some(shaders::LIGHTING_EMISSION_FRAG), &desc));
    if let (Some(pipeline), Some(m)) = (pipeline, materials) {
        let constants = gbuffer::constants(scene);
        pass.record(move |ctx| {
            let extent = vk::Extent2D { width: w, height: h };
            let buffers = (ctx.buffer(vb), ctx.buffer(ib));
            ctx.begin_over_depth(&[(emission, [0.0; 4])], depth, extent);
            let mut bindings = vec![(0, ctx.storage(faces))];
            bindings.extend(m.tables(ctx, 1));
            bindings.push((4, ctx.storage(m.texel_density)));
            ctx.draw_all_and_end_rendering(&pipeline, &bindings, &constants, buffers, count);
        });
    }
    compute_pass::add(
        g,
        "add-emission",
        Effect::Emission,
        pipes.and_then(|p| p.compute("add-emission", shaders::LIGHTING_ADD_EMISSION_COMP)),
        &[(emission, Access::ComputeRead), (hdr, Access::ComputeReadWrite)],
        AddEmissionConstants { size: [w, h, 0, 0] },
        Dispatch::Grid(w, h),
    );
}
