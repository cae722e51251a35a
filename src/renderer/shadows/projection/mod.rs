//! `projection` and `projection-soft`: planar projection shadows (Blythe 1999; the seed
//! research's projection shadows). The casters are flattened onto the receiving plane (the
//! ground: the horizontal plane at the lowest receiver) along the sun with the matrix
//! M = (π·L) I − L πᵀ and drawn over the G-buffer's depth; casters below the plane are clipped.
//!
//! - `projection`: one hard shadow. The stencil (EQUAL 0, then increment) marks each pixel once,
//!   however many flattened triangles cover it: no double darkening. `stencil-readout` and
//!   `volume-resolve` turn it into visibility, as for shadow volumes.
//! - `projection-soft`: the same from light positions spread over the sun's disc, each adding its
//!   weight into a shadow sum (the stencil, set to the sample's number, again stops a sample
//!   counting a pixel twice). Two schemes (`projection_soft`): 360 uniform samples, or the seed
//!   research's 8 rings of 1, 2, 4, ..., 128 (255).
//!
//! Only the plane receives: surfaces above it keep the facing test.

use std::sync::Arc;

use ash::vk;
use bytemuck::{Pod, Zeroable};
use glam::{DMat4, DVec3, DVec4, Vec3};

use crate::gpu::pipeline::{Blend, GraphicsDesc, Pipeline};
use crate::gpu::shaders;
use crate::graph::{Access, Effect, GraphBuilder, ResourceId};
use crate::renderer::frame::compute_pass::{self, Dispatch};
use crate::renderer::frame::context::RecordCtx;
use crate::renderer::frame::pipeline_cache::PipelineCache;
use crate::renderer::gbuffer::{self, Gbuffer, GeometryIds};
use crate::renderer::shadows::facing;
use crate::renderer::shadows::maps::twin::kernels::{geometric_rings, uniform_disc};
use crate::renderer::shadows::volumes::stencil;
use crate::renderer::shadows::volumes::twin;
use crate::scene::shadow_settings::SoftProjection;
use crate::scene::{Scene, ShadowTechnique, Vertex};

/// Mirrors the push constants of `src/renderer/shadows/projection/projection.vert`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct ProjectionConstants {
    /// The camera's view-projection times M (premultiplied: push constants hold 128 bytes).
    pub view_projection_m: [[f32; 4]; 4],
    pub plane: [f32; 4],
    pub weight: [f32; 4],
}

/// Mirrors the push constants of `src/renderer/shadows/projection/resolve.comp`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct ProjectionResolveConstants {
    pub sun_direction: [f32; 4],
    pub size: [u32; 4],
}

const SUM_FORMAT: vk::Format = vk::Format::R32_SFLOAT;

/// The projection draw's pipeline: hard (stencil counts the casters flattened onto the
/// plane) or soft (each light sample adds its coverage into the sum image).
fn projection_pipeline(pipes: &PipelineCache, soft: bool) -> Option<Arc<Pipeline>> {
    {
        let op = |compare, pass| vk::StencilOpState {
            fail_op: vk::StencilOp::KEEP,
            pass_op: pass,
            depth_fail_op: vk::StencilOp::KEEP,
            compare_op: compare,
            compare_mask: 0xFF,
            write_mask: 0xFF,
            reference: 0,
        };
        let hard_op = op(vk::CompareOp::EQUAL, vk::StencilOp::INCREMENT_AND_CLAMP);
        let soft_op = op(vk::CompareOp::NOT_EQUAL, vk::StencilOp::REPLACE);
        let desc = |colour: &'static [vk::Format], stencil_op, additive| GraphicsDesc {
            colour_formats: colour,
            depth_format: Some(gbuffer::DEPTH_FORMAT),
            depth_compare: vk::CompareOp::GREATER_OR_EQUAL,
            depth_write: false,
            stencil: Some((stencil_op, stencil_op)),
            cull_mode: vk::CullModeFlags::NONE,
            vertex_stride: std::mem::size_of::<Vertex>() as u32,
            blend: if additive { Blend::Add } else { Blend::Replace },
            dynamic_stencil_reference: additive,
        };
        let vert = shaders::SHADOWS_PROJECTION_VERT;
        match soft {
            false => pipes.graphics("projection-hard", vert, None, &desc(&[], hard_op, false)),
            true => pipes.graphics(
                "projection-soft",
                vert,
                Some(shaders::SHADOWS_PROJECTION_SOFT_FRAG),
                &desc(&[SUM_FORMAT], soft_op, true),
            ),
        }
    }
}

