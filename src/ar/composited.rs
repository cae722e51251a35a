//! What AR's GPU composition (`renderer::ar::composition`) gives back to the host: the
//! composited image, the exposure state its reduction left, and for tests the inputs it read.
//! Plain data, apart from the renderer, so that a frame's images can hold it.

use bytemuck::{Pod, Zeroable};

use crate::ar::composite::real_surface_depth;

/// The head of the exposure state (`exposure_state.glsl`); the two steps' histograms follow.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, Pod, Zeroable)]
pub struct ExposureState {
    pub candidates: u32,
    pub real_pixels: u32,
    pub object_pixels: u32,
    pub high_bin: u32,
    pub rank_in_bin: u32,
    pub exposure_bits: u32,
    pub estimated: u32,
    pub pad: u32,
}

/// The rendering without the virtual objects as the composition reads it, read back for
/// tests that hold the composition to its twin.
#[derive(Debug, Clone, Default)]
pub struct WithoutInputs {
    pub hdr: Vec<[f32; 4]>,
    pub depth: Vec<f32>,
    /// The w of its G-buffer's normal (2 on a virtual object's surface).
    pub normal_w: Vec<f32>,
}

impl WithoutInputs {
    /// The depth of a real surface per pixel, 0 on virtual objects' (`real_surface_depth`):
    /// what the twin's classification reads.
    pub fn real_depth(&self) -> Vec<f32> {
        self.depth.iter().zip(&self.normal_w).map(|(&d, &w)| real_surface_depth(d, w)).collect()
    }
}

/// What a frame's composition read back.
#[derive(Debug, Clone, Default)]
pub struct CompositionReadback {
    /// 8-bit sRGB, RGBA, row by row.
    pub rgba: Vec<u8>,
    pub state: ExposureState,
    /// The camera frame as the composition read it, 8-bit RGB (the lens taken out), where a
    /// test asked for the composition's inputs.
    pub camera: Vec<u8>,
}

impl CompositionReadback {
    pub fn exposure(&self) -> f32 {
        f32::from_bits(self.state.exposure_bits)
    }

    /// The composited frame as RGB rows.
    pub fn rgb(&self) -> Vec<u8> {
        self.rgba.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect()
    }
}
