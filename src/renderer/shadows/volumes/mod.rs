//! `volumes`: exact sun shadows from stencil shadow volumes whose costly steps run in compute.
//!
//! 1. `volume-cull`: per caster, is its swept bounding box needed (view frustum, receivers in
//!    view), how far to extrude it (clamped at the receivers' bounds), depth-pass or depth-fail.
//! 2. `silhouettes` (per edge) or `silhouette-facing` + `silhouette-triangle-edges` (per
//!    triangle): the silhouette records with their multiplicities, appended through an atomic
//!    counter.
//! 3. `volume-extrude-args`, `volume-extrude`: the side quads, through an indirect dispatch.
//! 4. `volume-caps`: near caps (depth-fail casters) and dark caps (clamped casters).
//! 5. `volume-draw-args`, `volume-stencil`: indirect draws into the G-buffer's stencil with
//!    two-sided increment/decrement-and-wrap, against its depth.
//! 6. `stencil-readout`, `volume-resolve`: stencil to the `visibility` image.
//!
//! The CPU twins of every step are in `crate::renderer::shadows::volumes::twin`; the frame's counters are read back so
//! a run reports edges tested, silhouettes found and what was drawn.

pub mod stencil;
pub mod twin;

use std::sync::Arc;

use ash::vk;
use bytemuck::{Pod, Zeroable};
use glam::Vec3;

use crate::gpu::{shaders, GpuError};
use crate::graph::{Access, Effect, GraphBuilder, ResourceId};
use crate::renderer::frame::compute_pass::{self, Dispatch};
use crate::renderer::frame::context::RecordCtx;
use crate::renderer::frame::persistent::{usage, Imports, PersistentBuffer};
use crate::renderer::frame::pipeline_cache::PipelineCache;
use crate::renderer::frame::readback::{self, ReadInto, Readback};
use crate::renderer::gbuffer::Gbuffer;
use crate::renderer::shadows::facing;
use crate::renderer::shadows::volumes::twin::volume_mesh;
use crate::renderer::shadows::volumes::twin::{classify, CasterMode, FrameVolumes, VolumeMesh};
use crate::renderer::sky::NoConstants;
use crate::scene::{Scene, SilhouetteMethod};

/// Mirrors `VolumeFrame` in `src/renderer/shadows/volumes/volumes.glsl`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct VolumeFrameParams {
    pub to_sun: [f32; 4],
    pub planes: [[f32; 4]; 5],
    pub receivers_lo: [f32; 4],
    pub receivers_hi: [f32; 4],
    pub near_lo: [f32; 4],
    pub near_hi: [f32; 4],
    pub view_lo: [f32; 4],
    pub view_hi: [f32; 4],
    /// Casters, edge records, triangles, flags (bit 0: clamped; bits 1-2: forced mode).
    pub sizes: [u32; 4],
    /// Quads, cap triangles per list.
    pub capacity: [u32; 4],
}

/// Mirrors `Caster` in `src/renderer/shadows/volumes/volumes.glsl`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct CasterInfo {
    pub lo: [f32; 4],
    pub hi: [f32; 4],
    /// Closed (1/0), first edge record, edge records, triangles.
    pub info: [u32; 4],
}

/// The frame's counters, as `src/renderer/shadows/volumes/volumes.glsl` numbers them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Counter {
    Silhouettes = 0,
    EdgesTested = 1,
    DepthPassQuads = 2,
    DepthFailQuads = 3,
    NearCaps = 4,
    DarkCapsPass = 5,
    DarkCapsFail = 6,
    Culled = 7,
    CastersPass = 8,
    CastersFail = 9,
    Overflow = 10,
}

pub const COUNTERS: usize = 16;
const COUNTER_BYTES: u64 = (COUNTERS * 4) as u64;
/// `VkDrawIndirectCommand` x 2 then `VkDrawIndexedIndirectCommand` x 3 (volume_draw_args.comp).
const DRAW_ARGS_BYTES: u64 = 23 * 4;
/// One side quad: six homogeneous vertices.
const QUAD_BYTES: u64 = 6 * 16;

use crate::renderer;
use crate::renderer::frame::images;
pub use twin::VolumeStats;

