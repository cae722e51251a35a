//! Where the sun is, when it rises and sets, the shadows it casts, and which way its light
//! travels in the scene. Plain math: this module never touches Vulkan or the scene file.

pub mod events;
pub mod preetham;
pub mod psa;
pub mod series;
pub mod shadow;
pub mod spa;

use chrono::{DateTime, Datelike, Utc};
use glam::{DVec3, Vec3};

/// What the sun's computations refuse.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SunError {
    /// A site, atmosphere, delta T or time span outside what the algorithms are defined on.
    #[error("{0}")]
    OutOfRange(String),
    /// The solar-position library refused the instant.
    #[error("sun position: {0}")]
    Spa(String),
}

crate::message_of!(SunError);

/// A sun position in the horizontal system, degrees. Azimuth is east of north.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SunPosition {
    /// Topocentric zenith angle without refraction.
    pub zenith_deg: f64,
    /// Zenith angle with SPA's refraction (equal to `zenith_deg` below SPA's cut-off).
    pub apparent_zenith_deg: f64,
    pub azimuth_deg: f64,
}

impl SunPosition {
    pub fn elevation_deg(&self) -> f64 {
        90.0 - self.zenith_deg
    }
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
    /// Unit vector towards the apparent sun in local east-north-up coordinates.
    pub fn enu(&self) -> DVec3 {
        enu(self.apparent_elevation_deg(), self.azimuth_deg)
    }
}

/// Unit vector for an elevation and azimuth (east of north) in east-north-up coordinates.
pub fn enu(elevation_deg: f64, azimuth_deg: f64) -> DVec3 {
    let (e, a) = (elevation_deg.to_radians(), azimuth_deg.to_radians());
    DVec3::new(e.cos() * a.sin(), e.cos() * a.cos(), e.sin())
}

/// Angle between two sun positions (without refraction), degrees.
pub fn angular_distance_deg(a: &SunPosition, b: &SunPosition) -> f64 {
    let u = enu(a.elevation_deg(), a.azimuth_deg);
    let v = enu(b.elevation_deg(), b.azimuth_deg);
    // atan2 of |u x v| and u.v stays accurate for tiny angles, unlike acos.
    u.cross(v).length().atan2(u.dot(v)).to_degrees()
}

/// Inputs to the sun position besides place and time.
#[derive(Debug, Clone, Copy)]
pub struct Atmosphere {
    pub pressure_hpa: f64,
    pub temperature_c: f64,
    /// TT - UT1 in seconds (SPA only; the cheap formulas take UT directly).
    pub delta_t_s: f64,
}

impl Default for Atmosphere {
    fn default() -> Self {
        Self { pressure_hpa: 1013.25, temperature_c: 12.0, delta_t_s: 69.0 }
    }
}

impl Atmosphere {
    /// The ranges SPA is stated for (Reda & Andreas 2004, table A4.1; ΔT -8000..8000 s), with
    /// the temperature narrowed to weather a person could stand in. NaN fails every check.
    pub fn check(&self) -> Result<(), SunError> {
        if !(0.0..=2000.0).contains(&self.pressure_hpa) {
            return Err(SunError::OutOfRange(format!("pressure {} hPa is outside 0..2000", self.pressure_hpa)));
        }
        if !(-100.0..=100.0).contains(&self.temperature_c) {
            return Err(SunError::OutOfRange(format!("temperature {} C is outside -100..100", self.temperature_c)));
        }
        if !(-8000.0..=8000.0).contains(&self.delta_t_s) {
            return Err(SunError::OutOfRange(format!("delta T {} s is outside -8000..8000", self.delta_t_s)));
        }
        Ok(())
    }
}

/// A place on the Earth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Site {
    pub latitude: f64,
    pub longitude: f64,
    pub elevation_m: f64,
}

