//! Radiosity caster culling's GPU passes (`mode = "radiosity-culled"`, `sky_light::radiosity::culling::twin`
//! is the CPU twin): the receiver mask of `sky_light.mask`, the senders that can light it,
//! and the list of sides the gathers run over (with its indirect dispatch). Every pass is
//! named `radiosity-culling-*`, so the profile shows what the mask costs.

pub mod twin;

use std::sync::Arc;

use bytemuck::{Pod, Zeroable};

use crate::gpu::shaders;
use crate::graph::{Access, Effect, GraphBuilder, ResourceId};
use crate::renderer::frame::compute_pass::{self, Dispatch};
use crate::renderer::frame::context::RecordCtx;
use crate::renderer::frame::pipeline_cache::PipelineCache;
use crate::renderer::frame::readback::{self, ReadInto};
use crate::renderer::sky_light::radiosity::culling::twin::{CullingView, BOUND_SLOTS};
use crate::renderer::sky_light::radiosity::RadiosityIds;
use crate::renderer::sky_light::SkyLightIds;
use crate::scene::description::CullingMask;
use crate::scene::Scene;

/// Mirrors the push constants of `src/renderer/sky_light/radiosity/culling/receivers.comp`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct CullingReceiversConstants {
    pub planes: [[f32; 4]; 5],
    /// xyz: the camera.
    pub eye: [f32; 4],
    /// x: elements per side, y: triangles.
    pub counts: [u32; 4],
}

/// Mirrors the push constants of `src/renderer/sky_light/radiosity/culling/receivers_fragment.comp`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct CullingFragmentConstants {
    /// Width, height; z: elements per side.
    pub size: [u32; 4],
}

/// Mirrors the push constants of the per-side culling passes (receiver bounds, senders,
/// compaction).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct CullingSidesConstants {
    /// x: elements per side, y: rays per element side (the link senders).
    pub counts: [u32; 4],
}

/// Mirrors the push constants of `src/renderer/sky_light/radiosity/culling/gather_args.comp`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct CullingArgsConstants {
    /// x: most work groups in x.
    pub limits: [u32; 4],
}

/// What the culling reads from the rest of the solve.
pub struct CullingIds {
    pub sources: ResourceId,
    pub state: ResourceId,
    pub surface: Option<ResourceId>,
}

/// The list of sides that gather and its dispatch arguments.
pub struct CulledList {
    pub list: ResourceId,
    pub args: ResourceId,
    /// The flags per side (tests read them back).
    pub flags: ResourceId,
}

/// Caster culling's flags per element side (tests).
pub fn read_flags() -> ReadInto {
    readback::into(|_, bytes, _, frame| {
        frame.culling_flags = Some(bytemuck::pod_collect_to_vec(bytes));
        Ok(())
    })
}

