//! Sky light beyond the SH at the normal (`[sky_light] mode = "occluded"`, `"radiosity"`,
//! `"radiosity-culled"`): the receiver elements and occluder BVH every mode imports, then
//! - `occlusion/`: `sky-occlusion` (which of each element's rays see the sky, which meet a
//!   surface) and `sky-element-irradiance` (each element's irradiance under this frame's sky,
//!   from those rays);
//! - `radiosity/`: the bounce between elements (links, sources, Jacobi gathers), with
//!   `radiosity/culling/`, which leaves out the senders that cannot reach what the camera sees;
//! - here: `ambient-occluded` / `ambient-radiosity`, each pixel interpolating its element
//!   cell's light through the G-buffer's `surface` attachment (triangle and barycentrics).
//!
//! `twin/` holds what the CPU twin and the GPU share: elements, the BVH, the twin's frame.

pub mod occlusion;
pub mod radiosity;
pub mod twin;

use std::sync::Arc;

use ash::vk;
use bytemuck::{Pod, Zeroable};

use crate::gpu::shaders;
use crate::graph;
use crate::graph::{Access, Effect, GraphBuilder, ResourceId};
use crate::renderer;
use crate::renderer::frame::compute_pass::{self, Dispatch};
use crate::renderer::frame::context::RecordCtx;
use crate::renderer::frame::formats;
use crate::renderer::frame::persistent::{usage, Imports, PersistentBuffer};
use crate::renderer::frame::pipeline_cache::PipelineCache;
use crate::renderer::gbuffer::materials::MaterialIds;
use crate::renderer::gbuffer::Gbuffer;
use crate::renderer::shadows;
use crate::renderer::sky_light::radiosity::RadiosityIds;
use crate::renderer::sky_light::twin::sky_geometry;
use crate::scene::description;
use crate::scene::Scene;

/// Mirrors the push constants of `src/renderer/sky_light/ambient.comp`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct AmbientElementsConstants {
    /// Width, height; z: elements per side.
    pub size: [u32; 4],
}

/// The scene buffers the occluded sky light imports into a frame.
pub struct SkyLightIds {
    pub elements: ResourceId,
    pub triangles: ResourceId,
    pub bvh_nodes: ResourceId,
    pub bvh_triangles: ResourceId,
    /// Which rays of each element side see the sky and which meet a surface: written by
    /// `sky-occlusion`, kept across frames.
    pub transfer: ResourceId,
    /// Each element side's sky irradiance: written by `sky-element-irradiance`, kept while the
    /// sky stays.
    pub irradiance: ResourceId,
    /// The scene's face normals (radiosity caster culling's facing test).
    pub face_normals: ResourceId,
    pub element_count: u32,
    /// Radiosity's buffers (links, solution), kept across frames.
    pub radiosity: Option<RadiosityIds>,
    /// The BVH rays' alpha test, when some material tests alpha.
    pub alpha: Option<BvhAlphaIds>,
}

/// The alpha records of the BVH's triangles and the material tables (`bvh.glsl` with
/// BVH_ALPHA_BINDING).
#[derive(Debug, Clone, Copy)]
pub struct BvhAlphaIds {
    pub index: ResourceId,
    pub triangles: ResourceId,
    pub tables: MaterialIds,
}

impl BvhAlphaIds {
    /// The five bindings after a pass's own, in `bvh.glsl`'s order.
    pub fn bindings(&self) -> [(ResourceId, Access); 5] {
        let t = &self.tables;
        [self.index, self.triangles, t.materials, t.levels, t.texels].map(|id| (id, Access::ComputeRead))
    }
}

