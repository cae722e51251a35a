//! Sky occlusion: which of each receiver element side's rays see the sky (`sky-occlusion`,
//! traced through the flat BVH; it depends on the geometry alone, so later frames reuse its
//! buffer and `--explain` says since when) and each side's irradiance under this frame's sky
//! from those rays, or from radiosity's link rays (`sky-element-irradiance`); `twin` is the
//! CPU twin and says why.

pub mod twin;

use std::sync::Arc;

use bytemuck::{Pod, Zeroable};

use crate::gpu::shaders;
use crate::graph::{Access, Effect, GraphBuilder, ResourceId};
use crate::renderer::frame::compute_pass::{self, Dispatch};
use crate::renderer::frame::context::RecordCtx;
use crate::renderer::frame::persistent::{zeros, PersistentBuffer};
use crate::renderer::frame::pipeline_cache::PipelineCache;
use crate::renderer::frame::readback::{self, ReadInto};
use crate::renderer::sky_light::twin::sky_geometry;
use crate::renderer::sky_light::SkyLightIds;
use crate::renderer::sky_light::KEPT;
use crate::scene::Scene;

/// Which of each element side's rays see the sky and which meet a surface, written by
/// `sky-occlusion` and kept while the geometry stays (`visibility_bytes`).
pub const TRANSFER: PersistentBuffer =
    PersistentBuffer { name: "sky-visibility", usage: KEPT, contents: |s| zeros(visibility_bytes(s)) };

/// Each element side's sky irradiance (w: the share of its view that surfaces fill), kept
/// while the sky and the visibility stay (`irradiance_key`).
pub const IRRADIANCE: PersistentBuffer =
    PersistentBuffer { name: "sky-element-irradiance", usage: KEPT, contents: |s| zeros(irradiance_bytes(s)) };

pub fn irradiance_bytes(scene: &Scene) -> u64 {
    (2 * sky_geometry(scene).elements.count() as u64 * 16).max(16)
}

/// What the elements' irradiance depends on beyond the geometry: the sky (its model, sun and
/// LUT), the frame that turns rays into east-north-up, the rays and the estimator.
pub fn irradiance_key(scene: &Scene) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    crate::renderer::sky::sky_key(scene).hash(&mut h);
    let (east, north) = scene.lighting.east_north();
    bytemuck::bytes_of(&[east, north]).hash(&mut h);
    (scene.file.sky_light.rays, scene.file.sky_light.mode.radiosity()).hash(&mut h);
    h.finish()
}

/// Bytes of the visibility words of every element side: `twin::words_per_side(rays)` each.
pub fn visibility_bytes(scene: &Scene) -> u64 {
    let sides = 2 * sky_geometry(scene).elements.count() as u64;
    (sides * twin::words_per_side(scene.file.sky_light.rays) as u64 * 4).max(16)
}

/// The visibility words (tests hold them to the twin's).
pub fn read_transfer() -> ReadInto {
    readback::into(|_, bytes, _, frame| {
        frame.sky_transfer = Some(bytemuck::pod_collect_to_vec(bytes));
        Ok(())
    })
}

/// Rays of a side one `sky-element-irradiance` dispatch sums (its loop has no inner loops, so
/// llvmpipe's limit of 65535 iterations an invocation is far off).
pub const IRRADIANCE_RAYS_PER_CHUNK: u32 = 8192;

/// Mirrors the push constants of `src/renderer/sky_light/occlusion/occlusion.comp`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct SkyOcclusionConstants {
    /// Scene-space east and north (xyz): ray directions into the east-north-up frame; east.w 1:
    /// rays below the horizon are traced too (radiosity).
    pub east: [f32; 4],
    pub north: [f32; 4],
    /// x: elements per side, y: rays per element, z: the chunk's first ray, w: its rays (one
    /// dispatch a chunk, `compute_pass::RAYS_PER_CHUNK`).
    pub counts: [u32; 4],
}

/// Mirrors the push constants of `src/renderer/sky_light/occlusion/element_irradiance.comp`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct ElementIrradianceConstants {
    /// Scene-space east and north (xyz).
    pub east: [f32; 4],
    pub north: [f32; 4],
    /// x: elements per side, y: rays per side, z: the chunk's first ray, w: its rays.
    pub counts: [u32; 4],
}

