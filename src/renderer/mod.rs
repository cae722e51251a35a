//! The GPU renderer: builds the frame graph from the scene each frame (one file per pass),
//! compiles it, binds physical resources and records it. See `executor` for the frame loop.

pub mod ar;
pub mod frame;
pub mod gbuffer;
pub mod lighting;
pub mod overlay;
pub mod shadows;
pub mod sky;
pub mod sky_light;
pub mod sun_hours;

use std::sync::Arc;

use crate::gpu::memory::Buffer;
use crate::gpu::{shaders, Device, GpuError};
use crate::graph;
use crate::graph::{CompiledGraph, Effect, EffectPolicy, GraphBuilder, ResourceId};
use crate::scene::description::SkyLightMode;
use crate::scene::{Aov, Scene};
use frame::compute_pass;
use frame::context::RecordCtx;
use frame::persistent::{Imports, PersistentBuffer};
use frame::pipeline_cache::PipelineCache;
use frame::readback::{self, Readback};
use sky_light::radiosity;

pub use frame::frame_context::FrameContext;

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
    sky_light::policy(scene, &mut policy);
    lighting::emission::policy(scene, &mut policy);
    policy
}

/// A graph and what the executor needs to bind and read it back.
pub struct FrameGraph {
    pub graph: GraphBuilder<RecordCtx>,
    pub readbacks: Vec<Readback>,
    /// Imported buffers the executor fills from the host before the frame runs.
    pub uploads: Vec<(graph::ResourceId, Vec<u8>)>,
    /// The persistent buffers this graph imports, by the id each has in it.
    pub imports: Imports,
    /// What the frame does with the radiosity solve.
    pub radiosity_plan: Option<radiosity::RadiosityPlan>,
    /// Buffers the renderer keeps by name that this graph imports (`GpuRenderer::keep_buffer`).
    pub kept: Vec<(graph::ResourceId, &'static str)>,
}

/// Intermediate results a frame can also read back, for tests that hold GPU steps to their
/// CPU twins.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub struct Captures {
    /// The shadow volumes' silhouette records (with multiplicities).
    pub silhouettes: bool,
    /// The shadow maps' depth atlas, moments and layer bounds (HSM: its cells and their list).
    pub shadow_maps: bool,
    /// What a shadow technique counts of its own work (HSM: the lookups its moments settled).
    pub shadow_statistics: bool,
    /// The sky occlusion's transfer buffer.
    pub sky_transfer: bool,
    /// Radiosity caster culling's flags per element side.
    pub culling_flags: bool,
    /// The sky-view LUT's texels.
    pub sky_lut: bool,
}

/// What earlier frames computed that this one may reuse, and whether this frame must show
/// finished work.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Reuse {
    /// The frame since which the sky transfer buffer holds this geometry's transfers.
    pub sky_transfer_since: Option<u32>,
    /// The frame since which the radiosity links hold this geometry's.
    pub radiosity_links_since: Option<u32>,
    /// How far the radiosity solve has got.
    pub radiosity: radiosity::RadiosityProgress,
    /// The frame is the last of a render (a still): the solve runs to its tolerance.
    pub still: bool,
    /// The sky (`sky::sky_key`) whose LUT and SH the kept buffers hold, and since when.
    pub sky_since: Option<(u64, u32)>,
    /// The key (`sky_light::occlusion::irradiance_key`) of the sky the kept element irradiance
    /// was computed under, and in which frame.
    pub sky_irradiance_since: Option<(u64, u32)>,
    /// Nothing the frame depends on changed since this frame: every pass is reused.
    pub unchanged_since: Option<u32>,
}

/// What a whole frame depends on: the scene's settings, camera, sun and sky, its geometry,
/// the AOVs asked for and the captures. Equal keys on consecutive frames: nothing to redo.
pub fn frame_key(scene: &Scene, aovs: &[Aov], captures: Captures) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    format!("{:?}", scene.file).hash(&mut h);
    format!("{:?} {:?} {:?} {:?}", scene.camera, scene.lighting.sun, scene.lighting.sun_direction, scene.instant)
        .hash(&mut h);
    sky::sky_key(scene).hash(&mut h);
    scene.geometry_hash().hash(&mut h);
    // The tone map's exposure is the scene's lighting, not its file (the viewer steps it).
    scene.lighting.exposure_scale.to_bits().hash(&mut h);
    (aovs, captures).hash(&mut h);
    h.finish()
}