/// The sky light's receiver elements, the surface triangles that find them and the
/// occluder BVH, built from the geometry and uploaded once. Its modes read the transfer
/// buffer back in tests and clear the radiosity solution for a fresh solve (TRANSFER_SRC,
/// TRANSFER_DST).
pub const KEPT: vk::BufferUsageFlags = usage(&[
    vk::BufferUsageFlags::STORAGE_BUFFER,
    vk::BufferUsageFlags::TRANSFER_SRC,
    vk::BufferUsageFlags::TRANSFER_DST,
]);
const ELEMENTS: PersistentBuffer = PersistentBuffer {
    name: "sky-elements",
    usage: KEPT,
    contents: |s| bytemuck::cast_slice(&sky_geometry(s).elements.elements).to_vec(),
};
const TRIANGLES: PersistentBuffer = PersistentBuffer {
    name: "sky-triangles",
    usage: KEPT,
    contents: |s| bytemuck::cast_slice(&sky_geometry(s).triangles).to_vec(),
};
const BVH_NODES: PersistentBuffer = PersistentBuffer {
    name: "sky-bvh-nodes",
    usage: KEPT,
    contents: |s| bytemuck::cast_slice(&sky_geometry(s).bvh.nodes).to_vec(),
};
const BVH_TRIANGLES: PersistentBuffer = PersistentBuffer {
    name: "sky-bvh-triangles",
    usage: KEPT,
    contents: |s| bytemuck::cast_slice(&sky_geometry(s).bvh.triangles).to_vec(),
};
/// At least 16 bytes: storage buffers may not be empty.
fn padded(mut bytes: Vec<u8>) -> Vec<u8> {
    bytes.resize(bytes.len().max(16), 0);
    bytes
}
const BVH_ALPHA_INDEX: PersistentBuffer = PersistentBuffer {
    name: "sky-bvh-alpha-index",
    usage: KEPT,
    contents: |s| {
        padded(sky_geometry(s).bvh.alpha.as_ref().map_or(Vec::new(), |a| bytemuck::cast_slice(&a.index).to_vec()))
    },
};
const BVH_ALPHA_TRIANGLES: PersistentBuffer = PersistentBuffer {
    name: "sky-bvh-alpha-triangles",
    usage: KEPT,
    contents: |s| {
        padded(sky_geometry(s).bvh.alpha.as_ref().map_or(Vec::new(), |a| bytemuck::cast_slice(&a.triangles).to_vec()))
    },
};

/// The occluder BVH's buffers, imported for a pass outside the sky light (a sun-hours study).
#[derive(Debug, Clone, Copy)]
pub struct BvhIds {
    pub nodes: ResourceId,
    pub triangles: ResourceId,
    /// Per triangle: its scene index, with `twin::bvh::CASTS`.
    pub ids: ResourceId,
    pub alpha: Option<BvhAlphaIds>,
}

pub fn import_bvh(g: &mut GraphBuilder<RecordCtx>, scene: &Scene, imports: &mut Imports) -> BvhIds {
    let sky = twin::sky_geometry(scene);
    let materials = MaterialIds::import(g, scene, imports);
    let mut import = |buffer: PersistentBuffer, bytes: usize| buffer.import(g, (bytes as u64).max(16), imports);
    let b = &sky.bvh;
    BvhIds {
        nodes: import(BVH_NODES, std::mem::size_of_val(b.nodes.as_slice())),
        triangles: import(BVH_TRIANGLES, std::mem::size_of_val(b.triangles.as_slice())),
        ids: import(radiosity::BVH_IDS, std::mem::size_of_val(b.ids.as_slice())),
        alpha: match (&b.alpha, materials) {
            (Some(a), Some(tables)) => Some(BvhAlphaIds {
                index: import(BVH_ALPHA_INDEX, std::mem::size_of_val(a.index.as_slice())),
                triangles: import(BVH_ALPHA_TRIANGLES, std::mem::size_of_val(a.triangles.as_slice())),
                tables,
            }),
            _ => None,
        },
    }
}

/// Imports the sky light's scene buffers.
pub fn import(
    g: &mut GraphBuilder<RecordCtx>,
    scene: &Scene,
    face_normals: ResourceId,
    materials: Option<MaterialIds>,
    imports: &mut Imports,
) -> SkyLightIds {
    let sky = twin::sky_geometry(scene);
    let count = sky.elements.count() as u64;
    let mut import = |buffer: PersistentBuffer, bytes: usize| buffer.import(g, (bytes as u64).max(16), imports);
    SkyLightIds {
        elements: import(ELEMENTS, std::mem::size_of_val(sky.elements.elements.as_slice())),
        triangles: import(TRIANGLES, std::mem::size_of_val(sky.triangles.as_slice())),
        bvh_nodes: import(BVH_NODES, std::mem::size_of_val(sky.bvh.nodes.as_slice())),
        bvh_triangles: import(BVH_TRIANGLES, std::mem::size_of_val(sky.bvh.triangles.as_slice())),
        transfer: import(occlusion::TRANSFER, occlusion::visibility_bytes(scene) as usize),
        irradiance: import(occlusion::IRRADIANCE, occlusion::irradiance_bytes(scene) as usize),
        face_normals,
        element_count: count as u32,
        alpha: match (&sky.bvh.alpha, materials) {
            (Some(a), Some(tables)) => Some(BvhAlphaIds {
                index: import(BVH_ALPHA_INDEX, std::mem::size_of_val(a.index.as_slice())),
                triangles: import(BVH_ALPHA_TRIANGLES, std::mem::size_of_val(a.triangles.as_slice())),
                tables,
            }),
            _ => None,
        },
        radiosity: scene.file.sky_light.mode.radiosity().then(|| {
            let side_bytes = radiosity::side_buffer_bytes(scene) as usize;
            RadiosityIds {
                materials: import(radiosity::MATERIALS, std::mem::size_of_val(sky.elements.materials.as_slice())),
                bvh_ids: import(radiosity::BVH_IDS, std::mem::size_of_val(sky.bvh.ids.as_slice())),
                links: import(radiosity::LINKS, radiosity::links_bytes(scene) as usize),
                element_objects: import(
                    radiosity::ELEMENT_OBJECTS,
                    std::mem::size_of_val(sky.elements.objects.as_slice()),
                ),
                radiance: [import(radiosity::B0, side_bytes), import(radiosity::B1, side_bytes)],
                bounce: import(radiosity::BOUNCE, side_bytes),
                rays: scene.file.sky_light.bounce_rays,
            }
        }),
    }
}