/// The counters as the GPU writes them (`Counter`'s order).
impl VolumeStats {
    pub fn from_counters(c: &[u32]) -> Self {
        let at = |k: Counter| c.get(k as usize).copied().unwrap_or(0);
        VolumeStats {
            edges_tested: at(Counter::EdgesTested),
            silhouettes: at(Counter::Silhouettes),
            depth_pass_quads: at(Counter::DepthPassQuads),
            depth_fail_quads: at(Counter::DepthFailQuads),
            near_cap_triangles: at(Counter::NearCaps),
            dark_cap_triangles: at(Counter::DarkCapsPass) + at(Counter::DarkCapsFail),
            casters_culled: at(Counter::Culled),
            casters_depth_pass: at(Counter::CastersPass),
            casters_depth_fail: at(Counter::CastersFail),
            overflowed: at(Counter::Overflow) != 0,
        }
    }
}

/// The casters' static buffers, uploaded once with the scene: the welded positions (also a
/// vertex buffer for the caps), triangles, edges, each edge's caster, the casters' bounds and
/// (per-triangle silhouettes) each triangle's edges.
const STORAGE: vk::BufferUsageFlags = vk::BufferUsageFlags::STORAGE_BUFFER;
pub const POSITIONS: PersistentBuffer = PersistentBuffer {
    name: "volume-positions",
    usage: usage(&[STORAGE, vk::BufferUsageFlags::VERTEX_BUFFER]),
    contents: |s| bytemuck::cast_slice(&volume_mesh(s).positions).to_vec(),
};
pub const TRIANGLES: PersistentBuffer = PersistentBuffer {
    name: "volume-triangles",
    usage: STORAGE,
    contents: |s| bytemuck::cast_slice(&volume_mesh(s).triangles).to_vec(),
};
pub const EDGES: PersistentBuffer = PersistentBuffer {
    name: "volume-edges",
    usage: STORAGE,
    contents: |s| bytemuck::cast_slice(&volume_mesh(s).edges).to_vec(),
};
pub const TRIANGLE_EDGES: PersistentBuffer = PersistentBuffer {
    name: "volume-triangle-edges",
    usage: STORAGE,
    contents: |s| bytemuck::cast_slice(&volume_mesh(s).triangle_edges).to_vec(),
};
pub const EDGE_CASTER: PersistentBuffer = PersistentBuffer {
    name: "volume-edge-caster",
    usage: STORAGE,
    contents: |s| bytemuck::cast_slice(&volume_mesh(s).edge_caster).to_vec(),
};
pub const CASTERS: PersistentBuffer = PersistentBuffer {
    name: "volume-casters",
    usage: STORAGE,
    contents: |s| bytemuck::cast_slice(&caster_infos(&volume_mesh(s))).to_vec(),
};

fn caster_infos(mesh: &VolumeMesh) -> Vec<CasterInfo> {
    mesh.casters
        .iter()
        .map(|c| CasterInfo {
            lo: c.lo.extend(0.0).to_array(),
            hi: c.hi.extend(0.0).to_array(),
            info: [c.closed() as u32, c.first_edge, c.edge_count, c.triangle_count],
        })
        .collect()
}

/// The list capacities: side quads (one per record of a closed caster, two per record of an
/// open one: |m| <= 2 per record) and cap triangles, each held to what one storage buffer of
/// the device can address. A frame that needs more fails with the figures, never draws wrong.
pub fn capacities(mesh: &VolumeMesh, max_storage_range: u64) -> (u32, u32) {
    let quads: u64 = mesh.casters.iter().map(|c| c.edge_count as u64 * if c.closed() { 1 } else { 2 }).sum();
    let quads = quads.min(max_storage_range / QUAD_BYTES).max(1);
    let caps = (mesh.triangles.len() as u64).min(max_storage_range / 12).max(1);
    (quads as u32, caps as u32)
}

/// The counters as `VolumeStats`; lists that overflowed their buffers fail the frame.
fn read_counters() -> ReadInto {
    readback::into(|_, bytes, _, frame| {
        let counters: Vec<u32> = bytemuck::pod_collect_to_vec(bytes);
        let stats = VolumeStats::from_counters(&counters);
        if stats.overflowed {
            return Err(GpuError::Limit {
                what: format!(
                    "shadow volumes: {} side quads and {} cap triangles this frame",
                    stats.depth_pass_quads + stats.depth_fail_quads,
                    stats.near_cap_triangles.max(stats.dark_cap_triangles)
                ),
                value: (stats.depth_pass_quads + stats.depth_fail_quads) as u64,
                limit: 0,
                limit_name: "the lists one storage buffer holds (maxStorageBufferRange)",
            });
        }
        frame.volume_stats = Some(stats);
        keep_written_silhouettes(frame);
        Ok(())
    })
}