pub fn add(
    g: &mut GraphBuilder<RecordCtx>,
    scene: &Scene,
    pipes: Option<&Arc<PipelineCache>>,
    ids: &SkyLightIds,
    r: &RadiosityIds,
    inputs: &CullingIds,
    uploads: &mut Vec<(ResourceId, Vec<u8>)>,
) -> CulledList {
    let pipeline = |name: &str, shader| pipes.and_then(|p| p.compute(name, shader));
    let count = ids.element_count;
    let sides = 2 * count as u64;
    let mask = scene.file.sky_light.mask;
    let flags = g.buffer("radiosity-culling-flags", (sides * 4).max(16));
    compute_pass::add_clear(g, "radiosity-culling-flags-clear", Effect::SkyOcclusion, flags);
    let geo = &scene.geometry;
    let triangles = (geo.indices.len() / 3) as u32;
    let cam = &scene.camera;
    let view = CullingView::new(&cam.frustum(), cam.position);
    let receivers = CullingReceiversConstants {
        planes: view.planes,
        eye: view.eye.extend(0.0).to_array(),
        counts: [count, triangles, 0, 0],
    };
    let note = format!("mask {}", mask.name());
    match mask {
        CullingMask::Bv | CullingMask::Geometry => {
            let bounds: Vec<[f32; 4]> = geo
                .objects
                .iter()
                .flat_map(|o| {
                    let (lo, hi) = geo.object_bounds(o);
                    [lo.extend(0.0).to_array(), hi.extend(0.0).to_array()]
                })
                .collect();
            let object_bounds = g.import_buffer("radiosity-culling-object-bounds", (bounds.len() as u64 * 16).max(16));
            let mut bytes = bytemuck::cast_slice(&bounds).to_vec();
            bytes.resize(bytes.len().max(16), 0);
            uploads.push((object_bounds, bytes));
            let (name, pipeline) = if mask == CullingMask::Bv {
                (
                    "radiosity-culling-receivers-bv",
                    pipeline("radiosity-culling-receivers-bv", shaders::SKY_LIGHT_RADIOSITY_CULLING_RECEIVERS_BV_COMP),
                )
            } else {
                (
                    "radiosity-culling-receivers-geometry",
                    pipeline(
                        "radiosity-culling-receivers-geometry",
                        shaders::SKY_LIGHT_RADIOSITY_CULLING_RECEIVERS_COMP,
                    ),
                )
            };
            compute_pass::add_with(
                g,
                name,
                Effect::SkyOcclusion,
                pipeline,
                &[
                    (ids.triangles, Access::ComputeRead),
                    (ids.face_normals, Access::ComputeRead),
                    (object_bounds, Access::ComputeRead),
                    (flags, Access::ComputeReadWrite),
                ],
                receivers,
                Dispatch::Linear(triangles as u64),
                |p| p.note(note.clone()),
            );
        }
        CullingMask::Fragment | CullingMask::Cafrag => {
            let surface = inputs.surface.expect("the G-buffer has its surface attachment with the sky light");
            let (w, h) = (cam.width, cam.height);
            compute_pass::add_with(
                g,
                "radiosity-culling-receivers-fragment",
                Effect::SkyOcclusion,
                pipeline(
                    "radiosity-culling-receivers-fragment",
                    shaders::SKY_LIGHT_RADIOSITY_CULLING_RECEIVERS_FRAGMENT_COMP,
                ),
                &[
                    (surface, Access::ComputeRead),
                    (ids.triangles, Access::ComputeRead),
                    (flags, Access::ComputeReadWrite),
                ],
                CullingFragmentConstants { size: [w, h, count, 0] },
                Dispatch::Grid(w, h),
                |p| p.note(note.clone()),
            );
        }
    }
    let per_side = CullingSidesConstants { counts: [count, r.rays, 0, 0] };
    if mask == CullingMask::Cafrag {
        compute_pass::add(
            g,
            "radiosity-culling-senders-links",
            Effect::SkyOcclusion,
            pipeline("radiosity-culling-senders-links", shaders::SKY_LIGHT_RADIOSITY_CULLING_SENDERS_LINKS_COMP),
            &[(r.links, Access::ComputeRead), (ids.triangles, Access::ComputeRead), (flags, Access::ComputeReadWrite)],
            per_side,
            Dispatch::Linear(sides),
        );
    } else {
        let bounds = g.buffer("radiosity-culling-receiver-bounds", BOUND_SLOTS as u64 * 6 * 4);
        compute_pass::add_clear(g, "radiosity-culling-receiver-bounds-clear", Effect::SkyOcclusion, bounds);
        compute_pass::add(
            g,
            "radiosity-culling-receiver-bounds",
            Effect::SkyOcclusion,
            pipeline("radiosity-culling-receiver-bounds", shaders::SKY_LIGHT_RADIOSITY_CULLING_RECEIVER_BOUNDS_COMP),
            &[
                (ids.elements, Access::ComputeRead),
                (r.element_objects, Access::ComputeRead),
                (flags, Access::ComputeRead),
                (bounds, Access::ComputeReadWrite),
            ],
            per_side,
            Dispatch::Linear(sides),
        );
        compute_pass::add(
            g,
            "radiosity-culling-senders-bounds",
            Effect::SkyOcclusion,
            pipeline("radiosity-culling-senders-bounds", shaders::SKY_LIGHT_RADIOSITY_CULLING_SENDERS_BOUNDS_COMP),
            &[(ids.elements, Access::ComputeRead), (bounds, Access::ComputeRead), (flags, Access::ComputeReadWrite)],
            per_side,
            Dispatch::Linear(sides),
        );
    }
    let list = g.buffer("radiosity-culling-list", (sides + 1) * 4);
    compute_pass::add_clear(g, "radiosity-culling-list-clear", Effect::SkyOcclusion, list);
    compute_pass::add(
        g,
        "radiosity-culling-compact",
        Effect::SkyOcclusion,
        pipeline("radiosity-culling-compact", shaders::SKY_LIGHT_RADIOSITY_CULLING_COMPACT_COMP),
        &[
            (flags, Access::ComputeRead),
            (r.materials, Access::ComputeRead),
            (inputs.sources, Access::ComputeRead),
            // Partial writes (the culled sides): read-write keeps what the others hold.
            (r.radiance[0], Access::ComputeReadWrite),
            (r.radiance[1], Access::ComputeReadWrite),
            (r.bounce, Access::ComputeReadWrite),
            (list, Access::ComputeReadWrite),
            (inputs.state, Access::ComputeReadWrite),
        ],
        per_side,
        Dispatch::Linear(sides),
    );
    let args = g.buffer("radiosity-culling-gather-args", 16);
    compute_pass::add(
        g,
        "radiosity-culling-gather-args",
        Effect::SkyOcclusion,
        pipeline("radiosity-culling-gather-args", shaders::SKY_LIGHT_RADIOSITY_CULLING_GATHER_ARGS_COMP),
        &[(list, Access::ComputeRead), (args, Access::ComputeWrite)],
        CullingArgsConstants { limits: [compute_pass::max_groups_x(), 0, 0, 0] },
        Dispatch::Linear(1),
    );
    CulledList { list, args, flags }
}