/// Leaves the occluded sky light's passes out, with the reason, where nothing needs them.
pub fn policy(scene: &Scene, policy: &mut graph::EffectPolicy) {
    if scene.file.sky_light.mode == description::SkyLightMode::Unoccluded {
        policy.disable(Effect::SkyOcclusion, "sky_light.mode is \"unoccluded\": the SH irradiance at the normal");
    }
    let g = &scene.geometry;
    if !g.objects.iter().any(|o| o.index_count > 0 && shadows::visible(scene, o)) {
        policy.disable(Effect::SkyOcclusion, "no surface in view receives sky light");
    }
}

/// Declares the occlusion (or its reuse), the per-element irradiance and the ambient pass.
#[allow(clippy::too_many_arguments)]
pub fn add(
    g: &mut GraphBuilder<RecordCtx>,
    scene: &Scene,
    pipes: Option<&Arc<PipelineCache>>,
    gb: &Gbuffer,
    ids: &SkyLightIds,
    sky: (ResourceId, ResourceId),
    hdr: ResourceId,
    reuse: &renderer::Reuse,
) -> SkyLightOutputs {
    let (transfer_since, links_since) = (reuse.sky_transfer_since, reuse.radiosity_links_since);
    let surface = gb.surface.expect("the occluded sky light draws the G-buffer with its surface attachment");
    let count = ids.element_count;
    let pipeline = |name: &str, shader| pipes.and_then(|p| p.compute(name, shader));
    occlusion::add_visibility(g, scene, pipes, ids, transfer_since);
    let irradiance = occlusion::add_irradiance(g, scene, pipes, ids, sky, reuse);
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
            let plan = radiosity::plan(scene, &reuse.radiosity, links_since, reuse.still);
            let mut uploads = Vec::new();
            radiosity::add_links(g, pipes, ids, r, links_since);
            let solve = radiosity::add(g, scene, pipes, gb, ids, r, irradiance, &plan, &mut uploads);
            let indirect = g.image("indirect", w, h, formats::HDR_FORMAT);
            bindings.push((r.bounce, Access::ComputeRead));
            bindings.push((indirect, Access::ComputeWrite));
            compute_pass::add(
                g,
                "ambient-radiosity",
                Effect::SkyOcclusion,
                pipeline("ambient-radiosity", shaders::SKY_LIGHT_AMBIENT_BOUNCE_COMP),
                &bindings,
                ambient,
                Dispatch::Grid(w, h),
            );
            SkyLightOutputs { radiosity: Some((plan, solve)), indirect: Some(indirect), uploads }
        }
        None => {
            compute_pass::add(
                g,
                "ambient-occluded",
                Effect::SkyOcclusion,
                pipeline("ambient-occluded", shaders::SKY_LIGHT_AMBIENT_COMP),
                &bindings,
                ambient,
                Dispatch::Grid(w, h),
            );
            SkyLightOutputs::default()
        }
    }
}

/// What the sky light's passes produce for the frame's readbacks.
#[derive(Debug, Clone, Default)]
pub struct SkyLightOutputs {
    /// Radiosity's plan for this frame and what its solve leaves to read back.
    pub radiosity: Option<(radiosity::RadiosityPlan, radiosity::RadiosityOutputs)>,
    /// The `indirect` image (radiosity).
    pub indirect: Option<ResourceId>,
    /// Buffers the host fills for this frame.
    pub uploads: Vec<(ResourceId, Vec<u8>)>,
}