/// The silhouette records (edge, multiplicity) in the GPU's append order (tests).
fn read_silhouettes() -> ReadInto {
    readback::into(|_, bytes, _, frame| {
        let words: Vec<u32> = bytemuck::pod_collect_to_vec(bytes);
        frame.silhouettes = Some(words.chunks_exact(2).map(|p| (p[0], p[1] as i32)).collect());
        keep_written_silhouettes(frame);
        Ok(())
    })
}

/// The silhouette buffer holds as many records as the counters say were written (whichever
/// of the two readbacks is read last cuts it).
fn keep_written_silhouettes(frame: &mut images::FrameImages) {
    if let (Some(s), Some(stats)) = (frame.silhouettes.as_mut(), frame.volume_stats) {
        s.truncate(stats.silhouettes as usize);
    }
}

/// This frame's parameters for the GPU and the same for the CPU twin.
pub fn frame_params(scene: &Scene, mesh: &VolumeMesh, capacity: (u32, u32)) -> (VolumeFrameParams, FrameVolumes) {
    let f = twin::frame_volumes(scene);
    let (to_sun, clamp) = (f.to_sun, f.clamp);
    // sizes.w: bit 0 clamps; bits 1-2 force a counting mode (the CasterMode code).
    let flags = clamp as u32 | f.force.map_or(0, |m| (m as u32) << 1);
    let v4 = |v: Vec3| v.extend(0.0).to_array();
    let params = VolumeFrameParams {
        to_sun: v4(to_sun),
        planes: f.planes.map(|(n, d)| n.extend(d).to_array()),
        receivers_lo: v4(f.receivers_lo),
        receivers_hi: v4(f.receivers_hi),
        near_lo: v4(f.near_lo),
        near_hi: v4(f.near_hi),
        view_lo: v4(f.view_lo),
        view_hi: v4(f.view_hi),
        sizes: [mesh.casters.len() as u32, mesh.edges.len() as u32, mesh.triangles.len() as u32, flags],
        capacity: [capacity.0, capacity.1, 0, 0],
    };
    (params, f)
}

/// What `add` hands back for the executor: the per-frame upload and the counters' readback.
pub struct VolumePlan {
    pub upload: (ResourceId, Vec<u8>),
    pub readbacks: Vec<Readback>,
}

