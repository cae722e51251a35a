//! The `[sun_hours]` table: a study of the hours of direct sun each surface gets over an
//! interval (`daylit sun-hours`, whose options of the same names win over it). Values are
//! range-checked as the file is read; the interval is resolved against the scene's time zone
//! by `resolve_interval`.

use chrono::{DateTime, Duration, NaiveDate, NaiveTime, Utc};
use serde::{Deserialize, Deserializer};

use crate::scene::fields::{coordinate3, finite3};
use crate::scene::shadow_settings::ShadowTechnique;
use crate::scene::time::{self, TimeError};
use crate::scene::InvalidScene;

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

fn point2(v: [f64; 2]) -> Result<[f64; 2], String> {
    if v.iter().any(|c| !c.is_finite() || c.abs() > 1e7) {
        return Err(format!("{v:?} must be finite and within 1e7 m of the origin"));
    }
    Ok(v)
}

fn opt_point2<'de, D: Deserializer<'de>>(d: D) -> Result<Option<[f64; 2]>, D::Error> {
    point2(<[f64; 2]>::deserialize(d)?).map(Some).map_err(serde::de::Error::custom)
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
    v.into_iter().map(|p| point2(p).map_err(serde::de::Error::custom)).collect()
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

/// Which end of the interval a date alone stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum End {
    From,
    To,
}

/// Reads `from` or `to`: a date alone is that day's start (`From`) or end (`To`), a wall-clock
/// time is in `zone` (UTC without one), an instant with `Z` or an offset is taken as it is.
pub fn parse_bound(text: &str, end: End, zone: Option<chrono_tz::Tz>) -> Result<DateTime<Utc>, TimeError> {
    let text = text.trim();
    // A sign after the date's 'T' is an offset (the date's own dashes come before it).
    let has_offset = text.ends_with('Z') || text.get(11..).is_some_and(|t| t.contains('+') || t.contains('-'));
    if has_offset {
        return time::parse_utc(text);
    }
    let naive = match NaiveDate::parse_from_str(text, "%Y-%m-%d") {
        Ok(date) => {
            let day = date.and_time(NaiveTime::MIN);
            if end == End::To {
                day + Duration::days(1)
            } else {
                day
            }
        }
        Err(_) => time::parse_naive(text)?,
    };
    match zone {
        Some(z) => time::local_to_utc(naive, z),
        None => Ok(DateTime::<Utc>::from_naive_utc_and_offset(naive, Utc)),
    }
}

/// Reads a step: `30s`, `10min`, `1.5h`, or a number of seconds.
pub fn parse_step(text: &str) -> Result<f64, InvalidScene> {
    let t = text.trim();
    let (number, unit) = match t.find(|c: char| c.is_ascii_alphabetic()) {
        Some(i) => (&t[..i], t[i..].trim()),
        None => (t, "s"),
    };
    let scale = match unit {
        "s" | "sec" => 1.0,
        "min" | "m" => 60.0,
        "h" => 3600.0,
        _ => return Err(InvalidScene::Value(format!("step '{text}': unknown unit '{unit}' (expected s, min or h)"))),
    };
    let v: f64 = number
        .trim()
        .parse()
        .map_err(|_| InvalidScene::Value(format!("step '{text}' is not a number with a unit such as 10min")))?;
    let s = v * scale;
    if !(STEP_RANGE_S.0..=STEP_RANGE_S.1).contains(&s) {
        return Err(InvalidScene::Value(format!("step '{text}' is outside 1 s .. 24 h")));
    }
    Ok(s)
}

/// Checks an interval: finite, in order, and no longer than `MAX_SPAN_DAYS`.
pub fn check_interval(from: DateTime<Utc>, to: DateTime<Utc>) -> Result<(), InvalidScene> {
    if to <= from {
        return Err(InvalidScene::Value(format!("sun_hours: the end {to} is not after the start {from}")));
    }
    let days = (to - from).num_seconds() as f64 / 86_400.0;
    if days > MAX_SPAN_DAYS {
        return Err(InvalidScene::Value(format!(
            "sun_hours: {days:.0} days is longer than the {MAX_SPAN_DAYS:.0} a study may span"
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_read_dates_times_and_instants() {
        let kl: chrono_tz::Tz = "Asia/Kuala_Lumpur".parse().unwrap();
        let day = parse_bound("2026-03-21", End::From, Some(kl)).unwrap();
        assert_eq!(day.to_rfc3339(), "2026-03-20T16:00:00+00:00");
        let end = parse_bound("2026-03-21", End::To, Some(kl)).unwrap();
        assert_eq!((end - day).num_hours(), 24);
        assert_eq!(parse_bound("2026-03-21T12:30", End::From, None).unwrap().to_rfc3339(), "2026-03-21T12:30:00+00:00");
        assert_eq!(
            parse_bound("2026-03-21T12:30:00Z", End::To, Some(kl)).unwrap().to_rfc3339(),
            "2026-03-21T12:30:00+00:00"
        );
        assert!(parse_bound("21 March", End::From, None).is_err());
    }

    #[test]
    fn steps_have_units_and_a_range() {
        assert_eq!(parse_step("10min").unwrap(), 600.0);
        assert_eq!(parse_step("30s").unwrap(), 30.0);
        assert_eq!(parse_step("1.5h").unwrap(), 5400.0);
        assert_eq!(parse_step("45").unwrap(), 45.0);
        assert!(parse_step("0s").is_err());
        assert!(parse_step("2d").is_err());
        assert!(parse_step("ten min").is_err());
    }
}