impl Site {
    pub fn new(latitude: f64, longitude: f64, elevation_m: f64) -> Result<Self, SunError> {
        if !(-90.0..=90.0).contains(&latitude) {
            return Err(SunError::OutOfRange(format!("latitude {latitude} is outside -90..90")));
        }
        if !(-180.0..=180.0).contains(&longitude) {
            return Err(SunError::OutOfRange(format!("longitude {longitude} is outside -180..180")));
        }
        if !elevation_m.is_finite() || !(-500.0..=9000.0).contains(&elevation_m) {
            return Err(SunError::OutOfRange(format!("elevation {elevation_m} m is outside -500..9000")));
        }
        Ok(Self { latitude, longitude, elevation_m })
    }
}

/// Which sun position algorithm to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Algorithm {
    /// NREL SPA (Reda & Andreas 2004): ±0.0003°, years -2000..6000. The reference.
    #[default]
    Spa,
    /// PSA (Blanco-Muriel et al. 2001): about 0.01° in 1999-2015, a few dozen flops.
    Psa,
    /// The day-of-year formula of Preetham et al. 1999 (after the IES handbook), with a
    /// correct atan2 azimuth: a fraction of a degree.
    Preetham,
}

impl Algorithm {
    pub const ALL: [Algorithm; 3] = [Algorithm::Spa, Algorithm::Psa, Algorithm::Preetham];
    pub fn name(self) -> &'static str {
        match self {
            Algorithm::Spa => "spa",
            Algorithm::Psa => "psa",
            Algorithm::Preetham => "preetham",
        }
    }
}

/// The sun's position by the chosen algorithm. The cheap algorithms get SPA's refraction
/// formula for their apparent zenith, so all three are compared on the same terms.
pub fn position(
    algorithm: Algorithm,
    site: &Site,
    when: &DateTime<Utc>,
    atmosphere: &Atmosphere,
) -> Result<SunPosition, SunError> {
    atmosphere.check()?;
    match algorithm {
        Algorithm::Spa => spa::position(site, when, atmosphere),
        Algorithm::Psa => Ok(with_refraction(psa::position(site, when), atmosphere)),
        Algorithm::Preetham => Ok(with_refraction(preetham::position(site, when), atmosphere)),
    }
}

/// SPA's atmospheric refraction (Reda & Andreas 2004, eq. 42), applied to a geometric
/// elevation; zero below its cut-off (the sun's upper limb below the refracted horizon).
pub fn spa_refraction_deg(elevation_deg: f64, atmosphere: &Atmosphere) -> f64 {
    const CUT_OFF: f64 = -(0.26667 + 0.5667);
    if elevation_deg < CUT_OFF {
        return 0.0;
    }
    let e = elevation_deg;
    (atmosphere.pressure_hpa / 1010.0) * (283.0 / (273.0 + atmosphere.temperature_c)) * 1.02
        / (60.0 * (e + 10.3 / (e + 5.11)).to_radians().tan())
}

fn with_refraction(mut p: SunPosition, atmosphere: &Atmosphere) -> SunPosition {
    p.apparent_zenith_deg = p.zenith_deg - spa_refraction_deg(p.elevation_deg(), atmosphere);
    p
}

/// ΔT estimated from the date (Espenak & Meeus polynomials with later fits).
pub fn estimate_delta_t(when: &DateTime<Utc>) -> f64 {
    solar_positioning::delta_t::estimate_from_date(when.year(), when.month()).unwrap_or(69.0)
}

/// The unit vector from a surface towards the sun, in scene space (Y up). `north_heading_deg`
/// is the angle from scene -Z to true north, clockwise seen from above, so with 0 north is -Z
/// and east is +X.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SunDirection(pub Vec3);

impl SunDirection {
    pub fn in_scene(position: &SunPosition, north_heading_deg: f64) -> Self {
        SunDirection(enu_to_scene(position.enu(), north_heading_deg).as_vec3())
    }
}

