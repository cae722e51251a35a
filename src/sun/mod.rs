//! Where the sun is, and which way its light travels in the scene. Plain math: this module
//! never touches Vulkan or the scene file.

use chrono::{DateTime, Datelike, Utc};
use glam::Vec3;
use solar_positioning::{Location, RefractionCorrection, SolarPositions};

/// A sun position in the horizontal system, degrees. Azimuth is east of north.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SunPosition {
    /// Topocentric zenith angle without refraction.
    pub zenith_deg: f64,
    /// Topocentric zenith angle with SPA's refraction (equal to `zenith_deg` below its cut-off).
    pub apparent_zenith_deg: f64,
    pub azimuth_deg: f64,
}

impl SunPosition {
    pub fn apparent_elevation_deg(&self) -> f64 {
        90.0 - self.apparent_zenith_deg
    }
    pub fn from_elevation_azimuth(elevation_deg: f64, azimuth_deg: f64) -> Self {
        Self {
            zenith_deg: 90.0 - elevation_deg,
            apparent_zenith_deg: 90.0 - elevation_deg,
            azimuth_deg: azimuth_deg.rem_euclid(360.0),
        }
    }
}

/// Inputs to SPA besides place and time.
#[derive(Debug, Clone, Copy)]
pub struct Atmosphere {
    pub pressure_hpa: f64,
    pub temperature_c: f64,
    /// TT - UT1 in seconds.
    pub delta_t_s: f64,
}

/// ΔT estimated from the date (Espenak & Meeus polynomials with later fits).
pub fn estimate_delta_t(when: &DateTime<Utc>) -> f64 {
    solar_positioning::delta_t::estimate_from_date(when.year(), when.month()).unwrap_or(69.0)
}

/// NREL SPA (Reda & Andreas 2004) through the `solar-positioning` crate.
pub fn spa_position(
    latitude: f64,
    longitude: f64,
    elevation_m: f64,
    when: &DateTime<Utc>,
    atmosphere: Atmosphere,
) -> Result<SunPosition, String> {
    let location = Location { latitude, longitude };
    let positions = SolarPositions::new();
    let refraction = RefractionCorrection::new(atmosphere.pressure_hpa, atmosphere.temperature_c)
        .map_err(|e| format!("refraction: {e}"))?;
    let geometric = positions
        .at(when, location, elevation_m, atmosphere.delta_t_s, None)
        .map_err(|e| format!("sun position: {e}"))?;
    let apparent = positions
        .at(when, location, elevation_m, atmosphere.delta_t_s, Some(refraction))
        .map_err(|e| format!("sun position: {e}"))?;
    Ok(SunPosition {
        zenith_deg: geometric.zenith_angle(),
        apparent_zenith_deg: apparent.zenith_angle(),
        azimuth_deg: geometric.azimuth(),
    })
}

/// The unit vector from a surface towards the sun, in scene space (Y up). `north_heading_deg`
/// is the angle from scene -Z to true north, clockwise seen from above, so with 0 north is -Z
/// and east is +X.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SunDirection(pub Vec3);

impl SunDirection {
    pub fn in_scene(position: &SunPosition, north_heading_deg: f64) -> Self {
        let h = north_heading_deg.to_radians();
        let north = glam::DVec3::new(h.sin(), 0.0, -h.cos());
        let east = glam::DVec3::new(h.cos(), 0.0, h.sin());
        let el = position.apparent_elevation_deg().to_radians();
        let az = position.azimuth_deg.to_radians();
        let d = el.cos() * (az.sin() * east + az.cos() * north) + el.sin() * glam::DVec3::Y;
        SunDirection(d.normalize().as_vec3())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use chrono::TimeZone;

    #[test]
    fn spa_paper_example_matches_published_zenith_and_azimuth() {
        // Reda & Andreas 2004, table A5.1: 2003-10-17 12:30:30 UTC-7 at Golden, CO.
        let when = Utc.with_ymd_and_hms(2003, 10, 17, 19, 30, 30).unwrap();
        let atm = Atmosphere { pressure_hpa: 820.0, temperature_c: 11.0, delta_t_s: 67.0 };
        let p = spa_position(39.742476, -105.1786, 1830.14, &when, atm).unwrap();
        // Tolerance: the published figures have 6 decimals.
        assert!((p.apparent_zenith_deg - 50.111622).abs() < 2e-6, "{p:?}");
        assert!((p.azimuth_deg - 194.340241).abs() < 2e-6, "{p:?}");
    }

    #[test]
    fn sun_direction_honours_north_heading() {
        let p = SunPosition::from_elevation_azimuth(0.0, 90.0); // due east on the horizon
        let d = SunDirection::in_scene(&p, 0.0).0;
        assert!((d - Vec3::X).length() < 1e-6, "{d}");
        // Rotate north a quarter turn clockwise: north is +X, so east is +Z.
        let d = SunDirection::in_scene(&p, 90.0).0;
        assert!((d - Vec3::Z).length() < 1e-6, "{d}");
    }
}
