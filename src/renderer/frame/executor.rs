//! Runs compiled frame graphs on the renderer's frames in flight (`frame_context`): a frame's
//! graph built, compiled, bound and submitted; what it computed for later frames noted; a
//! frame that changed nothing reusing the last one's images; graphs that are not frames (a
//! study's batches) run to completion.

use std::collections::BTreeMap;

use ash::vk;

use crate::gpu::memory::Buffer;
use crate::gpu::GpuError;
use crate::graph;
use crate::graph::{CompiledGraph, ResourceId};
use crate::interrupt;
use crate::profile::Profiler;
use crate::renderer;
use crate::renderer::frame::context::RecordCtx;
use crate::renderer::frame::frame_context::{read_back, read_back_sized};
use crate::renderer::frame::images::FrameImages;
use crate::renderer::frame::present_target::PresentTarget;
use crate::renderer::frame::readback::Readback;
use crate::renderer::sky;
use crate::renderer::sky_light::radiosity;
use crate::renderer::{build_frame_graph, effect_policy, FrameGraph, GpuRenderer};
use crate::scene::{Aov, Scene};

/// A graph that is not a frame: its passes, its readbacks and host-written buffers, the
/// persistent scene buffers it imports and the kept buffers (`GpuRenderer::keep_buffer`) it
/// imports by name.
pub struct Job {
    pub graph: graph::GraphBuilder<RecordCtx>,
    pub readbacks: Vec<Readback>,
    pub uploads: Vec<(ResourceId, Vec<u8>)>,
    pub imports: renderer::frame::persistent::Imports,
    pub kept: Vec<(ResourceId, &'static str)>,
}

impl GpuRenderer {
    /// Renders `frames` frames of the scene and returns the last one's images. Every frame is
    /// built, compiled and recorded afresh, as a changing scene would be.
    pub fn render(
        &mut self,
        scene: &Scene,
        aovs: &[Aov],
        frames: u32,
        profiler: &mut Profiler,
    ) -> Result<FrameImages, GpuError> {
        for i in 0..frames.max(1) {
            // Ctrl-C: stop between frames; the caller drops the renderer, which waits for the
            // frames in flight and destroys everything.
            if i > 0 && interrupt::requested() {
                return Err(GpuError::Interrupted);
            }
            profiler.frame = self.frame_number;
            self.reuse.still = i + 1 == frames.max(1);
            let key = renderer::frame_key(scene, aovs, self.captures);
            if let Some(since) = self.unchanged_since(scene, key) {
                // Nothing to redo: the last frame that ran holds this frame's images.
                self.reuse.unchanged_since = Some(since);
                let graph = profiler.cpu("build frame graph", |_| {
                    build_frame_graph(scene, aovs, Some(&self.pipes), self.captures, self.reuse)
                        .graph
                        .compile(&effect_policy(scene))
                });
                self.reuse.unchanged_since = None;
                for p in &graph.reused {
                    profiler.reused(&p.name);
                }
                self.frame_number += 1;
                continue;
            }
            let last = self.frame_number as usize % self.frames.len();
            self.frames[last].retire(profiler)?;
            self.note_radiosity(last, scene);
            self.submit_frame(last, scene, aovs, profiler)?;
            self.last_run = Some((key, self.frame_number, last));
            self.frame_number += 1;
        }
        for i in 0..self.frames.len() {
            let ctx = &mut self.frames[i];
            ctx.retire(profiler)?;
            self.note_radiosity(i, scene);
        }
        let last = self.last_run.map_or(0, |(_, _, context)| context);
        profiler.cpu("readback", |_| read_back(&self.frames[last], scene))
    }

    /// The frame since which nothing this frame depends on has changed (so it can reuse that
    /// frame's images), or None. A radiosity solve still under way is a change.
    fn unchanged_since(&self, scene: &Scene, key: u64) -> Option<u32> {
        self.unchanged_since_frame(scene, key, self.last_run.map(|(k, frame, _)| (k, frame)))
    }

    /// The same against `last` (the key and number of the last frame whose images are kept).
    pub(in crate::renderer) fn unchanged_since_frame(
        &self,
        scene: &Scene,
        key: u64,
        last: Option<(u64, u32)>,
    ) -> Option<u32> {
        if !self.reuse_unchanged_frames {
            return None;
        }
        let (last_key, frame) = last?;
        if last_key != key {
            return None;
        }
        if scene.file.sky_light.mode.radiosity() {
            let plan =
                radiosity::plan(scene, &self.reuse.radiosity, self.reuse.radiosity_links_since, self.reuse.still);
            if plan.gathers > 0 {
                return None;
            }
        }
        Some(frame)
    }

