//! The `[sun_hours]` table: a study of the hours of direct sun each surface gets over an
//! interval (`daylit sun-hours`, whose options of the same names win over it). Values are
//! range-checked as the file is read; the interval is resolved against the scene's time zone
//! by `resolve_interval`.

use serde::{Deserialize, Deserializer};

use crate::scene::fields::{coordinate3, finite3};
use crate::scene::shadow_settings::ShadowTechnique;

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SunHoursDesc {
    /// The study's start: `YYYY-MM-DD` (its midnight) or `YYYY-MM-DDTHH:MM[:SS]`, in the
    /// scene's `[time] tz` when it has one, else UTC; or an instant with `Z` or an offset.
    pub from: Option<String>,
    /// The study's end, as `from`; a date alone means the end of that day.
    pub to: Option<String>,
    /// The sun's positions are sampled this far apart: `30s`, `10min`, `1h` (default 10min).
    pub step: Option<String>,
    /// Where visibility flips between two steps, the crossing is found to this many seconds
    /// (default 1; 0 takes the middle of the step).
    #[serde(default, deserialize_with = "opt_refine")]
    pub refine: Option<f64>,
    /// What blocks the sun (default `volumes`: exact).
    pub shadows: Option<ShadowTechnique>,
    /// `hours` (default) or `irradiation`: also the sun's and the sky's energy, kWh/m².
    pub quantity: Option<Quantity>,
    /// Where the study's files go (default `sun_hours` beside the working directory).
    pub output: Option<String>,
    /// The ground's top-down map of hours.
    #[serde(default)]
    pub ground: GroundMapDesc,
    #[serde(default)]
    pub probes: Vec<ProbeDesc>,
    #[serde(default)]
    pub areas: Vec<AreaDesc>,
}

/// What a study adds up.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Quantity {
    /// Hours of direct sun.
    Hours,
    /// Hours, and the direct and diffuse irradiation in kWh/m².
    Irradiation,
}

/// The ground's receivers: a square grid at y = 0 over the casters' surroundings.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GroundMapDesc {
    /// Side of the square, metres (default: the casters' extent plus four times their height,
    /// every area inside).
    #[serde(default, deserialize_with = "opt_length")]
    pub size_m: Option<f64>,
    /// Its centre on the ground, [x, z] (default: the casters' centre).
    #[serde(default, deserialize_with = "opt_point2")]
    pub centre: Option<[f64; 2]>,
    /// Cells per side (default 200).
    #[serde(default, deserialize_with = "opt_cells")]
    pub cells: Option<u32>,
}

/// A named point whose hours are written to `probes.csv`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProbeDesc {
    pub name: String,
    #[serde(deserialize_with = "coordinate3")]
    pub position: [f64; 3],
    /// The surface's normal at the probe (default up); need not be unit length.
    #[serde(default, deserialize_with = "opt_normal")]
    pub normal: Option<[f64; 3]>,
}

/// A part of the ground checked against a threshold (BRE 209: at least half of it gets
/// `min_hours` or more).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AreaDesc {
    pub name: String,
    /// Its outline on the ground, [x, z] corners in order.
    #[serde(deserialize_with = "polygon")]
    pub polygon: Vec<[f64; 2]>,
    #[serde(default = "default_min_hours", deserialize_with = "hours")]
    pub min_hours: f64,
    /// The fraction of the area that must reach `min_hours` (BRE 209: one half).
    #[serde(default = "default_min_fraction", deserialize_with = "fraction")]
    pub min_fraction: f64,
}

fn default_min_hours() -> f64 {
    2.0
}
fn default_min_fraction() -> f64 {
    0.5
}

/// The longest study: two years of sun positions.
pub const MAX_SPAN_DAYS: f64 = 732.0;
/// The shortest and longest step, seconds.
pub const STEP_RANGE_S: (f64, f64) = (1.0, 86_400.0);

fn opt_refine<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    let v = f64::deserialize(d)?;
    if !(0.0..=3600.0).contains(&v) {
        return Err(serde::de::Error::custom(format!("sun_hours.refine {v} s is outside 0..3600")));
    }
    Ok(Some(v))
}

fn opt_length<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    let v = f64::deserialize(d)?;
    if !(v > 0.0 && v <= 1e5) {
        return Err(serde::de::Error::custom(format!("{v} m is outside (0, 100000]")));
    }
    Ok(Some(v))
}

fn opt_cells<'de, D: Deserializer<'de>>(d: D) -> Result<Option<u32>, D::Error> {
    let v = u32::deserialize(d)?;
    if !(2..=4096).contains(&v) {
        return Err(serde::de::Error::custom(format!("{v} cells per side is outside 2..4096")));
    }
    Ok(Some(v))
}

fn point2<E: serde::de::Error>(v: [f64; 2]) -> Result<[f64; 2], E> {
    if v.iter().any(|c| !c.is_finite() || c.abs() > 1e7) {
        return Err(E::custom(format!("{v:?} must be finite and within 1e7 m of the origin")));
    }
    Ok(v)
}

fn opt_point2<'de, D: Deserializer<'de>>(d: D) -> Result<Option<[f64; 2]>, D::Error> {
    point2(<[f64; 2]>::deserialize(d)?).map(Some)
}

fn opt_normal<'de, D: Deserializer<'de>>(d: D) -> Result<Option<[f64; 3]>, D::Error> {
    let v = finite3(d)?;
    if v.iter().map(|c| c * c).sum::<f64>() < 1e-12 {
        return Err(serde::de::Error::custom(format!("normal {v:?} has no direction")));
    }
    Ok(Some(v))
}

fn polygon<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<[f64; 2]>, D::Error> {
    let v = Vec::<[f64; 2]>::deserialize(d)?;
    if v.len() < 3 {
        return Err(serde::de::Error::custom(format!("a polygon needs at least 3 corners, got {}", v.len())));
    }
    v.into_iter().map(point2).collect()
}

fn hours<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    let v = f64::deserialize(d)?;
    if !(0.0..=24.0 * MAX_SPAN_DAYS).contains(&v) {
        return Err(serde::de::Error::custom(format!("{v} h is outside 0..{}", 24.0 * MAX_SPAN_DAYS)));
    }
    Ok(v)
}

fn fraction<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    let v = f64::deserialize(d)?;
    if !(0.0..=1.0).contains(&v) {
        return Err(serde::de::Error::custom(format!("{v} is outside 0..1")));
    }
    Ok(v)
}
