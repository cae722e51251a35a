//! The checks every scene-file value goes through on its way in (ranges, finiteness, sizes),
//! shared by the tables of `description`, `object` and the settings: serde `deserialize_with`
//! functions whose errors name what was wrong.

use serde::{Deserialize, Deserializer};

use crate::scene::geometry;

/// Reads an `f64` and rejects values outside `[lo, hi]` (and NaN) with a message naming the range.
pub(crate) fn ranged<'de, D: Deserializer<'de>>(d: D, lo: f64, hi: f64, what: &str) -> Result<f64, D::Error> {
    let v = f64::deserialize(d)?;
    if !(lo..=hi).contains(&v) {
        return Err(serde::de::Error::custom(format!("{what} {v} is outside {lo}..{hi}")));
    }
    Ok(v)
}

pub(crate) fn latitude<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    ranged(d, -90.0, 90.0, "latitude")
}
pub(crate) fn longitude<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    ranged(d, -180.0, 180.0, "longitude")
}
pub(crate) fn elevation_m<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    ranged(d, -500.0, 9000.0, "site elevation (m)")
}
pub(crate) fn heading<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    ranged(d, -360.0, 360.0, "north heading (deg)")
}
pub(crate) fn fov<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    ranged(d, 1.0, 170.0, "vertical field of view (deg)")
}
pub(crate) fn positive<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    let v = f64::deserialize(d)?;
    if !(v > 0.0 && v.is_finite()) {
        return Err(serde::de::Error::custom(format!("expected a positive finite number, got {v}")));
    }
    Ok(v)
}
/// An object's scale: one positive factor, or one per axis (`[sx, sy, sz]`), where a negative
/// factor mirrors along that axis. Every factor is finite and at least 1e-6 in size, so the
/// transform stays invertible.
pub(crate) fn scale3<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 3], D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Scale {
        Uniform(f64),
        PerAxis([f64; 3]),
    }
    match Scale::deserialize(d).map_err(|_| {
        serde::de::Error::custom("scale is a positive number or [sx, sy, sz] (a negative factor mirrors)")
    })? {
        Scale::Uniform(v) if v > 0.0 && v.is_finite() => Ok([v; 3]),
        Scale::Uniform(v) => Err(serde::de::Error::custom(format!(
            "scale {v} must be a positive finite number (to mirror, give [sx, sy, sz] with a negative factor)"
        ))),
        Scale::PerAxis(v) if v.iter().all(|c| c.is_finite() && c.abs() >= 1e-6) => Ok(v),
        Scale::PerAxis(v) => {
            Err(serde::de::Error::custom(format!("scale {v:?} must have finite factors of at least 1e-6 in size")))
        }
    }
}
pub(crate) fn colour<'de, D: Deserializer<'de>>(d: D) -> Result<[f32; 3], D::Error> {
    let v = <[f32; 3]>::deserialize(d)?;
    if v.iter().any(|c| !(c.is_finite() && *c >= 0.0)) {
        return Err(serde::de::Error::custom(format!("colour {v:?} must have finite, non-negative components")));
    }
    Ok(v)
}
pub(crate) fn albedo<'de, D: Deserializer<'de>>(d: D) -> Result<[f32; 3], D::Error> {
    let v = colour(d)?;
    if v.iter().any(|c| *c > 1.0) {
        return Err(serde::de::Error::custom(format!(
            "albedo {v:?} must lie in 0..1 (a surface cannot reflect more than it receives)"
        )));
    }
    Ok(v)
}
pub(crate) fn finite<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    let v = f64::deserialize(d)?;
    if !v.is_finite() {
        return Err(serde::de::Error::custom(format!("expected a finite number, got {v}")));
    }
    Ok(v)
}
pub(crate) fn pressure<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    ranged(d, 0.0, 2000.0, "pressure (hPa)")
}
pub(crate) fn temperature<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    ranged(d, -100.0, 100.0, "temperature (C)")
}
pub(crate) fn delta_t<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    ranged(d, -8000.0, 8000.0, "delta T (s)").map(Some)
}
pub(crate) fn opt_elevation_deg<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    ranged(d, -90.0, 90.0, "sun elevation (deg)").map(Some)
}
pub(crate) fn opt_finite<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    finite(d).map(Some)
}
/// A point in scene space: finite and within the coordinate limit on every axis.
pub(crate) fn coordinate3<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 3], D::Error> {
    let v = finite3(d)?;
    let limit = geometry::MAX_COORDINATE_M as f64;
    if v.iter().any(|c| c.abs() > limit) {
        return Err(serde::de::Error::custom(format!("{v:?} lies beyond {limit:e} m of the origin")));
    }
    Ok(v)
}
pub(crate) fn focal_px<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    ranged(d, 1e-2, 1e7, "focal length (px)")
}
pub(crate) fn principal_px<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    // The principal point may lie off the image (shifted lenses), not a million pixels off.
    ranged(d, -1e6, 1e6, "principal point (px)")
}
pub(crate) fn opt_finite3<'de, D: Deserializer<'de>>(d: D) -> Result<Option<[f64; 3]>, D::Error> {
    finite3(d).map(Some)
}
pub(crate) fn near_plane<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    // Below 0.1 mm the reversed-Z depth of everything in an outdoor scene rounds to nothing
    // useful in f32; above 1 km nothing near the camera is drawn.
    ranged(d, 1e-4, 1e3, "near plane (m)").map(Some)
}
pub(crate) fn finite3<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 3], D::Error> {
    let v = <[f64; 3]>::deserialize(d)?;
    if v.iter().any(|c| !c.is_finite()) {
        return Err(serde::de::Error::custom(format!("{v:?} must be finite")));
    }
    Ok(v)
}
pub(crate) fn image_size<'de, D: Deserializer<'de>>(d: D) -> Result<u32, D::Error> {
    let v = u32::deserialize(d)?;
    if !(1..=16384).contains(&v) {
        return Err(serde::de::Error::custom(format!("image size {v} is outside 1..16384")));
    }
    Ok(v)
}

pub(crate) fn yes() -> bool {
    true
}
