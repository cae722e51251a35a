//! The camera frame on the GPU: its 8-bit RGB uploaded as it came (rows of 32-bit words in an
//! image, `camera_words.glsl`), its lens taken out (`camera_undistort.comp`, whose twin is
//! `ar::calibration::Distortion::undistort_image`): what the composition reads, and what a
//! window shows while the board is lost (`composition::add_camera_only`).

use std::sync::Arc;

use ash::vk;
use bytemuck::{Pod, Zeroable};

use crate::ar::calibration::Distortion;
use crate::ar::composite::ExposureMode;
use crate::ar::pose::Intrinsics;
use crate::gpu::shaders;
use crate::graph::{Access, Effect, GraphBuilder, ResourceId};
use crate::renderer::frame::compute_pass::{self, Dispatch};
use crate::renderer::frame::context::RecordCtx;
use crate::renderer::frame::copy;
use crate::renderer::frame::pipeline_cache::PipelineCache;

/// One AR frame's inputs: the camera frame (8-bit sRGB RGB rows, the renderings' size), how
/// its exposure is found, and the lens whose distortion the GPU takes out of it (None: the
/// frame is a pinhole image already).
#[derive(Debug, Clone, Copy)]
pub struct CameraFrame<'a> {
    pub rgb: &'a [u8],
    pub exposure: ExposureMode,
    pub lens: Option<CameraLens>,
}

/// A lens's distortion and the intrinsics of the frame it distorted.
#[derive(Debug, Clone, Copy)]
pub struct CameraLens {
    pub distortion: Distortion,
    pub k: Intrinsics,
}

/// The camera frame's 32-bit words to a row of its image (`camera_words.glsl`).
pub const CAMERA_WORDS_PER_ROW: u32 = 4096;

/// Mirrors the push constants of `src/renderer/ar/camera_undistort.comp`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct UndistortConstants {
    /// k1, k2, k3.
    pub radial: [f32; 4],
    /// p1, p2.
    pub tangential: [f32; 4],
    /// fx, fy, cx, cy in pixels.
    pub intrinsics: [f32; 4],
    /// Width, height, pixels.
    pub size: [u32; 4],
}

/// Declares the upload of the `width` × `height` camera frame (8-bit sRGB RGB, row by row)
/// into an image of words and, where it has a lens, its undistortion: the image the frame's
/// passes read, and the upload buffer with the bytes the host fills it with.
pub fn add_upload(
    g: &mut GraphBuilder<RecordCtx>,
    pipes: Option<&Arc<PipelineCache>>,
    (width, height): (u32, u32),
    frame: &CameraFrame,
) -> (ResourceId, (ResourceId, Vec<u8>)) {
    let camera = frame.rgb;
    // The frame's bytes as they came, seen by the shaders as rows of CAMERA_WORDS_PER_ROW
    // 32-bit words: no host work beyond the copy into the upload buffer. Whole groups of four
    // pixels (three words), as the undistortion writes them.
    let words = (3 * (camera.len() / 3).div_ceil(4)).max(camera.len().div_ceil(4)).max(1) as u32;
    let rows = words.div_ceil(CAMERA_WORDS_PER_ROW);
    let mut camera_bytes = camera.to_vec();
    camera_bytes.resize((rows * CAMERA_WORDS_PER_ROW * 4) as usize, 0);
    let camera_upload = g.import_buffer("camera-upload", camera_bytes.len() as u64);
    let mut camera_frame = g.image("camera-frame", CAMERA_WORDS_PER_ROW, rows, vk::Format::R32_UINT);
    let what = format!("{} bytes of 8-bit RGB into a {CAMERA_WORDS_PER_ROW}x{rows} image of words", camera.len());
    copy::add_buffer_to_image(g, "camera-upload", Effect::Composition, (camera_upload, camera_frame), what);
    if let Some(lens) = frame.lens.filter(|l| !l.distortion.is_none()) {
        camera_frame = add_undistort(g, pipes, camera_frame, (width, height), &lens);
    }
    (camera_frame, (camera_upload, camera_bytes))
}

/// `camera-undistort`: the lens's distortion taken out of the camera frame (`camera_frame`,
/// words), into an image of words of the same layout.
fn add_undistort(
    g: &mut GraphBuilder<RecordCtx>,
    pipes: Option<&Arc<PipelineCache>>,
    camera_frame: ResourceId,
    (width, height): (u32, u32),
    lens: &CameraLens,
) -> ResourceId {
    let rows = match g.resources[camera_frame.0 as usize].desc.image_shape() {
        Some((_, rows, _)) => rows,
        None => 1,
    };
    let undistorted = g.image("camera-undistorted", CAMERA_WORDS_PER_ROW, rows, vk::Format::R32_UINT);
    let (d, k) = (lens.distortion, lens.k);
    let constants = UndistortConstants {
        radial: [d.k1 as f32, d.k2 as f32, d.k3 as f32, 0.0],
        tangential: [d.p1 as f32, d.p2 as f32, 0.0, 0.0],
        intrinsics: [k.fx as f32, k.fy as f32, k.cx as f32, k.cy as f32],
        size: [width, height, width * height, 0],
    };
    let pipeline = pipes.and_then(|p| p.compute("camera-undistort", shaders::AR_CAMERA_UNDISTORT_COMP));
    compute_pass::add_with(
        g,
        "camera-undistort",
        Effect::Composition,
        pipeline,
        &[(camera_frame, Access::ComputeRead), (undistorted, Access::ComputeWrite)],
        constants,
        Dispatch::Linear((width as u64 * height as u64).div_ceil(4)),
        |p| {
            p.note(format!(
                "k1 {:.4}, k2 {:.4}, p1 {:.4}, p2 {:.4}, k3 {:.4}; four pixels an invocation",
                d.k1, d.k2, d.p1, d.p2, d.k3
            ))
        },
    );
    undistorted
}
