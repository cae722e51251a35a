//! Running AR frames (`frame::build`) on the renderer's frames in flight: headless, waiting
//! for the frame and reading back what it composited; or into a window's image, which the
//! frame's submission waits to acquire and signals to present, with nothing read back and
//! nothing waited on (the frame retires when its context comes round again).

use crate::gpu::GpuError;
use crate::profile::Profiler;
use crate::renderer::ar::frame::{
    build, build_camera_only, unsupported, CameraFrame, FrameOutput, WindowOutput, WITHOUT,
};
use crate::renderer::frame::executor::Computed;
use crate::renderer::frame::frame_context::read_back_sized;
use crate::renderer::frame::images::FrameImages;
use crate::renderer::frame::present_target::PresentTarget;
pub use crate::renderer::frame::present_target::{Acquire, WindowFrame};
use crate::renderer::{effect_policy, GpuRenderer};
use crate::scene::Scene;

impl GpuRenderer {
    /// One AR frame: `with` (the scene with its virtual objects, this renderer's scene) and
    /// `without` rendered from the same camera in one graph, composed with `camera` on the
    /// GPU. The frame's `composition` holds the composited image; with `capture_inputs` the
    /// frame also reads back both renderings (`hdr`, the depth AOV, `without`).
    pub fn render_differential(
        &mut self,
        with: &Scene,
        without: &Scene,
        camera: CameraFrame,
        capture_inputs: bool,
        profiler: &mut Profiler,
    ) -> Result<FrameImages, GpuError> {
        let index = self.free_context(with, profiler)?;
        let output = FrameOutput::Host { inputs: capture_inputs };
        self.submit_differential(index, (with, without), camera, &output, None, profiler)?;
        self.frames[index].retire(profiler)?;
        // Sized 0 x 0: no HDR or LDR image to allocate, only what the readbacks fill.
        let mut images = profiler.cpu("readback", |_| read_back_sized(&self.frames[index], with, 0, 0))?;
        (images.width, images.height) = (with.camera.width, with.camera.height);
        Ok(images)
    }

    /// One AR frame composed into the window's image that `acquire` gives, the overlay drawn
    /// over it, submitted and not waited on: the caller presents the image once this returns
    /// (its `rendered` semaphore orders the two). None where `acquire` gave no image. The
    /// passes' GPU times reach `profiler` when the frame's context is next retired, two frames
    /// on. With `window.screenshot` the frame is waited on, and its images hold the window's
    /// image as shown (`presented`, in the image's byte order).
    pub fn present_differential(
        &mut self,
        (with, without): (&Scene, &Scene),
        camera: CameraFrame,
        window: WindowFrame,
        acquire: Acquire,
        profiler: &mut Profiler,
    ) -> Result<Option<FrameImages>, GpuError> {
        let index = self.free_context(with, profiler)?;
        let Some(target) = acquire(index)? else { return Ok(None) };
        let screenshot = window.screenshot;
        let output = FrameOutput::Window(WindowOutput::of(&target, window));
        self.submit_differential(index, (with, without), camera, &output, Some(target), profiler)?;
        let size = (with.camera.width, with.camera.height);
        if !screenshot {
            return Ok(Some(FrameImages::empty(size.0, size.1)));
        }
        self.read_back_window_frame(index, with, size, profiler).map(Some)
    }

    /// A window frame without a pose: the camera frame (`camera`, `size` pixels) drawn into
    /// the window's image that `acquire` gives, `window`'s overlay over it; submitted and not
    /// waited on (with `window.screenshot`, waited on and read back as `present_differential`
    /// does). None where `acquire` gave no image.
    pub fn present_camera_only(
        &mut self,
        scene: &Scene,
        size: (u32, u32),
        camera: CameraFrame,
        window: WindowFrame,
        acquire: Acquire,
        profiler: &mut Profiler,
    ) -> Result<Option<FrameImages>, GpuError> {
        profiler.frame = self.frame_number;
        let index = self.frame_number as usize % self.frames.len();
        self.frames[index].retire(profiler)?;
        let Some(target) = acquire(index)? else { return Ok(None) };
        let screenshot = window.screenshot;
        let output = WindowOutput::of(&target, window);
        let fg = profiler.cpu("build frame graph", |_| build_camera_only(size, Some(&self.pipes), camera, &output));
        self.submit_graph(index, scene, fg, Some(target), profiler)?;
        self.frame_number += 1;
        self.last_run = None;
        if !screenshot {
            return Ok(Some(FrameImages::empty(size.0, size.1)));
        }
        self.read_back_window_frame(index, scene, size, profiler).map(Some)
    }

    /// The frame context the next frame runs on, its last frame retired.
    fn free_context(&mut self, with: &Scene, profiler: &mut Profiler) -> Result<usize, GpuError> {
        if let Some(why) = unsupported(with) {
            return Err(GpuError::Unsupported(why));
        }
        profiler.frame = self.frame_number;
        let index = self.frame_number as usize % self.frames.len();
        self.frames[index].retire(profiler)?;
        Ok(index)
    }

    fn submit_differential(
        &mut self,
        index: usize,
        (with, without): (&Scene, &Scene),
        camera: CameraFrame,
        output: &FrameOutput,
        target: Option<PresentTarget>,
        profiler: &mut Profiler,
    ) -> Result<(), GpuError> {
        let reuse_without = self.scoped_reuse.get(WITHOUT).copied().unwrap_or_default();
        let fg = profiler.cpu("build frame graph", |_| {
            build(with, without, Some(&self.pipes), (&self.reuse, &reuse_without), camera, output)
        });
        if let Some(e) = self.pipes.take_error() {
            return Err(e);
        }
        let mut imports = self.imported_buffers(with, &fg.with_imports, &fg.kept, &fg.graph.resources)?;
        imports.extend(self.imported_buffers(without, &fg.without_imports, &[], &fg.graph.resources)?);
        let graph = profiler.cpu("compile frame graph", |_| fg.graph.compile(&effect_policy(with)));
        profiler.memory.insert(profiler.frame, graph.memory());
        let (computed_with, computed_without) = (Computed::of(&graph, ""), Computed::of(&graph, WITHOUT));
        for p in &graph.reused {
            profiler.reused(&p.name);
        }
        let ctx = &mut self.frames[index];
        let mut record = ctx.bind_presenting(&graph, imports, fg.readbacks, fg.uploads, target)?;
        profiler.cpu("record", |_| ctx.record(graph, &mut record))?;
        profiler.cpu("submit", |p| ctx.submit(p))?;
        ctx.frame_number = profiler.frame;
        let frame = profiler.frame;
        computed_with.note(&mut self.reuse, with, frame);
        let mut reuse_without = reuse_without;
        computed_without.note(&mut reuse_without, without, frame);
        self.scoped_reuse.insert(WITHOUT, reuse_without);
        self.frame_number += 1;
        // Not a frame `render` may reuse: its images are the composition's.
        self.last_run = None;
        Ok(())
    }
}
