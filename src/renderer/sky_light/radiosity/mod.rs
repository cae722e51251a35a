//! Radiosity's GPU passes (`[sky_light] mode = "radiosity"` and `"radiosity-culled"`):
//! - `radiosity-links`: per element side, the surfaces its rays first meet; depends on the
//!   geometry alone, so later frames reuse it;
//! - `radiosity-sources`: each side's direct light (sun through a shadow ray, occluded sky);
//! - with culling, the receiver mask and the senders (`radiosity_culling`);
//! - `radiosity-gather-i` + `radiosity-residual-i`: Jacobi gathers, each followed by the sum
//!   of its residual into the solve's state, which stops the later gathers once converged.
//!
//! The solution (B, and the bounce G that shading reads) lives in buffers the renderer keeps,
//! so the solve goes on across frames: a frame of a longer run gathers
//! `iterations_per_frame` times, the last frame of a render (a still) until converged, and a
//! converged solve is reused until the sun, the sky or (culled) the view change; then it
//! restarts warm, from the last solution (`RadiosityProgress`).

pub mod culling;
pub mod twin;

use std::hash::{Hash, Hasher};
use std::sync::Arc;

use bytemuck::{Pod, Zeroable};

use crate::gpu::shaders;
use crate::graph::{Access, Effect, GraphBuilder, ResourceId};
use crate::renderer::frame::compute_pass::{self, Dispatch};
use crate::renderer::frame::context::RecordCtx;
use crate::renderer::frame::images;
use crate::renderer::frame::persistent::{zeros, PersistentBuffer};
use crate::renderer::frame::pipeline_cache::PipelineCache;
use crate::renderer::frame::readback::{self, ReadInto, Readback};
use crate::renderer::gbuffer::Gbuffer;
use crate::renderer::sky_light::twin::sky_geometry;
use crate::renderer::sky_light::SkyLightIds;
use crate::renderer::sky_light::KEPT;
use crate::scene::description::SkyLightMode;
use crate::scene::Scene;

/// Radiosity's scene buffers in a frame.
pub struct RadiosityIds {
    pub materials: ResourceId,
    pub bvh_ids: ResourceId,
    pub links: ResourceId,
    pub element_objects: ResourceId,
    /// B (two, for the Jacobi ping-pong) and the bounce G: kept across frames.
    pub radiance: [ResourceId; 2],
    pub bounce: ResourceId,
    pub rays: u32,
}

/// Mirrors the push constants of `src/renderer/sky_light/radiosity/links.comp`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct RadiosityLinksConstants {
    /// x: elements per side, y: rays per element side, z: the chunk's first ray, w: its rays
    /// (one dispatch a chunk, `compute_pass::RAYS_PER_CHUNK`).
    pub counts: [u32; 4],
}

/// Mirrors the push constants of `src/renderer/sky_light/radiosity/sources.comp`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct RadiositySourcesConstants {
    /// xyz: towards the sun; w: 1 when it is above the horizon.
    pub to_sun: [f32; 4],
    /// rgb: E_sun / π.
    pub sun_colour: [f32; 4],
    /// x: elements per side.
    pub counts: [u32; 4],
}

/// Mirrors the push constants of `src/renderer/sky_light/radiosity/gather.comp`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct RadiosityGatherConstants {
    /// x: elements per side, y: rays per element side.
    pub counts: [u32; 4],
}

/// Mirrors the push constants of `src/renderer/sky_light/radiosity/residual.comp`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct RadiosityResidualConstants {
    /// x: work-group partials to sum, y: the iteration.
    pub counts: [u32; 4],
    /// x: the tolerance.
    pub tolerance: [f32; 4],
}

/// Bytes of a link (`sky_light::radiosity::twin::Link`).
pub const LINK_BYTES: u64 = 16;

pub fn links_bytes(scene: &Scene) -> u64 {
    sides(scene) * scene.file.sky_light.bounce_rays as u64 * LINK_BYTES
}

fn sides(scene: &Scene) -> u64 {
    2 * crate::renderer::sky_light::twin::sky_geometry(scene).elements.count() as u64
}

/// Bytes of one per-side vec4 buffer (B, G).
pub fn side_buffer_bytes(scene: &Scene) -> u64 {
    (sides(scene) * 16).max(16)
}

/// The solve's state words (`RadiosityState` in the shaders): iterations run, converged,
/// culling's receivers, senders and gathered sides, 3 unused, then (residual, total) per
/// iteration.
pub const STATE_HEADER_WORDS: u64 = 8;

