//! One frame in flight: its command buffer, fence, timestamp pool, pipeline statistics pool,
//! transient images and buffers, host uploads and readback buffers; the graph's resources bound
//! to them, its barriers recorded, a timestamp scope, a statistics query and a debug label
//! around every pass (barriers inside them, so no pass hides work), and the readbacks parsed
//! once the frame retires.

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
use crate::profile::{GpuClock, Profiler, Track};
use crate::renderer::frame::context::{ImageHandle, RecordCtx};
use crate::renderer::frame::images::FrameImages;
use crate::renderer::frame::present_target::PresentTarget;
use crate::renderer::frame::readback::Readback;
use crate::scene::Scene;

const MAX_PASSES: u32 = 64;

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
    pub(super) transient: Vec<(String, ImageDesc, Image)>,
    pub(super) readbacks: Vec<(Readback, Buffer)>,
    /// Transient buffers, reused like the images.
    transient_buffers: Vec<(String, BufferDesc, Buffer)>,
    /// Host-written buffers (parameters, the camera frame), kept from frame to frame while a
    /// graph uploads the same ones: with one context per frame in flight they make a ring,
    /// each written only after its context's last frame retired.
    uploads: Vec<(String, BufferDesc, Buffer)>,
    submitted_at_ns: u64,
    pub(in crate::renderer) frame_number: u32,
    /// The radiosity solve this frame's state readback belongs to.
    pub(super) radiosity_key: Option<u64>,
    /// The window's image this frame draws into: its semaphores, and the stage it is first
    /// touched at (`bind` sets it; `submit` waits and signals).
    presenting: Option<(PresentTarget, vk::PipelineStageFlags2)>,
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
            presenting: None,
        })
    }

    /// Waits for this context's last frame, if any, and records its GPU scopes. Resources the
    /// frame used are only released or reused after this.
    pub(in crate::renderer) fn retire(&mut self, profiler: &mut Profiler) -> Result<(), GpuError> {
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

    pub(in crate::renderer) fn upload_handles(&self) -> impl Iterator<Item = vk::Buffer> + '_ {
        self.uploads.iter().map(|(_, _, b)| b.raw)
    }

    /// A kept upload buffer `name` of `desc` that this frame has not `taken` yet (two passes
    /// may upload under one name), made where there is none.
    fn upload_for(&mut self, name: &str, desc: BufferDesc, taken: &mut Vec<usize>) -> Result<&mut Buffer, GpuError> {
        let free =
            |(i, (n, d, _)): &(usize, &(String, BufferDesc, Buffer))| n == name && *d == desc && !taken.contains(i);
        let index = match self.uploads.iter().enumerate().find(free).map(|(i, _)| i) {
            Some(i) => i,
            None => {
                self.uploads.push((name.to_string(), desc, Buffer::new(&self.device, name, desc)?));
                self.uploads.len() - 1
            }
        };
        taken.push(index);
        Ok(&mut self.uploads[index].2)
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

impl FrameContext {
    /// Physical resources for everything the scheduled passes touch: transient images and
    /// buffers from this context's pool (ones no longer asked for are released: the context's
    /// last frame has retired, so nothing still uses them), host-written parameters, readback
    /// buffers, and the window's image where the graph presents one.
    pub(in crate::renderer) fn bind(
        &mut self,
        graph: &CompiledGraph<RecordCtx>,
        imports: BTreeMap<ResourceId, vk::Buffer>,
        readbacks: Vec<Readback>,
        uploads: Vec<(ResourceId, Vec<u8>)>,
    ) -> Result<RecordCtx, GpuError> {
        self.bind_presenting(graph, imports, readbacks, uploads, None)
    }

    /// `bind`, with the window's image for the graph's presented image.
    pub(in crate::renderer) fn bind_presenting(
        &mut self,
        graph: &CompiledGraph<RecordCtx>,
        imports: BTreeMap<ResourceId, vk::Buffer>,
        readbacks: Vec<Readback>,
        uploads: Vec<(ResourceId, Vec<u8>)>,
        target: Option<PresentTarget>,
    ) -> Result<RecordCtx, GpuError> {
        let device = self.device.clone();
        let mut images = BTreeMap::new();
        let mut buffers = imports;
        let mut used_images = Vec::new();
        let mut used_buffers = Vec::new();
        for (&id, &usage) in &graph.image_usage {
            let decl = &graph.resources[id.0 as usize];
            match decl.desc {
                ResourceDesc::Image { width, height, format } => {
                    let desc = ImageDesc { width, height, format, usage };
                    images.insert(id, self.image_for(&decl.name, desc)?);
                    used_images.push((decl.name.clone(), desc));
                }
                ResourceDesc::PresentImage { width, height, format } => {
                    let t = target.ok_or_else(|| {
                        GpuError::Unsupported(format!(
                            "the frame presents {} but no window lent it an image",
                            decl.name
                        ))
                    })?;
                    if (t.width, t.height, t.format) != (width, height, format) || !t.usage.contains(usage) {
                        return Err(GpuError::Unsupported(format!(
                            "{}: the graph wants {width}x{height} {format:?} ({usage:?}); the window's image is \
                             {}x{} {:?} ({:?})",
                            decl.name, t.width, t.height, t.format, t.usage
                        )));
                    }
                    images.insert(id, t.handle());
                }
                _ => {}
            }
        }
        self.presenting = match (target, graph.present_wait_stage) {
            (Some(t), Some(stage)) => Some((t, stage)),
            _ => None,
        };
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
        let mut taken = Vec::new();
        for (id, bytes) in uploads.into_iter().filter(|(id, _)| graph.buffer_usage.contains_key(id)) {
            // Storage, plus whatever else the frame does with it (a test may copy it out).
            let usage = vk::BufferUsageFlags::STORAGE_BUFFER | graph.buffer_usage.get(&id).copied().unwrap_or_default();
            let desc = BufferDesc { size: bytes.len() as u64, usage, location: MemoryLocation::CpuToGpu };
            let name = &graph.resources[id.0 as usize].name;
            let buffer = self.upload_for(name, desc, &mut taken)?;
            buffer
                .mapped_mut()
                .ok_or_else(|| GpuError::Allocation("upload buffer is not mapped".into()))?
                .copy_from_slice(&bytes);
            buffers.insert(id, buffer.raw);
        }
        let mut index = 0;
        self.uploads.retain(|_| {
            index += 1;
            taken.contains(&(index - 1))
        });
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
    pub(in crate::renderer) fn record(
        &mut self,
        graph: CompiledGraph<RecordCtx>,
        record: &mut RecordCtx,
    ) -> Result<(), GpuError> {
        let device = self.device.clone();
        let cmd = self.cmd;
        let final_barriers = graph.final_barriers.clone();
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
        // The window's image, ready to present.
        record_barriers(&device, record, &final_barriers);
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

    pub(in crate::renderer) fn submit(&mut self, profiler: &Profiler) -> Result<(), GpuError> {
        let device = &self.device;
        let cmds = [vk::CommandBufferSubmitInfo::default().command_buffer(self.cmd)];
        let (mut waits, mut signals) = (Vec::new(), Vec::new());
        if let Some((target, stage)) = self.presenting.take() {
            waits.push(vk::SemaphoreSubmitInfo::default().semaphore(target.acquired).stage_mask(stage));
            signals.push(
                vk::SemaphoreSubmitInfo::default()
                    .semaphore(target.rendered)
                    .stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS),
            );
        }
        let submit = [vk::SubmitInfo2::default()
            .wait_semaphore_infos(&waits)
            .command_buffer_infos(&cmds)
            .signal_semaphore_infos(&signals)];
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

pub(in crate::renderer) fn read_back(ctx: &FrameContext, scene: &Scene) -> Result<FrameImages, GpuError> {
    read_back_sized(ctx, scene, scene.camera.width, scene.camera.height)
}

/// What the readbacks parse into, the images `w` x `h` (0 x 0 for a job that draws none).
pub(in crate::renderer) fn read_back_sized(
    ctx: &FrameContext,
    scene: &Scene,
    w: u32,
    h: u32,
) -> Result<FrameImages, GpuError> {
    let n = (w * h) as usize;
    let mut frame = FrameImages { hdr: vec![[0.0; 4]; n], ldr: vec![[0; 4]; n], ..FrameImages::empty(w, h) };
    for (rb, buffer) in &ctx.readbacks {
        let bytes = buffer.mapped().ok_or_else(|| GpuError::Allocation("readback buffer is not mapped".into()))?;
        (rb.into)(rb, bytes, scene, &mut frame)?;
    }
    Ok(frame)
}
