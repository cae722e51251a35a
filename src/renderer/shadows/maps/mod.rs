//! The shadow-map family. Every technique is a `Plan` (one file each: `ssm`, `pcf`, `vsm`,
//! `lvsm`, `csm`, `hsm`, `evsm`, `msm`, `pcss`) that this module turns into passes:
//!
//! 1. `shadow-depth`: the casters each cascade needs, rasterised from the sun into a tile of a
//!    depth atlas (frusta fitted to the casters and the receivers in view: `shadows::maps::twin::frusta`).
//! 2. `layer-bounds` (layered techniques with quantile bounds): the cascades' layer bounds from
//!    their caster-depth histograms, in compute.
//! 3. `shadow-moments`: the moments each texel stores (filterable techniques), in compute.
//! 4. `shadow-blur-x`, `shadow-blur-y`: the separable Gaussian over the moments, in compute.
//! 5. `shadow-<technique>`: the lookup per pixel, writing the `visibility` image.
//!
//! HSM makes its moments its own way, only where receivers read them (`hsm`).
//!
//! The compute filters' CPU twins are in `shadows::maps::twin::filter`.

pub mod capture;
pub mod csm;
pub mod evsm;
pub mod frame;
pub mod hsm;
pub mod lvsm;
pub mod msm;
pub mod pcf;
pub mod pcss;
pub mod reach;
pub mod resolution;
pub mod ssm;
pub mod twin;
pub mod vsm;

use std::sync::Arc;

use ash::vk;
use bytemuck::{Pod, Zeroable};

use crate::gpu::pipeline::{Blend, GraphicsDesc, Pipeline};
use crate::gpu::{shaders, Shader};
use crate::graph::{Access, Effect, GraphBuilder, ResourceId};
use crate::renderer;
use crate::renderer::frame::compute_pass::{self, Dispatch};
use crate::renderer::frame::context::RecordCtx;
use crate::renderer::frame::pipeline_cache::PipelineCache;
use crate::renderer::frame::readback;
use crate::renderer::gbuffer::{Gbuffer, GeometryIds};
use crate::renderer::shadows::maps::twin::filter::{layer_blocks, MomentKind};
use crate::renderer::shadows::maps::twin::moments::MomentFormat;
use crate::scene::{Scene, ShadowTechnique, Vertex};

pub const DEPTH_ATLAS_FORMAT: vk::Format = vk::Format::R32_SFLOAT;
pub const DEPTH_BUFFER_FORMAT: vk::Format = vk::Format::D32_SFLOAT;

/// Which lookup shader a technique uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Lookup {
    Ssm,
    Pcf,
    Pcss,
    Vsm,
    Layered,
    /// HSM's cells of depth moments, and PCF over the depth map where they do not prove the
    /// answer (`hsm::add` declares its passes).
    Hsm,
    Evsm,
    Msm,
}

/// A technique as the passes see it.
#[derive(Debug, Clone, Copy)]
pub struct Plan {
    pub technique: ShadowTechnique,
    pub cascades: u32,
    pub layers: u32,
    pub moments: Option<MomentKind>,
    pub blur_radius: u32,
    pub lookup: Lookup,
}

impl Plan {
    /// The plan of the scene's technique, if it renders a shadow map.
    pub fn for_scene(scene: &Scene) -> Option<Plan> {
        let s = &scene.file.shadows;
        Some(match s.technique {
            ShadowTechnique::Ssm => ssm::plan(s),
            ShadowTechnique::Pcf => pcf::plan(s),
            ShadowTechnique::Vsm => vsm::plan(s),
            ShadowTechnique::Lvsm => lvsm::plan(s),
            ShadowTechnique::Csm => csm::plan(s),
            ShadowTechnique::Hsm => hsm::plan(s),
            ShadowTechnique::Evsm => evsm::plan(s),
            ShadowTechnique::Msm => msm::plan(s),
            ShadowTechnique::Pcss => pcss::plan(s),
            _ => return None,
        })
    }