pub fn state_bytes(max_iterations: u32) -> u64 {
    (STATE_HEADER_WORDS + 2 * max_iterations as u64) * 4
}

/// How far the solve in the renderer's buffers has got, across frames.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RadiosityProgress {
    /// What the buffers were solved for (`solve_key`); None before the first solve.
    pub key: Option<u64>,
    /// Which of the two B buffers holds the latest B.
    pub latest: u8,
    /// Gathers scheduled for this key (those after convergence only carry B over).
    pub scheduled: u32,
    /// The frame that started this key's solve.
    pub since: u32,
    /// Iterations run for this key, from the frames that have retired.
    pub iterations: u32,
    /// The frame in which it converged, with the last residual / total.
    pub converged: Option<(u32, f32)>,
}

/// What one frame does with the solve.
#[derive(Debug, Clone, PartialEq)]
pub struct RadiosityPlan {
    pub key: u64,
    /// Gathers this frame (0: the solution is reused).
    pub gathers: u32,
    /// B starts from zero (no earlier solution for this geometry).
    pub fresh: bool,
    /// The buffer holding the latest B as the frame starts.
    pub latest: u8,
    pub reused: Option<String>,
}

/// What the solution depends on besides the geometry: the sun, the sky, the solve's settings
/// and, with culling, the view.
pub fn solve_key(scene: &Scene) -> u64 {
    let mut h = std::collections::hash_map::DefaultHasher::new();
    let l = &scene.lighting;
    let bits =
        |v: &[f32], h: &mut std::collections::hash_map::DefaultHasher| v.iter().for_each(|x| x.to_bits().hash(h));
    bits(&l.sun_direction.0.to_array(), &mut h);
    bits(&l.sun_colour.to_array(), &mut h);
    l.sun_above_horizon().hash(&mut h);
    for c in &l.sky_sh {
        bits(&c.as_vec3().to_array(), &mut h);
    }
    let s = &scene.file.sky_light;
    (s.mode.name(), s.mask.name(), s.bounce_rays, s.iterations, s.tolerance.to_bits()).hash(&mut h);
    if s.mode == SkyLightMode::RadiosityCulled {
        let c = &scene.camera;
        for v in [c.position, c.forward, c.right, c.up] {
            v.to_array().iter().for_each(|x| x.to_bits().hash(&mut h));
        }
        (c.fx.to_bits(), c.fy.to_bits(), c.cx.to_bits(), c.cy.to_bits(), c.near.to_bits(), c.width, c.height)
            .hash(&mut h);
    }
    h.finish()
}

/// This frame's share of the solve. `still`: the frame must show the converged solution (the
/// last frame of a render), so it may run every iteration left.
pub fn plan(scene: &Scene, progress: &RadiosityProgress, links_since: Option<u32>, still: bool) -> RadiosityPlan {
    let s = &scene.file.sky_light;
    let key = solve_key(scene);
    let fresh = links_since.is_none() || progress.key.is_none();
    let same = !fresh && progress.key == Some(key);
    let scheduled = if same { progress.scheduled } else { 0 };
    let left = s.iterations.saturating_sub(scheduled);
    let reused = if !same {
        None
    } else if let Some((frame, r)) = progress.converged {
        Some(format!(
            "converged in frame {frame} after {} iterations (change {r:.1e} of B); sun, sky{} unchanged since frame {}",
            progress.iterations,
            if s.mode == SkyLightMode::RadiosityCulled { ", view" } else { "" },
            progress.since
        ))
    } else if left == 0 {
        Some(format!("stopped at the iteration limit ({}) since frame {}", s.iterations, progress.since))
    } else {
        None
    };
    let gathers = match reused {
        Some(_) => 0,
        None if still => left,
        None => left.min(s.iterations_per_frame),
    };
    RadiosityPlan { key, gathers, fresh, latest: if fresh { 0 } else { progress.latest }, reused }
}

impl RadiosityProgress {
    /// After submitting a frame that followed `plan`.
    pub fn submitted(&mut self, plan: &RadiosityPlan, frame: u32) {
        if self.key != Some(plan.key) || plan.fresh {
            *self = RadiosityProgress { key: Some(plan.key), since: frame, ..Default::default() };
        }
        self.scheduled += plan.gathers;
        self.latest = ((plan.latest as u32 + plan.gathers) % 2) as u8;
    }