    /// Takes a retired frame's radiosity state into the solve's progress (once).
    pub(in crate::renderer) fn note_radiosity(&mut self, index: usize, scene: &Scene) {
        let ctx = &mut self.frames[index];
        let Some(key) = ctx.radiosity_key.take() else { return };
        for (rb, buffer) in &ctx.readbacks {
            if let (true, Some(bytes)) = (radiosity::is_state(rb, key), buffer.mapped()) {
                let state = radiosity::parse_state(bytes, scene);
                self.reuse.radiosity.retired(key, ctx.frame_number, &state);
            }
        }
    }

    /// The device buffers of a graph's imports: the scene buffers it names (made from `scene`
    /// on first use, kept under their scoped names in the graph, so that two renderings in
    /// one graph keep theirs apart) and the buffers kept by name (`keep_buffer`).
    pub(in crate::renderer) fn imported_buffers(
        &mut self,
        scene: &Scene,
        imports: &renderer::frame::persistent::Imports,
        kept: &[(ResourceId, &'static str)],
        resources: &[graph::ResourceDecl],
    ) -> Result<BTreeMap<ResourceId, vk::Buffer>, GpuError> {
        let key = |id: &ResourceId| resources[id.0 as usize].name.clone();
        let wanted: Vec<_> = imports.iter().map(|(id, which)| (key(id), *which)).collect();
        self.ensure_scene_buffers(scene, &wanted)?;
        let mut out: BTreeMap<ResourceId, vk::Buffer> =
            imports.iter().filter_map(|(id, _)| Some((*id, self.scene_buffers.get(&key(id))?.raw))).collect();
        for (id, name) in kept {
            let buffer =
                self.kept_buffers.get(name).ok_or_else(|| GpuError::Allocation(format!("{name} was never kept")))?;
            out.insert(*id, buffer.raw);
        }
        Ok(out)
    }

    /// Keeps `bytes` on the device under `name` (replacing what was kept there) for jobs to
    /// import: what a study uploads once and every batch reads.
    pub fn keep_buffer(&mut self, name: &'static str, bytes: &[u8]) -> Result<(), GpuError> {
        let usage = vk::BufferUsageFlags::STORAGE_BUFFER;
        let mut padded = bytes.to_vec();
        padded.resize(padded.len().max(16), 0);
        let buffer = Buffer::with_data(&self.device, name, usage, &padded)?;
        // A kept buffer a frame in flight still reads is released only after it retires.
        self.finish()?;
        self.kept_buffers.insert(name, buffer);
        Ok(())
    }

    /// Waits for every frame in flight.
    pub(in crate::renderer) fn finish(&mut self) -> Result<(), GpuError> {
        let mut profiler = Profiler::default();
        for ctx in &mut self.frames {
            ctx.retire(&mut profiler)?;
        }
        Ok(())
    }

    /// Runs a graph that is not a frame (a study's batch) to completion and returns what its
    /// readbacks parsed. Its passes are timed and labelled like a frame's, on the profile's
    /// next frame number.
    pub fn run_job(&mut self, scene: &Scene, job: Job, profiler: &mut Profiler) -> Result<FrameImages, GpuError> {
        if let Some(e) = self.pipes.take_error() {
            return Err(e);
        }
        profiler.frame = self.frame_number;
        let index = self.frame_number as usize % self.frames.len();
        self.frames[index].retire(profiler)?;
        self.note_radiosity(index, scene);
        let imports = self.imported_buffers(scene, &job.imports, &job.kept, &job.graph.resources)?;
        let graph = profiler.cpu("compile job graph", |_| job.graph.compile(&graph::EffectPolicy::default()));
        let ctx = &mut self.frames[index];
        let mut record = ctx.bind(&graph, imports, job.readbacks, job.uploads)?;
        profiler.cpu("record", |_| ctx.record(graph, &mut record))?;
        profiler.cpu("submit", |p| ctx.submit(p))?;
        ctx.frame_number = self.frame_number;
        self.frame_number += 1;
        // The job's results are not a frame's: a later frame must not reuse its context's images.
        self.last_run = None;
        ctx.retire(profiler)?;
        profiler.cpu("readback", |_| read_back_sized(&self.frames[index], scene, 0, 0))
    }

    /// Transient images alive in all frame contexts (what the pool holds between frames).
    pub fn transient_images(&self) -> usize {
        self.frames.iter().map(|f| f.transient.len()).sum()
    }

    /// The host-written buffers the frame contexts keep, by handle (tests: the ring is reused,
    /// not remade each frame).
    pub fn upload_buffers(&self) -> Vec<vk::Buffer> {
        self.frames.iter().flat_map(|f| f.upload_handles()).collect()
    }

    /// The compiled graph of the frame, for `--explain` and tests.
    pub fn compile(&self, scene: &Scene, aovs: &[Aov]) -> CompiledGraph<RecordCtx> {
        let mut reuse = self.reuse;
        reuse.unchanged_since = self.unchanged_since(scene, renderer::frame_key(scene, aovs, self.captures));
        build_frame_graph(scene, aovs, Some(&self.pipes), self.captures, reuse).graph.compile(&effect_policy(scene))
    }

    fn submit_frame(
        &mut self,
        index: usize,
        scene: &Scene,
        aovs: &[Aov],
        profiler: &mut Profiler,
    ) -> Result<(), GpuError> {
        let fg = profiler
            .cpu("build frame graph", |_| build_frame_graph(scene, aovs, Some(&self.pipes), self.captures, self.reuse));
        self.submit_graph(index, scene, fg, None, profiler)
    }

    /// Compiles, binds (with the window's image for the graph's presented image, where there
    /// is one), records and submits a frame's graph on frame context `index`, and notes what
    /// it computed for later frames.
    pub(in crate::renderer) fn submit_graph(
        &mut self,
        index: usize,
        scene: &Scene,
        fg: FrameGraph,
        target: Option<PresentTarget>,
        profiler: &mut Profiler,
    ) -> Result<(), GpuError> {
        // A pipeline a pass asked for and could not have: its pass would record nothing.
        if let Some(e) = self.pipes.take_error() {
            return Err(e);
        }
        let imports = self.imported_buffers(scene, &fg.imports, &fg.kept, &fg.graph.resources)?;
        let radiosity_plan = fg.radiosity_plan.clone();
        let (graph, readbacks, uploads) = profiler
            .cpu("compile frame graph", |_| (fg.graph.compile(&effect_policy(scene)), fg.readbacks, fg.uploads));
        profiler.memory.insert(profiler.frame, graph.memory());
        let computed = Computed::of(&graph, "");
        for p in &graph.reused {
            profiler.reused(&p.name);
        }
        let ctx = &mut self.frames[index];
        let mut record = ctx.bind_presenting(&graph, imports, readbacks, uploads, target)?;
        profiler.cpu("record", |_| ctx.record(graph, &mut record))?;
        profiler.cpu("submit", |p| ctx.submit(p))?;
        ctx.frame_number = profiler.frame;
        computed.note(&mut self.reuse, scene, profiler.frame);
        if let Some(plan) = radiosity_plan {
            self.reuse.radiosity.submitted(&plan, profiler.frame);
            ctx.radiosity_key = (plan.gathers > 0).then_some(plan.key);
        }
        Ok(())
    }
}

/// What a frame computes that later frames keep (the submission's end-of-frame barrier makes
/// its writes visible to them), for one rendering in its graph (`scope`, as
/// `GraphBuilder::set_scope` named its passes).
pub(in crate::renderer) struct Computed {
    transfer: bool,
    links: bool,
    sky: bool,
    irradiance: bool,
}

impl Computed {
    pub(in crate::renderer) fn of(graph: &CompiledGraph<RecordCtx>, scope: &str) -> Computed {
        let scheduled = |name: &str| {
            graph.is_scheduled(&if scope.is_empty() { name.to_string() } else { format!("{scope}/{name}") })
        };
        Computed {
            transfer: scheduled("sky-occlusion"),
            links: scheduled("radiosity-links"),
            sky: scheduled("sky-sh"),
            irradiance: scheduled("sky-element-irradiance"),
        }
    }

    /// Notes in `reuse` what `frame` computed for `scene`.
    pub(in crate::renderer) fn note(&self, reuse: &mut renderer::Reuse, scene: &Scene, frame: u32) {
        if self.transfer {
            reuse.sky_transfer_since = Some(frame);
        }
        if self.links {
            reuse.radiosity_links_since = Some(frame);
        }
        if self.sky {
            reuse.sky_since = Some((sky::sky_key(scene), frame));
        }
        if self.irradiance {
            let key = crate::renderer::sky_light::occlusion::irradiance_key(scene);
            reuse.sky_irradiance_since = Some((key, frame));
        }
    }
}