    /// Bytes of the shadow resources: depth atlas and its depth buffer, moments (and the blur's
    /// second copy), per frame.
    pub fn memory_bytes(&self, resolution: u32, format: MomentFormat) -> u64 {
        let texels = resolution as u64 * resolution as u64 * self.cascades as u64;
        let depth = texels * 8;
        let moments = match self.moments {
            _ if self.lookup == Lookup::Hsm => hsm::memory_bytes(resolution, self.cascades),
            None => 0,
            Some(kind) => {
                let per = if format == MomentFormat::Fp16 { 8 } else { 16 };
                let layers = if kind == MomentKind::Layered { layer_blocks(self.layers) as u64 } else { 1 };
                texels * layers * per * if self.blur_radius > 0 { 2 } else { 1 }
            }
        };
        depth + moments
    }
}

/// Push constants of the depth pass (`src/renderer/shadows/maps/depth.vert`).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct ShadowDepthConstants {
    pub world_to_clip: [[f32; 4]; 4],
}

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct MapLookupConstants {
    pub size: [u32; 4],
}

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct MomentsConstants {
    /// Atlas width, tile size, layers, kind.
    pub size: [u32; 4],
    /// c+, c-, layer overlap.
    pub params: [f32; 4],
}

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct BlurConstants {
    /// Atlas width, height, tile size, radius.
    pub size: [u32; 4],
    /// Direction (x, y), sigma.
    pub direction: [f32; 4],
}

/// The lookup pass's shader, in the moments' storage format.
fn lookup_shader(lookup: Lookup, format: MomentFormat) -> (&'static str, Shader) {
    use shaders as s;
    let fp16 = format == MomentFormat::Fp16;
    let pick = |fp32: Shader, half: Shader| if fp16 { half } else { fp32 };
    match lookup {
        Lookup::Ssm => ("shadow-ssm", s::SHADOWS_MAPS_SSM_COMP),
        Lookup::Pcf => ("shadow-pcf", s::SHADOWS_MAPS_PCF_COMP),
        Lookup::Pcss => ("shadow-pcss", s::SHADOWS_MAPS_PCSS_COMP),
        Lookup::Vsm => ("shadow-vsm", pick(s::SHADOWS_MAPS_VSM_COMP, s::SHADOWS_MAPS_VSM_FP16_COMP)),
        Lookup::Layered => {
            ("shadow-layered-vsm", pick(s::SHADOWS_MAPS_LAYERED_VSM_COMP, s::SHADOWS_MAPS_LAYERED_VSM_FP16_COMP))
        }
        // `add` hands HSM to `hsm::add` before any lookup pass is declared here.
        Lookup::Hsm => unreachable!("HSM declares its own lookup passes"),
        Lookup::Evsm => ("shadow-evsm", pick(s::SHADOWS_MAPS_EVSM_COMP, s::SHADOWS_MAPS_EVSM_FP16_COMP)),
        Lookup::Msm => ("shadow-msm", pick(s::SHADOWS_MAPS_MSM_COMP, s::SHADOWS_MAPS_MSM_FP16_COMP)),
    }
}

/// The depth pass's pipeline: the atlas's colour target and a depth buffer, nearest wins;
/// with `alpha_tested`, the variant that cuts what the materials' alpha test cuts.
fn depth_pipeline(pipes: &PipelineCache, alpha_tested: bool) -> Option<Arc<Pipeline>> {
    let desc = GraphicsDesc {
        colour_formats: &[DEPTH_ATLAS_FORMAT],
        depth_format: Some(DEPTH_BUFFER_FORMAT),
        depth_compare: vk::CompareOp::LESS,
        depth_write: true,
        stencil: None,
        cull_mode: vk::CullModeFlags::NONE,
        vertex_stride: std::mem::size_of::<Vertex>() as u32,
        blend: Blend::Replace,
        dynamic_stencil_reference: false,
    };
    let (name, fragment) = match alpha_tested {
        true => ("shadow-depth-masked", shaders::SHADOWS_MAPS_DEPTH_MASKED_FRAG),
        false => ("shadow-depth", shaders::SHADOWS_MAPS_DEPTH_FRAG),
    };
    pipes.graphics(name, shaders::SHADOWS_MAPS_DEPTH_VERT, Some(fragment), &desc)
}

pub fn moment_format(format: MomentFormat) -> vk::Format {
    match format {
        MomentFormat::Fp32 => vk::Format::R32G32B32A32_SFLOAT,
        MomentFormat::Fp16 => vk::Format::R16G16B16A16_SFLOAT,
    }
}

