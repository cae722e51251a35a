//! The occluded sky light's GPU passes (`[sky_light] mode = "occluded"`):
//! - `sky-occlusion`: per element, the visible sky's SH transfer, traced through the flat BVH
//!   (`skylight::occlusion` is its twin). It depends on the geometry alone, so it runs in the
//!   renderer's first frame and later frames reuse its buffer (`--explain` says since when);
//! - `sky-element-irradiance`: each element's irradiance under this frame's sky SH;
//! - `ambient-occluded`: each pixel interpolates its element cell's irradiance, through the
//!   G-buffer's `surface` attachment (triangle and barycentrics).

use std::sync::Arc;

use bytemuck::{Pod, Zeroable};

use super::compute_pass::{self, Dispatch};
use super::context::RecordCtx;
use super::gbuffer::Gbuffer;
use super::{Pipelines, SceneBuffer};
use crate::gpu::pipeline::Pipeline;
use crate::gpu::{shaders, Device, GpuError};
use crate::graph::{Access, Effect, GraphBuilder, ResourceId};
use crate::scene::Scene;
use crate::skylight::occlusion::COEFFICIENTS;

pub struct SkyLightPipelines {
    pub occlusion: Arc<Pipeline>,
    pub element_irradiance: Arc<Pipeline>,
    pub ambient_occluded: Arc<Pipeline>,
    pub radiosity_links: Arc<Pipeline>,
    pub radiosity_sources: Arc<Pipeline>,
    pub radiosity_gather: Arc<Pipeline>,
    pub ambient_radiosity: Arc<Pipeline>,
}

impl SkyLightPipelines {
    pub fn new(device: &Arc<Device>) -> Result<Self, GpuError> {
        let compute = |name, spirv| Pipeline::compute(device, name, spirv).map(Arc::new);
        Ok(Self {
            occlusion: compute("sky-occlusion", shaders::SKY_LIGHT_OCCLUSION_COMP)?,
            element_irradiance: compute("sky-element-irradiance", shaders::SKY_LIGHT_ELEMENT_IRRADIANCE_COMP)?,
            ambient_occluded: compute("ambient-occluded", shaders::SKY_LIGHT_AMBIENT_OCCLUDED_COMP)?,
            radiosity_links: compute("radiosity-links", shaders::SKY_LIGHT_RADIOSITY_LINKS_COMP)?,
            radiosity_sources: compute("radiosity-sources", shaders::SKY_LIGHT_RADIOSITY_SOURCES_COMP)?,
            radiosity_gather: compute("radiosity-gather", shaders::SKY_LIGHT_RADIOSITY_GATHER_COMP)?,
            ambient_radiosity: compute("ambient-radiosity", shaders::SKY_LIGHT_AMBIENT_RADIOSITY_COMP)?,
        })
    }
}

/// Mirrors the push constants of `shaders/sky_light/occlusion.comp`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct SkyOcclusionConstants {
    /// Scene-space east and north (xyz): ray directions into the SH's east-north-up frame.
    pub east: [f32; 4],
    pub north: [f32; 4],
    /// x: elements per side, y: rays per element.
    pub counts: [u32; 4],
}

/// Mirrors the push constants of `shaders/sky_light/element_irradiance.comp`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct ElementIrradianceConstants {
    /// x: elements, both sides.
    pub counts: [u32; 4],
}

/// Mirrors the push constants of `shaders/include/ambient_elements.glsl`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct AmbientElementsConstants {
    /// Width, height; z: elements per side.
    pub size: [u32; 4],
}

/// Mirrors the push constants of `shaders/sky_light/radiosity_links.comp`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct RadiosityLinksConstants {
    /// x: elements per side, y: rays per element side.
    pub counts: [u32; 4],
}

/// Mirrors the push constants of `shaders/sky_light/radiosity_sources.comp`.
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

/// Mirrors the push constants of `shaders/sky_light/radiosity_gather.comp`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct RadiosityGatherConstants {
    /// x: elements per side, y: rays per element side, z: the iteration (its residual row).
    pub counts: [u32; 4],
}

