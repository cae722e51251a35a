//! Shadow geometry on flat ground and on façades, from a sun position.
//! Elevation α, azimuth A clockwise from north: a pole of height h casts a shadow of length
//! h·cot α towards A + 180°. A façade whose outward normal points to azimuth ORI sees the sun
//! at the horizontal shadow angle HSA = A − ORI (wrapped to ±180°; beyond ±90° the façade is in
//! its own shade) and the vertical shadow angle VSA with tan VSA = tan α / cos HSA.

use glam::DVec3;

use crate::sun::{enu_to_scene, SunPosition};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundShadow {
    pub length_m: f64,
    /// Where the shadow points, degrees east of north.
    pub direction_deg: f64,
    /// The shadow tip relative to the foot of the pole, in scene space.
    pub tip_scene: DVec3,
}

/// None when the sun is on or below the horizon: the shadow has no finite length.
pub fn pole_shadow(height_m: f64, sun: &SunPosition, north_heading_deg: f64) -> Option<GroundShadow> {
    let alpha = sun.apparent_elevation_deg().to_radians();
    if alpha <= 0.0 {
        return None;
    }
    let length = height_m / alpha.tan();
    let direction = (sun.azimuth_deg + 180.0).rem_euclid(360.0);
    let a = direction.to_radians();
    let tip_enu = DVec3::new(a.sin(), a.cos(), 0.0) * length;
    let tip_scene = enu_to_scene(tip_enu.normalize_or_zero(), north_heading_deg) * length;
    Some(GroundShadow { length_m: length, direction_deg: direction, tip_scene })
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FacadeAngles {
    /// Horizontal shadow angle, degrees in -180..180.
    pub hsa_deg: f64,
    /// Vertical shadow angle, degrees; None when the façade faces away from the sun.
    pub vsa_deg: Option<f64>,
    /// The façade is in its own shade (|HSA| >= 90 deg, or the sun is down).
    pub in_shade: bool,
}

pub fn facade_angles(sun: &SunPosition, facade_azimuth_deg: f64) -> FacadeAngles {
    let hsa = (sun.azimuth_deg - facade_azimuth_deg + 180.0).rem_euclid(360.0) - 180.0;
    let alpha = sun.apparent_elevation_deg();
    let faces_sun = hsa.abs() < 90.0 && alpha > 0.0;
    let vsa = faces_sun.then(|| (alpha.to_radians().tan() / hsa.to_radians().cos()).atan().to_degrees());
    FacadeAngles { hsa_deg: hsa, vsa_deg: vsa, in_shade: !faces_sun }
}

#[cfg(test)]
mod tests {
    use crate::sun::shadow::*;

    #[test]
    fn pole_at_45_degrees_casts_its_own_height_away_from_the_sun() {
        let sun = SunPosition::from_elevation_azimuth(45.0, 90.0);
        let s = pole_shadow(3.0, &sun, 0.0).unwrap();
        assert!((s.length_m - 3.0).abs() < 1e-12);
        assert!((s.direction_deg - 270.0).abs() < 1e-12);
        // West is -X in scene space with north at -Z.
        assert!((s.tip_scene - DVec3::new(-3.0, 0.0, 0.0)).length() < 1e-9);
    }

    #[test]
    fn sun_on_or_below_horizon_has_no_finite_shadow() {
        assert!(pole_shadow(1.0, &SunPosition::from_elevation_azimuth(0.0, 90.0), 0.0).is_none());
        assert!(pole_shadow(1.0, &SunPosition::from_elevation_azimuth(-3.0, 90.0), 0.0).is_none());
    }

    #[test]
    fn facade_angles_follow_the_definitions() {
        let sun = SunPosition::from_elevation_azimuth(30.0, 150.0);
        let f = facade_angles(&sun, 180.0); // south façade
        assert!((f.hsa_deg - -30.0).abs() < 1e-12);
        let expect = (30f64.to_radians().tan() / 30f64.to_radians().cos()).atan().to_degrees();
        assert!((f.vsa_deg.unwrap() - expect).abs() < 1e-12);
        assert!(facade_angles(&sun, 0.0).in_shade, "north façade faces away");
    }
}