/// What the shadow-map passes read from the rest of the frame and the image they write.
pub struct MapTargets<'a> {
    pub gbuffer: &'a Gbuffer,
    pub geometry: &'a GeometryIds,
    pub visibility: ResourceId,
}

/// Declares the technique's passes writing `visibility`; returns the host uploads.
pub fn add(
    g: &mut GraphBuilder<RecordCtx>,
    scene: &Scene,
    pipes: Option<&Arc<PipelineCache>>,
    targets: MapTargets,
    plan: Plan,
    captures: renderer::Captures,
) -> (Vec<(ResourceId, Vec<u8>)>, Vec<readback::Readback>) {
    let MapTargets { gbuffer: gb, geometry, visibility } = targets;
    let s = &scene.file.shadows;
    let fitted = frame::fitted(scene, &plan);
    let params = frame::params(scene, &plan, &fitted);
    let res = s.resolution;
    let atlas_w = res * plan.cascades;
    let fp16 = s.moment_format == MomentFormat::Fp16;
    let format = s.moment_format;
    let mut uploads = Vec::new();

    let frame_buf = g.import_buffer("shadow-map-frame", std::mem::size_of::<frame::MapFrameParams>() as u64);
    uploads.push((frame_buf, bytemuck::bytes_of(&params).to_vec()));
    let atlas = g.image("shadow-depth-atlas", atlas_w, res, DEPTH_ATLAS_FORMAT);
    let depth_buffer = g.image("shadow-depth-buffer", atlas_w, res, DEPTH_BUFFER_FORMAT);
    add_depth_pass(g, scene, pipes, geometry, atlas, depth_buffer, &plan, &fitted);

    // Layer bounds: even over each cascade's depth range, from the host.
    let bounds = {
        let b = g.import_buffer("layer-bounds-uniform", 64);
        let edges: Vec<[f32; 4]> = (0..4)
            .map(|_| {
                std::array::from_fn(|j| {
                    if (j as u32) + 1 < plan.layers {
                        (j + 1) as f32 / plan.layers as f32
                    } else {
                        1.0
                    }
                })
            })
            .collect();
        uploads.push((b, bytemuck::cast_slice(&edges).to_vec()));
        b
    };

    if plan.lookup == Lookup::Hsm {
        let inputs = hsm::HsmInputs { gbuffer: gb, frame: frame_buf, atlas, visibility };
        let mut readbacks = hsm::add(g, scene, pipes, inputs, &plan, captures);
        if captures.shadow_maps {
            readbacks.extend(capture_readbacks(g, atlas, None, bounds));
        }
        note_lookup(g, &plan, &fitted, res, format);
        return (uploads, readbacks);
    }

    let technique_input = match plan.moments {
        None => atlas,
        Some(kind) => {
            let rows = if kind == MomentKind::Layered { res * layer_blocks(plan.layers) } else { res };
            let mformat = moment_format(format);
            let moments = g.image("shadow-moments", atlas_w, rows, mformat);
            let (c_pos, c_neg) = (params.evsm[0], params.evsm[1]);
            let c = MomentsConstants {
                size: [atlas_w, res, plan.layers, kind as u32],
                params: [c_pos, c_neg, s.layer_overlap as f32, 0.0],
            };
            compute_pass::add(
                g,
                "shadow-moments",
                Effect::Shadows,
                pipes.and_then(|p| {
                    let shader = if fp16 {
                        shaders::SHADOWS_MAPS_MOMENTS_GEN_FP16_COMP
                    } else {
                        shaders::SHADOWS_MAPS_MOMENTS_GEN_COMP
                    };
                    p.compute("shadow-moments", shader)
                }),
                &[(atlas, Access::ComputeRead), (moments, Access::ComputeWrite), (bounds, Access::ComputeRead)],
                c,
                Dispatch::Grid(atlas_w, res),
            );
            if plan.blur_radius > 0 {
                let temp = g.image("shadow-moments-blurred-x", atlas_w, rows, mformat);
                let sigma = (plan.blur_radius as f32 * 0.5).max(0.5);
                for (name, src, dst, dir) in
                    [("shadow-blur-x", moments, temp, [1.0, 0.0]), ("shadow-blur-y", temp, moments, [0.0, 1.0])]
                {
                    let c = BlurConstants {
                        size: [atlas_w, rows, res, plan.blur_radius],
                        direction: [dir[0], dir[1], sigma, 0.0],
                    };
                    compute_pass::add(
                        g,
                        name,
                        Effect::Shadows,
                        pipes.and_then(|p| {
                            let shader = if fp16 {
                                shaders::SHADOWS_MAPS_BLUR_FP16_COMP
                            } else {
                                shaders::SHADOWS_MAPS_BLUR_COMP
                            };
                            p.compute("shadow-blur", shader)
                        }),
                        &[(src, Access::ComputeRead), (dst, Access::ComputeWrite)],
                        c,
                        Dispatch::Grid(atlas_w, rows),
                    );
                }
            }
            moments
        }
    };

    let (w, h) = (scene.camera.width, scene.camera.height);
    let mut bindings = vec![
        (frame_buf, Access::ComputeUniform),
        (gb.geometric_normal, Access::ComputeRead),
        (gb.view_depth, Access::ComputeRead),
        (visibility, Access::ComputeWrite),
        (technique_input, Access::ComputeRead),
    ];
    if plan.lookup == Lookup::Layered {
        bindings.push((bounds, Access::ComputeRead));
    }
    let mut readbacks = Vec::new();
    if captures.shadow_maps {
        let moments = plan.moments.is_some().then_some(technique_input);
        readbacks.extend(capture_readbacks(g, atlas, moments, bounds));
    }
    let name = format!("shadow-{}", plan.technique.name());
    compute_pass::add(
        g,
        &name,
        Effect::Shadows,
        pipes.and_then(|p| {
            let (name, shader) = lookup_shader(plan.lookup, format);
            p.compute(name, shader)
        }),
        &bindings,
        MapLookupConstants { size: [w, h, 0, 0] },
        Dispatch::Grid(w, h),
    );
    note_lookup(g, &plan, &fitted, res, format);
    (uploads, readbacks)
}

