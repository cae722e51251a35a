//! AR's composition on the GPU, in the frame graph that renders both AR renderings
//! (`renderer::ar::frame`): the camera frame uploaded (`renderer::ar::camera`), the exposure
//! estimated from the lit ground by an exact radix select of the median
//! (`exposure_high_bits.comp`, `exposure_low_bits.comp`, `exposure_select.comp`), and one
//! fragment pass (`composite.frag`) writing the 8-bit composited image.
//! `ar::composite::composite_frame` is the CPU twin of all of it. A frame without a pose draws
//! the camera frame alone (`camera.frag`).

use std::sync::Arc;

use ash::vk;
use bytemuck::{Pod, Zeroable};

use crate::ar::composite::{srgb_table_floats, ExposureMode};
use crate::ar::composited::ExposureState;
use crate::gpu::pipeline::{Blend, GraphicsDesc};
use crate::gpu::shaders;
use crate::graph::{Access, Effect, GraphBuilder, ResourceId};
use crate::renderer::ar::camera;
pub use crate::renderer::ar::camera::{CameraFrame, CameraLens};
use crate::renderer::frame::compute_pass::{self, Dispatch};
use crate::renderer::frame::context::RecordCtx;
use crate::renderer::frame::copy;
use crate::renderer::frame::pipeline_cache::{presentable_pipeline, PipelineCache};
use crate::renderer::frame::readback::{self, Readback};

/// Pixels of a row each invocation of `exposure_high_bits.comp` and `exposure_low_bits.comp`
/// takes.
const PIXELS_PER_INVOCATION: u32 = 16;

/// The composited image: 8-bit sRGB (stored as codes), RGBA.
pub const COMPOSITED_FORMAT: vk::Format = vk::Format::R8G8B8A8_UNORM;

/// The bands of rows `exposure_low_bits.comp` counts, one work group (of 64) each.
const LOW_BITS_BANDS: u32 = 32;

/// Mirrors the push constants of `src/renderer/ar/exposure_high_bits.comp`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct ExposureHighBitsConstants {
    /// Width, height, and 1 to estimate (0 only counts the pixel kinds).
    pub size: [u32; 4],
}

/// Mirrors the push constants of `src/renderer/ar/exposure_low_bits.comp`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct ExposureLowBitsConstants {
    /// Width, height.
    pub size: [u32; 4],
}

/// Mirrors the push constants of `src/renderer/ar/exposure_select.comp`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct ExposureSelectConstants {
    /// x: which histogram step it follows.
    pub step: [u32; 4],
    /// x: the exposure where no pixel says what it is.
    pub fallback: [f32; 4],
}

/// Mirrors the push constants of `src/renderer/ar/camera.frag`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct CameraFrameConstants {
    /// The frame's width and height.
    pub size: [u32; 4],
    /// The frame's pixel under a target pixel: (target - xy) * zw.
    pub target_to_frame: [f32; 4],
}

/// Mirrors the push constants of `src/renderer/ar/composite.frag`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct CompositeConstants {
    /// x: the locked exposure; y: 1 where the frame's estimate decides.
    pub exposure: [f32; 4],
    pub size: [u32; 4],
    /// The frame's pixel under a target pixel: (target - xy) * zw. (0, 0, 1, 1) where the
    /// target is the frame's own size; a window of another size shows the frame fitted.
    pub target_to_frame: [f32; 4],
}

/// Where the composition draws: an image of the frame's size, or a window's image with the
/// frame fitted into `rect` (x0, y0, x1, y1 in its pixels, the aspect kept) over black.
#[derive(Debug, Clone, Copy)]
pub struct CompositeTarget {
    pub image: ResourceId,
    pub format: vk::Format,
    pub extent: (u32, u32),
    pub rect: (i32, i32, i32, i32),
}

impl CompositeTarget {
    /// `image` covered by the frame exactly.
    pub fn whole(image: ResourceId, format: vk::Format, (width, height): (u32, u32)) -> CompositeTarget {
        CompositeTarget { image, format, extent: (width, height), rect: (0, 0, width as i32, height as i32) }
    }

    fn fills(&self) -> bool {
        self.rect == (0, 0, self.extent.0 as i32, self.extent.1 as i32)
    }

