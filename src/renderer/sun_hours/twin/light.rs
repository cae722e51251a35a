//! Irradiation (`--quantity irradiation`): the sun's direct-normal irradiance times the cosine
//! at the receiver while it sees the sun, plus the sky's diffuse irradiance at its normal, per
//! sample from the scene's own sun and sky models, integrated to kWh/m².
//!
//! daylit's sky models are photometric (luminance, kcd/m²), so watts come from fixed luminous
//! efficacies: 100 lm/W for the direct beam and 125 lm/W for the clear sky's diffuse light
//! (the middle of Littlefair 1985's measured ranges, about 90-115 and 110-140 lm/W). The
//! diffuse share is the unoccluded sky's SH irradiance at the normal: a receiver's own view of
//! the sky (`[sky_light] mode = "occluded"`) is not taken into it.

use chrono::{DateTime, Utc};
use glam::{DVec3, Vec3};

use crate::renderer::sun_hours::twin::clock::{instant, SunClock};
use crate::scene::{Lighting, SceneFile};
use crate::sky::{colour, sh};
use crate::sun;

/// Lumens per watt of the direct beam and of the sky's diffuse light.
pub const BEAM_EFFICACY_LM_PER_W: f64 = 100.0;
pub const DIFFUSE_EFFICACY_LM_PER_W: f64 = 125.0;

/// The sun's and the sky's light at one sample, in W/m².
#[derive(Debug, Clone, Copy, Default)]
pub struct SampleLight {
    /// On a surface facing the sun.
    pub direct_normal: f64,
    /// The sky's radiance on 9 SH coefficients (east-north-up), luminance only, W/(m² sr).
    pub sky_sh: [f64; 9],
}

impl SampleLight {
    /// The sky's irradiance on a surface of unit normal `n_enu`.
    pub fn diffuse(&self, n_enu: DVec3) -> f64 {
        let c = self.sky_sh.map(DVec3::splat);
        sh::irradiance(&c, n_enu).x.max(0.0)
    }
}

/// The models' light at `unix_s` (nothing while the sun's centre is below the horizon).
pub fn sample_light(file: &SceneFile, clock: &SunClock, unix_s: f64) -> SampleLight {
    let p = clock.position(unix_s);
    if p.apparent_elevation_deg() <= 0.0 {
        return SampleLight::default();
    }
    let when: DateTime<Utc> = instant(unix_s);
    let lighting = Lighting::new(file, p, &when);
    // kcd/m² (and klux) to lm: x 1000.
    let beam = colour::luminance(lighting.sky.sun_irradiance()) * 1e3 / BEAM_EFFICACY_LM_PER_W;
    let sky_sh = lighting.sky_sh.map(|c| colour::luminance(c) * 1e3 / DIFFUSE_EFFICACY_LM_PER_W);
    SampleLight { direct_normal: beam.max(0.0), sky_sh }
}

/// A scene-space normal in the sky's east-north-up frame.
pub fn normal_enu(n: Vec3, north_heading_deg: f64) -> DVec3 {
    sun::scene_to_enu(n.as_dvec3(), north_heading_deg)
}
