//! The sky as the renderer uses it: one of the models, clamped so that it stays finite,
//! continuous and non-negative for every sun and view, in the renderer's radiance unit
//! (linear sRGB scaled so that luminance is in kcd/m²).
//!
//! What happens outside each model's range:
//! - Turbidity: Preetham clamps T to 2..10 (below 1.2 its horizon term blows up and below 1.23
//!   its zenith luminance goes negative); Hosek clamps to its tables' 1..10.
//! - View below the horizon: evaluated as the horizon (θ = 90°). The ground hides it anyway.
//! - Sun below the horizon: the model is evaluated for the sun on the horizon and faded to zero
//!   as the sun sinks to -6° (civil twilight): fade = ((e + 6°) / 6°)², continuous at 0°.
//!   A constant night-sky floor (`NIGHT`, about 1 mcd/m²) keeps the sky from going black.
//! - Colour: out-of-gamut results are mapped at constant luminance, then negatives (Hosek's
//!   RGB can dip below zero within 0.1° of the horizon) are clamped to zero.
//!
//! The sun disc comes from the Hosek-Wilkie 2013 solar model for every sky model, drawn at the
//! apparent (refracted) sun; the sky itself is driven by the true sun, as the models assume.

use glam::DVec3;

use crate::sky::colour::gamut_map_constant_luminance;
use crate::sky::hosek::{self, HosekSky};
use crate::sky::preetham::{CoefficientSet, PreethamSky};
use crate::sun;
use crate::sun::SunPosition;

/// Night-sky radiance in kcd/m² (a moonless sky is 0.2-1 mcd/m²), slightly blue.
pub const NIGHT: DVec3 = DVec3::new(0.7e-6, 0.85e-6, 1.2e-6);
/// Hosek's RGB unit (W m⁻² sr⁻¹) to the renderer's (kcd/m²): 683 lm/W / 1000.
pub const HOSEK_TO_KCD: f64 = 0.683;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SkyModel {
    /// Perez with Preetham's coefficients as printed in the paper.
    #[default]
    Preetham,
    /// Perez with the coefficients of the Utah reference code.
    PreethamReferenceCode,
    /// Hosek-Wilkie 2012, RGB coefficients.
    Hosek,
    /// A constant background and ambient term (no model).
    Constant,
}