    /// The frame's pixel under a target pixel, for a `width` × `height` frame fitted into
    /// `rect`: (target - xy) * zw.
    pub fn target_to_frame(&self, (width, height): (u32, u32)) -> [f32; 4] {
        let (x0, y0, x1, y1) = self.rect;
        [x0 as f32, y0 as f32, width as f32 / (x1 - x0) as f32, height as f32 / (y1 - y0) as f32]
    }

    /// What a full-screen pass drawing the frame rasterises: the target's extent, the frame's
    /// rectangle in it, and how the target is loaded (a window's bars cleared; where the frame
    /// fills it, every pixel is drawn).
    pub fn raster(&self) -> (vk::Extent2D, vk::Rect2D, vk::AttachmentLoadOp) {
        let extent = vk::Extent2D { width: self.extent.0, height: self.extent.1 };
        let (x0, y0, x1, y1) = self.rect;
        let rect = vk::Rect2D {
            offset: vk::Offset2D { x: x0, y: y0 },
            extent: vk::Extent2D { width: (x1 - x0) as u32, height: (y1 - y0) as u32 },
        };
        let load = if self.fills() { vk::AttachmentLoadOp::DONT_CARE } else { vk::AttachmentLoadOp::CLEAR };
        (extent, rect, load)
    }
}

/// The median key's bits the first step finds, and the coarse bins' (`HIGH_BITS`,
/// `COARSE_BITS` in exposure_state.glsl).
const HIGH_BITS: u64 = 20;
const COARSE_BITS: u64 = 12;
const STATE_BYTES: u64 =
    std::mem::size_of::<ExposureState>() as u64 + ((1 << HIGH_BITS) + (1 << (32 - HIGH_BITS)) + (1 << COARSE_BITS)) * 4;

/// What the composition reads of a rendering: its HDR radiance, view depth and G-buffer
/// normal (whose w marks a virtual object's surface, where the rendering without them lights
/// the G-buffer of the one with them: `ar::composite::real_surface_depth`).
#[derive(Debug, Clone, Copy)]
pub struct RenderingIds {
    pub hdr: ResourceId,
    pub depth: ResourceId,
    pub normal: ResourceId,
}

/// The composition's outputs in the graph, and the buffers the host fills.
pub struct Composition {
    /// The image it drew (the target's).
    pub composited: ResourceId,
    /// The camera frame it read: 8-bit RGB as words, the lens taken out where there is one.
    pub camera: ResourceId,
    pub state: ResourceId,
    pub uploads: Vec<(ResourceId, Vec<u8>)>,
}