/// What one rendering of a scene declared into a graph: its images and what the executor
/// needs to bind and run them.
pub struct View {
    pub hdr: ResourceId,
    pub gbuffer: gbuffer::Gbuffer,
    pub visibility: ResourceId,
    pub sky: sky::SkyIds,
    pub shadow_readbacks: Vec<Readback>,
    pub uploads: Vec<(graph::ResourceId, Vec<u8>)>,
    pub imports: Imports,
    pub sky_light: Option<sky_light::SkyLightIds>,
    pub sky_outputs: sky_light::SkyLightOutputs,
    /// The HDR image with the sky and sky light in it, where `ViewOptions::keep_sky_lit` asked.
    pub sky_lit: Option<ResourceId>,
}

/// How one rendering in a graph works with another (AR's with and without the virtual
/// objects); the default renders alone.
#[derive(Debug, Clone, Copy, Default)]
pub struct ViewOptions {
    /// The other rendering's sky (parameters, LUT, SH: the same sun and sky), read instead of
    /// computing one.
    pub shared_sky: Option<sky::SkyIds>,
    /// The other rendering's G-buffer, lit instead of drawing one: it sees this scene's
    /// surfaces and some this one lacks, which its normal's w marks (`virtual_triangles`).
    /// Taken only where the sky light keeps nothing per triangle (`sky_light.mode`
    /// "unoccluded"), since the other scene numbers its triangles differently.
    pub shared_gbuffer: Option<gbuffer::Gbuffer>,
    /// The triangles [x, y) of this scene that are virtual objects, marked in its G-buffer.
    pub virtual_triangles: Option<(u32, u32)>,
    /// Keep the HDR image with the sky and sky light in it (`View::sky_lit`), for another
    /// rendering lighting this G-buffer under the same unoccluded sky light.
    pub keep_sky_lit: bool,
    /// Start from another rendering's kept sky-lit image (`keep_sky_lit`) instead of drawing
    /// the sky and sky light: only with its G-buffer and an unoccluded sky light.
    pub shared_sky_lit: Option<ResourceId>,
}

/// Declares one rendering of `scene` into `g` (under the graph's current scope): the
/// G-buffer, the shadow technique's `visibility`, the sky and sky light, the sun and emission
/// into its HDR image, taking from another rendering in the graph what `options` say.
pub fn add_view(
    g: &mut GraphBuilder<RecordCtx>,
    scene: &Scene,
    pipes: Option<&Arc<PipelineCache>>,
    captures: Captures,
    reuse: &Reuse,
    options: ViewOptions,
) -> View {
    let geo = &scene.geometry;
    let mut imports = Imports::new();
    let geometry = gbuffer::GeometryIds {
        vertices: gbuffer::VERTICES.import(g, std::mem::size_of_val(geo.vertices.as_slice()) as u64, &mut imports),
        indices: gbuffer::INDICES.import(g, std::mem::size_of_val(geo.indices.as_slice()) as u64, &mut imports),
        face_normals: gbuffer::FACE_NORMALS.import(
            g,
            std::mem::size_of_val(geo.face_normals.as_slice()) as u64,
            &mut imports,
        ),
        index_count: geo.indices.len() as u32,
        materials: gbuffer::materials::MaterialIds::import(g, scene, &mut imports),
    };
    let sky_light = if scene.file.sky_light.mode == SkyLightMode::Unoccluded {
        // Declared so that `--explain` says why it does not run.
        g.pass("sky-occlusion", Effect::SkyOcclusion);
        None
    } else {
        Some(sky_light::import(g, scene, geometry.face_normals, geometry.materials, &mut imports))
    };
    let gb = match options.shared_gbuffer {
        Some(gb) if sky_light.is_none() => gb,
        _ => {
            gbuffer::add(g, scene, pipes, &geometry, sky_light.as_ref().map(|s| s.triangles), options.virtual_triangles)
        }
    };
    let (visibility, shadow_plan) = shadows::add(g, scene, pipes, &gb, &geometry, &mut imports, captures);
    let share = lighting::LightingShare {
        sky: options.shared_sky,
        keep_sky_lit: options.keep_sky_lit,
        sky_lit: options.shared_sky_lit.filter(|_| options.shared_gbuffer.is_some()),
    };
    let lit = lighting::add(g, scene, pipes, &gb, visibility, sky_light.as_ref(), reuse, &mut imports, share);
    let (hdr, sky, sky_params, mut sky_outputs) = (lit.hdr, lit.sky, lit.params, lit.outputs);
    let mut uploads = match sky_params {
        Some(params) => vec![(sky.params, bytemuck::bytes_of(&params).to_vec())],
        None => Vec::new(),
    };
    uploads.extend(shadow_plan.uploads);
    uploads.extend(std::mem::take(&mut sky_outputs.uploads));
    lighting::emission::add(g, scene, pipes, &gb, &geometry, hdr);
    View {
        hdr,
        gbuffer: gb,
        visibility,
        sky,
        shadow_readbacks: shadow_plan.readbacks,
        uploads,
        imports,
        sky_light,
        sky_outputs,
        sky_lit: lit.sky_lit,
    }
}

