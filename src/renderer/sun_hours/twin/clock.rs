//! Where the sun is at any second of a study: SPA's time part interpolated over the interval
//! (`sun::series`, within 1e-8° of SPA) and the site part per instant, so that a year of
//! positions and the bisection's own instants all cost the same few hundred nanoseconds.

use chrono::{DateTime, Utc};

use crate::renderer::sun_hours::twin::SunSample;
use crate::sun::series::{SiteTerms, SunSeries};
use crate::sun::{Atmosphere, Site, SunDirection, SunError, SunPosition};

/// Julian date of the Unix epoch.
const UNIX_EPOCH_JD: f64 = 2_440_587.5;

pub struct SunClock {
    series: SunSeries,
    terms: SiteTerms,
    atmosphere: Atmosphere,
    north_heading_deg: f64,
}

/// Seconds since the Unix epoch, with the instant's fraction.
pub fn unix_seconds(t: &DateTime<Utc>) -> f64 {
    t.timestamp() as f64 + t.timestamp_subsec_nanos() as f64 * 1e-9
}

/// The instant `s` seconds after the Unix epoch (to the microsecond).
pub fn instant(s: f64) -> DateTime<Utc> {
    let micros = (s * 1e6).round() as i64;
    DateTime::from_timestamp_micros(micros).unwrap_or_default()
}

impl SunClock {
    /// A clock over `[from_s, to_s]` (Unix seconds) at `site`.
    pub fn new(
        site: &Site,
        atmosphere: Atmosphere,
        north_heading_deg: f64,
        from_s: f64,
        to_s: f64,
    ) -> Result<Self, SunError> {
        atmosphere.check()?;
        let jd = |s: f64| s / 86_400.0 + UNIX_EPOCH_JD;
        let series = SunSeries::new(jd(from_s), jd(to_s), atmosphere.delta_t_s)?;
        Ok(SunClock { series, terms: SiteTerms::new(site), atmosphere, north_heading_deg })
    }

    pub fn position(&self, unix_s: f64) -> SunPosition {
        self.series.position_with(&self.terms, unix_s / 86_400.0 + UNIX_EPOCH_JD, &self.atmosphere)
    }

    /// The sun as the visibility test takes it: apparent centre, scene space.
    pub fn sample(&self, unix_s: f64) -> SunSample {
        let p = self.position(unix_s);
        let d = SunDirection::in_scene(&p, self.north_heading_deg).0;
        let above = p.apparent_elevation_deg() > 0.0;
        SunSample { direction: d.extend(if above { 1.0 } else { 0.0 }).to_array() }
    }
}