    /// After a frame solved for `key` retired with this state.
    pub fn retired(&mut self, key: u64, frame: u32, state: &RadiosityState) {
        if self.key != Some(key) || self.converged.is_some() {
            return;
        }
        self.iterations += state.iterations;
        if state.converged {
            let (r, t) = state.rows.last().copied().unwrap_or((0.0, 0.0));
            self.converged = Some((frame, if t > 0.0 { (r / t) as f32 } else { 0.0 }));
        }
    }
}

/// The solve's state a frame read back.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RadiosityState {
    pub iterations: u32,
    pub converged: bool,
    pub culling: Option<culling::twin::CullingCounts>,
    /// Per iteration run this frame: max|ΔB| and max|B| (luminance) over the sides that gather.
    pub rows: Vec<(f64, f64)>,
}

impl RadiosityState {
    pub fn parse(bytes: &[u8], culled: bool, sides: u32) -> Self {
        let words: Vec<u32> = bytemuck::pod_collect_to_vec(bytes);
        let h = STATE_HEADER_WORDS as usize;
        let iterations = words.first().copied().unwrap_or(0);
        let rows = (0..iterations as usize)
            .filter_map(|i| {
                let r = *words.get(h + 2 * i)?;
                let t = *words.get(h + 2 * i + 1)?;
                Some((f32::from_bits(r) as f64, f32::from_bits(t) as f64))
            })
            .collect();
        RadiosityState {
            iterations,
            converged: words.get(1).copied().unwrap_or(0) != 0,
            culling: culled.then(|| culling::twin::CullingCounts {
                receivers: words[2],
                senders: words[3],
                gathered: words[4],
                sides,
            }),
            rows,
        }
    }
}

/// What a state readback holds (the tag is the solve's key).
const STATE_READBACK: &str = "radiosity-state";

/// Reads the state of the solve `key` back with the frame.
pub fn state_readback(g: &mut GraphBuilder<RecordCtx>, scene: &Scene, state: ResourceId, key: u64) -> Readback {
    let bytes = state_bytes(scene.file.sky_light.iterations);
    readback::add_buffer(g, STATE_READBACK, state, bytes, read_state()).tagged(key)
}

/// A state readback's bytes, in this scene's mode and element count.
pub fn parse_state(bytes: &[u8], scene: &Scene) -> RadiosityState {
    let culled = scene.file.sky_light.mode == SkyLightMode::RadiosityCulled;
    RadiosityState::parse(bytes, culled, 2 * sky_geometry(scene).elements.count() as u32)
}

/// The solve's state as the frame reports it: residuals and totals per iteration, whether it
/// converged, and caster culling's counts.
fn read_state() -> ReadInto {
    readback::into(|_, bytes, scene, frame| {
        let state = parse_state(bytes, scene);
        frame.radiosity = Some(images::RadiosityReport {
            residuals: state.rows.iter().map(|r| r.0).collect(),
            totals: state.rows.iter().map(|r| r.1).collect(),
            converged: state.converged,
            culling: state.culling,
        });
        Ok(())
    })
}

/// Whether `rb` is the state readback of the solve `key` (the renderer takes it into the
/// solve's progress when its frame retires).
pub fn is_state(rb: &Readback, key: u64) -> bool {
    rb.what == STATE_READBACK && rb.tag == key
}

/// What radiosity keeps: the elements' materials and objects and the BVH's triangle ids
/// (uploaded once), the links (written by `radiosity-links`, kept while the geometry stays) and
/// the solution: the two Jacobi buffers and the bounce, kept across frames.
pub const MATERIALS: PersistentBuffer = PersistentBuffer {
    name: "sky-materials",
    usage: KEPT,
    contents: |s| bytemuck::cast_slice(&sky_geometry(s).elements.materials).to_vec(),
};
pub const BVH_IDS: PersistentBuffer = PersistentBuffer {
    name: "sky-bvh-ids",
    usage: KEPT,
    contents: |s| bytemuck::cast_slice(&sky_geometry(s).bvh.ids).to_vec(),
};
pub const ELEMENT_OBJECTS: PersistentBuffer = PersistentBuffer {
    name: "sky-element-objects",
    usage: KEPT,
    contents: |s| bytemuck::cast_slice(&sky_geometry(s).elements.objects).to_vec(),
};
pub const LINKS: PersistentBuffer =
    PersistentBuffer { name: "radiosity-links", usage: KEPT, contents: |s| zeros(links_bytes(s)) };
pub const B0: PersistentBuffer =
    PersistentBuffer { name: "radiosity-b0", usage: KEPT, contents: |s| zeros(side_buffer_bytes(s)) };