/// The receiving plane, horizontal, as (n, d) with n · x + d = 0: at `[shadows]
/// receiving_plane_m` when the scene names it, else the ground's (y = 0) when it has a
/// `[ground]`, else at the lowest receiver in view. Never at the lowest receiver when there is
/// a ground: a view that sees only a floating caster would put the plane through its bottom.
pub fn receiving_plane(scene: &Scene) -> DVec4 {
    let y = match (scene.file.shadows.receiving_plane_m, &scene.file.ground) {
        (Some(y), _) => y,
        (None, Some(_)) => 0.0,
        (None, None) => {
            let (lo, _) = twin::receivers_in_view(scene);
            if lo.y.is_finite() && lo.y < f32::MAX {
                lo.y as f64
            } else {
                0.0
            }
        }
    };
    DVec4::new(0.0, 1.0, 0.0, -y)
}

/// M = (π·L) I − L πᵀ for plane π and the homogeneous sun direction L = (l, 0): a point goes
/// to where the sun's ray through it meets the plane.
pub fn planar_projection(plane: DVec4, to_sun: DVec3) -> DMat4 {
    let l = to_sun.extend(0.0);
    let dot = plane.dot(l);
    let mut cols = [DVec4::ZERO; 4];
    for (j, col) in cols.iter_mut().enumerate() {
        // Column j: dot e_j - L pi_j.
        let mut e = DVec4::ZERO;
        e[j] = dot;
        *col = e - l * plane[j];
    }
    DMat4::from_cols(cols[0], cols[1], cols[2], cols[3])
}

/// Sun directions for soft projection: the scheme's points over the disc of the sun's
/// angular size.
pub fn light_samples(scene: &Scene) -> Vec<Vec3> {
    let l = scene.lighting.sun_direction.0;
    let r = (0.5 * scene.lighting.sun_angular_diameter_deg).to_radians().tan() as f32;
    let helper = if l.y.abs() < 0.9 { Vec3::Y } else { Vec3::X };
    let u = l.cross(helper).normalize();
    let v = l.cross(u);
    let points = match scene.file.shadows.projection_soft {
        SoftProjection::Uniform => uniform_disc(360),
        SoftProjection::Geometric => geometric_rings(),
    };
    points.iter().map(|p| (l + (u * p.x + v * p.y) * r).normalize()).collect()
}

