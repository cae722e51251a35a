//! The G-buffer pass: rasterises every object once into normal, albedo and view depth (and a
//! reversed-Z depth buffer). Everything after it is compute over these images, the same inputs
//! the CPU twin gets from its primary rays.

pub mod materials;

use std::sync::Arc;

use ash::vk;
use bytemuck::{Pod, Zeroable};

use crate::gpu::pipeline::{Blend, GraphicsDesc};
use crate::gpu::shaders;
use crate::graph::{Access, Effect, GraphBuilder, ResourceId};
use crate::renderer::frame::context::RecordCtx;
use crate::renderer::frame::persistent::PersistentBuffer;
use crate::renderer::frame::pipeline_cache::PipelineCache;
use crate::scene::Scene;
use crate::scene::Vertex;

/// Mirrors `src/renderer/gbuffer/gbuffer_constants.glsl`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct GbufferConstants {
    pub view_projection: [[f32; 4]; 4],
    pub camera_position: [f32; 4],
    pub camera_forward: [f32; 4],
    /// One pixel's angular size at the image centre, radians: the textures' footprint.
    pub pixel_angle: f32,
    /// Triangles [x, y) of the draw are virtual objects (AR): the normal's w says so (2, not
    /// 1), so that a rendering sharing this G-buffer without them knows its real surfaces.
    pub virtual_triangles: [u32; 2],
    pub pad: f32,
}

/// The G-buffer's push constants for the scene's camera (the emission pass draws with them too).
pub fn constants(scene: &Scene) -> GbufferConstants {
    let cam = &scene.camera;
    GbufferConstants {
        view_projection: cam.view_projection().to_cols_array_2d(),
        camera_position: cam.position.as_vec3().extend(1.0).to_array(),
        camera_forward: cam.forward.as_vec3().extend(0.0).to_array(),
        pixel_angle: cam.pixel_angle(),
        virtual_triangles: [0, 0],
        pad: 0.0,
    }
}

/// Where the textured variants bind the material tables (`MATERIAL_BINDING` in gbuffer.frag)
/// and the texel densities.
const MATERIAL_BINDING: u32 = 2;
const TEXEL_DENSITY_BINDING: u32 = 5;

pub const NORMAL_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;
pub const ALBEDO_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;
pub const VIEW_DEPTH_FORMAT: vk::Format = vk::Format::R32_SFLOAT;
/// Geometric normal on the camera's side, exactly the scene's f32 face normal (so sign tests
/// against the sun match the CPU twin bit for bit); w: 1 if the surface receives shadows.
pub const GEOMETRIC_NORMAL_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;
/// Which triangle a pixel sees (+1; 0: none), the barycentrics of its corners 1 and 2 (f32
/// bits) and whether it is the triangle's back: written when the sky light looks up elements.
pub const SURFACE_FORMAT: vk::Format = vk::Format::R32G32B32A32_UINT;
/// Reversed-Z depth with a stencil for shadow volumes to count into.
pub const DEPTH_FORMAT: vk::Format = vk::Format::D32_SFLOAT_S8_UINT;

#[derive(Debug, Clone, Copy)]
pub struct Gbuffer {
    pub normal: ResourceId,
    pub albedo: ResourceId,
    pub view_depth: ResourceId,
    pub geometric_normal: ResourceId,
    pub depth: ResourceId,
    /// The surface attachment, when the frame's sky light needs it.
    pub surface: Option<ResourceId>,
}

pub struct GeometryIds {
    pub vertices: ResourceId,
    pub indices: ResourceId,
    /// Per-triangle face normals (`SceneGeometry::face_normals`).
    pub face_normals: ResourceId,
    pub index_count: u32,
    /// The material tables, when some material samples a texture or tests alpha.
    pub materials: Option<materials::MaterialIds>,
}

/// The scene's vertices, indices and per-triangle face normals (xyz, and w: receives shadows),
/// uploaded once; every technique that draws or traces the geometry imports them.
pub const VERTICES: PersistentBuffer = PersistentBuffer {
    name: "vertices",
    usage: vk::BufferUsageFlags::VERTEX_BUFFER,
    contents: |s| bytemuck::cast_slice(&s.geometry.vertices).to_vec(),
};
pub const INDICES: PersistentBuffer = PersistentBuffer {
    name: "indices",
    usage: vk::BufferUsageFlags::INDEX_BUFFER,
    contents: |s| bytemuck::cast_slice(&s.geometry.indices).to_vec(),
};
pub const FACE_NORMALS: PersistentBuffer = PersistentBuffer {
    name: "face-normals",
    usage: vk::BufferUsageFlags::STORAGE_BUFFER,
    contents: |s| bytemuck::cast_slice(&s.geometry.face_normals).to_vec(),
};

/// The colour attachments, in binding order; the last (surface) only in the sky light's modes.
const FORMATS: [vk::Format; 5] =
    [NORMAL_FORMAT, ALBEDO_FORMAT, VIEW_DEPTH_FORMAT, GEOMETRIC_NORMAL_FORMAT, SURFACE_FORMAT];

/// Reversed-Z depth test and write, both faces drawn, one interleaved vertex buffer.
fn desc(colour_formats: &[vk::Format]) -> GraphicsDesc<'_> {
    GraphicsDesc {
        colour_formats,
        depth_format: Some(DEPTH_FORMAT),
        depth_compare: vk::CompareOp::GREATER,
        depth_write: true,
        stencil: None,
        cull_mode: vk::CullModeFlags::NONE,
        vertex_stride: std::mem::size_of::<Vertex>() as u32,
        blend: Blend::Replace,
        dynamic_stencil_reference: false,
    }
}

