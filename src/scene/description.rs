//! The scene file as written by a person: a TOML document, deserialised with serde, every
//! number range-checked while it is read so that an error carries the file, line and key.
//! Nothing here loads meshes or touches Vulkan; `scene::load` turns this into a `Scene`.

use serde::{Deserialize, Deserializer};

use crate::scene::fields::*;
use crate::scene::InvalidScene;

pub use crate::scene::object::ObjectDesc;

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    pub site: SiteDesc,
    pub time: TimeDesc,
    #[serde(default)]
    pub sun: SunDesc,
    #[serde(default)]
    pub sky: SkyDesc,
    #[serde(default)]
    pub shadows: ShadowsDesc,
    #[serde(default)]
    pub sky_light: SkyLightDesc,
    pub ground: Option<GroundDesc>,
    #[serde(default, rename = "object")]
    pub objects: Vec<ObjectDesc>,
    pub camera: CameraDesc,
    #[serde(default)]
    pub output: OutputDesc,
    /// Augmented reality: the ground marker, the camera, time and exposure (`daylit ar`).
    pub ar: Option<ar_settings::ArDesc>,
    /// A study of hours of direct sun (`daylit sun-hours`).
    pub sun_hours: Option<crate::scene::sun_hours_settings::SunHoursDesc>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SiteDesc {
    #[serde(deserialize_with = "latitude")]
    pub latitude: f64,
    #[serde(deserialize_with = "longitude")]
    pub longitude: f64,
    #[serde(default, deserialize_with = "elevation_m")]
    pub elevation_m: f64,
    /// Angle from the scene's -Z axis to true north, clockwise seen from above (towards +X).
    #[serde(default, deserialize_with = "heading")]
    pub north_heading_deg: f64,
}

/// Either `local` + `tz` (an IANA zone) or `utc`. Checked in `scene::time`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeDesc {
    pub local: Option<String>,
    pub tz: Option<String>,
    pub utc: Option<String>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SunDesc {
    /// Overrides the sun's light on surfaces (linear RGB, as E/π in the renderer's unit). By
    /// default it comes from the solar model: no hand-placed light.
    #[serde(default, deserialize_with = "opt_colour")]
    pub colour: Option<[f32; 3]>,
    #[serde(default = "default_pressure", deserialize_with = "pressure")]
    pub pressure_hpa: f64,
    #[serde(default = "default_temperature", deserialize_with = "temperature")]
    pub temperature_c: f64,
    /// TT - UT1 in seconds; estimated from the date when absent.
    #[serde(default, deserialize_with = "delta_t")]
    pub delta_t_s: Option<f64>,
    /// Overrides the computed sun (degrees above the horizon, and east of north).
    #[serde(default, deserialize_with = "opt_elevation_deg")]
    pub fixed_elevation_deg: Option<f64>,
    #[serde(default, deserialize_with = "opt_finite")]
    pub fixed_azimuth_deg: Option<f64>,
    /// Sun position algorithm: "spa" (default), "psa" or "preetham".
    #[serde(default)]
    pub algorithm: sun::Algorithm,
    /// Scene-space vector towards the sun, overriding the computed position (normalised; the
    /// sky follows its elevation and azimuth). For exact hard cases: a face plane, grazing.
    #[serde(default, deserialize_with = "opt_direction")]
    pub direction: Option<[f64; 3]>,
    /// The sun's angular diameter for soft shadows and the CPU twin's disc truth; default: the
    /// apparent diameter on the scene's date.
    #[serde(default, deserialize_with = "angular_diameter")]
    pub angular_diameter_deg: Option<f64>,
}

fn opt_direction<'de, D: Deserializer<'de>>(d: D) -> Result<Option<[f64; 3]>, D::Error> {
    let v = finite3(d)?;
    let len = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    if len <= 1e-12 {
        return Err(serde::de::Error::custom(format!("sun direction {v:?} has no length")));
    }
    Ok(Some(v))
}

fn angular_diameter<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    // Zero is a point sun; past 10 degrees the disc stops being a small-angle source.
    ranged(d, 0.0, 10.0, "sun angular diameter (deg)").map(Some)
}