pub fn add(
    g: &mut GraphBuilder<RecordCtx>,
    scene: &Scene,
    pipes: Option<&Arc<PipelineCache>>,
    gb: &Gbuffer,
    geometry: &GeometryIds,
    visibility: ResourceId,
) {
    let soft = scene.file.shadows.technique == ShadowTechnique::ProjectionSoft;
    let (w, h) = (scene.camera.width, scene.camera.height);
    let plane = receiving_plane(scene);
    let directions: Vec<Vec3> = if soft { light_samples(scene) } else { vec![scene.lighting.sun_direction.0] };
    let vp = scene.camera.projection() * scene.camera.view();
    let weight = 1.0 / directions.len() as f32;
    let constants: Vec<ProjectionConstants> = directions
        .iter()
        .map(|d| ProjectionConstants {
            view_projection_m: (vp * planar_projection(plane, d.as_dvec3())).as_mat4().to_cols_array_2d(),
            plane: plane.as_vec4().to_array(),
            weight: [weight, 0.0, 0.0, 0.0],
        })
        .collect();
    // Casters only; their index ranges.
    let casters: Vec<(u32, u32)> = scene
        .geometry
        .objects
        .iter()
        .filter(|o| o.casts_shadows && o.index_count > 0)
        .map(|o| (o.first_index, o.index_count))
        .collect();
    let sum = soft.then(|| g.image("shadow-sum", w, h, SUM_FORMAT));
    let (vb, ib, depth) = (geometry.vertices, geometry.indices, gb.depth);
    let mut pass = g
        .pass(if soft { "projection-soft" } else { "projection" }, Effect::Shadows)
        .reads(vb, Access::VertexBuffer)
        .reads(ib, Access::IndexBuffer)
        .writes(depth, Access::StencilCount);
    if let Some(sum) = sum {
        pass = pass.writes(sum, Access::ColorAttachmentWrite);
    }
    let pass = pass.note(format!(
        "{} flattened onto the plane y = {:.3} m{}",
        if soft { format!("{} light samples", directions.len()) } else { "casters".into() },
        -plane.w,
        if soft { format!(" ({:?} scheme)", scene.file.shadows.projection_soft) } else { String::new() }
    ));
    if let Some(pipeline) = pipes.and_then(|p| projection_pipeline(p, soft)) {
        pass.record(move |ctx| {
            let d = ctx.device.clone();
            let cmd = ctx.cmd;
            let extent = vk::Extent2D { width: w, height: h };
            let (ds, ds_stencil) = ctx.stencil_counting(depth);
            let colour: Vec<vk::RenderingAttachmentInfo> = sum
                .iter()
                .map(|&s| {
                    vk::RenderingAttachmentInfo::default()
                        .image_view(ctx.image(s).view)
                        .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
                        .load_op(vk::AttachmentLoadOp::CLEAR)
                        .store_op(vk::AttachmentStoreOp::STORE)
                        .clear_value(vk::ClearValue { color: vk::ClearColorValue { float32: [0.0; 4] } })
                })
                .collect();
            let info = vk::RenderingInfo::default()
                .render_area(extent.into())
                .layer_count(1)
                .color_attachments(&colour)
                .depth_attachment(&ds)
                .stencil_attachment(&ds_stencil);
            let (vbuf, ibuf) = (ctx.buffer(vb), ctx.buffer(ib));
            ctx.begin_rendering(&info, extent);
            let mut result = Ok(());
            for (k, c) in constants.iter().enumerate() {
                result = result.and_then(|_| pipeline.bind(cmd, &[], c));
                if result.is_err() {
                    break;
                }
                // SAFETY: bound above; ranges within the index buffer.
                unsafe {
                    if soft {
                        // Stencil values 1..=255 name the samples; start afresh every 255.
                        if k > 0 && k % 255 == 0 {
                            let clear = vk::ClearAttachment {
                                aspect_mask: vk::ImageAspectFlags::STENCIL,
                                color_attachment: 0,
                                clear_value: vk::ClearValue {
                                    depth_stencil: vk::ClearDepthStencilValue { depth: 0.0, stencil: 0 },
                                },
                            };
                            let rect = vk::ClearRect { rect: extent.into(), base_array_layer: 0, layer_count: 1 };
                            d.raw.cmd_clear_attachments(cmd, &[clear], &[rect]);
                        }
                        d.raw.cmd_set_stencil_reference(
                            cmd,
                            vk::StencilFaceFlags::FRONT_AND_BACK,
                            (k % 255) as u32 + 1,
                        );
                    }
                    d.raw.cmd_bind_vertex_buffers(cmd, 0, &[vbuf], &[0]);
                    d.raw.cmd_bind_index_buffer(cmd, ibuf, 0, vk::IndexType::UINT32);
                    for &(first, count) in &casters {
                        d.raw.cmd_draw_indexed(cmd, count, 1, first, 0, 0);
                    }
                }
            }
            // SAFETY: rendering began above.
            unsafe { d.raw.cmd_end_rendering(cmd) };
            ctx.fail(result);
        });
    }
    let sun = facing::sun_constant(scene);
    match sum {
        Some(sum) => compute_pass::add(
            g,
            "projection-resolve",
            Effect::Shadows,
            pipes.and_then(|p| p.compute("projection-resolve", shaders::SHADOWS_PROJECTION_RESOLVE_COMP)),
            &[
                (gb.geometric_normal, Access::ComputeRead),
                (sum, Access::ComputeRead),
                (visibility, Access::ComputeWrite),
            ],
            ProjectionResolveConstants { sun_direction: sun, size: [w, h, 0, 0] },
            Dispatch::Grid(w, h),
        ),
        None => {
            let values = g.buffer("stencil-values", (w as u64 * h as u64).div_ceil(4) * 4);
            stencil::add_readout(g, scene, depth, values);
            compute_pass::add(
                g,
                "volume-resolve",
                Effect::Shadows,
                pipes.and_then(|p| p.compute("volume-resolve", shaders::SHADOWS_VOLUMES_RESOLVE_COMP)),
                &[
                    (gb.geometric_normal, Access::ComputeRead),
                    (values, Access::ComputeRead),
                    (visibility, Access::ComputeWrite),
                ],
                stencil::VolumeResolveConstants { sun_direction: sun, size: [w, h, 0, 0] },
                Dispatch::Grid(w, h),
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::renderer::shadows::projection::*;

    #[test]
    fn the_projection_matrix_puts_points_on_the_plane_along_the_sun() {
        let plane = DVec4::new(0.0, 1.0, 0.0, -0.5);
        let l = DVec3::new(0.3, 0.9, -0.2).normalize();
        let m = planar_projection(plane, l);
        for p in [DVec3::new(1.0, 3.0, 2.0), DVec3::new(-4.0, 0.7, 0.1)] {
            let q = m * p.extend(1.0);
            let q = q.truncate() / q.w;
            assert!((plane.truncate().dot(q) + plane.w).abs() < 1e-12, "{q} is off the plane");
            // q - p is parallel to the sun direction.
            assert!((q - p).cross(l).length() < 1e-12);
        }
    }
}