pub const B1: PersistentBuffer =
    PersistentBuffer { name: "radiosity-b1", usage: KEPT, contents: |s| zeros(side_buffer_bytes(s)) };
pub const BOUNCE: PersistentBuffer =
    PersistentBuffer { name: "radiosity-bounce", usage: KEPT, contents: |s| zeros(side_buffer_bytes(s)) };

/// Work groups of a 64-wide 1D pass over `sides` sides (as dispatched).
fn groups(sides: u64) -> u32 {
    let [x, y, _] = compute_pass::linear_groups(sides, 64);
    x * y
}

/// What a frame's solve leaves to read back: its state (when it gathers) and culling's flags.
#[derive(Debug, Clone, Copy, Default)]
pub struct RadiosityOutputs {
    pub state: Option<ResourceId>,
    pub flags: Option<ResourceId>,
}

/// With alpha-tested materials, the variant whose rays test alpha, its tables bound last.
fn with_alpha(
    ids: &SkyLightIds,
    mut bindings: Vec<(ResourceId, Access)>,
    plain: crate::gpu::Shader,
    tested: crate::gpu::Shader,
) -> (Vec<(ResourceId, Access)>, crate::gpu::Shader) {
    match &ids.alpha {
        Some(a) => {
            bindings.extend(a.bindings());
            (bindings, tested)
        }
        None => (bindings, plain),
    }
}

/// Declares `radiosity-links` (or its reuse since `links_since`): the rays that give each
/// element side its sky and its bounce.
pub fn add_links(
    g: &mut GraphBuilder<RecordCtx>,
    pipes: Option<&Arc<PipelineCache>>,
    ids: &SkyLightIds,
    r: &RadiosityIds,
    links_since: Option<u32>,
) {
    let pipeline = |name: &str, shader| pipes.and_then(|p| p.compute(name, shader));
    let count = ids.element_count;
    let sides = 2 * count as u64;
    let alpha = |bindings, plain, tested| with_alpha(ids, bindings, plain, tested);
    let (bindings, shader) = alpha(
        vec![
            (ids.elements, Access::ComputeRead),
            (ids.bvh_nodes, Access::ComputeRead),
            (ids.bvh_triangles, Access::ComputeRead),
            (r.bvh_ids, Access::ComputeRead),
            (r.links, Access::ComputeWrite),
        ],
        shaders::SKY_LIGHT_RADIOSITY_LINKS_COMP,
        shaders::SKY_LIGHT_RADIOSITY_LINKS_ALPHA_COMP,
    );
    let chunks = compute_pass::chunks(r.rays, compute_pass::RAYS_PER_CHUNK)
        .into_iter()
        .map(|(first, n)| RadiosityLinksConstants { counts: [count, r.rays, first, n] })
        .collect();
    compute_pass::add_in_chunks(
        g,
        "radiosity-links",
        Effect::SkyOcclusion,
        pipeline("radiosity-links", shader),
        &bindings,
        chunks,
        Dispatch::Linear(sides),
        |pass| match links_since {
            Some(frame) => pass.reused(format!("geometry unchanged since frame {frame}")),
            None => pass.note(format!("{sides} element sides x {} rays", r.rays)),
        },
    );
}

