//! The PSA algorithm (Blanco-Muriel, Alarcón-Padilla, López-Moratalla & Lara-Coira, Solar
//! Energy 70(5), 2001): a few dozen flops, about 0.01 deg over 1999-2015. No ΔT, no refraction.

use chrono::{DateTime, Datelike, Timelike, Utc};

use crate::sun::{Site, SunPosition};

const EARTH_MEAN_RADIUS_KM: f64 = 6371.01;
const ASTRONOMICAL_UNIT_KM: f64 = 149_597_890.0;

pub fn position(site: &Site, when: &DateTime<Utc>) -> SunPosition {
    let hours = when.hour() as f64
        + (when.minute() as f64 + (when.second() as f64 + when.nanosecond() as f64 * 1e-9) / 60.0) / 60.0;
    let (year, month, day) = (when.year() as i64, when.month() as i64, when.day() as i64);
    // Julian day number by the integer formula the paper uses (integer division truncates).
    let aux1 = (month - 14) / 12;
    let aux2 = (1461 * (year + 4800 + aux1)) / 4 + (367 * (month - 2 - 12 * aux1)) / 12
        - (3 * ((year + 4900 + aux1) / 100)) / 4
        + day
        - 32075;
    let julian_date = aux2 as f64 - 0.5 + hours / 24.0;
    let n = julian_date - 2_451_545.0;

    // Ecliptic coordinates.
    let omega = 2.1429 - 0.0010394594 * n;
    let mean_longitude = 4.8950630 + 0.017202791698 * n;
    let mean_anomaly = 6.2400600 + 0.0172019699 * n;
    let ecliptic_longitude = mean_longitude + 0.03341607 * mean_anomaly.sin() + 0.00034894 * (2.0 * mean_anomaly).sin()
        - 0.0001134
        - 0.0000203 * omega.sin();
    let obliquity = 0.4090928 - 6.2140e-9 * n + 0.0000396 * omega.cos();

    // Celestial coordinates.
    let sin_l = ecliptic_longitude.sin();
    let right_ascension = (obliquity.cos() * sin_l).atan2(ecliptic_longitude.cos()).rem_euclid(std::f64::consts::TAU);
    let declination = (obliquity.sin() * sin_l).asin();

    // Local coordinates.
    let gmst = 6.6974243242 + 0.0657098283 * n + hours;
    let lmst = (gmst * 15.0 + site.longitude).to_radians();
    let hour_angle = lmst - right_ascension;
    let lat = site.latitude.to_radians();
    let cos_zenith =
        (lat.cos() * hour_angle.cos() * declination.cos() + declination.sin() * lat.sin()).clamp(-1.0, 1.0);
    let mut zenith = cos_zenith.acos();
    let azimuth = (-hour_angle.sin())
        .atan2(declination.tan() * lat.cos() - lat.sin() * hour_angle.cos())
        .rem_euclid(std::f64::consts::TAU);
    // Parallax of the Sun seen from the Earth's surface rather than its centre.
    zenith += (EARTH_MEAN_RADIUS_KM / ASTRONOMICAL_UNIT_KM) * zenith.sin();
    let zenith_deg = zenith.to_degrees();
    SunPosition { zenith_deg, apparent_zenith_deg: zenith_deg, azimuth_deg: azimuth.to_degrees() }
}
