//! Runs compiled frame graphs: per frame in flight a command buffer, fence, timestamp pool,
//! pipeline statistics pool, transient images and readback buffers; barriers recorded from the
//! graph; a timestamp scope, a statistics query and a debug label around every pass (barriers
//! inside them, so no pass hides work).

use std::collections::BTreeMap;
use std::sync::Arc;

use ash::vk;
use gpu_allocator::MemoryLocation;

use crate::gpu::commands;
use crate::gpu::commands::{begin_label, command_pool_with_buffer, end_label, pipeline_barrier};
use crate::gpu::memory::{aspect_of, subresource_range, Buffer, BufferDesc, Image, ImageDesc};
use crate::gpu::statistics::StatisticsPool;
use crate::gpu::timing::TimestampPool;
use crate::gpu::{Device, GpuError};
use crate::graph;
use crate::graph::{CompiledGraph, ResourceDesc, ResourceId};
use crate::interrupt;
use crate::profile::{GpuClock, Profiler, Track};
use crate::renderer;
use crate::renderer::frame::context::{ImageHandle, RecordCtx};
use crate::renderer::frame::images::FrameImages;
use crate::renderer::frame::readback::Readback;
use crate::renderer::sky;
use crate::renderer::sky_light::radiosity;
use crate::renderer::{build_frame_graph, effect_policy, GpuRenderer};
use crate::scene::{Aov, Scene};

const MAX_PASSES: u32 = 64;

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

pub struct FrameContext {
    device: Arc<Device>,
    pool: vk::CommandPool,
    cmd: vk::CommandBuffer,
    fence: vk::Fence,
    in_flight: bool,
    timestamps: TimestampPool,
    /// None where the device cannot count.
    statistics: Option<StatisticsPool>,
    /// The device tick and the profiler's host time read together just before the submission.
    calibration: Option<(u64, u64)>,
    /// Transient images, reused from frame to frame while the graph asks for the same ones.
    transient: Vec<(String, ImageDesc, Image)>,
    readbacks: Vec<(Readback, Buffer)>,
    /// Transient buffers, reused like the images.
    transient_buffers: Vec<(String, BufferDesc, Buffer)>,
    /// Host-written buffers of this frame (parameters).
    uploads: Vec<Buffer>,
    submitted_at_ns: u64,
    frame_number: u32,
    /// The radiosity solve this frame's state readback belongs to.
    radiosity_key: Option<u64>,
}

impl FrameContext {
    pub fn new(device: &Arc<Device>) -> Result<Self, GpuError> {
        // The timestamp pool first: it cleans up after itself, so a failure below leaks nothing.
        let timestamps = TimestampPool::new(device, MAX_PASSES)?;
        let statistics = StatisticsPool::new(device, MAX_PASSES)?;
        let (pool, cmd) = command_pool_with_buffer(device)?;
        // SAFETY: plain object creation; destroyed in Drop after the fence is waited on.
        let fence = match unsafe { device.raw.create_fence(&vk::FenceCreateInfo::default(), None) } {
            Ok(f) => f,
            Err(e) => {
                unsafe { device.raw.destroy_command_pool(pool, None) };
                return Err(e.into());
            }
        };
        Ok(Self {
            device: device.clone(),
            pool,
            cmd,
            fence,
            in_flight: false,
            timestamps,
            statistics,
            calibration: None,
            transient: Vec::new(),
            readbacks: Vec::new(),
            transient_buffers: Vec::new(),
            uploads: Vec::new(),
            submitted_at_ns: 0,
            frame_number: 0,
            radiosity_key: None,
        })
    }