fn opt_colour<'de, D: Deserializer<'de>>(d: D) -> Result<Option<[f32; 3]>, D::Error> {
    colour(d).map(Some)
}
fn default_pressure() -> f64 {
    1013.25
}
fn default_temperature() -> f64 {
    20.0
}

impl Default for SunDesc {
    fn default() -> Self {
        Self {
            colour: None,
            pressure_hpa: default_pressure(),
            temperature_c: default_temperature(),
            delta_t_s: None,
            fixed_elevation_deg: None,
            fixed_azimuth_deg: None,
            algorithm: Default::default(),
            direction: None,
            angular_diameter_deg: None,
        }
    }
}

fn turbidity<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    ranged(d, 1.0, 20.0, "turbidity")
}
fn unit<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    ranged(d, 0.0, 1.0, "ground albedo")
}
fn exposure<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f32>, D::Error> {
    let v = ranged(d, -40.0, 40.0, "exposure (EV)")?;
    Ok(Some(v as f32))
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SkyDesc {
    /// "preetham" (default), "preetham-reference-code", "hosek" or "constant".
    #[serde(default)]
    pub model: model::SkyModel,
    /// Atmospheric turbidity (2 = very clear, 3 = clear, 6 = hazy, 10 = very hazy).
    #[serde(default = "default_turbidity", deserialize_with = "turbidity")]
    pub turbidity: f64,
    /// Ground albedo the Hosek-Wilkie sky is fitted with.
    #[serde(default = "default_ground_albedo_sky", deserialize_with = "unit")]
    pub ground_albedo: f64,
    /// Radiance of the "constant" model's sky (linear RGB).
    #[serde(default = "default_background", deserialize_with = "colour")]
    pub background: [f32; 3],
    /// Exposure in stops: the image is scaled by 2^exposure_ev before tone mapping. Absent:
    /// automatic (see `Lighting::exposure_scale`).
    #[serde(default, deserialize_with = "exposure")]
    pub exposure_ev: Option<f32>,
    /// "on" (default): the sky is evaluated into a sky-view LUT once per sky change and
    /// sampled (`sky::lut`); "off": the model is evaluated per pixel and per SH cell.
    #[serde(default)]
    pub lut: SkyLutMode,
    /// The LUT's columns and rows.
    #[serde(default = "default_lut_size", deserialize_with = "lut_size")]
    pub lut_size: [u32; 2],
    /// How the sky behind the geometry is drawn: "raster" (default) or "compute".
    #[serde(default)]
    pub background_pass: SkyBackgroundMode,
}

/// How `sky-background` runs (`[sky] background_pass`).
#[derive(Debug, Clone, Copy, Deserialize, Default, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SkyBackgroundMode {
    /// A full-screen triangle at the far plane, depth-tested against the G-buffer so only sky
    /// pixels run the shader, the LUT filtered by the sampler.
    #[default]
    Raster,
    /// A compute pass over every pixel, the LUT filtered by hand (for comparison).
    Compute,
}

/// Whether the sky is sampled from its LUT (`[sky] lut`, `--sky-lut`).
#[derive(Debug, Clone, Copy, Deserialize, Default, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SkyLutMode {
    #[default]
    On,
    Off,
}

fn default_lut_size() -> [u32; 2] {
    lut::DEFAULT_SIZE
}

fn lut_size<'de, D: Deserializer<'de>>(d: D) -> Result<[u32; 2], D::Error> {
    let v = <[u32; 2]>::deserialize(d)?;
    if !v.iter().all(|s| (2..=4096).contains(s)) {
        return Err(serde::de::Error::custom(format!("sky.lut_size {v:?}: each side must be 2..4096")));
    }
    Ok(v)
}

fn default_turbidity() -> f64 {
    3.0
}
fn default_ground_albedo_sky() -> f64 {
    0.3
}
fn default_background() -> [f32; 3] {
    [0.45, 0.62, 0.95]
}

impl Default for SkyDesc {
    fn default() -> Self {
        Self {
            model: Default::default(),
            turbidity: default_turbidity(),
            ground_albedo: default_ground_albedo_sky(),
            background: default_background(),
            exposure_ev: None,
            lut: SkyLutMode::default(),
            lut_size: default_lut_size(),
            background_pass: SkyBackgroundMode::default(),
        }
    }
}

