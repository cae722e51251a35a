//! Sunrise, transit, sunset and civil twilight on the *local* calendar day of a site's IANA
//! zone, by root-finding on SPA. SPA's own appendix routine works on the UT day and can return
//! the neighbouring day's event (seconds to a minute off, or the wrong date at UTC+13/+14); a
//! search inside the local day's instants cannot. Rise and set use SPA's convention: the
//! geometric topocentric elevation crosses -0.8333 deg (refraction plus the solar radius).

use chrono::{DateTime, Duration, LocalResult, NaiveDate, NaiveTime, TimeZone, Utc};
use chrono_tz::Tz;

use crate::sun::spa;
use crate::sun::Site;
use crate::sun::SunError;

pub const SUNRISE_ELEVATION_DEG: f64 = -0.8333;
pub const CIVIL_TWILIGHT_ELEVATION_DEG: f64 = -6.0;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DayStatus {
    Normal,
    /// The sun's upper limb never sets this day.
    PolarDay,
    /// The sun's upper limb never rises this day.
    PolarNight,
    /// The date does not exist on the local calendar (Samoa skipped 2011-12-30).
    SkippedDate,
}

impl DayStatus {
    pub fn name(self) -> &'static str {
        match self {
            DayStatus::Normal => "normal",
            DayStatus::PolarDay => "polar_day",
            DayStatus::PolarNight => "polar_night",
            DayStatus::SkippedDate => "skipped_date",
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct SunEvents {
    pub status: DayStatus,
    pub sunrise: Option<DateTime<Utc>>,
    pub transit: Option<DateTime<Utc>>,
    pub sunset: Option<DateTime<Utc>>,
    pub civil_dawn: Option<DateTime<Utc>>,
    pub civil_dusk: Option<DateTime<Utc>>,
    /// Geometric elevation at transit, degrees.
    pub transit_elevation_deg: Option<f64>,
}

/// The first instant of a local date: midnight, or the first minute that exists when a clock
/// change skips midnight. None when the whole date was skipped.
fn start_of_local_date(zone: Tz, date: NaiveDate) -> Option<DateTime<Utc>> {
    for minute in 0..(24 * 60) {
        let t = date.and_time(NaiveTime::MIN) + Duration::minutes(minute);
        if t.date() != date {
            break;
        }
        match zone.from_local_datetime(&t) {
            LocalResult::Single(x) => return Some(x.with_timezone(&Utc)),
            LocalResult::Ambiguous(early, _) => return Some(early.with_timezone(&Utc)),
            LocalResult::None => {}
        }
    }
    None
}

const STEP_S: i64 = 600;

/// Bisection to 1 ms of a sign change of `f` between `a` and `b`.
fn bisect(
    mut a: DateTime<Utc>,
    mut b: DateTime<Utc>,
    fa: f64,
    f: &dyn Fn(DateTime<Utc>) -> Result<f64, SunError>,
) -> Result<DateTime<Utc>, SunError> {
    let mut fa = fa;
    while (b - a) > Duration::milliseconds(1) {
        let m = a + (b - a) / 2;
        let fm = f(m)?;
        if (fm >= 0.0) == (fa >= 0.0) {
            a = m;
            fa = fm;
        } else {
            b = m;
        }
    }
    Ok(a + (b - a) / 2)
}

pub fn events_on_local_date(site: &Site, zone: Tz, date: NaiveDate, delta_t_s: f64) -> Result<SunEvents, SunError> {
    let none = SunEvents {
        status: DayStatus::SkippedDate,
        sunrise: None,
        transit: None,
        sunset: None,
        civil_dawn: None,
        civil_dusk: None,
        transit_elevation_deg: None,
    };
    let Some(start) = start_of_local_date(zone, date) else { return Ok(none) };
    let mut next = date.succ_opt().ok_or(SunError::OutOfRange("date out of range".into()))?;
    let end = loop {
        if let Some(e) = start_of_local_date(zone, next) {
            break e;
        }
        next = next.succ_opt().ok_or(SunError::OutOfRange("date out of range".into()))?;
    };
    let elevation = |t: DateTime<Utc>| spa::geometric(site, &t, delta_t_s).map(|(e, _)| e);
    // East-west component of the sun direction: positive east of the meridian, so it falls
    // through zero at the upper culmination.
    let east = |t: DateTime<Utc>| {
        spa::geometric(site, &t, delta_t_s).map(|(e, a)| a.to_radians().sin() * e.to_radians().cos())
    };

    let mut samples = Vec::new();
    let mut t = start;
    while t < end {
        samples.push(t);
        t += Duration::seconds(STEP_S);
    }
    samples.push(end - Duration::milliseconds(1));
    let elevations: Vec<f64> = samples.iter().map(|&t| elevation(t)).collect::<Result<_, _>>()?;
    let easts: Vec<f64> = samples.iter().map(|&t| east(t)).collect::<Result<_, _>>()?;

    let crossing = |level: f64, rising: bool| -> Result<Option<DateTime<Utc>>, SunError> {
        for i in 1..samples.len() {
            let (a, b) = (elevations[i - 1] - level, elevations[i] - level);
            if (rising && a < 0.0 && b >= 0.0) || (!rising && a >= 0.0 && b < 0.0) {
                let f = |t: DateTime<Utc>| elevation(t).map(|e| e - level);
                return bisect(samples[i - 1], samples[i], a, &f).map(Some);
            }
        }
        Ok(None)
    };
    let mut transit = None;
    for i in 1..samples.len() {
        if easts[i - 1] > 0.0 && easts[i] <= 0.0 {
            transit = Some(bisect(samples[i - 1], samples[i], easts[i - 1], &east)?);
            break;
        }
    }
    let sunrise = crossing(SUNRISE_ELEVATION_DEG, true)?;
    let sunset = crossing(SUNRISE_ELEVATION_DEG, false)?;
    let status = if sunrise.is_some() || sunset.is_some() {
        DayStatus::Normal
    } else if elevations[0] >= SUNRISE_ELEVATION_DEG {
        DayStatus::PolarDay
    } else {
        DayStatus::PolarNight
    };
    Ok(SunEvents {
        status,
        sunrise,
        transit,
        sunset,
        civil_dawn: crossing(CIVIL_TWILIGHT_ELEVATION_DEG, true)?,
        civil_dusk: crossing(CIVIL_TWILIGHT_ELEVATION_DEG, false)?,
        transit_elevation_deg: transit.map(elevation).transpose()?,
    })
}

#[cfg(test)]
mod tests {
    use crate::sun::events::*;

    fn day(lat: f64, lon: f64, tz: &str, date: &str) -> SunEvents {
        let site = Site::new(lat, lon, 0.0).unwrap();
        events_on_local_date(&site, tz.parse().unwrap(), date.parse().unwrap(), 69.0).unwrap()
    }

    #[test]
    fn tromso_late_november_is_polar_night_not_garbage_times() {
        let e = day(69.6492, 18.9553, "Europe/Oslo", "2024-11-27");
        assert_eq!(e.status, DayStatus::PolarNight);
        assert!(e.sunrise.is_none() && e.sunset.is_none());
        assert!(e.transit.is_some(), "the meridian passage still happens");
        assert!(e.civil_dawn.is_some(), "civil twilight does happen at noon");
    }

    #[test]
    fn tromso_midsummer_is_polar_day() {
        assert_eq!(day(69.6492, 18.9553, "Europe/Oslo", "2024-06-21").status, DayStatus::PolarDay);
    }

    #[test]
    fn samoa_skipped_2011_12_30_has_no_events() {
        let e = day(-13.8333, -171.75, "Pacific/Apia", "2011-12-30");
        assert_eq!(e.status, DayStatus::SkippedDate);
        let next = day(-13.8333, -171.75, "Pacific/Apia", "2011-12-31");
        assert_eq!(next.status, DayStatus::Normal);
    }

    #[test]
    fn kiritimati_events_fall_on_the_local_date_at_utc_plus_14() {
        let zone: Tz = "Pacific/Kiritimati".parse().unwrap();
        let e = day(1.87, -157.43, "Pacific/Kiritimati", "2024-03-20");
        for t in [e.sunrise.unwrap(), e.transit.unwrap(), e.sunset.unwrap()] {
            assert_eq!(t.with_timezone(&zone).date_naive().to_string(), "2024-03-20");
        }
    }
}
