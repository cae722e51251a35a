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
    /// per-element transfer of the visible sky (`src/skylight/`).
    Occluded,
    /// Occluded sky light plus the light surfaces pass on to each other, by radiosity over the
    /// same elements (`skylight::radiosity`).
    Radiosity,
}

impl SkyLightMode {
    pub fn name(self) -> &'static str {
        match self {
            SkyLightMode::Unoccluded => "unoccluded",
            SkyLightMode::Occluded => "occluded",
            SkyLightMode::Radiosity => "radiosity",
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
}

fn default_bounce_rays() -> u32 {
    16
}
fn default_iterations() -> u32 {
    24
}

fn iterations<'de, D: Deserializer<'de>>(d: D) -> Result<u32, D::Error> {
    let v = u32::deserialize(d)?;
    if !(1..=256).contains(&v) {
        return Err(serde::de::Error::custom(format!("sky_light.iterations {v} is outside 1..256")));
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