/// Declares this frame's passes. With `pipes == None` the passes are declared but record
/// nothing: enough to compile, explain and test the graph without a device.
pub fn build_frame_graph(
    scene: &Scene,
    aovs: &[Aov],
    pipes: Option<&Arc<PipelineCache>>,
    captures: Captures,
    reuse: Reuse,
) -> FrameGraph {
    let mut g = GraphBuilder::<RecordCtx>::default();
    let View {
        hdr, gbuffer: gb, visibility, sky, shadow_readbacks, uploads, mut imports, sky_light, sky_outputs, ..
    } = add_view(&mut g, scene, pipes, captures, &reuse, ViewOptions::default());
    let ldr = lighting::add_tonemap(&mut g, scene, pipes, hdr);
    let mut readbacks = vec![
        readback::add(
            &mut g,
            "hdr",
            hdr,
            readback::into(|_, b, _, f| {
                f.hdr = bytemuck::pod_collect_to_vec(b);
                Ok(())
            }),
        ),
        readback::add(
            &mut g,
            "ldr",
            ldr,
            readback::into(|_, b, _, f| {
                f.ldr = bytemuck::pod_collect_to_vec(b);
                Ok(())
            }),
        ),
        // 144 bytes: always read back so the frame reports the sky light it used.
        readback::add_buffer(&mut g, "sky-sh", sky.sh, sky::SH_BYTES, sky::read_sh()),
    ];
    readbacks.extend(shadow_readbacks);
    if let (Some((plan, solve)), Some(s)) = (&sky_outputs.radiosity, &sky_light) {
        if let Some(state) = solve.state {
            readbacks.push(radiosity::state_readback(&mut g, scene, state, plan.key));
        }
        if let (Some(flags), true) = (solve.flags, captures.culling_flags) {
            let bytes = (2 * s.element_count as u64 * 4).max(16);
            readbacks.push(readback::add_buffer(
                &mut g,
                "culling-flags",
                flags,
                bytes,
                radiosity::culling::read_flags(),
            ));
        }
    }
    if let (Some(lut), true) = (sky.lut, captures.sky_lut) {
        let bytes = sky::lut_bytes(scene);
        readbacks.push(readback::add_buffer(&mut g, "sky-lut", lut, bytes, sky::read_lut()));
    }
    if let (Some(s), true) = (&sky_light, captures.sky_transfer) {
        readbacks.push(readback::add_buffer(
            &mut g,
            "sky-visibility",
            s.transfer,
            sky_light::occlusion::visibility_bytes(scene),
            sky_light::occlusion::read_transfer(),
        ));
    }
    for &aov in aovs {
        let image = match aov {
            Aov::Depth => gb.view_depth,
            Aov::Normal => gb.normal,
            Aov::Albedo => gb.albedo,
            Aov::Visibility => visibility,
            Aov::Indirect => match sky_outputs.indirect {
                Some(image) => image,
                None => {
                    // No bounce light this frame: the AOV is zero.
                    let (w, h) = (scene.camera.width, scene.camera.height);
                    let image = g.image("indirect", w, h, frame::formats::HDR_FORMAT);
                    compute_pass::add(
                        &mut g,
                        "indirect-none",
                        Effect::Aov,
                        pipes.and_then(|p| p.compute("clear-image", shaders::FRAME_CLEAR_IMAGE_COMP)),
                        &[(image, graph::Access::ComputeWrite)],
                        lighting::ClearImageConstants { size: [w, h, 0, 0] },
                        compute_pass::Dispatch::Grid(w, h),
                    );
                    image
                }
            },
        };
        readbacks.push(readback::add(&mut g, aov.name(), image, readback::aov(aov)));
    }
    imports.sort_by_key(|(id, _)| *id);
    let radiosity_plan = sky_outputs.radiosity.map(|(plan, _)| plan);
    if let Some(frame) = reuse.unchanged_since {
        g.reuse_all(&format!("nothing changed since frame {frame}"));
    }
    FrameGraph { graph: g, readbacks, uploads, imports, radiosity_plan, kept: Vec::new() }
}