/// Declares the technique's passes writing `visibility`. The scene buffers it imports are
/// pushed onto `imports`.
pub fn add(
    g: &mut GraphBuilder<RecordCtx>,
    scene: &Scene,
    pipes: Option<&Arc<PipelineCache>>,
    gb: &Gbuffer,
    visibility: ResourceId,
    imports: &mut Imports,
    captures: renderer::Captures,
) -> VolumePlan {
    let mesh = twin::volume_mesh(scene);
    // The device's `maxStorageBufferRange`: the most any one list may hold.
    let range = pipes.map_or(128 << 20, |p| p.device.info.max_storage_buffer_range as u64);
    let capacity = capacities(&mesh, range);
    let (params, frame) = frame_params(scene, &mesh, capacity);
    let (w, h) = (scene.camera.width, scene.camera.height);
    let per_triangle = scene.file.shadows.silhouette == SilhouetteMethod::PerTriangle;

    let mut import = |buffer: PersistentBuffer, bytes: usize| buffer.import(g, bytes as u64, imports);
    let positions = import(POSITIONS, mesh.positions.len() * 16);
    let triangles = import(TRIANGLES, mesh.triangles.len() * 16);
    let edges = import(EDGES, mesh.edges.len() * 16);
    let edge_caster = import(EDGE_CASTER, mesh.edge_caster.len() * 4);
    let casters = import(CASTERS, mesh.casters.len() * 48);
    let triangle_edges = per_triangle.then(|| import(TRIANGLE_EDGES, mesh.triangle_edges.len() * 16));

    let frame_buf = g.import_buffer("volume-frame", std::mem::size_of::<VolumeFrameParams>() as u64);
    let states = g.buffer("caster-states", (mesh.casters.len().max(1) * 16) as u64);
    let counters = g.buffer("volume-counters", COUNTER_BYTES);
    let silhouettes = g.buffer("silhouettes", (mesh.edges.len().max(1) * 8) as u64);
    let dispatch_args = g.buffer("volume-dispatch-args", 16);
    let quads = g.buffer("volume-quads", capacity.0 as u64 * QUAD_BYTES);
    let near_caps = g.buffer("near-caps", capacity.1 as u64 * 12);
    let dark_caps = g.buffer("dark-caps", capacity.1 as u64 * 12);
    let draw_args = g.buffer("volume-draw-args", DRAW_ARGS_BYTES);
    let stencil_values = g.buffer("stencil-values", (w as u64 * h as u64).div_ceil(4) * 4);

    use Access::{ComputeRead as R, ComputeReadWrite as RW, ComputeWrite as W};
    let pipe = |name: &str, shader| pipes.and_then(|p| p.compute(name, shader));
    compute_pass::add_clear(g, "volume-reset", Effect::Shadows, counters);
    compute_pass::add(
        g,
        "volume-cull",
        Effect::Shadows,
        pipe("volume-cull", shaders::SHADOWS_VOLUMES_CULL_COMP),
        &[(frame_buf, R), (casters, R), (states, W), (counters, RW)],
        NoConstants,
        Dispatch::Linear(mesh.casters.len() as u64),
    );
    // The CPU twin's decision per caster, for --explain (the GPU makes the same one). Without
    // a device the graph is being explained: then also the fill clamping saves, which takes
    // the CPU twin's whole extrusion and is not worth doing every frame.
    let mut notes = caster_notes(&mesh, &frame);
    if pipes.is_none() {
        notes.push(fill_note(scene, &mesh));
    }
    if let Some(last) = g.passes.last_mut() {
        last.notes.extend(notes);
    }
    match triangle_edges {
        None => compute_pass::add(
            g,
            "silhouettes",
            Effect::Shadows,
            pipe("silhouettes", shaders::SHADOWS_VOLUMES_SILHOUETTE_EDGES_COMP),
            &[
                (frame_buf, R),
                (positions, R),
                (edges, R),
                (edge_caster, R),
                (casters, R),
                (states, R),
                (counters, RW),
                (silhouettes, W),
            ],
            NoConstants,
            Dispatch::Linear(mesh.edges.len() as u64),
        ),
        Some(triangle_edges) => {
            let facing = g.buffer("triangle-facing", (mesh.triangles.len().max(1) * 4) as u64);
            compute_pass::add(
                g,
                "silhouette-facing",
                Effect::Shadows,
                pipe("silhouette-facing", shaders::SHADOWS_VOLUMES_SILHOUETTE_FACING_COMP),
                &[(frame_buf, R), (positions, R), (triangles, R), (states, R), (facing, W)],
                NoConstants,
                Dispatch::Linear(mesh.triangles.len() as u64),
            );
            compute_pass::add(
                g,
                "silhouette-triangle-edges",
                Effect::Shadows,
                pipe("silhouette-triangle-edges", shaders::SHADOWS_VOLUMES_SILHOUETTE_TRIANGLE_EDGES_COMP),
                &[
                    (frame_buf, R),
                    (triangle_edges, R),
                    (edge_caster, R),
                    (casters, R),
                    (states, R),
                    (facing, R),
                    (counters, RW),
                    (silhouettes, W),
                ],
                NoConstants,
                Dispatch::Linear(mesh.triangle_edges.len() as u64),
            );
        }
    }
    compute_pass::add(
        g,
        "volume-extrude-args",
        Effect::Shadows,
        pipe("volume-extrude-args", shaders::SHADOWS_VOLUMES_EXTRUDE_ARGS_COMP),
        &[(frame_buf, R), (casters, R), (states, R), (counters, RW), (dispatch_args, W)],
        NoConstants,
        Dispatch::Linear(1),
    );
    compute_pass::add(
        g,
        "volume-extrude",
        Effect::Shadows,
        pipe("volume-extrude", shaders::SHADOWS_VOLUMES_EXTRUDE_COMP),
        &[
            (frame_buf, R),
            (positions, R),
            (edges, R),
            (edge_caster, R),
            (states, R),
            (silhouettes, R),
            (counters, RW),
            (quads, W),
        ],
        NoConstants,
        Dispatch::Indirect(dispatch_args),
    );
    compute_pass::add(
        g,
        "volume-caps",
        Effect::Shadows,
        pipe("volume-caps", shaders::SHADOWS_VOLUMES_CAPS_COMP),
        &[
            (frame_buf, R),
            (positions, R),
            (triangles, R),
            (casters, R),
            (states, R),
            (counters, RW),
            (near_caps, W),
            (dark_caps, W),
        ],
        NoConstants,
        Dispatch::Linear(mesh.triangles.len() as u64),
    );
    compute_pass::add(
        g,
        "volume-draw-args",
        Effect::Shadows,
        pipe("volume-draw-args", shaders::SHADOWS_VOLUMES_DRAW_ARGS_COMP),
        &[(frame_buf, R), (counters, RW), (draw_args, W)],
        NoConstants,
        Dispatch::Linear(1),
    );
    let lists = stencil::Lists { quads, positions, near_caps, dark_caps, states, draw_args };
    stencil::add_draws(g, scene, pipes, gb.depth, lists);
    stencil::add_readout(g, scene, gb.depth, stencil_values);
    let resolve = stencil::VolumeResolveConstants { sun_direction: facing::sun_constant(scene), size: [w, h, 0, 0] };
    compute_pass::add(
        g,
        "volume-resolve",
        Effect::Shadows,
        pipe("volume-resolve", shaders::SHADOWS_VOLUMES_RESOLVE_COMP),
        &[(gb.geometric_normal, R), (stencil_values, R), (visibility, W)],
        resolve,
        Dispatch::Grid(w, h),
    );
    let mut readbacks = vec![readback::add_buffer(g, "volume-counters", counters, COUNTER_BYTES, read_counters())];
    if captures.silhouettes {
        let bytes = (mesh.edges.len().max(1) * 8) as u64;
        readbacks.push(readback::add_buffer(g, "silhouettes", silhouettes, bytes, read_silhouettes()));
    }
    VolumePlan { upload: (frame_buf, bytemuck::bytes_of(&params).to_vec()), readbacks }
}