/// Declares this frame's share of the solve.
#[allow(clippy::too_many_arguments)]
pub fn add(
    g: &mut GraphBuilder<RecordCtx>,
    scene: &Scene,
    pipes: Option<&Arc<PipelineCache>>,
    gb: &Gbuffer,
    ids: &SkyLightIds,
    r: &RadiosityIds,
    sky_irradiance: ResourceId,
    plan: &RadiosityPlan,
    uploads: &mut Vec<(ResourceId, Vec<u8>)>,
) -> RadiosityOutputs {
    let pipeline = |name: &str, shader| pipes.and_then(|p| p.compute(name, shader));
    let count = ids.element_count;
    let sides = 2 * count as u64;
    let alpha = |bindings, plain, tested| with_alpha(ids, bindings, plain, tested);
    if let Some(reason) = &plan.reused {
        g.pass("radiosity-gather", Effect::SkyOcclusion)
            .reads(r.links, Access::ComputeRead)
            .writes(r.bounce, Access::ComputeWrite)
            .reused(reason.clone());
        return RadiosityOutputs::default();
    }
    let l = &scene.lighting;
    let sources = g.buffer("radiosity-sources", (sides * 16).max(16));
    let (bindings, shader) = alpha(
        vec![
            (ids.elements, Access::ComputeRead),
            (ids.bvh_nodes, Access::ComputeRead),
            (ids.bvh_triangles, Access::ComputeRead),
            (r.bvh_ids, Access::ComputeRead),
            (r.materials, Access::ComputeRead),
            (sky_irradiance, Access::ComputeRead),
            (sources, Access::ComputeWrite),
        ],
        shaders::SKY_LIGHT_RADIOSITY_SOURCES_COMP,
        shaders::SKY_LIGHT_RADIOSITY_SOURCES_ALPHA_COMP,
    );
    compute_pass::add(
        g,
        "radiosity-sources",
        Effect::SkyOcclusion,
        pipeline("radiosity-sources", shader),
        &bindings,
        RadiositySourcesConstants {
            to_sun: l.sun_direction.0.extend(if l.sun_above_horizon() { 1.0 } else { 0.0 }).to_array(),
            sun_colour: l.sun_colour.extend(0.0).to_array(),
            counts: [count, 0, 0, 0],
        },
        Dispatch::Linear(sides),
    );
    if plan.fresh {
        // No earlier solution for this geometry: B and G start at zero.
        compute_pass::add_clear(g, "radiosity-start-b0", Effect::SkyOcclusion, r.radiance[0]);
        compute_pass::add_clear(g, "radiosity-start-b1", Effect::SkyOcclusion, r.radiance[1]);
        compute_pass::add_clear(g, "radiosity-start-bounce", Effect::SkyOcclusion, r.bounce);
    }
    let max_iterations = scene.file.sky_light.iterations;
    let state = g.buffer("radiosity-state", state_bytes(max_iterations));
    compute_pass::add_clear(g, "radiosity-state-clear", Effect::SkyOcclusion, state);
    let all_groups = groups(sides);
    let partials = g.buffer("radiosity-partials", all_groups as u64 * 8);
    compute_pass::add_clear(g, "radiosity-partials-clear", Effect::SkyOcclusion, partials);
    let culled = (scene.file.sky_light.mode == SkyLightMode::RadiosityCulled).then(|| {
        let inputs = culling::CullingIds { sources, state, surface: gb.surface };
        culling::add(g, scene, pipes, ids, r, &inputs, uploads)
    });
    let tolerance = scene.file.sky_light.tolerance as f32;
    for i in 0..plan.gathers {
        let from = r.radiance[(plan.latest as usize + i as usize) % 2];
        let to = r.radiance[(plan.latest as usize + i as usize + 1) % 2];
        let mut bindings = vec![
            (r.links, Access::ComputeRead),
            (ids.triangles, Access::ComputeRead),
            (r.materials, Access::ComputeRead),
            (sources, Access::ComputeRead),
            (from, Access::ComputeRead),
            // Partial writes (culled sides, a converged solve's carried-over bounce, the work
            // groups of a shorter list): read-write keeps what the rest holds.
            (to, Access::ComputeReadWrite),
            (r.bounce, Access::ComputeReadWrite),
            (partials, Access::ComputeReadWrite),
            (state, Access::ComputeRead),
        ];
        let constants = RadiosityGatherConstants { counts: [count, r.rays, 0, 0] };
        let name = format!("radiosity-gather-{}", i + 1);
        match &culled {
            Some(c) => {
                bindings.push((c.list, Access::ComputeRead));
                compute_pass::add(
                    g,
                    &name,
                    Effect::SkyOcclusion,
                    pipeline("radiosity-gather-culled", shaders::SKY_LIGHT_RADIOSITY_GATHER_CULLED_COMP),
                    &bindings,
                    constants,
                    Dispatch::Indirect(c.args),
                );
            }
            None => compute_pass::add(
                g,
                &name,
                Effect::SkyOcclusion,
                pipeline("radiosity-gather", shaders::SKY_LIGHT_RADIOSITY_GATHER_COMP),
                &bindings,
                constants,
                Dispatch::Linear(sides),
            ),
        }
        compute_pass::add(
            g,
            &format!("radiosity-residual-{}", i + 1),
            Effect::SkyOcclusion,
            pipeline("radiosity-residual", shaders::SKY_LIGHT_RADIOSITY_RESIDUAL_COMP),
            &[(partials, Access::ComputeRead), (state, Access::ComputeReadWrite)],
            RadiosityResidualConstants { counts: [all_groups, i, 0, 0], tolerance: [tolerance, 0.0, 0.0, 0.0] },
            Dispatch::Linear(1),
        );
    }
    RadiosityOutputs { state: Some(state), flags: culled.map(|c| c.flags) }
}
