//! The `[ar]` table: the ground marker (tag36h11: one tag or a grid board, its size and the
//! compass heading of its +y edge), the camera's intrinsics, which time lights the scene, and
//! how exposure and the sky are matched to the camera. Every value is checked as the file is
//! read; the marker-to-ENU rotation follows from the heading.

use std::path::Path;

use glam::DMat3;
use serde::{Deserialize, Deserializer};

use crate::ar::calibration;
use crate::ar::calibration::Distortion;
use crate::ar::pose::Intrinsics;
use crate::scene::object;
use crate::scene::InvalidScene;

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArDesc {
    pub marker: MarkerDesc,
    pub camera: CameraIntrinsicsDesc,
    /// `marker` (the tags' pose in every frame) or `scene` (markerless: the scene's
    /// `[camera]`, which the window's mouse then moves).
    #[serde(default)]
    pub pose: ArPoseSource,
    /// `scene` (the `[time]` table) or `now` (the clock); unset, `now` for a webcam and
    /// `scene` for everything else (`time_for`).
    #[serde(default)]
    pub time: Option<ArTime>,
    #[serde(default)]
    pub exposure: ArExposure,
    /// `model` keeps the scene's sky; `fit` fits turbidity, exposure and white balance to the
    /// sky the video shows.
    #[serde(default)]
    pub sky: ArSky,
    /// The "real" objects of daylit's own test clip (`--source test`), in scene space like
    /// `[[object]]`: rendered into the camera frames with their real shadows, never drawn as
    /// virtual objects.
    #[serde(default, rename = "test_object")]
    pub test_objects: Vec<object::ObjectDesc>,
    /// Stand-ins for real objects the camera sees (`[[ar.proxy]]`: boxes, planes, glTF meshes,
    /// in scene space like `[[object]]`), never drawn themselves: in both renderings, so the
    /// virtual objects' shadows fall on them as on the ground (r = with / without on their
    /// pixels) and they hide the virtual objects behind them.
    #[serde(default, rename = "proxy")]
    pub proxies: Vec<object::ObjectDesc>,
}

impl ArDesc {
    /// Which time lights the scene: `[ar] time`, else the clock for a live camera.
    pub fn time_for(&self, live: bool) -> ArTime {
        self.time.unwrap_or(if live { ArTime::Now } else { ArTime::Scene })
    }
}

#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MarkerDesc {
    /// Only `tag36h11` for now.
    #[serde(default = "tag36h11", deserialize_with = "family")]
    pub family: String,
    /// The first tag's id; a board's ids follow along its rows.
    #[serde(default, deserialize_with = "tag_id")]
    pub id: u32,
    /// A board of `columns` × `rows` tags (1 × 1: a single tag).
    #[serde(default = "one", deserialize_with = "grid_count")]
    pub columns: u32,
    #[serde(default = "one", deserialize_with = "grid_count")]
    pub rows: u32,
    /// The black-bordered square's side, metres.
    #[serde(deserialize_with = "marker_size")]
    pub size_m: f64,
    /// Centre-to-centre distance of a board's tags, metres (default 1.5 × the size).
    #[serde(default)]
    pub pitch_m: Option<f64>,
    /// The compass heading of the marker's +y edge: degrees east of true north.
    #[serde(default, deserialize_with = "heading")]
    pub heading_deg: f64,
}

impl MarkerDesc {
    pub fn pitch(&self) -> f64 {
        self.pitch_m.unwrap_or(1.5 * self.size_m)
    }

    /// Marker frame (x right, y along the +y edge, z up) to east-north-up.
    pub fn marker_to_enu(&self) -> DMat3 {
        let (s, c) = self.heading_deg.to_radians().sin_cos();
        DMat3::from_cols(glam::DVec3::new(c, -s, 0.0), glam::DVec3::new(s, c, 0.0), glam::DVec3::Z)
    }
}

/// The camera: pinhole intrinsics in pixels and the lens's distortion, given inline or read
/// from an OpenCV calibration file (whose values replace the inline ones).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CameraIntrinsicsDesc {
    #[serde(default)]
    pub fx: f64,
    #[serde(default)]
    pub fy: f64,
    #[serde(default)]
    pub cx: f64,
    #[serde(default)]
    pub cy: f64,
    /// Brown–Conrady k1, k2, p1, p2[, k3] (OpenCV's order); none, an ideal pinhole.
    #[serde(default)]
    pub distortion: Vec<f64>,
    /// An OpenCV FileStorage YAML file (`camera_matrix`, `distortion_coefficients`), relative
    /// to the scene file.
    #[serde(default)]
    pub calibration: Option<String>,
}

impl CameraIntrinsicsDesc {
    pub fn intrinsics(&self) -> Result<Intrinsics, InvalidScene> {
        Intrinsics::new(self.fx, self.fy, self.cx, self.cy).map_err(|e| InvalidScene::Value(format!("ar.camera: {e}")))
    }

