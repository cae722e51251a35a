//! `hsm`: hybrid shadow maps, the seed research's method: cascades (practical split, stable)
//! where moments decide wherever they can, and PCF wherever they cannot.
//!
//! 1. `hsm-receivers`: every receiver pixel marks the cells (4 x 4 depth texels) its lookup
//!    will read; the first to mark a cell puts it on a list. Moments are made only where a
//!    receiver reads them, at a sixteenth of the atlas's texels. Pixels with a lookup go on
//!    the lookup list (their map position, depth and receiver plane), those in a cascade's
//!    blend band on the edge list.
//!    The last work group to finish writes the dispatches over the two lists.
//! 2. `hsm-cells`: per listed cell, the mean and variance of its texels'
//!    depths and their covariances with the texel offsets, summed about the mean.
//! 3. `shadow-hsm`: over the cells under PCF's kernel, the heights of their texels above the
//!    lookup's own receiver plane have a mean and variance that follow from those four
//!    moments, and Cantelli's one-sided bound on them says whether any texel lies in front of
//!    the plane, or any behind it. Where none does, every PCF tap would be lit (or shadowed),
//!    and the lookup answers 1 (or 0) with a few reads; the others go on the edge list.
//!    Its last work group writes the dispatch over the edge list.
//! 4. `shadow-hsm-edges`: CSM's PCF over the edge list.
//!
//! The bound allows for rounding (`twin::Slack`), so a settled pixel is exactly what PCF
//! gives: HSM's visibility is CSM's, pixel for pixel, and it pays for PCF only at shadow edges
//! and where a receiver's cells hold other surfaces.
//!
//! The old design (layered variance maps for every texel of four cascades, Gaussian-blurred in
//! full, and a Chebyshev answer where the moments "settled") cost 11-29x CSM and lost the
//! shadows of thin casters: where a caster stood closer to its receiver than the variance
//! floor's spread, the floored bound called the receiver lit although the moments had settled
//! it as shadowed. Layers only ever served that Chebyshev answer (they keep light from bleeding
//! between depth ranges); a proof against the receiver's own plane needs none, so `layers`
//! is LVSM's alone.

pub mod twin;

use std::sync::Arc;

use bytemuck::{Pod, Zeroable};

use crate::gpu::shaders;
use crate::graph::{Access, Effect, GraphBuilder, ResourceId};
use crate::renderer;
use crate::renderer::frame::compute_pass::{self, Dispatch};
use crate::renderer::frame::context::RecordCtx;
use crate::renderer::frame::pipeline_cache::PipelineCache;
use crate::renderer::frame::readback::{self, Readback};
use crate::renderer::gbuffer::Gbuffer;
use crate::renderer::shadows::maps::twin::moments::MomentFormat;
use crate::renderer::shadows::maps::{moment_format, Lookup, MapLookupConstants, Plan};
use crate::scene::shadow_settings::ShadowsDesc;
use crate::scene::{Scene, ShadowTechnique};
use twin::{CellLayout, HsmStatistics};

pub fn plan(s: &ShadowsDesc) -> Plan {
    Plan {
        technique: ShadowTechnique::Hsm,
        cascades: s.cascades,
        // HSM makes its own moments, in cells (`hsm-cells`): no moment map, no layers.
        moments: None,
        layers: 1,
        blur_radius: 0,
        lookup: Lookup::Hsm,
    }
}

/// Push constants of `hsm/receivers.comp`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct HsmReceiversConstants {
    /// View width, height, the most groups a dispatch puts in x.
    pub size: [u32; 4],
}

/// Push constants of `hsm/classify.comp`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct HsmClassifyConstants {
    /// View width, height, the most groups a dispatch puts in x.
    pub size: [u32; 4],
}

/// Push constants of `hsm/cells.comp`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct HsmCellsConstants {
    /// Tile size, cells a side per cascade, cells across the atlas.
    pub size: [u32; 4],
}