/// The stencil pass's fill (pixels rasterised, with overdraw) with the volumes clamped to the
/// receivers and extruded to infinity, from the CPU twin's geometry.
pub fn fill_note(scene: &Scene, mesh: &VolumeMesh) -> String {
    let fill = |clamp: bool| {
        let mut s = scene.clone();
        s.file.shadows.volume_clamp = clamp;
        let v = twin::cpu_frame(&s, mesh);
        twin::fill::covered_pixels(&v.geometry, mesh, &v.states, s.lighting.sun_direction.0, &s.camera)
    };
    let (clamped, infinite) = (fill(true), fill(false));
    let saved = if infinite > 0.0 { 100.0 * (1.0 - clamped / infinite) } else { 0.0 };
    format!(
        "fill: {:.0} px with volumes clamped to the receivers, {:.0} px extruded to infinity ({saved:.0}% saved; now {})",
        clamped,
        infinite,
        if scene.file.shadows.volume_clamp { "clamped" } else { "to infinity" }
    )
}

/// One line per caster: culled (and why), or counted by depth-pass or depth-fail (and why),
/// clamped or to infinity.
pub fn caster_notes(mesh: &VolumeMesh, frame: &FrameVolumes) -> Vec<String> {
    mesh.casters
        .iter()
        .map(|c| {
            let s = classify(c.lo, c.hi, frame);
            let how = match s.mode {
                CasterMode::Culled => "culled".to_string(),
                CasterMode::DepthPass => "depth-pass".to_string(),
                CasterMode::DepthFail => "depth-fail".to_string(),
            };
            let extent = match (s.mode, s.clamp.is_finite()) {
                (CasterMode::Culled, _) => String::new(),
                (_, true) if s.dark_caps => format!(", clamped at {:.1} m and closed by a dark cap", s.clamp),
                (_, true) => {
                    format!(", clamped at {:.1} m (open there: no eye-to-surface segment reaches it)", s.clamp)
                }
                (_, false) => ", to infinity".to_string(),
            };
            format!("caster '{}': {how}: {}{extent}", c.name, s.reason.text())
        })
        .collect()
}