use crate::camera;
use crate::scene::ar_settings;
pub use crate::scene::shadow_settings::{ShadowTechnique, ShadowsDesc, SilhouetteMethod, VolumeCounting};
pub use crate::scene::sky_light_settings::{CullingMask, SkyLightDesc, SkyLightMode};
use crate::sky::lut;
use crate::sky::model;
use crate::sun;

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GroundDesc {
    #[serde(default = "default_ground_size", deserialize_with = "positive")]
    pub size_m: f64,
    #[serde(default = "default_ground_albedo", deserialize_with = "albedo")]
    pub albedo: [f32; 3],
    #[serde(default = "yes")]
    pub receives_shadows: bool,
}

fn default_ground_size() -> f64 {
    200.0
}
fn default_ground_albedo() -> [f32; 3] {
    [0.32, 0.3, 0.27]
}

#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IntrinsicsDesc {
    #[serde(deserialize_with = "focal_px")]
    pub fx: f64,
    #[serde(deserialize_with = "focal_px")]
    pub fy: f64,
    #[serde(deserialize_with = "principal_px")]
    pub cx: f64,
    #[serde(deserialize_with = "principal_px")]
    pub cy: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraDesc {
    #[serde(default, deserialize_with = "coordinate3")]
    pub position: [f64; 3],
    #[serde(default, deserialize_with = "coordinate3")]
    pub target: [f64; 3],
    /// A perspective camera of an object's glTF file, by its name or its node's: it places
    /// the camera (position, target and roll) and sets its field of view, and its aspect ratio
    /// the output's width. `position`, `target`, `vfov_deg` and `intrinsics` are not given then.
    #[serde(default)]
    pub gltf_camera: Option<String>,
    #[serde(default = "default_fov", deserialize_with = "fov")]
    pub vfov_deg: f64,
    /// Pinhole intrinsics in pixels of the output size; override `vfov_deg` when present.
    pub intrinsics: Option<IntrinsicsDesc>,
    #[serde(default = "default_near", deserialize_with = "near_plane")]
    pub near_m: Option<f64>,
}

/// The scene file's camera made a `Camera` (here, so the camera module knows no scene file).
impl camera::Camera {
    pub fn from_desc(desc: &CameraDesc, width: u32, height: u32) -> Result<Self, InvalidScene> {
        if desc.position == [0.0; 3] && desc.target == [0.0; 3] {
            return Err(InvalidScene::Value(
                "give position and target (or gltf_camera = \"NAME\", a camera of an object's file)".into(),
            ));
        }
        let position = glam::DVec3::from_array(desc.position);
        let target = glam::DVec3::from_array(desc.target);
        let forward = (target - position)
            .try_normalize()
            .ok_or(InvalidScene::Value("camera.target must differ from camera.position".into()))?;
        // A camera looking straight up or down has no horizon to align with; use scene -Z as up.
        let world_up = if forward.y.abs() > 0.999 { glam::DVec3::NEG_Z } else { glam::DVec3::Y };
        let right = forward.cross(world_up).normalize();
        let up = right.cross(forward);
        let (fx, fy, cx, cy) = match desc.intrinsics {
            Some(k) => (k.fx, k.fy, k.cx, k.cy),
            None => {
                let fy = 0.5 * height as f64 / (0.5 * desc.vfov_deg.to_radians()).tan();
                (fy, fy, 0.5 * width as f64, 0.5 * height as f64)
            }
        };
        Ok(camera::Camera {
            position,
            forward,
            right,
            up,
            fx,
            fy,
            cx,
            cy,
            near: desc.near_m.unwrap_or(0.05),
            width,
            height,
        })
    }
}

fn default_fov() -> f64 {
    50.0
}
/// Unset: 5 cm, or a glTF camera's own znear.
fn default_near() -> Option<f64> {
    None
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputDesc {
    #[serde(default = "default_width", deserialize_with = "image_size")]
    pub width: u32,
    #[serde(default = "default_height", deserialize_with = "image_size")]
    pub height: u32,
    #[serde(default)]
    pub aovs: Vec<String>,
}

fn default_width() -> u32 {
    1280
}
fn default_height() -> u32 {
    720
}

impl Default for OutputDesc {
    fn default() -> Self {
        Self { width: default_width(), height: default_height(), aovs: Vec::new() }
    }
}