    pub fn lens(&self) -> Result<Distortion, InvalidScene> {
        if self.distortion.is_empty() {
            return Ok(Distortion::default());
        }
        Distortion::from_coefficients(&self.distortion)
            .map_err(|e| InvalidScene::Value(format!("ar.camera.distortion: {e}")))
    }

    /// Fills the intrinsics and the distortion from `calibration`, if there is one.
    pub fn load_calibration(&mut self, scene_dir: &Path) -> Result<(), InvalidScene> {
        let Some(file) = &self.calibration else { return Ok(()) };
        let c = calibration::read(&scene_dir.join(file))
            .map_err(|e| InvalidScene::Value(format!("ar.camera.calibration: {e}")))?;
        [self.fx, self.fy, self.cx, self.cy] = c.k;
        let d = c.distortion;
        self.distortion = vec![d.k1, d.k2, d.p1, d.p2, d.k3];
        Ok(())
    }
}

#[derive(Debug, Clone, Copy, Deserialize, Default, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum ArTime {
    #[default]
    Scene,
    Now,
}

#[derive(Debug, Clone, Copy, Deserialize, Default, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum ArExposure {
    /// A per-frame scale from lit ground pixels against the modelled ground radiance.
    #[default]
    Estimate,
    /// The camera's exposure is locked: one scale for the run.
    Locked,
}

/// Where the camera's pose comes from.
#[derive(Debug, Clone, Copy, Deserialize, Default, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum ArPoseSource {
    #[default]
    Marker,
    Scene,
}

#[derive(Debug, Clone, Copy, Deserialize, Default, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum ArSky {
    #[default]
    Model,
    Fit,
}

fn tag36h11() -> String {
    "tag36h11".into()
}
fn one() -> u32 {
    1
}
fn family<'de, D: Deserializer<'de>>(d: D) -> Result<String, D::Error> {
    let v = String::deserialize(d)?;
    if v != "tag36h11" {
        return Err(serde::de::Error::custom(format!("ar.marker.family '{v}': only tag36h11 is supported")));
    }
    Ok(v)
}
fn tag_id<'de, D: Deserializer<'de>>(d: D) -> Result<u32, D::Error> {
    let v = u32::deserialize(d)?;
    if v >= 587 {
        return Err(serde::de::Error::custom(format!("ar.marker.id {v} is outside tag36h11's 0..586")));
    }
    Ok(v)
}
fn grid_count<'de, D: Deserializer<'de>>(d: D) -> Result<u32, D::Error> {
    let v = u32::deserialize(d)?;
    if !(1..=24).contains(&v) {
        return Err(serde::de::Error::custom(format!("ar.marker columns/rows {v} is outside 1..24")));
    }
    Ok(v)
}
fn marker_size<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    let v = f64::deserialize(d)?;
    if !(v.is_finite() && (0.005..=10.0).contains(&v)) {
        return Err(serde::de::Error::custom(format!("ar.marker.size_m {v} is outside 0.005..10 m")));
    }
    Ok(v)
}
fn heading<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    let v = f64::deserialize(d)?;
    if !(v.is_finite() && (-360.0..=360.0).contains(&v)) {
        return Err(serde::de::Error::custom(format!("ar.marker.heading_deg {v} is outside -360..360")));
    }
    Ok(v)
}

impl ArDesc {
    /// The checks that span keys: the board's ids within the family, its pitch, the camera.
    pub fn check(&self) -> Result<(), InvalidScene> {
        let m = &self.marker;
        let last = u64::from(m.id) + u64::from(m.columns) * u64::from(m.rows) - 1;
        if last >= 587 {
            return Err(InvalidScene::Value(format!(
                "ar.marker: a {}x{} board from id {} runs past tag36h11's last id 586",
                m.columns, m.rows, m.id
            )));
        }
        if let Some(p) = m.pitch_m {
            if !(p.is_finite() && p >= 1.25 * m.size_m) {
                return Err(InvalidScene::Value(format!(
                    "ar.marker.pitch_m {p} must be at least 1.25 x size_m ({})",
                    m.size_m
                )));
            }
        }
        self.camera.lens()?;
        self.camera.intrinsics().map(drop)
    }
}

#[cfg(test)]
mod tests {
    use crate::scene::ar_settings::*;

    #[test]
    fn the_heading_turns_the_marker_into_east_north_up() {
        let m: MarkerDesc = toml::from_str("size_m = 0.2\nheading_deg = 90.0").unwrap();
        let r = m.marker_to_enu();
        // +y faces east, +x south.
        assert!((r * glam::DVec3::Y - glam::DVec3::X).length() < 1e-12);
        assert!((r * glam::DVec3::X + glam::DVec3::Y).length() < 1e-12);
        assert!((r.determinant() - 1.0).abs() < 1e-12);
        assert_eq!(m.pitch(), 0.2 * 1.5);
    }
}
