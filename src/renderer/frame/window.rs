//! A scene's frame drawn into a window's image (`daylit view`): the frame graph's tone map
//! writes the swapchain image itself, the overlay is drawn over it, and nothing is read back
//! (a screenshot, and radiosity's progress, aside). The frame is submitted and not waited on:
//! it retires when its frame context comes round again.
//!
//! A frame where nothing changed copies the last frame's image back instead of rendering it
//! again: every rendered frame keeps a copy of its tone-mapped image on the device
//! (`LAST_FRAME`), a copy a GPU makes in well under a millisecond. The window's image itself
//! cannot be kept: it belongs to the presentation engine once shown.

use std::sync::Arc;

use ash::vk;
use gpu_allocator::MemoryLocation;

use crate::gpu::memory::{Buffer, BufferDesc};
use crate::gpu::GpuError;
use crate::graph::{Effect, GraphBuilder, ResourceId};
use crate::profile::Profiler;
use crate::renderer::frame::context::RecordCtx;
use crate::renderer::frame::copy;
use crate::renderer::frame::frame_context::read_back_sized;
use crate::renderer::frame::images::FrameImages;
use crate::renderer::frame::pipeline_cache::PipelineCache;
use crate::renderer::frame::present_target::{Acquire, WindowFrame, WindowOutput, WINDOW_IMAGE};
use crate::renderer::frame::readback::{self, Readback};
use crate::renderer::sky_light::radiosity;
use crate::renderer::{self, add_view, lighting, overlay, Captures, FrameGraph, GpuRenderer, Reuse, ViewOptions};
use crate::scene::Scene;

/// The name the last rendered window frame's image is kept under (`GpuRenderer::keep_buffer`).
pub const LAST_FRAME: &str = "window-last-frame";

/// Whether a window frame renders the scene where it changed, or holds the last frame's image.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WindowRefresh {
    /// Render the scene unless nothing changed since the last frame kept.
    IfChanged,
    /// Show the last frame kept, whatever changed (a paused viewer); render where there is
    /// none of this size.
    Hold,
}

/// The last window frame kept in `LAST_FRAME`: its `frame_key`, number, size and format.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(in crate::renderer) struct KeptWindowFrame {
    key: u64,
    frame: u32,
    shape: (u32, u32, vk::Format),
}

/// What a window frame did.
#[derive(Debug, Clone, Default)]
pub struct WindowShown {
    /// The last frame's image was shown again (nothing had changed, or the frame held it).
    pub reused: bool,
    /// The window's image as the frame left it (its format's byte order), where a screenshot
    /// was asked for.
    pub presented: Option<Vec<u8>>,
}

impl GpuRenderer {
    /// The scene's frame drawn into the window's image that `acquire` gives, the overlay over
    /// it, submitted and not waited on: the caller presents the image once this returns. None
    /// where `acquire` gave no image. The frame is the scene's camera size; a window of
    /// another size (resized under it) shows it at its top left, over black, and keeps
    /// nothing. The passes' GPU times reach `profiler` when the frame's context is next
    /// retired, two frames on. With `window.screenshot` the frame is waited on.
    pub fn present(
        &mut self,
        scene: &Scene,
        window: WindowFrame,
        refresh: WindowRefresh,
        acquire: Acquire,
        profiler: &mut Profiler,
    ) -> Result<Option<WindowShown>, GpuError> {
        profiler.frame = self.frame_number;
        self.reuse.still = true;
        let index = self.frame_number as usize % self.frames.len();
        self.frames[index].retire(profiler)?;
        self.note_radiosity(index, scene);
        let Some(target) = acquire(index)? else { return Ok(None) };
        let screenshot = window.screenshot;
        let output = WindowOutput::of(&target, window);
        let (w, h) = (scene.camera.width, scene.camera.height);
        let shape = (w, h, target.format);
        let fits = (target.width, target.height) == (w, h);
        let key = renderer::frame_key(scene, &[], self.captures);
        let kept = self.kept_window.filter(|k| fits && k.shape == shape);
        let since = match refresh {
            WindowRefresh::Hold => kept.map(|k| k.frame),
            WindowRefresh::IfChanged => self.unchanged_since_frame(scene, key, kept.map(|k| (k.key, k.frame))),
        };
        let bytes = 4 * w as u64 * h as u64;
        if fits {
            self.keep_window_frame(bytes)?;
        }
        let pipes = Some(&self.pipes);
        let fg = profiler.cpu("build frame graph", |_| match since {
            Some(since) => reused_window_graph(pipes, &output, bytes, since),
            None => window_graph(scene, pipes, self.reuse, &output, fits.then_some(bytes)),
        });
        self.submit_graph(index, scene, fg, Some(target), profiler)?;
        if since.is_none() {
            self.kept_window = fits.then_some(KeptWindowFrame { key, frame: profiler.frame, shape });
        }
        // Not a frame `render` may reuse: its context reads back no images.
        self.last_run = None;
        self.frame_number += 1;
        let mut shown = WindowShown { reused: since.is_some(), presented: None };
        if screenshot {
            shown.presented = self.read_back_window_frame(index, scene, (w, h), profiler)?.presented;
        }
        Ok(Some(shown))
    }

    /// Waits for the window frame on frame context `index` (`size` pixels) and reads back what
    /// it asked for: the window's image, for a screenshot (`FrameImages::presented`).
    pub(in crate::renderer) fn read_back_window_frame(
        &mut self,
        index: usize,
        scene: &Scene,
        size: (u32, u32),
        profiler: &mut Profiler,
    ) -> Result<FrameImages, GpuError> {
        self.frames[index].retire(profiler)?;
        let mut images = profiler.cpu("readback", |_| read_back_sized(&self.frames[index], scene, 0, 0))?;
        (images.width, images.height) = size;
        Ok(images)
    }

