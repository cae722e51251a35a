//! The GPU renderer: builds the frame graph from the scene each frame (one file per pass),
//! compiles it, binds physical resources and records it. See `executor` for the frame loop.

pub mod context;
mod executor;
pub mod gbuffer;
pub mod image_pass;
pub mod lighting;
pub mod readback;
pub mod shadows;
pub mod sky;

use std::sync::Arc;

use crate::gpu::memory::Buffer;
use crate::gpu::pipeline::{GraphicsDesc, Pipeline};
use crate::gpu::{shaders, Device, GpuError};
use crate::graph::{CompiledGraph, Effect, EffectPolicy, GraphBuilder};
use crate::scene::{Aov, Scene, Vertex};

use context::RecordCtx;
pub use executor::FrameContext;
use readback::{Readback, ReadbackKind};

pub struct Pipelines {
    pub gbuffer: Pipeline,
    pub sky_background: Arc<Pipeline>,
    pub sky_sh: Arc<Pipeline>,
    pub ambient_light: Arc<Pipeline>,
    pub sun_shading: Arc<Pipeline>,
    pub tonemap: Arc<Pipeline>,
    pub visibility_facing: Arc<Pipeline>,
}

impl Pipelines {
    pub fn new(device: &Arc<Device>) -> Result<Self, GpuError> {
        let compute = |name, spirv| Pipeline::compute(device, name, spirv).map(Arc::new);
        Ok(Self {
            gbuffer: Pipeline::graphics(
                device,
                "gbuffer",
                shaders::GBUFFER_VERT,
                shaders::GBUFFER_FRAG,
                &GraphicsDesc {
                    colour_formats: &[
                        gbuffer::NORMAL_FORMAT,
                        gbuffer::ALBEDO_FORMAT,
                        gbuffer::VIEW_DEPTH_FORMAT,
                        gbuffer::GEOMETRIC_NORMAL_FORMAT,
                    ],
                    depth_format: Some(gbuffer::DEPTH_FORMAT),
                    depth_compare: ash::vk::CompareOp::GREATER,
                    depth_write: true,
                    stencil: None,
                    cull_mode: ash::vk::CullModeFlags::NONE,
                    vertex_stride: std::mem::size_of::<Vertex>() as u32,
                },
            )?,
            sky_background: compute("sky-background", shaders::SKY_BACKGROUND_COMP)?,
            sky_sh: compute("sky-sh", shaders::SKY_SH_COMP)?,
            ambient_light: compute("ambient-light", shaders::AMBIENT_LIGHT_COMP)?,
            sun_shading: compute("sun-shading", shaders::SUN_SHADING_COMP)?,
            tonemap: compute("tonemap", shaders::TONEMAP_COMP)?,
            visibility_facing: compute("visibility-facing", shaders::SHADOWS_VISIBILITY_FACING_COMP)?,
        })
    }
}

/// The effects this scene calls for, and why the others are left out.
pub fn effect_policy(scene: &Scene) -> EffectPolicy {
    let mut policy = EffectPolicy::default();
    let elevation = scene.lighting.sun.apparent_elevation_deg();
    if !scene.lighting.sun_above_horizon() {
        let reason = format!("sun {:.1} deg below the horizon", -elevation);
        policy.disable(Effect::SunShading, reason.clone());
        policy.disable(Effect::Shadows, reason);
    }
    shadows::policy(scene, &mut policy);
    policy
}

/// Buffers the renderer owns for the scene's lifetime and imports into every frame's graph.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum SceneBuffer {
    Vertices,
    Indices,
    FaceNormals,
}

/// A graph and what the executor needs to bind and read it back.
pub struct FrameGraph {
    pub graph: GraphBuilder<RecordCtx>,
    pub readbacks: Vec<Readback>,
    /// Imported buffers the executor fills from the host before the frame runs.
    pub uploads: Vec<(crate::graph::ResourceId, Vec<u8>)>,
    /// The renderer's scene buffers, by the id each has in this graph.
    pub imports: Vec<(crate::graph::ResourceId, SceneBuffer)>,
}