/// Readbacks of the depth atlas, the moments (if any) and the layer bounds, for tests that
/// hold the filters to their twins.
fn capture_readbacks(
    g: &mut GraphBuilder<RecordCtx>,
    atlas: ResourceId,
    moments: Option<ResourceId>,
    bounds: ResourceId,
) -> Vec<readback::Readback> {
    use crate::renderer::frame::readback as rb;
    let mut out = vec![rb::add(g, "shadow-depth-atlas", atlas, capture::depth_atlas())];
    if let Some(m) = moments {
        out.push(rb::add(g, "shadow-moments", m, capture::moments()));
    }
    out.push(rb::add_buffer(g, "shadow-layer-bounds", bounds, 64, capture::layer_bounds()));
    out
}

/// `--explain`'s note on the lookup pass (the last declared): cascades, layers, casters culled
/// and the memory of the shadow resources.
fn note_lookup(
    g: &mut GraphBuilder<RecordCtx>,
    plan: &Plan,
    fitted: &twin::frusta::Fitted,
    res: u32,
    format: MomentFormat,
) {
    if let Some(last) = g.passes.last_mut() {
        last.notes.push(format!(
            "{} cascade(s) of {res}x{res}{}, {}, {} of {} casters culled by the light frusta, {:.1} MiB of shadow resources",
            plan.cascades,
            if plan.moments == Some(MomentKind::Layered) { format!(", {} layers", plan.layers) } else { String::new() },
            resolution::describe_texels(&resolution::texels_of(fitted, res)),
            fitted.culled(),
            fitted.casters_in.first().map_or(0, |c| c.len()),
            plan.memory_bytes(res, format) as f64 / (1u64 << 20) as f64
        ));
    }
}