/// Scene space (Y up) to east-north-up for a heading of north: the inverse of `enu_to_scene`.
pub fn scene_to_enu(v: DVec3, north_heading_deg: f64) -> DVec3 {
    let h = north_heading_deg.to_radians();
    let north = DVec3::new(h.sin(), 0.0, -h.cos());
    let east = DVec3::new(h.cos(), 0.0, h.sin());
    DVec3::new(v.dot(east), v.dot(north), v.y).normalize()
}

/// The sun's apparent angular diameter in degrees on a date: 2 atan(R_sun / r) with the
/// Earth-Sun distance r from the low-precision formula of the Astronomical Almanac (good to
/// ~1e-4 AU, a few 1e-6 degrees of diameter). 0.5242 deg in early July, 0.5419 deg in early
/// January.
pub fn apparent_diameter_deg(when: &DateTime<Utc>) -> f64 {
    const SUN_RADIUS_KM: f64 = 695_700.0;
    const AU_KM: f64 = 149_597_870.7;
    let jd = when.timestamp() as f64 / 86_400.0 + 2_440_587.5;
    let g = (357.529 + 0.985_600_28 * (jd - 2_451_545.0)).to_radians();
    let r_au = 1.000_14 - 0.016_71 * g.cos() - 0.000_14 * (2.0 * g).cos();
    2.0 * (SUN_RADIUS_KM / (r_au * AU_KM)).atan().to_degrees()
}

/// East-north-up to scene space (Y up) for a heading of north.
pub fn enu_to_scene(v: DVec3, north_heading_deg: f64) -> DVec3 {
    let h = north_heading_deg.to_radians();
    let north = DVec3::new(h.sin(), 0.0, -h.cos());
    let east = DVec3::new(h.cos(), 0.0, h.sin());
    (v.x * east + v.y * north + v.z * DVec3::Y).normalize()
}

#[cfg(test)]
mod tests {
    use crate::sun::*;
    use chrono::TimeZone;

    #[test]
    fn spa_paper_example_matches_published_zenith_and_azimuth() {
        // Reda & Andreas 2004, table A5.1: 2003-10-17 12:30:30 UTC-7 at Golden, CO.
        let when = Utc.with_ymd_and_hms(2003, 10, 17, 19, 30, 30).unwrap();
        let atm = Atmosphere { pressure_hpa: 820.0, temperature_c: 11.0, delta_t_s: 67.0 };
        let site = Site::new(39.742476, -105.1786, 1830.14).unwrap();
        let p = position(Algorithm::Spa, &site, &when, &atm).unwrap();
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

    #[test]
    fn apparent_diameter_follows_the_earth_sun_distance() {
        let jan = Utc.with_ymd_and_hms(2024, 1, 3, 0, 0, 0).unwrap();
        let jul = Utc.with_ymd_and_hms(2024, 7, 5, 0, 0, 0).unwrap();
        // Almanac values: 32.53' at perihelion, 31.46' at aphelion.
        assert!((apparent_diameter_deg(&jan) * 60.0 - 32.53).abs() < 0.02);
        assert!((apparent_diameter_deg(&jul) * 60.0 - 31.46).abs() < 0.02);
        let v = DVec3::new(0.3, 0.5, -0.8).normalize();
        assert!((scene_to_enu(enu_to_scene(v, 37.0), 37.0) - v).length() < 1e-12);
    }

    #[test]
    fn cheap_algorithms_stay_near_spa_at_skudai() {
        let site = Site::new(1.56, 103.64, 0.0).unwrap();
        let when = Utc.with_ymd_and_hms(2011, 5, 14, 2, 16, 0).unwrap();
        let atm = Atmosphere::default();
        let spa = position(Algorithm::Spa, &site, &when, &atm).unwrap();
        let psa = position(Algorithm::Psa, &site, &when, &atm).unwrap();
        let pre = position(Algorithm::Preetham, &site, &when, &atm).unwrap();
        assert!(angular_distance_deg(&spa, &psa) < 0.02, "psa off by {}", angular_distance_deg(&spa, &psa));
        assert!(angular_distance_deg(&spa, &pre) < 1.0, "preetham off by {}", angular_distance_deg(&spa, &pre));
    }
}
