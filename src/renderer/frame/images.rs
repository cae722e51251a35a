//! The images one frame produces, whichever backend made them.

use std::collections::BTreeMap;

use crate::renderer::shadows::volumes::twin;
use crate::scene::Aov;

#[derive(Debug, Clone)]
pub struct FrameImages {
    pub width: u32,
    pub height: u32,
    /// Linear HDR radiance, RGBA, row 0 at the top.
    pub hdr: Vec<[f32; 4]>,
    /// Tone-mapped sRGB, RGBA8.
    pub ldr: Vec<[u8; 4]>,
    /// Requested AOVs, `Aov::channels()` floats per pixel, interleaved.
    pub aovs: BTreeMap<Aov, Vec<f32>>,
    /// The sky light the frame used: 9 SH coefficients (east-north-up) of RGB radiance.
    pub sky_sh: Option<[[f32; 3]; 9]>,
    /// What the shadow volumes counted (GPU, technique `volumes`).
    pub volume_stats: Option<twin::VolumeStats>,
    /// The silhouette records (edge record, multiplicity) in the GPU's append order, when the
    /// renderer was asked to capture them.
    pub silhouettes: Option<Vec<(u32, i32)>>,
    /// The shadow maps' intermediate images, when the renderer was asked to capture them.
    pub shadow_maps: Option<ShadowMapCapture>,
    /// What HSM's lookup counted, when the renderer was asked (`Captures::shadow_statistics`).
    pub hsm_statistics: Option<crate::renderer::shadows::maps::hsm::twin::HsmStatistics>,
    /// Sky occlusion's visibility words (which rays of each element side see the sky, front
    /// sides then back sides), when the renderer was asked to capture them.
    pub sky_transfer: Option<Vec<u32>>,
    /// The sky-view LUT's texels (RGBA, rows from the horizon up), when the renderer was asked
    /// to capture them.
    pub sky_lut: Option<Vec<f32>>,
    /// What this frame's radiosity solve did, when it gathered.
    pub radiosity: Option<RadiosityReport>,
    /// Radiosity caster culling's flags per element side, when the renderer was asked to
    /// capture them (CPU: always, in that mode).
    pub culling_flags: Option<Vec<u32>>,
    /// A sun-hours job's answers (`renderer::sun_hours`).
    pub sun_visibility: Option<Vec<u32>>,
    /// AR's composited frame and its exposure, composed on the GPU (`renderer::ar::frame`).
    pub composition: Option<crate::ar::composited::CompositionReadback>,
    /// AR's rendering without the virtual objects, when a test asks for the composition's
    /// inputs.
    pub without: Option<crate::ar::composited::WithoutInputs>,
    /// A window's image as the frame left it to be shown (a screenshot), in its format's byte
    /// order (BGRA or RGBA), the window's size.
    pub presented: Option<Vec<u8>>,
}

impl FrameImages {
    /// A `width` × `height` frame with nothing in it (nothing was read back).
    pub fn empty(width: u32, height: u32) -> FrameImages {
        FrameImages {
            width,
            height,
            hdr: Vec::new(),
            ldr: Vec::new(),
            aovs: BTreeMap::new(),
            sky_sh: None,
            volume_stats: None,
            silhouettes: None,
            shadow_maps: None,
            hsm_statistics: None,
            sky_transfer: None,
            sky_lut: None,
            radiosity: None,
            culling_flags: None,
            sun_visibility: None,
            composition: None,
            without: None,
            presented: None,
        }
    }
}

/// A frame's share of the radiosity solve.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RadiosityReport {
    /// Per iteration this frame ran: max|ΔB| and max|B| (luminance over the sides that gather).
    pub residuals: Vec<f64>,
    pub totals: Vec<f64>,
    /// Whether the last iteration met the tolerance.
    pub converged: bool,
    /// Radiosity caster culling's counts (`radiosity-culled`).
    pub culling: Option<crate::renderer::sky_light::radiosity::culling::twin::CullingCounts>,
}

/// A shadow-map frame's intermediate results (tests hold the compute filters to their twins).
#[derive(Debug, Clone, Default)]
pub struct ShadowMapCapture {
    pub depth: Vec<f32>,
    pub depth_size: (u32, u32),
    /// RGBA per texel, converted to f32 from the storage format.
    pub moments: Vec<[f32; 4]>,
    pub moments_size: (u32, u32),
    pub layer_bounds: Vec<[f32; 4]>,
    /// HSM: the cells the receivers marked, in list order (`hsm::twin::CellLayout::index`).
    pub cells: Vec<u32>,
}

impl FrameImages {
    /// The first non-finite value, as (what, pixel x, pixel y), if any.
    pub fn find_non_finite(&self) -> Option<(String, u32, u32)> {
        let at = |i: usize| ((i as u32) % self.width, (i as u32) / self.width);
        if let Some(i) = self.hdr.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
            let (x, y) = at(i);
            return Some(("colour".into(), x, y));
        }
        for (aov, data) in &self.aovs {
            if let Some(i) = data.iter().position(|c| !c.is_finite()) {
                let (x, y) = at(i / aov.channels());
                return Some((aov.name().into(), x, y));
            }
        }
        None
    }
}