    /// Waits for this context's last frame, if any, and records its GPU scopes. Resources the
    /// frame used are only released or reused after this.
    fn retire(&mut self, profiler: &mut Profiler) -> Result<(), GpuError> {
        if !self.in_flight {
            return Ok(());
        }
        let waited = commands::wait_fence(&self.device, self.fence, &format!("frame {}", self.frame_number));
        // Whatever happened, this frame is over: a lost device will not signal it later.
        self.in_flight = false;
        waited?;
        let frame = profiler.frame;
        profiler.frame = self.frame_number;
        let scopes = self.timestamps.read()?;
        let origin = self.gpu_origin_ns(scopes.origin_ticks, profiler);
        for s in scopes.scopes {
            profiler.record(&s.name, Track::Gpu, origin + s.begin_ns, s.end_ns - s.begin_ns);
        }
        if let Some(pool) = &self.statistics {
            for (name, stats) in pool.read()? {
                profiler.statistics(&name, stats);
            }
        }
        profiler.frame = frame;
        Ok(())
    }

    /// Where the frame's first timestamp sits on the profiler's time line: from the
    /// calibration taken at submission where the device has one, else the submission's time.
    fn gpu_origin_ns(&self, origin_ticks: u64, profiler: &mut Profiler) -> u64 {
        if let Some((ticks, host_ns)) = self.calibration {
            let (mask, period) = self.timestamps.clock();
            let since = (origin_ticks.wrapping_sub(ticks) & mask) as f64 * period;
            // A frame starts after its submission; anything else (a counter that wrapped, a
            // device that reset its clock) is not trusted.
            if since < 60e9 {
                if profiler.gpu_clock.is_none() {
                    profiler.gpu_clock = Some(GpuClock::Calibrated);
                }
                return host_ns + since as u64;
            }
        }
        profiler.gpu_clock = Some(GpuClock::Submission);
        self.submitted_at_ns
    }

    fn image_for(&mut self, name: &str, desc: ImageDesc) -> Result<ImageHandle, GpuError> {
        let found = self.transient.iter().position(|(n, d, _)| n == name && *d == desc);
        let index = match found {
            Some(i) => i,
            None => {
                let image = Image::new(&self.device, name, desc)?;
                self.transient.push((name.to_string(), desc, image));
                self.transient.len() - 1
            }
        };
        let image = &self.transient[index].2;
        Ok(ImageHandle { raw: image.raw, view: image.view, desc })
    }

    fn buffer_for(&mut self, name: &str, desc: BufferDesc) -> Result<vk::Buffer, GpuError> {
        if let Some((_, _, b)) = self.transient_buffers.iter().find(|(n, d, _)| n == name && *d == desc) {
            return Ok(b.raw);
        }
        let buffer = Buffer::new(&self.device, name, desc)?;
        let raw = buffer.raw;
        self.transient_buffers.push((name.to_string(), desc, buffer));
        Ok(raw)
    }
}

impl Drop for FrameContext {
    fn drop(&mut self) {
        // Wait for the GPU before destroying what it may still use (bounded: a lost device
        // must not hang the exit).
        if self.in_flight {
            let _ = commands::wait_fence(&self.device, self.fence, "the last frame");
        }
        // SAFETY: the frame has retired (or the device is lost, when nothing runs any more).
        unsafe {
            self.device.raw.destroy_fence(self.fence, None);
            self.device.raw.destroy_command_pool(self.pool, None);
        }
    }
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
        if !self.reuse_unchanged_frames {
            return None;
        }
        let (last_key, frame, _) = self.last_run?;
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
    fn note_radiosity(&mut self, index: usize, scene: &Scene) {
        let ctx = &mut self.frames[index];
        let Some(key) = ctx.radiosity_key.take() else { return };
        for (rb, buffer) in &ctx.readbacks {
            if let (true, Some(bytes)) = (radiosity::is_state(rb, key), buffer.mapped()) {
                let state = radiosity::parse_state(bytes, scene);
                self.reuse.radiosity.retired(key, ctx.frame_number, &state);
            }
        }
    }