/// What HSM's passes read from the rest of the shadow maps.
pub struct HsmInputs<'a> {
    pub gbuffer: &'a Gbuffer,
    pub frame: ResourceId,
    pub atlas: ResourceId,
    pub visibility: ResourceId,
}

/// Bytes of HSM's own resources at `resolution`: the cells (four f32 moments each, and their
/// marks and list); the lists of pixels add 28 bytes a pixel of the view.
pub fn memory_bytes(resolution: u32, cascades: u32) -> u64 {
    let layout = CellLayout::new(resolution, cascades);
    layout.cells() * (16 + 4) + (COUNT_WORDS + layout.mark_words()) * 4
}

/// Words of the counts ahead of the marks (`HSM_MARKS_HEADER`; which is which: `HSM_COUNT_*`
/// in `cells.glsl`).
pub const COUNT_WORDS: u64 = 8;
/// Bytes of an entry of the lookup list (`HsmLookup`: the pixel and five floats).
const LOOKUP_BYTES: u64 = 24;

/// Declares the receivers' marks and lists, the cells' moments, and the two lookup passes
/// writing `visibility`.
pub fn add(
    g: &mut GraphBuilder<RecordCtx>,
    scene: &Scene,
    pipes: Option<&Arc<PipelineCache>>,
    inputs: HsmInputs,
    plan: &Plan,
    captures: renderer::Captures,
) -> Vec<Readback> {
    let HsmInputs { gbuffer: gb, frame, atlas, visibility } = inputs;
    let s = &scene.file.shadows;
    let layout = CellLayout::new(s.resolution, plan.cascades);
    let (w, h) = (scene.camera.width, scene.camera.height);
    let pixels = w as u64 * h as u64;
    // The counts (`HSM_COUNT_*`), then the marks.
    let marks = g.buffer("hsm-cell-marks", COUNT_WORDS * 4 + layout.mark_words() * 4);
    compute_pass::add_clear(g, "hsm-cell-marks-clear", Effect::Shadows, marks);
    let cell_list = g.buffer("hsm-cell-list", layout.cells() * 4);
    let lookups = g.buffer("hsm-lookups", pixels * LOOKUP_BYTES);
    let edges = g.buffer("hsm-edge-pixels", pixels * 4);
    let (cell_args, lookup_args) = (g.buffer("hsm-cell-args", 16), g.buffer("hsm-lookup-args", 16));
    let edge_args = g.buffer("hsm-edge-args", 16);
    let pipeline = |name: &str, shader| pipes.and_then(|p| p.compute(name, shader));
    compute_pass::add(
        g,
        "hsm-receivers",
        Effect::Shadows,
        pipeline("hsm-receivers", shaders::SHADOWS_MAPS_HSM_RECEIVERS_COMP),
        &[
            (frame, Access::ComputeUniform),
            (gb.geometric_normal, Access::ComputeRead),
            (gb.view_depth, Access::ComputeRead),
            // The pixels without a lookup; the two lookup passes write the rest.
            (visibility, Access::ComputeWrite),
            (marks, Access::ComputeReadWrite),
            // The lists' counted entries are written, and only those are read.
            (cell_list, Access::ComputeWrite),
            (lookups, Access::ComputeWrite),
            (edges, Access::ComputeWrite),
            // The last group writes the dispatches over the two lists it completed.
            (cell_args, Access::ComputeWrite),
            (lookup_args, Access::ComputeWrite),
        ],
        HsmReceiversConstants { size: [w, h, compute_pass::max_groups_x(), 0] },
        Dispatch::Grid(w, h),
    );
    // Always f32: half floats would round the moments past what the proof can allow for.
    let cells = g.image("hsm-cells", layout.width, layout.side, moment_format(MomentFormat::Fp32));
    compute_pass::add(
        g,
        "hsm-cells",
        Effect::Shadows,
        pipeline("hsm-cells", shaders::SHADOWS_MAPS_HSM_CELLS_COMP),
        &[
            (atlas, Access::ComputeRead),
            // Only the listed cells are written; the lookups read no other (their marks say so).
            (cells, Access::ComputeWrite),
            (marks, Access::ComputeRead),
            (cell_list, Access::ComputeRead),
        ],
        HsmCellsConstants { size: [s.resolution, layout.side, layout.width, 0] },
        Dispatch::Indirect(cell_args),
    );

    compute_pass::add(
        g,
        "shadow-hsm",
        Effect::Shadows,
        pipeline("shadow-hsm", shaders::SHADOWS_MAPS_HSM_CLASSIFY_COMP),
        &[
            (frame, Access::ComputeUniform),
            // The settled lookups' pixels; the receivers wrote others, PCF's pass writes the rest.
            (visibility, Access::ComputeReadWrite),
            (cells, Access::ComputeRead),
            (marks, Access::ComputeReadWrite),
            (lookups, Access::ComputeRead),
            (edges, Access::ComputeReadWrite),
            (edge_args, Access::ComputeWrite),
        ],
        HsmClassifyConstants { size: [w, h, compute_pass::max_groups_x(), 0] },
        Dispatch::Indirect(lookup_args),
    );
    compute_pass::add(
        g,
        "shadow-hsm-edges",
        Effect::Shadows,
        pipeline("shadow-hsm-edges", shaders::SHADOWS_MAPS_HSM_EDGES_COMP),
        &[
            (frame, Access::ComputeUniform),
            (gb.geometric_normal, Access::ComputeRead),
            (gb.view_depth, Access::ComputeRead),
            // Only the listed pixels.
            (visibility, Access::ComputeReadWrite),
            (cells, Access::ComputeRead),
            (marks, Access::ComputeRead),
            (edges, Access::ComputeRead),
            (atlas, Access::ComputeRead),
        ],
        MapLookupConstants { size: [w, h, 0, 0] },
        Dispatch::Indirect(edge_args),
    );

    let mut readbacks = Vec::new();
    if captures.shadow_statistics || captures.shadow_maps {
        // Declared after the lookups, whose counts it reads back.
        readbacks.push(readback::add_buffer(g, "hsm-counts", marks, COUNT_WORDS * 4, read_counts()));
    }
    if captures.shadow_maps {
        readbacks.push(readback::add(g, "hsm-cells", cells, super::capture::moments()));
        readbacks.push(readback::add_buffer(g, "hsm-cell-list", cell_list, layout.cells() * 4, read_cell_list()));
    }
    readbacks
}