/// Declares the camera upload, the exposure estimate and the composition of a
/// `width` × `height` frame into `target`. `camera` is the frame's 8-bit sRGB RGB, row by row.
pub fn add(
    g: &mut GraphBuilder<RecordCtx>,
    pipes: Option<&Arc<PipelineCache>>,
    (width, height): (u32, u32),
    (with, without): (RenderingIds, RenderingIds),
    frame: &CameraFrame,
    target: CompositeTarget,
) -> Composition {
    let mode = frame.exposure;
    let (camera_frame, camera_upload) = camera::add_upload(g, pipes, (width, height), frame);
    let tables = srgb_table_floats();
    let tables_upload = g.import_buffer("srgb-tables-upload", std::mem::size_of_val(&tables) as u64);
    let srgb_tables = g.image("srgb-tables", tables.len() as u32, 1, vk::Format::R32G32B32A32_SFLOAT);
    let what = "the 8-bit sRGB codes' linear values and halfway values".to_string();
    copy::add_buffer_to_image(g, "srgb-tables", Effect::Composition, (tables_upload, srgb_tables), what);
    let state = g.buffer("exposure-state", STATE_BYTES);
    compute_pass::add_clear(g, "exposure-clear", Effect::Composition, state);
    let inputs = [
        (camera_frame, Access::ComputeRead),
        (srgb_tables, Access::ComputeRead),
        (with.hdr, Access::ComputeRead),
        (with.depth, Access::ComputeRead),
        (without.hdr, Access::ComputeRead),
        (without.depth, Access::ComputeRead),
        (without.normal, Access::ComputeRead),
        (state, Access::ComputeReadWrite),
    ];
    let (estimate, exposure) = match mode {
        ExposureMode::Estimate { fallback } => (true, fallback),
        ExposureMode::Locked(k) => (false, k),
    };
    // Each pixel's key, written by the first step and read alone by the second; the first
    // step's counts per invocation, which the select sums.
    let keys = g.image("exposure-keys", width.div_ceil(4), height, vk::Format::R32G32B32A32_UINT);
    let runs = width.div_ceil(PIXELS_PER_INVOCATION);
    let partials = g.image("exposure-counts", runs, height, vk::Format::R32G32B32A32_UINT);
    let kinds = g.image("pixel-kinds", runs, height, vk::Format::R32_UINT);
    let high_bits = pipes.and_then(|p| p.compute("exposure-high-bits", shaders::AR_EXPOSURE_HIGH_BITS_COMP));
    let low_bits = pipes.and_then(|p| p.compute("exposure-low-bits", shaders::AR_EXPOSURE_LOW_BITS_COMP));
    let select = pipes.and_then(|p| p.compute("exposure-select", shaders::AR_EXPOSURE_SELECT_COMP));
    for step in 0..if estimate { 2 } else { 1 } {
        if step == 0 {
            let mut bindings = inputs.to_vec();
            bindings.extend([
                (keys, Access::ComputeWrite),
                (partials, Access::ComputeWrite),
                (kinds, Access::ComputeWrite),
            ]);
            let constants = ExposureHighBitsConstants { size: [width, height, u32::from(estimate), 0] };
            compute_pass::add_with(
                g,
                "exposure-histogram-high",
                Effect::Composition,
                high_bits.clone(),
                &bindings,
                constants,
                Dispatch::Grid(runs, height),
                |p| p.note("counts the real and virtual pixels"),
            );
        } else {
            compute_pass::add(
                g,
                "exposure-histogram-low",
                Effect::Composition,
                low_bits.clone(),
                &[(state, Access::ComputeReadWrite), (keys, Access::ComputeRead)],
                ExposureLowBitsConstants { size: [width, height, 0, 0] },
                Dispatch::Grid(64, LOW_BITS_BANDS),
            );
        }
        // After the first step it also sums the counts (a locked exposure needs only those).
        let name = ["exposure-select-high", "exposure-select-low"][step as usize];
        let constants = ExposureSelectConstants { step: [step, 0, 0, 0], fallback: [exposure, 0.0, 0.0, 0.0] };
        compute_pass::add(
            g,
            name,
            Effect::Composition,
            select.clone(),
            &[(state, Access::ComputeReadWrite), (partials, Access::ComputeRead)],
            constants,
            Dispatch::Grid(256, 1),
        );
    }
    let constants = CompositeConstants {
        exposure: [exposure, f32::from(u8::from(estimate)), 0.0, 0.0],
        size: [width, height, 0, 0],
        target_to_frame: target.target_to_frame((width, height)),
    };
    let composite_inputs = [camera_frame, srgb_tables, with.hdr, without.hdr, state, kinds];
    add_composite(g, pipes, &composite_inputs, target, constants);
    let uploads = vec![camera_upload, (tables_upload, bytemuck::cast_slice(&tables).to_vec())];
    Composition { composited: target.image, camera: camera_frame, state, uploads }
}

