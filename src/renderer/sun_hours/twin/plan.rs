//! A study resolved from a scene and its `[sun_hours]` table (with the command line's values
//! over the table's): the interval in the scene's time zone, the sun's clock at its site, the
//! technique, and the probes and areas. Errors name the key that was wrong.

use chrono::{DateTime, Duration, NaiveDate, NaiveTime, Utc};

use crate::renderer::sun_hours::twin::clock::{unix_seconds, SunClock};
use crate::renderer::sun_hours::twin::study::Interval;
use crate::scene::shadow_settings::ShadowTechnique;
use crate::scene::sun_hours_settings::{SunHoursDesc, MAX_SPAN_DAYS, STEP_RANGE_S};
use crate::scene::time::{self, TimeError};
use crate::scene::{InvalidScene, Scene};
use crate::sun::{self, Atmosphere, Site};

/// What blocks the sun in a study.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Occlusion {
    /// Every shadow caster, exactly: rays through the BVH (what shadow volumes give).
    Exact,
    /// Nothing: the horizon and the receiver's own surface alone.
    None,
}

#[derive(Debug, Clone)]
pub struct StudyPlan {
    pub from: DateTime<Utc>,
    pub to: DateTime<Utc>,
    pub interval: Interval,
    pub occlusion: Occlusion,
    /// The technique asked for (`[sun_hours] shadows`, else the scene's).
    pub technique: ShadowTechnique,
    /// A technique the camera's image is also rendered with, frame by frame (a shadow map, the
    /// projection), to be measured against the exact image.
    pub frames: Option<ShadowTechnique>,
    pub desc: SunHoursDesc,
    pub site: Site,
    pub atmosphere: Atmosphere,
    pub north_heading_deg: f64,
    /// The scene's time zone, where it has one (for dates and the maps' titles).
    pub zone: Option<chrono_tz::Tz>,
}

/// The command line's values, each over the table's.
#[derive(Debug, Clone, Default)]
pub struct PlanOverrides {
    pub from: Option<String>,
    pub to: Option<String>,
    pub step: Option<String>,
    pub refine: Option<f64>,
    pub shadows: Option<ShadowTechnique>,
}

impl StudyPlan {
    pub fn new(scene: &Scene, o: &PlanOverrides) -> Result<StudyPlan, InvalidScene> {
        let file = &scene.file;
        if file.sun.fixed_elevation_deg.is_some() || file.sun.direction.is_some() {
            return Err(InvalidScene::Value(
                "sun_hours: the scene fixes the sun (sun.fixed_elevation_deg or sun.direction); a study follows \
                 the sun's motion, so leave them out"
                    .into(),
            ));
        }
        let desc = file.sun_hours.clone().unwrap_or_default();
        let zone = file.time.tz.as_deref().map(time::parse_zone).transpose()?;
        let key = |k: &'static str| move |e| InvalidScene::Time(time::TimeError::Key { key: k, error: Box::new(e) });
        // Without bounds, the scene's own day (midnight to midnight in its zone).
        let day = match zone {
            Some(z) => scene.instant.with_timezone(&z).date_naive().to_string(),
            None => scene.instant.date_naive().to_string(),
        };
        let from_text = o.from.clone().or(desc.from.clone()).unwrap_or(day.clone());
        let to_text = o.to.clone().or(desc.to.clone()).unwrap_or(day);
        let from = parse_bound(&from_text, End::From, zone).map_err(key("sun_hours.from"))?;
        let to = parse_bound(&to_text, End::To, zone).map_err(key("sun_hours.to"))?;
        check_interval(from, to)?;
        let step_s = match o.step.as_deref().or(desc.step.as_deref()) {
            Some(s) => parse_step(s).map_err(|e| InvalidScene::Value(format!("sun_hours.{e}")))?,
            None => 600.0,
        };
        let refine_s = o.refine.or(desc.refine).unwrap_or(1.0);
        if !(0.0..=3600.0).contains(&refine_s) {
            return Err(InvalidScene::Value(format!("sun_hours.refine {refine_s} s is outside 0..3600")));
        }
        let interval = Interval { from_s: unix_seconds(&from), to_s: unix_seconds(&to), step_s, refine_s };
        if interval.samples() > 50_000_000 {
            return Err(InvalidScene::Value(format!(
                "sun_hours: {} sun positions is too many (a longer step, or a shorter interval)",
                interval.samples()
            )));
        }
        let technique = o.shadows.or(desc.shadows).unwrap_or(file.shadows.technique);
        // Probes, elements and the ground are points, not pixels: only rays answer for them. A
        // frame technique draws the camera's image beside the exact one.
        let (occlusion, frames) = match technique {
            ShadowTechnique::None => (Occlusion::None, None),
            ShadowTechnique::Volumes => (Occlusion::Exact, None),
            other => (Occlusion::Exact, Some(other)),
        };
        let s = &file.site;
        let site = Site::new(s.latitude, s.longitude, s.elevation_m)?;
        let atmosphere = Atmosphere {
            pressure_hpa: file.sun.pressure_hpa,
            temperature_c: file.sun.temperature_c,
            delta_t_s: file.sun.delta_t_s.unwrap_or_else(|| sun::estimate_delta_t(&from)),
        };
        Ok(StudyPlan {
            from,
            to,
            interval,
            occlusion,
            technique,
            frames,
            desc,
            site,
            atmosphere,
            north_heading_deg: s.north_heading_deg,
            zone,
        })
    }

    pub fn clock(&self) -> Result<SunClock, InvalidScene> {
        Ok(SunClock::new(
            &self.site,
            self.atmosphere,
            self.north_heading_deg,
            self.interval.from_s,
            self.interval.to_s,
        )?)
    }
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