/// The scene buffers the occluded sky light imports into a frame.
pub struct SkyLightIds {
    pub elements: ResourceId,
    pub triangles: ResourceId,
    pub bvh_nodes: ResourceId,
    pub bvh_triangles: ResourceId,
    /// Written by `sky-occlusion`, kept across frames.
    pub transfer: ResourceId,
    pub element_count: u32,
    /// Radiosity's: materials, the BVH's triangle ids and the links (written by
    /// `radiosity-links`, kept across frames).
    pub radiosity: Option<RadiosityIds>,
}

pub struct RadiosityIds {
    pub materials: ResourceId,
    pub bvh_ids: ResourceId,
    pub links: ResourceId,
    pub rays: u32,
    pub iterations: u32,
}

/// Bytes of a link (`skylight::radiosity::Link`).
const LINK_BYTES: u64 = 16;

pub const TRANSFER_BYTES_PER_ELEMENT: u64 = (COEFFICIENTS * 4) as u64;

/// Bytes of each scene buffer of the sky light.
pub fn scene_buffer_bytes(scene: &Scene, which: SceneBuffer) -> Option<Vec<u8>> {
    let sky = scene.sky_geometry();
    Some(match which {
        SceneBuffer::SkyElements => bytemuck::cast_slice(&sky.elements.elements).to_vec(),
        SceneBuffer::SkyTriangles => bytemuck::cast_slice(&sky.triangles).to_vec(),
        SceneBuffer::SkyBvhNodes => bytemuck::cast_slice(&sky.bvh.nodes).to_vec(),
        SceneBuffer::SkyBvhTriangles => bytemuck::cast_slice(&sky.bvh.triangles).to_vec(),
        SceneBuffer::SkyTransfer => vec![0; (2 * sky.elements.count() as u64 * TRANSFER_BYTES_PER_ELEMENT) as usize],
        SceneBuffer::SkyMaterials => bytemuck::cast_slice(&sky.elements.materials).to_vec(),
        SceneBuffer::SkyBvhIds => bytemuck::cast_slice(&sky.bvh.ids).to_vec(),
        SceneBuffer::SkyLinks => vec![0; links_bytes(scene) as usize],
        _ => return None,
    })
}

fn links_bytes(scene: &Scene) -> u64 {
    2 * scene.sky_geometry().elements.count() as u64 * scene.file.sky_light.bounce_rays as u64 * LINK_BYTES
}

/// Imports the sky light's scene buffers.
pub fn import(
    g: &mut GraphBuilder<RecordCtx>,
    scene: &Scene,
    imports: &mut Vec<(ResourceId, SceneBuffer)>,
) -> SkyLightIds {
    let sky = scene.sky_geometry();
    let count = sky.elements.count() as u64;
    let mut import = |name: &str, which: SceneBuffer, bytes: usize| {
        let id = g.import_buffer(name, (bytes as u64).max(16));
        imports.push((id, which));
        id
    };
    SkyLightIds {
        elements: import(
            "sky-elements",
            SceneBuffer::SkyElements,
            std::mem::size_of_val(sky.elements.elements.as_slice()),
        ),
        triangles: import("sky-triangles", SceneBuffer::SkyTriangles, std::mem::size_of_val(sky.triangles.as_slice())),
        bvh_nodes: import("sky-bvh-nodes", SceneBuffer::SkyBvhNodes, std::mem::size_of_val(sky.bvh.nodes.as_slice())),
        bvh_triangles: import(
            "sky-bvh-triangles",
            SceneBuffer::SkyBvhTriangles,
            std::mem::size_of_val(sky.bvh.triangles.as_slice()),
        ),
        transfer: import("sky-transfer", SceneBuffer::SkyTransfer, (2 * count * TRANSFER_BYTES_PER_ELEMENT) as usize),
        element_count: count as u32,
        radiosity: (scene.file.sky_light.mode == crate::scene::description::SkyLightMode::Radiosity).then(|| {
            RadiosityIds {
                materials: import(
                    "sky-materials",
                    SceneBuffer::SkyMaterials,
                    std::mem::size_of_val(sky.elements.materials.as_slice()),
                ),
                bvh_ids: import("sky-bvh-ids", SceneBuffer::SkyBvhIds, std::mem::size_of_val(sky.bvh.ids.as_slice())),
                links: import("radiosity-links", SceneBuffer::SkyLinks, links_bytes(scene) as usize),
                rays: scene.file.sky_light.bounce_rays,
                iterations: scene.file.sky_light.iterations,
            }
        }),
    }
}