    /// The device buffers of a graph's imports: the scene buffers it names (made on first use)
    /// and the buffers kept by name (`keep_buffer`).
    fn imported_buffers(
        &mut self,
        scene: &Scene,
        imports: &renderer::frame::persistent::Imports,
        kept: &[(ResourceId, &'static str)],
    ) -> Result<BTreeMap<ResourceId, vk::Buffer>, GpuError> {
        let wanted: Vec<_> = imports.iter().map(|(_, which)| *which).collect();
        self.ensure_scene_buffers(scene, &wanted)?;
        let mut out: BTreeMap<ResourceId, vk::Buffer> =
            imports.iter().filter_map(|(id, which)| Some((*id, self.scene_buffers.get(which.name)?.raw))).collect();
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
    fn finish(&mut self) -> Result<(), GpuError> {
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
        let imports = self.imported_buffers(scene, &job.imports, &job.kept)?;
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
        // A pipeline a pass asked for and could not have: its pass would record nothing.
        if let Some(e) = self.pipes.take_error() {
            return Err(e);
        }
        let imports = self.imported_buffers(scene, &fg.imports, &[])?;
        let radiosity_plan = fg.radiosity_plan.clone();
        let (graph, readbacks, uploads) = profiler
            .cpu("compile frame graph", |_| (fg.graph.compile(&effect_policy(scene)), fg.readbacks, fg.uploads));
        profiler.memory.insert(profiler.frame, graph.memory());
        // What this frame computes that later frames keep (the submission's end-of-frame
        // barrier makes its writes visible to them).
        let computes_transfer = graph.is_scheduled("sky-occlusion");
        let computes_links = graph.is_scheduled("radiosity-links");
        let computes_sky = graph.is_scheduled("sky-sh");
        let computes_irradiance = graph.is_scheduled("sky-element-irradiance");
        for p in &graph.reused {
            profiler.reused(&p.name);
        }
        let ctx = &mut self.frames[index];
        let mut record = ctx.bind(&graph, imports, readbacks, uploads)?;
        profiler.cpu("record", |_| ctx.record(graph, &mut record))?;
        profiler.cpu("submit", |p| ctx.submit(p))?;
        ctx.frame_number = profiler.frame;
        if computes_transfer {
            self.reuse.sky_transfer_since = Some(profiler.frame);
        }
        if computes_links {
            self.reuse.radiosity_links_since = Some(profiler.frame);
        }
        if computes_sky {
            self.reuse.sky_since = Some((sky::sky_key(scene), profiler.frame));
        }
        if computes_irradiance {
            let key = crate::renderer::sky_light::occlusion::irradiance_key(scene);
            self.reuse.sky_irradiance_since = Some((key, profiler.frame));
        }
        if let Some(plan) = radiosity_plan {
            self.reuse.radiosity.submitted(&plan, profiler.frame);
            ctx.radiosity_key = (plan.gathers > 0).then_some(plan.key);
        }
        Ok(())
    }
}

impl FrameContext {
    /// Physical resources for everything the scheduled passes touch: transient images and
    /// buffers from this context's pool (ones no longer asked for are released: the context's
    /// last frame has retired, so nothing still uses them), host-written parameters, readback
    /// buffers.
    fn bind(
        &mut self,
        graph: &CompiledGraph<RecordCtx>,
        imports: BTreeMap<ResourceId, vk::Buffer>,
        readbacks: Vec<Readback>,
        uploads: Vec<(ResourceId, Vec<u8>)>,
    ) -> Result<RecordCtx, GpuError> {
        let device = self.device.clone();
        let mut images = BTreeMap::new();
        let mut buffers = imports;
        let mut used_images = Vec::new();
        let mut used_buffers = Vec::new();
        for (&id, &usage) in &graph.image_usage {
            let decl = &graph.resources[id.0 as usize];
            if let ResourceDesc::Image { width, height, format } = decl.desc {
                let desc = ImageDesc { width, height, format, usage };
                images.insert(id, self.image_for(&decl.name, desc)?);
                used_images.push((decl.name.clone(), desc));
            }
        }
        for (&id, &usage) in &graph.buffer_usage {
            let decl = &graph.resources[id.0 as usize];
            if let ResourceDesc::Buffer { size } = decl.desc {
                let desc = BufferDesc { size, usage, location: MemoryLocation::GpuOnly };
                buffers.insert(id, self.buffer_for(&decl.name, desc)?);
                used_buffers.push((decl.name.clone(), desc));
            }
        }
        self.transient.retain(|(n, d, _)| used_images.iter().any(|(un, ud)| un == n && ud == d));
        self.transient_buffers.retain(|(n, d, _)| used_buffers.iter().any(|(un, ud)| un == n && ud == d));

        // Parameters written by the host. Host writes before the submission are visible to it
        // (vkQueueSubmit's implicit host-write ordering), so no barrier is needed.
        self.uploads.clear();
        for (id, bytes) in uploads.into_iter().filter(|(id, _)| graph.buffer_usage.contains_key(id)) {
            // Storage, plus whatever else the frame does with it (a test may copy it out).
            let usage = vk::BufferUsageFlags::STORAGE_BUFFER | graph.buffer_usage.get(&id).copied().unwrap_or_default();
            let desc = BufferDesc { size: bytes.len() as u64, usage, location: MemoryLocation::CpuToGpu };
            let mut buffer = Buffer::new(&device, &graph.resources[id.0 as usize].name, desc)?;
            buffer
                .mapped_mut()
                .ok_or_else(|| GpuError::Allocation("upload buffer is not mapped".into()))?
                .copy_from_slice(&bytes);
            buffers.insert(id, buffer.raw);
            self.uploads.push(buffer);
        }
        self.readbacks.clear();
        for rb in readbacks.into_iter().filter(|rb| graph.buffer_usage.contains_key(&rb.buffer)) {
            let desc = BufferDesc {
                size: rb.size(),
                usage: vk::BufferUsageFlags::TRANSFER_DST,
                location: MemoryLocation::GpuToCpu,
            };
            let buffer = Buffer::new(&device, &format!("readback {}", rb.what), desc)?;
            buffers.insert(rb.buffer, buffer.raw);
            self.readbacks.push((rb, buffer));
        }
        Ok(RecordCtx { device, cmd: self.cmd, images, buffers, error: None })
    }

    /// Records every scheduled pass: a debug label, a timestamp scope with the pass's barriers
    /// inside it, the pass itself.
    fn record(&mut self, graph: CompiledGraph<RecordCtx>, record: &mut RecordCtx) -> Result<(), GpuError> {
        let device = self.device.clone();
        let cmd = self.cmd;
        // SAFETY: the context's previous submission has retired, so its pool can be reset.
        unsafe {
            device.raw.reset_command_pool(self.pool, vk::CommandPoolResetFlags::empty())?;
            device.raw.begin_command_buffer(
                cmd,
                &vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT),
            )?;
        }
        self.timestamps.reset(cmd);
        if let Some(pool) = &mut self.statistics {
            pool.reset(cmd);
        }
        for pass in graph.scheduled {
            begin_label(&device, cmd, &pass.name);
            let scope = self.timestamps.begin(cmd, &pass.name);
            let query = self.statistics.as_mut().and_then(|pool| pool.begin(cmd, &pass.name));
            record_barriers(&device, record, &pass.barriers);
            if let Some(f) = pass.record {
                f(record);
            }
            if let Some(pool) = &mut self.statistics {
                pool.end(cmd, query);
            }
            self.timestamps.end(cmd, scope);
            end_label(&device, cmd);
            if let Some(e) = record.error.take() {
                return Err(GpuError::Shader(format!("pass {}: {e}", pass.name)));
            }
        }
        // Readback copies must be visible to the host once the fence signals.
        let to_host = vk::MemoryBarrier2::default()
            .src_stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS)
            .src_access_mask(vk::AccessFlags2::MEMORY_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags2::HOST)
            .dst_access_mask(vk::AccessFlags2::HOST_READ);
        // Buffers a frame writes and later frames read (the sky transfer): a barrier's second
        // scope covers everything submitted after it on the queue.
        let to_later_frames = vk::MemoryBarrier2::default()
            .src_stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS)
            .src_access_mask(vk::AccessFlags2::MEMORY_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS)
            .dst_access_mask(vk::AccessFlags2::MEMORY_READ | vk::AccessFlags2::MEMORY_WRITE);
        pipeline_barrier(&device, cmd, &[], &[], &[to_host, to_later_frames]);
        // SAFETY: recording began above.
        unsafe { device.raw.end_command_buffer(cmd) }?;
        Ok(())
    }