/// `ar-composite`: a full-screen triangle whose fragments compose the pixels.
fn add_composite(
    g: &mut GraphBuilder<RecordCtx>,
    pipes: Option<&Arc<PipelineCache>>,
    inputs: &[ResourceId],
    target: CompositeTarget,
    constants: CompositeConstants,
) {
    let note = if target.fills() {
        "raster: one fragment a pixel".to_string()
    } else {
        let (x0, y0, x1, y1) = target.rect;
        format!(
            "raster: the frame fitted into {}x{} at ({x0}, {y0}) of a {}x{} window, black around it",
            x1 - x0,
            y1 - y0,
            target.extent.0,
            target.extent.1
        )
    };
    let mut pass = g.pass("ar-composite", Effect::Composition).note(note);
    for &r in inputs {
        pass = pass.reads(r, Access::FragmentStorageRead);
    }
    let composited = target.image;
    let pass = pass.writes(composited, Access::ColorAttachmentWrite);
    let names = ("ar-composite", "ar-composite-bgra");
    let Some(name) = presentable_pipeline(pipes, names, target.format, "the composition") else {
        return;
    };
    let formats = [target.format];
    let desc = GraphicsDesc::colour_only(&formats, Blend::Replace);
    let Some(pipeline) =
        pipes.and_then(|p| p.graphics(name, shaders::SKY_FULLSCREEN_VERT, Some(shaders::AR_COMPOSITE_FRAG), &desc))
    else {
        return;
    };
    let ids = inputs.to_vec();
    let (extent, rect, load) = target.raster();
    pass.record(move |ctx| {
        let bindings: Vec<_> =
            ids.iter().enumerate().map(|(i, &r)| (i as u32, ctx.bound(r, Access::FragmentStorageRead))).collect();
        ctx.begin_colour(composited, load, extent, rect);
        ctx.draw_fullscreen_and_end_rendering(&pipeline, &bindings, &constants);
    });
}

/// The composited image and the exposure state's head, read back.
pub fn readbacks(g: &mut GraphBuilder<RecordCtx>, c: &Composition) -> Vec<Readback> {
    let image = readback::add(
        g,
        "composited",
        c.composited,
        readback::into(|_, bytes, _, frame| {
            frame.composition.get_or_insert_with(Default::default).rgba = bytes.to_vec();
            Ok(())
        }),
    );
    let head = std::mem::size_of::<ExposureState>() as u64;
    let state = readback::add_buffer(
        g,
        "exposure-state",
        c.state,
        head,
        readback::into(|_, bytes, _, frame| {
            frame.composition.get_or_insert_with(Default::default).state = bytemuck::pod_read_unaligned(bytes);
            Ok(())
        }),
    );
    vec![image, state]
}

/// The camera frame as the composition read it (after `camera-undistort`, where the frame has
/// a lens), for tests that hold the undistortion to its twin: `pixels` × 3 bytes of RGB.
pub fn camera_readback(g: &mut GraphBuilder<RecordCtx>, c: &Composition, pixels: usize) -> Readback {
    readback::add(
        g,
        "camera",
        c.camera,
        readback::into(move |_, bytes, _, frame| {
            frame.composition.get_or_insert_with(Default::default).camera =
                bytes[..(3 * pixels).min(bytes.len())].to_vec();
            Ok(())
        }),
    )
}

/// `camera-frame`: the camera frame (`camera`, words) drawn into `target` as it is, fitted
/// where the target is a window of another size: a frame without a pose.
pub fn add_camera_only(
    g: &mut GraphBuilder<RecordCtx>,
    pipes: Option<&Arc<PipelineCache>>,
    camera: ResourceId,
    (width, height): (u32, u32),
    target: CompositeTarget,
) {
    let pass = g
        .pass("camera-frame", Effect::Composition)
        .note("raster: no pose, the camera's pixels as they are")
        .reads(camera, Access::FragmentStorageRead)
        .writes(target.image, Access::ColorAttachmentWrite);
    let names = ("camera-frame", "camera-frame-bgra");
    let Some(name) = presentable_pipeline(pipes, names, target.format, "the camera frame") else {
        return;
    };
    let formats = [target.format];
    let desc = GraphicsDesc::colour_only(&formats, Blend::Replace);
    let Some(pipeline) =
        pipes.and_then(|p| p.graphics(name, shaders::SKY_FULLSCREEN_VERT, Some(shaders::AR_CAMERA_FRAG), &desc))
    else {
        return;
    };
    let constants =
        CameraFrameConstants { size: [width, height, 0, 0], target_to_frame: target.target_to_frame((width, height)) };
    let (extent, rect, load) = target.raster();
    let image = target.image;
    pass.record(move |ctx| {
        let bindings = [(0, ctx.bound(camera, Access::FragmentStorageRead))];
        ctx.begin_colour(image, load, extent, rect);
        ctx.draw_fullscreen_and_end_rendering(&pipeline, &bindings, &constants);
    });
}