/// The counts as `HsmStatistics` (and the cell list cut to its count).
fn read_counts() -> readback::ReadInto {
    readback::into(|_, bytes, _, frame| {
        let w: Vec<u32> = bytemuck::pod_collect_to_vec(bytes);
        let (cells, lookups, edges, lit, band) = (w[0] as u64, w[1] as u64, w[2] as u64, w[3] as u64, w[4] as u64);
        // Every listed lookup settles or joins the blend band's pixels on the edge list.
        let unsettled = edges.saturating_sub(band);
        frame.hsm_statistics = Some(HsmStatistics {
            settled_lit: lit,
            settled_shadowed: lookups.saturating_sub(unsettled + lit),
            by_pcf: edges,
            cells,
        });
        if let Some(c) = frame.shadow_maps.as_mut() {
            c.cells.truncate(cells as usize);
        }
        Ok(())
    })
}

fn read_cell_list() -> readback::ReadInto {
    readback::into(|_, bytes, _, frame| {
        let words: Vec<u32> = bytemuck::pod_collect_to_vec(bytes);
        let count = frame.hsm_statistics.map_or(words.len() as u64, |s| s.cells) as usize;
        let c = frame.shadow_maps.get_or_insert_with(Default::default);
        c.cells = words;
        c.cells.truncate(count);
        Ok(())
    })
}