#[allow(clippy::too_many_arguments)]
fn add_depth_pass(
    g: &mut GraphBuilder<RecordCtx>,
    scene: &Scene,
    pipes: Option<&Arc<PipelineCache>>,
    geometry: &GeometryIds,
    atlas: ResourceId,
    depth_buffer: ResourceId,
    plan: &Plan,
    fitted: &twin::frusta::Fitted,
) {
    let (vb, ib) = (geometry.vertices, geometry.indices);
    let mut pass = g
        .pass("shadow-depth", Effect::Shadows)
        .reads(vb, Access::VertexBuffer)
        .reads(ib, Access::IndexBuffer)
        .writes(atlas, Access::ColorAttachmentWrite)
        .writes(depth_buffer, Access::DepthAttachmentCleared);
    // Only a scene with alpha-tested materials pays for the test.
    let materials = geometry.materials.filter(|_| scene.geometry.materials.any_alpha_tested());
    if let Some(m) = materials {
        pass = m.read_by(pass, Access::FragmentStorageRead, false);
    }
    let Some(depth_pipeline) = pipes.and_then(|p| depth_pipeline(p, materials.is_some())) else { return };
    let res = scene.file.shadows.resolution;
    let width = res * plan.cascades;
    // Per cascade: its clip transform and the index ranges of the casters it needs.
    let casters: Vec<(u32, u32)> = scene
        .geometry
        .objects
        .iter()
        .filter(|o| o.casts_shadows && o.index_count > 0)
        .map(|o| (o.first_index, o.index_count))
        .collect();
    // Per cascade: the world-to-clip matrix and the index ranges to draw.
    type CascadeDraw = ([[f32; 4]; 4], Vec<(u32, u32)>);
    let draws: Vec<CascadeDraw> = fitted
        .cascades
        .iter()
        .enumerate()
        .map(|(i, k)| {
            let m = (frame::map_to_clip() * k.world_to_map(&fitted.basis)).as_mat4().to_cols_array_2d();
            let ranges =
                casters.iter().zip(&fitted.casters_in[i]).filter(|(_, &inside)| inside).map(|(r, _)| *r).collect();
            (m, ranges)
        })
        .collect();
    pass.record(move |ctx| {
        let d = ctx.device.clone();
        let cmd = ctx.cmd;
        let colour = [vk::RenderingAttachmentInfo::default()
            .image_view(ctx.image(atlas).view)
            .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::STORE)
            .clear_value(vk::ClearValue { color: vk::ClearColorValue { float32: [1.0; 4] } })];
        let depth = vk::RenderingAttachmentInfo::default()
            .image_view(ctx.image(depth_buffer).view)
            .image_layout(vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::DONT_CARE)
            .clear_value(vk::ClearValue { depth_stencil: vk::ClearDepthStencilValue { depth: 1.0, stencil: 0 } });
        let info = vk::RenderingInfo::default()
            .render_area(vk::Extent2D { width, height: res }.into())
            .layer_count(1)
            .color_attachments(&colour)
            .depth_attachment(&depth);
        let (vbuf, ibuf) = (ctx.buffer(vb), ctx.buffer(ib));
        // SAFETY: attachments in the layouts the graph set; buffers live with the renderer.
        unsafe { d.raw.cmd_begin_rendering(cmd, &info) };
        let mut result = Ok(());
        for (i, (m, ranges)) in draws.iter().enumerate() {
            let viewport = vk::Viewport {
                x: (i as u32 * res) as f32,
                y: 0.0,
                width: res as f32,
                height: res as f32,
                min_depth: 0.0,
                max_depth: 1.0,
            };
            let scissor = vk::Rect2D {
                offset: vk::Offset2D { x: (i as u32 * res) as i32, y: 0 },
                extent: vk::Extent2D { width: res, height: res },
            };
            let tables = match materials {
                Some(t) => t.tables(ctx, 0).to_vec(),
                None => Vec::new(),
            };
            result =
                result.and_then(|_| depth_pipeline.bind(cmd, &tables, &ShadowDepthConstants { world_to_clip: *m }));
            if result.is_err() {
                break;
            }
            // SAFETY: bound above; the ranges lie within the index buffer.
            unsafe {
                d.raw.cmd_set_viewport(cmd, 0, &[viewport]);
                d.raw.cmd_set_scissor(cmd, 0, &[scissor]);
                d.raw.cmd_bind_vertex_buffers(cmd, 0, &[vbuf], &[0]);
                d.raw.cmd_bind_index_buffer(cmd, ibuf, 0, vk::IndexType::UINT32);
                for &(first, count) in ranges {
                    d.raw.cmd_draw_indexed(cmd, count, 1, first, 0, 0);
                }
            }
        }
        // SAFETY: rendering began above.
        unsafe { d.raw.cmd_end_rendering(cmd) };
        ctx.fail(result);
    });
}
