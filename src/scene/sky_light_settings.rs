//! The `[sky_light]` table: how the sky's light reaches surfaces, and the knobs of each mode,
//! each with a default that works without tuning and a range checked as the file is read.

use serde::{Deserialize, Deserializer};

#[derive(Debug, Clone, Copy, Deserialize, Default, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SkyLightMode {
    /// The sky's SH irradiance at the normal, as if nothing stood between a surface and the
    /// sky.
    #[default]
    Unoccluded,
    /// Only the sky each receiver element can see: the SH irradiance through a precomputed,
    /// per-element transfer of the visible sky (`src/renderer/sky_light/twin/`).
    Occluded,
    /// Occluded sky light plus the light surfaces pass on to each other, by radiosity over the
    /// same elements (`sky_light::radiosity::twin`).
    Radiosity,
    /// Radiosity that gathers only the element sides the camera's receivers need: the
    /// receivers of `sky_light.mask` and the senders that can light them
    /// (`sky_light::radiosity::culling::twin`, radiosity caster culling).
    RadiosityCulled,
}

impl SkyLightMode {
    pub fn name(self) -> &'static str {
        match self {
            SkyLightMode::Unoccluded => "unoccluded",
            SkyLightMode::Occluded => "occluded",
            SkyLightMode::Radiosity => "radiosity",
            SkyLightMode::RadiosityCulled => "radiosity-culled",
        }
    }

    /// Whether the mode solves for bounce light.
    pub fn radiosity(self) -> bool {
        matches!(self, SkyLightMode::Radiosity | SkyLightMode::RadiosityCulled)
    }
}

/// The receiver mask of radiosity caster culling, loosest and cheapest first (after Bittner
/// et al. 2011's shadow caster culling masks).
#[derive(
    Debug, Clone, Copy, Deserialize, Default, PartialEq, Eq, PartialOrd, Ord, clap::ValueEnum, serde::Serialize,
)]
#[serde(rename_all = "kebab-case")]
pub enum CullingMask {
    /// Every element of an object whose bounding box meets the view frustum.
    Bv,
    /// Every element of a triangle that meets the view frustum, on the side facing the camera.
    Geometry,
    /// The elements of the cells the camera's pixels see (the G-buffer's `surface`).
    Fragment,
    /// The fragment mask, with each sender kept only if a receiver's link rays reach it.
    #[default]
    Cafrag,
}

impl CullingMask {
    pub const ALL: [CullingMask; 4] =
        [CullingMask::Bv, CullingMask::Geometry, CullingMask::Fragment, CullingMask::Cafrag];

    pub fn name(self) -> &'static str {
        match self {
            CullingMask::Bv => "bv",
            CullingMask::Geometry => "geometry",
            CullingMask::Fragment => "fragment",
            CullingMask::Cafrag => "cafrag",
        }
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SkyLightDesc {
    #[serde(default)]
    pub mode: SkyLightMode,
    /// Largest spacing of receiver elements, metres: triangles longer than this get a grid of
    /// elements over them, and the ground is a grid this fine near the objects.
    #[serde(default = "default_patch_size", deserialize_with = "patch_size")]
    pub patch_size_m: f64,
    /// Visibility rays per element (cosine-weighted, stratified).
    #[serde(default = "default_rays", deserialize_with = "rays")]
    pub rays: u32,
    /// Radiosity: rays per element side that find the surfaces it gathers from.
    #[serde(default = "default_bounce_rays", deserialize_with = "rays")]
    pub bounce_rays: u32,
    /// Radiosity: Jacobi iterations of a solve (a still frame runs them all; each bounce of
    /// light is one iteration).
    #[serde(default = "default_iterations", deserialize_with = "iterations")]
    pub iterations: u32,
    /// Radiosity: gathers a frame runs while the solve has not converged, in a run of several
    /// frames (its last frame, and a still render, solve to the tolerance).
    #[serde(default = "default_iterations_per_frame", deserialize_with = "iterations_per_frame")]
    pub iterations_per_frame: u32,
    /// Radiosity: the solve has converged when an iteration changes B by at most this
    /// fraction (max|ΔB| / max|B| over the element sides, luminance); 0 runs every iteration.
    #[serde(default = "default_tolerance", deserialize_with = "tolerance")]
    pub tolerance: f64,
    /// Radiosity caster culling's receiver mask (`mode = "radiosity-culled"`).
    #[serde(default)]
    pub mask: CullingMask,
}

fn default_iterations_per_frame() -> u32 {
    4
}
fn default_tolerance() -> f64 {
    1e-4
}

fn tolerance<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    let v = f64::deserialize(d)?;
    if !(0.0..=1.0).contains(&v) {
        return Err(serde::de::Error::custom(format!("sky_light.tolerance {v} is outside 0..1")));
    }
    Ok(v)
}

fn default_bounce_rays() -> u32 {
    16
}
fn default_iterations() -> u32 {
    24
}

fn iterations<'de, D: Deserializer<'de>>(d: D) -> Result<u32, D::Error> {
    iteration_count(d, "iterations")
}

fn iterations_per_frame<'de, D: Deserializer<'de>>(d: D) -> Result<u32, D::Error> {
    iteration_count(d, "iterations_per_frame")
}

fn iteration_count<'de, D: Deserializer<'de>>(d: D, key: &str) -> Result<u32, D::Error> {
    let v = u32::deserialize(d)?;
    if !(1..=256).contains(&v) {
        return Err(serde::de::Error::custom(format!("sky_light.{key} {v} is outside 1..256")));
    }
    Ok(v)
}

fn default_patch_size() -> f64 {
    0.5
}
fn default_rays() -> u32 {
    128
}

fn patch_size<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    let v = f64::deserialize(d)?;
    if !(0.01..=1000.0).contains(&v) {
        return Err(serde::de::Error::custom(format!("sky_light.patch_size_m {v} is outside 0.01..1000")));
    }
    Ok(v)
}

fn rays<'de, D: Deserializer<'de>>(d: D) -> Result<u32, D::Error> {
    let v = u32::deserialize(d)?;
    if !(1..=65536).contains(&v) {
        return Err(serde::de::Error::custom(format!("sky_light.rays {v} is outside 1..65536")));
    }
    Ok(v)
}

impl Default for SkyLightDesc {
    fn default() -> Self {
        // The defaults of a `[sky_light]` table with nothing in it.
        toml::from_str("").expect("an empty [sky_light] table takes every default")
    }
}