/// Leaves the occluded sky light's passes out, with the reason, where nothing needs them.
pub fn policy(scene: &Scene, policy: &mut crate::graph::EffectPolicy) {
    if scene.file.sky_light.mode == crate::scene::description::SkyLightMode::Unoccluded {
        policy.disable(Effect::SkyOcclusion, "sky_light.mode is \"unoccluded\": the SH irradiance at the normal");
    }
    let g = &scene.geometry;
    if !g.objects.iter().any(|o| o.index_count > 0 && super::shadows::visible(scene, o)) {
        policy.disable(Effect::SkyOcclusion, "no surface in view receives sky light");
    }
}

/// Declares the occlusion (or its reuse), the per-element irradiance and the ambient pass.
#[allow(clippy::too_many_arguments)]
pub fn add(
    g: &mut GraphBuilder<RecordCtx>,
    scene: &Scene,
    pipes: Option<&Arc<Pipelines>>,
    gb: &Gbuffer,
    ids: &SkyLightIds,
    sky_sh: ResourceId,
    hdr: ResourceId,
    transfer_since: Option<u32>,
    links_since: Option<u32>,
) -> SkyLightOutputs {
    let surface = gb.surface.expect("the occluded sky light draws the G-buffer with its surface attachment");
    let count = ids.element_count;
    let (east, north) = scene.lighting.east_north();
    let occlusion = SkyOcclusionConstants {
        east: east.extend(0.0).to_array(),
        north: north.extend(0.0).to_array(),
        counts: [count, scene.file.sky_light.rays, 0, 0],
    };
    let sky = pipes.map(|p| &p.sky_light);
    let note = format!(
        "{} elements x 2 sides x {} rays (patch {:.2} m)",
        count,
        scene.file.sky_light.rays,
        scene.sky_geometry().elements.patch_size
    );
    compute_pass::add_with(
        g,
        "sky-occlusion",
        Effect::SkyOcclusion,
        sky.map(|s| s.occlusion.clone()),
        &[
            (ids.elements, Access::ComputeRead),
            (ids.bvh_nodes, Access::ComputeRead),
            (ids.bvh_triangles, Access::ComputeRead),
            (ids.transfer, Access::ComputeWrite),
        ],
        occlusion,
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
        sky.map(|s| s.element_irradiance.clone()),
        &[(ids.transfer, Access::ComputeRead), (sky_sh, Access::ComputeRead), (irradiance, Access::ComputeWrite)],
        ElementIrradianceConstants { counts: [2 * count, 0, 0, 0] },
        Dispatch::Linear(2 * count as u64),
    );
    let (w, h) = (scene.camera.width, scene.camera.height);
    let ambient = AmbientElementsConstants { size: [w, h, count, 0] };
    let mut bindings = vec![
        (surface, Access::ComputeRead),
        (gb.albedo, Access::ComputeRead),
        (hdr, Access::ComputeReadWrite),
        (ids.triangles, Access::ComputeRead),
        (irradiance, Access::ComputeRead),
    ];
    match &ids.radiosity {
        Some(r) => {
            let (bounce, residual) = add_radiosity(g, scene, pipes, ids, r, irradiance, links_since);
            let indirect = g.image("indirect", w, h, super::lighting::HDR_FORMAT);
            bindings.push((bounce, Access::ComputeRead));
            bindings.push((indirect, Access::ComputeWrite));
            compute_pass::add(
                g,
                "ambient-radiosity",
                Effect::SkyOcclusion,
                sky.map(|s| s.ambient_radiosity.clone()),
                &bindings,
                ambient,
                Dispatch::Grid(w, h),
            );
            SkyLightOutputs { residual: Some(residual), indirect: Some(indirect) }
        }
        None => {
            compute_pass::add(
                g,
                "ambient-occluded",
                Effect::SkyOcclusion,
                sky.map(|s| s.ambient_occluded.clone()),
                &bindings,
                ambient,
                Dispatch::Grid(w, h),
            );
            SkyLightOutputs::default()
        }
    }
}

/// What the sky light's passes produce for the frame's readbacks.
#[derive(Debug, Clone, Copy, Default)]
pub struct SkyLightOutputs {
    /// Radiosity's residual buffer.
    pub residual: Option<ResourceId>,
    /// The `indirect` image (radiosity).
    pub indirect: Option<ResourceId>,
}

