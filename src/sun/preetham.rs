//! The day-of-year sun formula of Preetham, Shirley & Smits (1999, appendix A.6, after the IES
//! Lighting Handbook), the one real-time sky code copies. Its printed azimuth is wrong: it
//! mixes the hour angle from midnight with an `atan` that loses the quadrant, so at 40 N on day
//! 134 at 10:00 solar time it gives -31.6 deg for a true 121.1 deg. Near the equator the error
//! hides (1.5-4 deg in the morning at Skudai). Here the azimuth uses the hour angle from noon
//! and `atan2`, clockwise from north.

use chrono::{DateTime, Datelike, Duration, Timelike, Utc};

use crate::sun::{Site, SunPosition};

/// Solar time in hours and the day of year it falls on, for a UTC instant at a longitude:
/// t_std + (L - SM)/15 is the same as UTC + L/15, so no standard meridian is needed.
fn solar_time(site: &Site, when: &DateTime<Utc>) -> (f64, f64) {
    let mean_solar = *when + Duration::milliseconds((site.longitude / 15.0 * 3_600_000.0) as i64);
    let j = mean_solar.ordinal() as f64;
    let t = mean_solar.hour() as f64
        + mean_solar.minute() as f64 / 60.0
        + (mean_solar.second() as f64 + mean_solar.nanosecond() as f64 * 1e-9) / 3600.0;
    let pi = std::f64::consts::PI;
    let equation_of_time = 0.170 * (4.0 * pi * (j - 80.0) / 373.0).sin() - 0.129 * (2.0 * pi * (j - 8.0) / 355.0).sin();
    (t + equation_of_time, j)
}

pub fn position(site: &Site, when: &DateTime<Utc>) -> SunPosition {
    let pi = std::f64::consts::PI;
    let (ts, j) = solar_time(site, when);
    let declination = 0.4093 * (2.0 * pi * (j - 81.0) / 368.0).sin();
    let lat = site.latitude.to_radians();
    let hour_angle = pi * (ts - 12.0) / 12.0;
    let sin_elevation = lat.sin() * declination.sin() + lat.cos() * declination.cos() * hour_angle.cos();
    let elevation = sin_elevation.clamp(-1.0, 1.0).asin();
    let azimuth = (-declination.cos() * hour_angle.sin())
        .atan2(lat.cos() * declination.sin() - lat.sin() * declination.cos() * hour_angle.cos())
        .rem_euclid(2.0 * pi);
    let zenith_deg = 90.0 - elevation.to_degrees();
    SunPosition { zenith_deg, apparent_zenith_deg: zenith_deg, azimuth_deg: azimuth.to_degrees() }
}

/// The azimuth exactly as printed in the paper, kept to test that the pitfall is real.
pub fn printed_azimuth_deg(site: &Site, when: &DateTime<Utc>) -> f64 {
    let pi = std::f64::consts::PI;
    let (ts, j) = solar_time(site, when);
    let d = 0.4093 * (2.0 * pi * (j - 81.0) / 368.0).sin();
    let l = site.latitude.to_radians();
    let h = pi * ts / 12.0;
    ((-d.cos() * h.sin()) / (l.cos() * d.sin() - l.sin() * d.cos() * h.cos())).atan().to_degrees()
}

#[cfg(test)]
mod tests {
    use crate::sun::preetham::*;
    use chrono::TimeZone;

    #[test]
    fn printed_azimuth_is_wrong_at_mid_latitudes_and_the_atan2_form_is_not() {
        // 40 N, day 134 (2011-05-14), 10:00 solar time at longitude 0.
        let site = Site::new(40.0, 0.0, 0.0).unwrap();
        let when = Utc.with_ymd_and_hms(2011, 5, 14, 10, 0, 0).unwrap();
        let eot_h = 0.170 * (4.0 * std::f64::consts::PI * (134.0 - 80.0) / 373.0).sin()
            - 0.129 * (2.0 * std::f64::consts::PI * (134.0 - 8.0) / 355.0).sin();
        let when = when - Duration::milliseconds((eot_h * 3_600_000.0) as i64);
        let printed = printed_azimuth_deg(&site, &when);
        let fixed = position(&site, &when).azimuth_deg;
        assert!((printed - -31.6).abs() < 0.2, "printed {printed}");
        assert!((fixed - 121.1).abs() < 0.2, "fixed {fixed}");
    }
}