    /// Makes the buffer a window frame's image is kept in `bytes` long (waiting for the frames
    /// in flight only where it has to be made again: a new window size).
    fn keep_window_frame(&mut self, bytes: u64) -> Result<(), GpuError> {
        if self.kept_buffers.get(LAST_FRAME).is_some_and(|b| b.desc.size == bytes) {
            return Ok(());
        }
        self.finish()?;
        self.kept_window = None;
        let usage = vk::BufferUsageFlags::TRANSFER_SRC | vk::BufferUsageFlags::TRANSFER_DST;
        let desc = BufferDesc { size: bytes, usage, location: MemoryLocation::GpuOnly };
        self.kept_buffers.insert(LAST_FRAME, Buffer::new(&self.device, LAST_FRAME, desc)?);
        Ok(())
    }
}

/// The scene's passes, the tone map into the window's image and, where `keep` gives the
/// image's bytes, its copy into `LAST_FRAME`; then the overlay and the screenshot.
fn window_graph(
    scene: &Scene,
    pipes: Option<&Arc<PipelineCache>>,
    reuse: Reuse,
    win: &WindowOutput,
    keep: Option<u64>,
) -> FrameGraph {
    let mut g = GraphBuilder::<RecordCtx>::default();
    let view = add_view(&mut g, scene, pipes, Captures::default(), &reuse, ViewOptions::default());
    // The shadow technique's own statistics stay on the device: a window frame reads back
    // only what the next frames need.
    for rb in &view.shadow_readbacks {
        g.unrequest(rb.buffer);
    }
    let window = g.present_image(WINDOW_IMAGE, win.width, win.height, win.format);
    lighting::add_tonemap_into(&mut g, scene, pipes, view.hdr, (window, win.format, (win.width, win.height)));
    let mut readbacks = Vec::new();
    // The radiosity solve's progress, which the next frame's plan reads.
    if let Some((plan, solve)) = &view.sky_outputs.radiosity {
        if let Some(state) = solve.state {
            readbacks.push(radiosity::state_readback(&mut g, scene, state, plan.key));
        }
    }
    let mut kept = Vec::new();
    if let Some(bytes) = keep {
        let last = g.import_buffer(LAST_FRAME, bytes);
        let what = "the tone-mapped image kept on the device, for a frame that changes nothing".to_string();
        copy::add_image_to_buffer(&mut g, "keep-frame", Effect::Composition, (window, last), what);
        // Nothing in this frame reads it: the next frames may.
        g.request(last);
        kept.push((last, LAST_FRAME));
    }
    let mut imports = view.imports;
    imports.sort_by_key(|(id, _)| *id);
    let mut uploads = view.uploads;
    finish(&mut g, pipes, window, win, (&mut readbacks, &mut uploads, &mut kept));
    let radiosity_plan = view.sky_outputs.radiosity.map(|(plan, _)| plan);
    FrameGraph { graph: g, readbacks, uploads, imports, radiosity_plan, kept }
}

/// The last frame's kept image (`bytes` long, frame `since`) copied into the window's image,
/// then the overlay and the screenshot: what a frame that changes nothing runs.
fn reused_window_graph(pipes: Option<&Arc<PipelineCache>>, win: &WindowOutput, bytes: u64, since: u32) -> FrameGraph {
    let mut g = GraphBuilder::<RecordCtx>::default();
    let window = g.present_image(WINDOW_IMAGE, win.width, win.height, win.format);
    let last = g.import_buffer(LAST_FRAME, bytes);
    let what = format!("nothing changed since frame {since}: its image, kept on the device");
    copy::add_buffer_to_image(&mut g, "reuse-frame", Effect::Composition, (last, window), what);
    let (mut readbacks, mut uploads, mut kept) = (Vec::new(), Vec::new(), vec![(last, LAST_FRAME)]);
    finish(&mut g, pipes, window, win, (&mut readbacks, &mut uploads, &mut kept));
    FrameGraph { graph: g, readbacks, uploads, imports: Vec::new(), radiosity_plan: None, kept }
}

/// The overlay over the window's image and, where asked, its readback.
fn finish(
    g: &mut GraphBuilder<RecordCtx>,
    pipes: Option<&Arc<PipelineCache>>,
    window: ResourceId,
    win: &WindowOutput,
    (readbacks, uploads, kept): (
        &mut Vec<Readback>,
        &mut Vec<(ResourceId, Vec<u8>)>,
        &mut Vec<(ResourceId, &'static str)>,
    ),
) {
    let text = overlay::add(g, pipes, (window, win.format, (win.width, win.height)), &win.overlay, win.atlas);
    uploads.extend(text.uploads);
    kept.extend(text.kept);
    if win.screenshot {
        readbacks.push(readback::window_screenshot(g, window));
    }
}

/// The compiled graph of a window frame of `scene` into a `width` × `height` image of
/// `format`, without a device: what tests read to find what such a frame runs.
pub fn compile_window_frame(
    scene: &Scene,
    (width, height, format): (u32, u32, vk::Format),
    overlay: &[crate::overlay::OverlayQuad],
) -> crate::graph::CompiledGraph<RecordCtx> {
    let win = WindowOutput { width, height, format, overlay: overlay.to_vec(), atlas: (0, 0), screenshot: false };
    let keep = (width, height) == (scene.camera.width, scene.camera.height);
    window_graph(scene, None, Reuse::default(), &win, keep.then_some(4 * width as u64 * height as u64))
        .graph
        .compile(&renderer::effect_policy(scene))
}