impl SkyModel {
    pub fn name(self) -> &'static str {
        match self {
            SkyModel::Preetham => "preetham",
            SkyModel::PreethamReferenceCode => "preetham-reference-code",
            SkyModel::Hosek => "hosek",
            SkyModel::Constant => "constant",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SkySettings {
    pub model: SkyModel,
    pub turbidity: f64,
    pub ground_albedo: f64,
    /// Radiance of the constant model (kcd/m² scale).
    pub constant: DVec3,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Evaluator {
    Preetham(PreethamSky),
    Hosek(HosekSky),
    Constant(DVec3),
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sky {
    pub settings: SkySettings,
    pub evaluator: Evaluator,
    /// Unit vector to the true sun (drives the sky), east-north-up.
    pub sun_true: DVec3,
    /// Unit vector to the apparent sun (where the disc is drawn), east-north-up.
    pub sun_apparent: DVec3,
    /// 1 with the sun above the horizon, falling to 0 at -6°.
    pub fade: f64,
    /// Turbidity the solar model uses.
    pub solar_turbidity: f64,
}

pub fn twilight_fade(elevation_deg: f64) -> f64 {
    ((elevation_deg + 6.0) / 6.0).clamp(0.0, 1.0).powi(2)
}

impl Sky {
    pub fn new(settings: SkySettings, sun: &SunPosition) -> Self {
        let true_elevation = sun.elevation_deg();
        let theta_s = (90.0 - true_elevation.max(0.0)).to_radians();
        let evaluator = match settings.model {
            SkyModel::Preetham | SkyModel::PreethamReferenceCode => {
                let set = if settings.model == SkyModel::Preetham {
                    CoefficientSet::Paper
                } else {
                    CoefficientSet::ReferenceCode
                };
                Evaluator::Preetham(PreethamSky::new(settings.turbidity.clamp(2.0, 10.0), theta_s, set))
            }
            SkyModel::Hosek => {
                let a = settings.ground_albedo;
                Evaluator::Hosek(HosekSky::new(settings.turbidity, [a, a, a], true_elevation.max(0.0).to_radians()))
            }
            SkyModel::Constant => Evaluator::Constant(settings.constant),
        };
        Self {
            settings,
            evaluator,
            sun_true: sun::enu(true_elevation, sun.azimuth_deg),
            sun_apparent: sun.enu(),
            fade: if settings.model == SkyModel::Constant { 1.0 } else { twilight_fade(true_elevation) },
            solar_turbidity: settings.turbidity.clamp(1.0, 10.0),
        }
    }

    /// Sky radiance (without the sun disc) for a unit view direction in east-north-up.
    pub fn radiance(&self, view: DVec3) -> DVec3 {
        let view = view.normalize_or(DVec3::Z);
        // Views below the horizon see the horizon; the sun on or below it is placed on it.
        let cos_theta = view.z.clamp(0.0, 1.0);
        let theta = cos_theta.acos();
        let sun_h = DVec3::new(self.sun_true.x, self.sun_true.y, self.sun_true.z.max(0.0)).normalize_or(DVec3::Z);
        let view_h = DVec3::new(view.x, view.y, cos_theta).normalize_or(DVec3::Z);
        let gamma = view_h.dot(sun_h).clamp(-1.0, 1.0).acos();
        let model = match &self.evaluator {
            Evaluator::Preetham(p) => {
                let s = p.evaluate(theta.min(std::f64::consts::FRAC_PI_2 - 1e-6), gamma);
                if s.luminance.is_finite() && s.rgb.is_finite() {
                    s.rgb
                } else {
                    DVec3::ZERO
                }
            }
            Evaluator::Hosek(h) => h.radiance(theta, gamma) * HOSEK_TO_KCD,
            Evaluator::Constant(c) => return *c,
        };
        gamut_map_constant_luminance(model * self.fade) + NIGHT
    }

    /// The sun disc's radiance for a view direction (zero outside the disc or below the
    /// horizon), renderer units.
    pub fn sun_disc(&self, view: DVec3) -> DVec3 {
        if self.settings.model == SkyModel::Constant {
            return DVec3::ZERO;
        }
        let view = view.normalize_or(DVec3::Z);
        let gamma = view.dot(self.sun_apparent).clamp(-1.0, 1.0).acos();
        let h = view.z.clamp(-1.0, 1.0).asin();
        hosek::solar_radiance(self.solar_turbidity, h, gamma).max(DVec3::ZERO) * HOSEK_TO_KCD
    }

    /// Irradiance from the sun disc on a surface facing it (klux-scale: kcd/m² × sr),
    /// integrated over the disc so that limb darkening and a half-set sun count.
    pub fn sun_irradiance(&self) -> DVec3 {
        if self.settings.model == SkyModel::Constant {
            return DVec3::ZERO;
        }
        let rho = hosek::SUN_ANGULAR_RADIUS_DEG.to_radians();
        let s = self.sun_apparent;
        let east = DVec3::Z.cross(s).normalize_or(DVec3::X);
        let up = s.cross(east);
        // Concentric rings over the disc: equal-area cells.
        let (rings, per_ring) = (8, 16);
        let cell = std::f64::consts::PI * rho * rho / (rings * per_ring) as f64;
        let mut sum = DVec3::ZERO;
        for i in 0..rings {
            let r = rho * ((i as f64 + 0.5) / rings as f64).sqrt();
            for j in 0..per_ring {
                let a = (j as f64 + 0.5) / per_ring as f64 * std::f64::consts::TAU;
                let v = (s + r * (a.cos() * east + a.sin() * up)).normalize();
                sum += self.sun_disc(v) * cell;
            }
        }
        sum
    }
}