/// Declares this frame's passes. With `pipes == None` the passes are declared but record
/// nothing: enough to compile, explain and test the graph without a device.
pub fn build_frame_graph(scene: &Scene, aovs: &[Aov], pipes: Option<&Arc<Pipelines>>) -> FrameGraph {
    let mut g = GraphBuilder::<RecordCtx>::default();
    let geo = &scene.geometry;
    let geometry = gbuffer::GeometryIds {
        vertices: g.import_buffer("vertices", std::mem::size_of_val(geo.vertices.as_slice()) as u64),
        indices: g.import_buffer("indices", std::mem::size_of_val(geo.indices.as_slice()) as u64),
        face_normals: g.import_buffer("face-normals", std::mem::size_of_val(geo.face_normals.as_slice()) as u64),
        index_count: geo.indices.len() as u32,
    };
    let mut imports = vec![
        (geometry.vertices, SceneBuffer::Vertices),
        (geometry.indices, SceneBuffer::Indices),
        (geometry.face_normals, SceneBuffer::FaceNormals),
    ];
    let gb = gbuffer::add(&mut g, scene, pipes, &geometry);
    let visibility = shadows::add(&mut g, scene, pipes, &gb);
    let (hdr, sky, sky_params) = lighting::add(&mut g, scene, pipes, &gb, visibility);
    let uploads = vec![(sky.params, bytemuck::bytes_of(&sky_params).to_vec())];
    let ldr = lighting::add_tonemap(&mut g, scene, pipes, hdr);
    let mut readbacks = vec![
        readback::add(&mut g, ReadbackKind::Hdr, hdr),
        readback::add(&mut g, ReadbackKind::Ldr, ldr),
        // 144 bytes: always read back so the frame reports the sky light it used.
        readback::add_buffer(&mut g, ReadbackKind::SkySh, sky.sh, sky::SH_BYTES),
    ];
    for &aov in aovs {
        let image = match aov {
            Aov::Depth => gb.view_depth,
            Aov::Normal => gb.normal,
            Aov::Albedo => gb.albedo,
            Aov::Visibility => visibility,
        };
        readbacks.push(readback::add(&mut g, ReadbackKind::Aov(aov), image));
    }
    imports.sort();
    FrameGraph { graph: g, readbacks, uploads, imports }
}

/// Compiles the scene's graph without a device: what `--explain` prints.
pub fn compile_for_explain(scene: &Scene, aovs: &[Aov]) -> CompiledGraph<RecordCtx> {
    build_frame_graph(scene, aovs, None).graph.compile(&effect_policy(scene))
}

pub struct GpuRenderer {
    pub device: Arc<Device>,
    pipes: Arc<Pipelines>,
    scene_buffers: std::collections::BTreeMap<SceneBuffer, Buffer>,
    frames: Vec<FrameContext>,
    frame_number: u32,
}

/// Two frames in flight: the CPU builds and records one while the GPU runs the other.
pub const FRAMES_IN_FLIGHT: usize = 2;

impl GpuRenderer {
    pub fn new(device: Arc<Device>, scene: &Scene) -> Result<Self, GpuError> {
        let pipes = Arc::new(Pipelines::new(&device)?);
        let geo = &scene.geometry;
        use ash::vk::BufferUsageFlags as U;
        let mut scene_buffers = std::collections::BTreeMap::new();
        let mut upload = |which: SceneBuffer, name: &str, usage: U, bytes: &[u8]| -> Result<(), GpuError> {
            scene_buffers.insert(which, Buffer::with_data(&device, name, usage, bytes)?);
            Ok(())
        };
        upload(SceneBuffer::Vertices, "vertices", U::VERTEX_BUFFER, bytemuck::cast_slice(&geo.vertices))?;
        upload(SceneBuffer::Indices, "indices", U::INDEX_BUFFER, bytemuck::cast_slice(&geo.indices))?;
        upload(SceneBuffer::FaceNormals, "face-normals", U::STORAGE_BUFFER, bytemuck::cast_slice(&geo.face_normals))?;
        let frames = (0..FRAMES_IN_FLIGHT).map(|_| FrameContext::new(&device)).collect::<Result<_, _>>()?;
        Ok(Self { device, pipes, scene_buffers, frames, frame_number: 0 })
    }
}