/// Compiles the scene's graph without a device: what `--explain` prints.
pub fn compile_for_explain(scene: &Scene, aovs: &[Aov]) -> CompiledGraph<RecordCtx> {
    build_frame_graph(scene, aovs, None, Captures::default(), Reuse::default()).graph.compile(&effect_policy(scene))
}

pub struct GpuRenderer {
    pub device: Arc<Device>,
    /// What frames also read back (tests).
    pub captures: Captures,
    pipes: Arc<PipelineCache>,
    /// The techniques' persistent buffers, by their scoped name in the graph
    /// (`frame::persistent`).
    scene_buffers: std::collections::BTreeMap<String, Buffer>,
    frames: Vec<FrameContext>,
    frame_number: u32,
    /// What earlier frames left that later ones reuse.
    reuse: Reuse,
    /// The same for the other renderings a graph holds, by scope (AR's `without`).
    scoped_reuse: std::collections::BTreeMap<&'static str, Reuse>,
    /// The last frame that ran: its key (`frame_key`), number and frame context, whose
    /// readbacks hold its images.
    last_run: Option<(u64, u32, usize)>,
    /// A frame with nothing changed since the last one reuses its images (on by default;
    /// `--recompute` and the benches turn it off to time every frame).
    pub reuse_unchanged_frames: bool,
    /// Buffers kept by name for jobs (`keep_buffer`), apart from the scene's.
    kept_buffers: std::collections::BTreeMap<&'static str, Buffer>,
    /// The last window frame whose image is kept (`frame::window::LAST_FRAME`).
    kept_window: Option<frame::window::KeptWindowFrame>,
}

impl Drop for GpuRenderer {
    /// A frame still in flight (a window's, which nothing waited on) reads the scene's buffers:
    /// they go only after it.
    fn drop(&mut self) {
        let _ = self.finish();
    }
}

/// Two frames in flight: the CPU builds and records one while the GPU runs the other.
pub const FRAMES_IN_FLIGHT: usize = 2;

impl GpuRenderer {
    pub fn new(device: Arc<Device>, scene: &Scene) -> Result<Self, GpuError> {
        let pipes = Arc::new(PipelineCache::new(&device));
        Self::with_pipelines(device, pipes, scene)
    }

    /// A renderer for another scene that reuses the pipelines an earlier one made (sweeps over
    /// many scenes compile each shader once). The scene's buffers are its own.
    pub fn with_pipelines(device: Arc<Device>, pipes: Arc<PipelineCache>, scene: &Scene) -> Result<Self, GpuError> {
        let frames = (0..FRAMES_IN_FLIGHT).map(|_| FrameContext::new(&device)).collect::<Result<_, _>>()?;
        let mut r = Self {
            device,
            captures: Captures::default(),
            pipes,
            scene_buffers: Default::default(),
            frames,
            frame_number: 0,
            reuse: Reuse::default(),
            scoped_reuse: Default::default(),
            last_run: None,
            reuse_unchanged_frames: true,
            kept_buffers: Default::default(),
            kept_window: None,
        };
        // The buffers every frame draws; a technique's own are made when a frame first asks.
        let every_frame = [gbuffer::VERTICES, gbuffer::INDICES, gbuffer::FACE_NORMALS];
        r.ensure_scene_buffers(scene, &every_frame.map(|b| (b.name.to_string(), b)))?;
        Ok(r)
    }

    /// The pipelines the passes have asked for so far.
    pub fn pipelines(&self) -> &PipelineCache {
        &self.pipes
    }

    /// The pipeline cache, to share with `with_pipelines`.
    pub fn shared_pipelines(&self) -> Arc<PipelineCache> {
        self.pipes.clone()
    }

    /// Uploads the scene buffers in `which` (by the key each is kept under) that do not exist
    /// yet (staged, device-local).
    fn ensure_scene_buffers(&mut self, scene: &Scene, which: &[(String, PersistentBuffer)]) -> Result<(), GpuError> {
        for (key, b) in which {
            if !self.scene_buffers.contains_key(key) {
                let bytes = (b.contents)(scene);
                self.scene_buffers.insert(key.clone(), Buffer::with_data(&self.device, b.name, b.usage, &bytes)?);
            }
        }
        Ok(())
    }
}