/// Declares `sky-occlusion` (or its reuse since `transfer_since`).
pub fn add_visibility(
    g: &mut GraphBuilder<RecordCtx>,
    scene: &Scene,
    pipes: Option<&Arc<PipelineCache>>,
    ids: &SkyLightIds,
    transfer_since: Option<u32>,
) {
    let pipeline = |name: &str, shader| pipes.and_then(|p| p.compute(name, shader));
    let count = ids.element_count;
    let (east, north) = scene.lighting.east_north();
    let rays = scene.file.sky_light.rays;
    // Radiosity's bounce fills the share of the view its rays find surfaces in, below the
    // horizon too (the ground).
    let below = if scene.file.sky_light.mode.radiosity() { 1.0 } else { 0.0 };
    // Each chunk writes one word of each side's sky bits and one of its surface bits.
    const { assert!(compute_pass::RAYS_PER_CHUNK == twin::RAYS_PER_WORD) };
    let chunks: Vec<SkyOcclusionConstants> = compute_pass::chunks(rays, compute_pass::RAYS_PER_CHUNK)
        .into_iter()
        .map(|(first, n)| SkyOcclusionConstants {
            east: east.extend(below).to_array(),
            north: north.extend(0.0).to_array(),
            counts: [count, rays, first, n],
        })
        .collect();
    let elements = &sky_geometry(scene).elements;
    let coarser = if elements.max_steps < crate::renderer::sky_light::twin::elements::MAX_STEPS {
        format!(", the largest triangles at most {} steps for the element budget", elements.max_steps)
    } else {
        String::new()
    };
    let note = format!(
        "{} elements x 2 sides x {} rays in {} dispatches (patch {:.2} m{coarser})",
        count,
        rays,
        chunks.len(),
        elements.patch_size
    );
    let mut bindings = vec![
        (ids.elements, Access::ComputeRead),
        (ids.bvh_nodes, Access::ComputeRead),
        (ids.bvh_triangles, Access::ComputeRead),
        (ids.transfer, Access::ComputeWrite),
    ];
    let shader = match &ids.alpha {
        Some(alpha) => {
            bindings.extend(alpha.bindings());
            shaders::SKY_LIGHT_OCCLUSION_ALPHA_COMP
        }
        None => shaders::SKY_LIGHT_OCCLUSION_COMP,
    };
    compute_pass::add_in_chunks(
        g,
        "sky-occlusion",
        Effect::SkyOcclusion,
        pipeline("sky-occlusion", shader),
        &bindings,
        chunks,
        Dispatch::Linear(2 * count as u64),
        |pass| {
            let pass = pass.note(note);
            match transfer_since {
                Some(frame) => pass.reused(format!("geometry unchanged since frame {frame}")),
                None => pass,
            }
        },
    );
}

/// Declares `sky-element-irradiance` from sky-occlusion's bits: the visible share of the sky
/// (`occluded`), or its Monte Carlo estimate with the share of the view surfaces fill
/// (radiosity; `twin` says why). Returns the element sides' irradiance buffer (w: that share).
pub fn add_irradiance(
    g: &mut GraphBuilder<RecordCtx>,
    scene: &Scene,
    pipes: Option<&Arc<PipelineCache>>,
    ids: &SkyLightIds,
    sky: (ResourceId, ResourceId),
    reuse: &crate::renderer::Reuse,
) -> ResourceId {
    let (sky_params, sky_sh) = sky;
    // Reused while neither the sky nor the visibility changed since it was computed.
    let unchanged = match reuse.sky_irradiance_since {
        Some((key, frame)) if reuse.sky_transfer_since.is_some() && key == irradiance_key(scene) => Some(frame),
        _ => None,
    };
    let count = ids.element_count;
    let sides = 2 * count as u64;
    let (east, north) = scene.lighting.east_north();
    let rays = scene.file.sky_light.rays;
    let (shader, estimate) = if scene.file.sky_light.mode.radiosity() {
        (shaders::SKY_LIGHT_OCCLUSION_ELEMENT_IRRADIANCE_MONTE_CARLO_COMP, "the sky of the rays that see it")
    } else {
        (shaders::SKY_LIGHT_OCCLUSION_ELEMENT_IRRADIANCE_COMP, "the visible share of the sky")
    };
    let chunks: Vec<ElementIrradianceConstants> = compute_pass::chunks(rays, IRRADIANCE_RAYS_PER_CHUNK)
        .into_iter()
        .map(|(first, n)| ElementIrradianceConstants {
            east: east.extend(0.0).to_array(),
            north: north.extend(0.0).to_array(),
            counts: [count, rays, first, n],
        })
        .collect();
    let sums = g.buffer("sky-element-sums", (sides * 32).max(16));
    let irradiance = ids.irradiance;
    compute_pass::add_in_chunks(
        g,
        "sky-element-irradiance",
        Effect::SkyOcclusion,
        pipes.and_then(|p| p.compute("sky-element-irradiance", shader)),
        &[
            (ids.elements, Access::ComputeRead),
            (ids.transfer, Access::ComputeRead),
            (sky_sh, Access::ComputeRead),
            (sky_params, Access::ComputeUniform),
            // Written by the first chunk, read and added to by the next (the chunks' barriers
            // order them); to the graph the pass makes it.
            (sums, Access::ComputeWrite),
            (irradiance, Access::ComputeWrite),
        ],
        chunks,
        Dispatch::Linear(sides),
        |pass| {
            let pass = pass.note(format!("{sides} element sides x {rays} rays: {estimate}"));
            match unchanged {
                Some(frame) => pass.reused(format!("sky and visibility unchanged since frame {frame}")),
                None => pass,
            }
        },
    );
    irradiance
}
