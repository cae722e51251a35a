//! Sky occlusion: the visible sky's SH transfer per receiver element (`sky-occlusion`, traced
//! through the flat BVH; it depends on the geometry alone, so later frames reuse its buffer and
//! `--explain` says since when) and each element's irradiance under this frame's sky SH
//! (`sky-element-irradiance`); `twin` is the CPU twin.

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
use crate::renderer::sky_light::{KEPT, TRANSFER_BYTES_PER_ELEMENT};
use crate::scene::Scene;

/// The visible sky's SH transfer per element side, written by `sky-occlusion` and kept while
/// the geometry stays.
pub const TRANSFER: PersistentBuffer = PersistentBuffer {
    name: "sky-transfer",
    usage: KEPT,
    contents: |s| zeros(2 * sky_geometry(s).elements.count() as u64 * TRANSFER_BYTES_PER_ELEMENT),
};

/// The transfers as floats, 9 per element side (tests hold them to the twin's).
pub fn read_transfer() -> ReadInto {
    readback::into(|_, bytes, _, frame| {
        frame.sky_transfer = Some(readback::floats(bytes));
        Ok(())
    })
}

/// Mirrors the push constants of `src/renderer/sky_light/occlusion/occlusion.comp`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct SkyOcclusionConstants {
    /// Scene-space east and north (xyz): ray directions into the SH's east-north-up frame.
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
    /// x: elements, both sides.
    pub counts: [u32; 4],
}

/// Declares `sky-occlusion` (or its reuse since `transfer_since`) and `sky-element-irradiance`;
/// returns the elements' irradiance buffer.
pub fn add(
    g: &mut GraphBuilder<RecordCtx>,
    scene: &Scene,
    pipes: Option<&Arc<PipelineCache>>,
    ids: &SkyLightIds,
    sky_sh: ResourceId,
    transfer_since: Option<u32>,
) -> ResourceId {
    let pipeline = |name: &str, shader| pipes.and_then(|p| p.compute(name, shader));
    let count = ids.element_count;
    let (east, north) = scene.lighting.east_north();
    let rays = scene.file.sky_light.rays;
    let chunks: Vec<SkyOcclusionConstants> = compute_pass::chunks(rays, compute_pass::RAYS_PER_CHUNK)
        .into_iter()
        .map(|(first, n)| SkyOcclusionConstants {
            east: east.extend(0.0).to_array(),
            north: north.extend(0.0).to_array(),
            counts: [count, rays, first, n],
        })
        .collect();
    let note = format!(
        "{} elements x 2 sides x {} rays in {} dispatches (patch {:.2} m)",
        count,
        rays,
        chunks.len(),
        crate::renderer::sky_light::twin::sky_geometry(scene).elements.patch_size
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
    let irradiance = g.buffer("sky-element-irradiance", (2 * count as u64 * 16).max(16));
    compute_pass::add(
        g,
        "sky-element-irradiance",
        Effect::SkyOcclusion,
        pipeline("sky-element-irradiance", shaders::SKY_LIGHT_OCCLUSION_ELEMENT_IRRADIANCE_COMP),
        &[(ids.transfer, Access::ComputeRead), (sky_sh, Access::ComputeRead), (irradiance, Access::ComputeWrite)],
        ElementIrradianceConstants { counts: [2 * count, 0, 0, 0] },
        Dispatch::Linear(2 * count as u64),
    );
    irradiance
}