/// Work groups of a 64-wide 1D pass over both sides of `count` elements.
fn groups(count: u32) -> u64 {
    let [x, y, _] = compute_pass::linear_groups(2 * count as u64, 64);
    x as u64 * y as u64
}

/// Bytes of the radiosity residual buffer: one float per work group and iteration.
pub fn residual_bytes(count: u32, iterations: u32) -> u64 {
    groups(count) * iterations as u64 * 4
}

/// Radiosity: the links (or their reuse), the sources, `iterations` Jacobi gathers. Returns
/// the bounce buffer and the residual buffer.
fn add_radiosity(
    g: &mut GraphBuilder<RecordCtx>,
    scene: &Scene,
    pipes: Option<&Arc<Pipelines>>,
    ids: &SkyLightIds,
    r: &RadiosityIds,
    sky_irradiance: ResourceId,
    links_since: Option<u32>,
) -> (ResourceId, ResourceId) {
    let sky = pipes.map(|p| &p.sky_light);
    let count = ids.element_count;
    let sides = 2 * count as u64;
    compute_pass::add_with(
        g,
        "radiosity-links",
        Effect::SkyOcclusion,
        sky.map(|s| s.radiosity_links.clone()),
        &[
            (ids.elements, Access::ComputeRead),
            (ids.bvh_nodes, Access::ComputeRead),
            (ids.bvh_triangles, Access::ComputeRead),
            (r.bvh_ids, Access::ComputeRead),
            (r.links, Access::ComputeWrite),
        ],
        RadiosityLinksConstants { counts: [count, r.rays, 0, 0] },
        Dispatch::Linear(sides),
        |pass| match links_since {
            Some(frame) => pass.reused(format!("geometry unchanged since frame {frame}")),
            None => pass.note(format!("{sides} element sides x {} rays", r.rays)),
        },
    );
    let l = &scene.lighting;
    let sources = g.buffer("radiosity-sources", (sides * 16).max(16));
    compute_pass::add(
        g,
        "radiosity-sources",
        Effect::SkyOcclusion,
        sky.map(|s| s.radiosity_sources.clone()),
        &[
            (ids.elements, Access::ComputeRead),
            (ids.bvh_nodes, Access::ComputeRead),
            (ids.bvh_triangles, Access::ComputeRead),
            (r.bvh_ids, Access::ComputeRead),
            (r.materials, Access::ComputeRead),
            (sky_irradiance, Access::ComputeRead),
            (sources, Access::ComputeWrite),
        ],
        RadiositySourcesConstants {
            to_sun: l.sun_direction.0.extend(if l.sun_above_horizon() { 1.0 } else { 0.0 }).to_array(),
            sun_colour: l.sun_colour.extend(0.0).to_array(),
            counts: [count, 0, 0, 0],
        },
        Dispatch::Linear(sides),
    );
    // B starts at zero; each iteration reads one buffer and writes the other.
    let radiance = [g.buffer("radiosity-b0", (sides * 16).max(16)), g.buffer("radiosity-b1", (sides * 16).max(16))];
    compute_pass::add_clear(g, "radiosity-start", Effect::SkyOcclusion, radiance[0]);
    let bounce = g.buffer("radiosity-bounce", (sides * 16).max(16));
    let residual = g.buffer("radiosity-residual", residual_bytes(count, r.iterations).max(16));
    compute_pass::add_clear(g, "radiosity-residual-clear", Effect::SkyOcclusion, residual);
    for i in 0..r.iterations {
        let (from, to) = (radiance[i as usize % 2], radiance[(i as usize + 1) % 2]);
        compute_pass::add(
            g,
            &format!("radiosity-gather-{}", i + 1),
            Effect::SkyOcclusion,
            sky.map(|s| s.radiosity_gather.clone()),
            &[
                (r.links, Access::ComputeRead),
                (ids.triangles, Access::ComputeRead),
                (r.materials, Access::ComputeRead),
                (sources, Access::ComputeRead),
                (from, Access::ComputeRead),
                (to, Access::ComputeWrite),
                (bounce, Access::ComputeWrite),
                // Each iteration writes its own row: read-write keeps the earlier rows.
                (residual, Access::ComputeReadWrite),
            ],
            RadiosityGatherConstants { counts: [count, r.rays, i, 0] },
            Dispatch::Linear(sides),
        );
    }
    (bounce, residual)
}
