//! A study resolved from a scene and its `[sun_hours]` table (with the command line's values
//! over the table's): the interval in the scene's time zone, the sun's clock at its site, the
//! technique, and the probes and areas. Errors name the key that was wrong.

use chrono::{DateTime, Utc};

use crate::renderer::sun_hours::twin::clock::{unix_seconds, SunClock};
use crate::renderer::sun_hours::twin::study::Interval;
use crate::scene::shadow_settings::ShadowTechnique;
use crate::scene::sun_hours_settings::{self, End, SunHoursDesc};
use crate::scene::{time, InvalidScene, Scene};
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
        let from = sun_hours_settings::parse_bound(&from_text, End::From, zone).map_err(key("sun_hours.from"))?;
        let to = sun_hours_settings::parse_bound(&to_text, End::To, zone).map_err(key("sun_hours.to"))?;
        sun_hours_settings::check_interval(from, to)?;
        let step_s = match o.step.as_deref().or(desc.step.as_deref()) {
            Some(s) => sun_hours_settings::parse_step(s).map_err(|e| InvalidScene::Value(format!("sun_hours.{e}")))?,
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