/// Declares the G-buffer pass; with `sky_triangles` (the sky light's per-triangle records) it
/// also writes the surface attachment.
pub fn add(
    g: &mut GraphBuilder<RecordCtx>,
    scene: &Scene,
    pipes: Option<&Arc<PipelineCache>>,
    geo: &GeometryIds,
    sky_triangles: Option<ResourceId>,
    virtual_triangles: Option<(u32, u32)>,
) -> Gbuffer {
    let (w, h) = (scene.camera.width, scene.camera.height);
    let gb = Gbuffer {
        normal: g.image("normal", w, h, NORMAL_FORMAT),
        albedo: g.image("albedo", w, h, ALBEDO_FORMAT),
        view_depth: g.image("view-depth", w, h, VIEW_DEPTH_FORMAT),
        geometric_normal: g.image("geometric-normal", w, h, GEOMETRIC_NORMAL_FORMAT),
        depth: g.image("depth-buffer", w, h, DEPTH_FORMAT),
        surface: sky_triangles.map(|_| g.image("surface", w, h, SURFACE_FORMAT)),
    };
    let mut constants = constants(scene);
    if let Some((first, end)) = virtual_triangles {
        constants.virtual_triangles = [first, end];
    }
    let (normal, albedo, view_depth, geometric, depth) =
        (gb.normal, gb.albedo, gb.view_depth, gb.geometric_normal, gb.depth);
    let (vb, ib, faces, count) = (geo.vertices, geo.indices, geo.face_normals, geo.index_count);
    let mut pass = g
        .pass("gbuffer", Effect::Surfaces)
        .reads(vb, Access::VertexBuffer)
        .reads(ib, Access::IndexBuffer)
        .reads(faces, Access::FragmentStorageRead)
        .writes(normal, Access::ColorAttachmentWrite)
        .writes(albedo, Access::ColorAttachmentWrite)
        .writes(view_depth, Access::ColorAttachmentWrite)
        .writes(geometric, Access::ColorAttachmentWrite)
        .writes(depth, Access::DepthAttachmentCleared);
    let surface = gb.surface.zip(sky_triangles);
    if let Some((image, triangles)) = surface {
        pass = pass.reads(triangles, Access::FragmentStorageRead).writes(image, Access::ColorAttachmentWrite);
    }
    let materials = geo.materials;
    if let Some(m) = materials {
        pass = m.read_by(pass, Access::FragmentStorageRead, true);
    }
    use shaders::{GBUFFER_FRAG, GBUFFER_SURFACE_FRAG, GBUFFER_SURFACE_TEXTURED_FRAG, GBUFFER_TEXTURED_FRAG};
    let pipeline = pipes.and_then(|p| {
        let (name, fragment, formats) = match (surface.is_some(), materials.is_some()) {
            (true, false) => ("gbuffer-surface", GBUFFER_SURFACE_FRAG, &FORMATS[..]),
            (true, true) => ("gbuffer-surface-textured", GBUFFER_SURFACE_TEXTURED_FRAG, &FORMATS[..]),
            (false, false) => ("gbuffer", GBUFFER_FRAG, &FORMATS[..4]),
            (false, true) => ("gbuffer-textured", GBUFFER_TEXTURED_FRAG, &FORMATS[..4]),
        };
        p.graphics(name, shaders::GBUFFER_VERT, Some(fragment), &desc(formats))
    });
    let Some(pipeline) = pipeline else { return gb };
    pass.record(move |ctx| {
        let extent = vk::Extent2D { width: w, height: h };
        let clear = vk::ClearValue { color: vk::ClearColorValue { float32: [0.0; 4] } };
        let colour = |id| {
            vk::RenderingAttachmentInfo::default()
                .image_view(ctx.image(id).view)
                .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
                .load_op(vk::AttachmentLoadOp::CLEAR)
                .store_op(vk::AttachmentStoreOp::STORE)
                .clear_value(clear)
        };
        let mut colours = vec![colour(normal), colour(albedo), colour(view_depth), colour(geometric)];
        if let Some((image, _)) = surface {
            colours.push(colour(image));
        }
        // Reversed Z: clear to 0 (infinitely far), keep the greater depth. The stencil is
        // cleared to 0 for shadow volumes; both are kept for the passes after this one.
        let depth_attachment = vk::RenderingAttachmentInfo::default()
            .image_view(ctx.image(depth).view)
            .image_layout(vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::STORE)
            .clear_value(vk::ClearValue { depth_stencil: vk::ClearDepthStencilValue { depth: 0.0, stencil: 0 } });
        let info = vk::RenderingInfo::default()
            .render_area(extent.into())
            .layer_count(1)
            .color_attachments(&colours)
            .depth_attachment(&depth_attachment)
            .stencil_attachment(&depth_attachment);
        let buffers = (ctx.buffer(vb), ctx.buffer(ib));
        ctx.begin_rendering(&info, extent);
        let mut bindings = vec![(0, ctx.storage(faces))];
        if let Some((_, triangles)) = surface {
            bindings.push((1, ctx.storage(triangles)));
        }
        if let Some(m) = materials {
            bindings.extend(m.tables(ctx, MATERIAL_BINDING));
            bindings.push((TEXEL_DENSITY_BINDING, ctx.storage(m.texel_density)));
        }
        ctx.draw_all_and_end_rendering(&pipeline, &bindings, &constants, buffers, count);
    });
    gb
}