    fn submit(&mut self, profiler: &Profiler) -> Result<(), GpuError> {
        let device = &self.device;
        let cmds = [vk::CommandBufferSubmitInfo::default().command_buffer(self.cmd)];
        let submit = [vk::SubmitInfo2::default().command_buffer_infos(&cmds)];
        // SAFETY: the command buffer is complete; the fence is unsignalled after the reset.
        unsafe {
            device.raw.reset_fences(&[self.fence])?;
            self.calibration = device.calibrated_now().map(|(ticks, host)| (ticks, profiler.from_monotonic_ns(host)));
            self.submitted_at_ns = profiler.now_ns();
            device.raw.queue_submit2(device.queue, &submit, self.fence)?;
        }
        self.in_flight = true;
        Ok(())
    }
}

fn record_barriers(device: &Device, ctx: &RecordCtx, barriers: &[graph::Barrier]) {
    let mut images = Vec::new();
    let mut buffers = Vec::new();
    for b in barriers {
        if b.is_image {
            let img = ctx.image(b.resource);
            images.push(
                vk::ImageMemoryBarrier2::default()
                    .src_stage_mask(b.src_stage)
                    .src_access_mask(b.src_access)
                    .dst_stage_mask(b.dst_stage)
                    .dst_access_mask(b.dst_access)
                    .old_layout(b.old_layout)
                    .new_layout(b.new_layout)
                    .image(img.raw)
                    .subresource_range(subresource_range(aspect_of(img.desc.format))),
            );
        } else if let Some(&buffer) = ctx.buffers.get(&b.resource) {
            buffers.push(
                vk::BufferMemoryBarrier2::default()
                    .src_stage_mask(b.src_stage)
                    .src_access_mask(b.src_access)
                    .dst_stage_mask(b.dst_stage)
                    .dst_access_mask(b.dst_access)
                    .buffer(buffer)
                    .size(vk::WHOLE_SIZE),
            );
        }
    }
    pipeline_barrier(device, ctx.cmd, &images, &buffers, &[]);
}

fn read_back(ctx: &FrameContext, scene: &Scene) -> Result<FrameImages, GpuError> {
    read_back_sized(ctx, scene, scene.camera.width, scene.camera.height)
}

/// What the readbacks parse into, the images `w` x `h` (0 x 0 for a job that draws none).
fn read_back_sized(ctx: &FrameContext, scene: &Scene, w: u32, h: u32) -> Result<FrameImages, GpuError> {
    let n = (w * h) as usize;
    let mut frame = FrameImages {
        width: w,
        height: h,
        hdr: vec![[0.0; 4]; n],
        ldr: vec![[0; 4]; n],
        aovs: BTreeMap::new(),
        sky_sh: None,
        volume_stats: None,
        silhouettes: None,
        shadow_maps: None,
        sky_transfer: None,
        sky_lut: None,
        radiosity: None,
        culling_flags: None,
        sun_visibility: None,
    };
    for (rb, buffer) in &ctx.readbacks {
        let bytes = buffer.mapped().ok_or_else(|| GpuError::Allocation("readback buffer is not mapped".into()))?;
        (rb.into)(rb, bytes, scene, &mut frame)?;
    }
    Ok(frame)
}
