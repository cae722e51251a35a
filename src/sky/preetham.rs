//! The Perez all-weather luminance distribution with Preetham, Shirley & Smits' (1999)
//! turbidity-driven coefficients and zenith luminance and chromaticity. Luminance is in
//! kcd/m². Two coefficient sets circulate and both are here, named: the paper's Appendix A.2
//! (the default) and the 5-decimal set of the Utah reference code that most renderers copy.
//!
//! `PreethamSky::evaluate` is the model as published, for the batch and the tests; outside
//! its fitted range it goes negative or infinite, and `flags` says so. The renderer uses
//! `sky::model`, which clamps as documented there.

use glam::DVec3;

use crate::sky::colour::{xyy_to_xyz, xyz_to_linear_srgb};

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum CoefficientSet {
    /// Preetham et al. 1999, Appendix A.2, as printed.
    #[default]
    Paper,
    /// The Utah reference code (Smits) used by most renderers.
    ReferenceCode,
}

/// (a, b) for A..E: coefficient = a·T + b.
type Distribution = [(f64, f64); 5];

struct Coefficients {
    y: Distribution,
    x: Distribution,
    yc: Distribution,
    /// Zenith chromaticity matrices, rows for T², T, 1; columns for θs³, θs², θs, 1.
    mx: [[f64; 4]; 3],
    my: [[f64; 4]; 3],
}

const PAPER: Coefficients = Coefficients {
    y: [(0.1787, -1.4630), (-0.3554, 0.4275), (-0.0227, 5.3251), (0.1206, -2.5771), (-0.0670, 0.3703)],
    x: [(-0.0193, -0.2592), (-0.0665, 0.0008), (-0.0004, 0.2125), (-0.0641, -0.8989), (-0.0033, 0.0452)],
    yc: [(-0.0167, -0.2608), (-0.0950, 0.0092), (-0.0079, 0.2102), (-0.0441, -1.6537), (-0.0109, 0.0529)],
    mx: [
        [0.00166, -0.00375, 0.00209, 0.0],
        [-0.02903, 0.06377, -0.03202, 0.00394],
        [0.11693, -0.21196, 0.06052, 0.25886],
    ],
    my: [
        [0.00275, -0.00610, 0.00317, 0.0],
        [-0.04214, 0.08970, -0.04153, 0.00516],
        [0.15346, -0.26756, 0.06670, 0.26688],
    ],
};

const REFERENCE_CODE: Coefficients = Coefficients {
    y: [(0.17872, -1.46303), (-0.35540, 0.42749), (-0.02266, 5.32505), (0.12064, -2.57705), (-0.06696, 0.37027)],
    x: [(-0.01925, -0.25922), (-0.06651, 0.00081), (-0.00041, 0.21247), (-0.06409, -0.89887), (-0.00325, 0.04517)],
    yc: [(-0.01669, -0.26078), (-0.09495, 0.00921), (-0.00792, 0.21023), (-0.04405, -1.65369), (-0.01092, 0.05291)],
    mx: [
        [0.00165, -0.00374, 0.00208, 0.0],
        [-0.02902, 0.06377, -0.03202, 0.00394],
        [0.11693, -0.21196, 0.06052, 0.25885],
    ],
    my: [
        [0.00275, -0.00610, 0.00316, 0.0],
        [-0.04214, 0.08970, -0.04153, 0.00515],
        [0.15346, -0.26756, 0.06669, 0.26688],
    ],
};

/// Perez coefficients A..E for one quantity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Perez(pub [f64; 5]);

impl Perez {
    /// F(θ, γ) = (1 + A e^{B / cos θ}) (1 + C e^{D γ} + E cos² γ).
    pub fn f(&self, cos_theta: f64, gamma: f64) -> f64 {
        let [a, b, c, d, e] = self.0;
        let cg = gamma.cos();
        (1.0 + a * (b / cos_theta).exp()) * (1.0 + c * (d * gamma).exp() + e * cg * cg)
    }
}

/// The sky for one turbidity and sun zenith, with everything that does not depend on the view
/// precomputed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PreethamSky {
    pub turbidity: f64,
    pub theta_sun: f64,
    pub perez_y: Perez,
    pub perez_x: Perez,
    pub perez_yc: Perez,
    /// Zenith luminance (kcd/m²) and chromaticity.
    pub zenith_y: f64,
    pub zenith_x: f64,
    pub zenith_yc: f64,
}

/// One evaluated direction: chromaticity, luminance (kcd/m²), XYZ and linear sRGB (same unit).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SkySample {
    pub x: f64,
    pub y: f64,
    pub luminance: f64,
    pub xyz: DVec3,
    pub rgb: DVec3,
}

fn distribution(d: &Distribution, t: f64) -> Perez {
    Perez(d.map(|(a, b)| a * t + b))
}

fn zenith_chromaticity(m: &[[f64; 4]; 3], t: f64, theta_s: f64) -> f64 {
    let tv = [t * t, t, 1.0];
    let sv = [theta_s.powi(3), theta_s * theta_s, theta_s, 1.0];
    (0..3).map(|r| tv[r] * (0..4).map(|c| m[r][c] * sv[c]).sum::<f64>()).sum()
}

impl PreethamSky {
    /// `theta_sun` in radians from the zenith.
    pub fn new(turbidity: f64, theta_sun: f64, set: CoefficientSet) -> Self {
        let k = match set {
            CoefficientSet::Paper => &PAPER,
            CoefficientSet::ReferenceCode => &REFERENCE_CODE,
        };
        let t = turbidity;
        // 4/9 in floating point: integer 4/9 is a known bug in circulating code.
        let chi = (4.0 / 9.0 - t / 120.0) * (std::f64::consts::PI - 2.0 * theta_sun);
        Self {
            turbidity: t,
            theta_sun,
            perez_y: distribution(&k.y, t),
            perez_x: distribution(&k.x, t),
            perez_yc: distribution(&k.yc, t),
            zenith_y: (4.0453 * t - 4.9710) * chi.tan() - 0.2155 * t + 2.4192,
            zenith_x: zenith_chromaticity(&k.mx, t, theta_sun),
            zenith_yc: zenith_chromaticity(&k.my, t, theta_sun),
        }
    }

    /// The published model at view zenith θ and view-sun angle γ (radians), unclamped.
    pub fn evaluate(&self, theta: f64, gamma: f64) -> SkySample {
        let ct = theta.cos();
        let ratio = |p: &Perez| p.f(ct, gamma) / p.f(1.0, self.theta_sun);
        let x = self.zenith_x * ratio(&self.perez_x);
        let y = self.zenith_yc * ratio(&self.perez_yc);
        let luminance = self.zenith_y * ratio(&self.perez_y);
        let xyz = xyy_to_xyz(x, y, luminance);
        SkySample { x, y, luminance, xyz, rgb: xyz_to_linear_srgb(xyz) }
    }

    /// The model's validity problems at a point, named as in tests/data/reference/sky.
    pub fn flags(&self, theta: f64, sample: &SkySample) -> Vec<&'static str> {
        let mut f = Vec::new();
        if !(1.7..=10.0).contains(&self.turbidity) {
            f.push("T_outside_1.7..10");
        }
        if self.perez_y.0[1] > 0.0 {
            f.push("B_Y>0(horizon_blowup)");
        }
        if self.zenith_y <= 0.0 {
            f.push("Yz<=0");
        }
        if self.theta_sun > std::f64::consts::FRAC_PI_2 {
            f.push("sun_below_horizon");
        }
        if theta >= std::f64::consts::FRAC_PI_2 {
            f.push("view_at_horizon");
        }
        if sample.luminance < 0.0 {
            f.push("Y<0");
        }
        if sample.rgb.min_element() < 0.0 {
            f.push("negative_linear_sRGB");
        }
        f
    }
}

/// cos γ from the two zenith angles and the azimuth difference.
pub fn gamma(theta_view: f64, theta_sun: f64, dphi: f64) -> f64 {
    let c = theta_view.sin() * theta_sun.sin() * dphi.cos() + theta_view.cos() * theta_sun.cos();
    c.clamp(-1.0, 1.0).acos()
}

#[cfg(test)]
mod tests {
    use crate::sky::preetham::*;

    #[test]
    fn check_value_from_the_notes_for_both_sets() {
        // T = 6, θs = 72.9996°, Δφ = 44.0935°, θ = 30°.
        for (set, x, y, big_y) in [
            (CoefficientSet::ReferenceCode, 0.286651, 0.301443, 7.49824),
            (CoefficientSet::Paper, 0.287169, 0.302004, 7.49796),
        ] {
            let ts = 72.9996f64.to_radians();
            let sky = PreethamSky::new(6.0, ts, set);
            let th = 30f64.to_radians();
            let s = sky.evaluate(th, gamma(th, ts, 44.0935f64.to_radians()));
            assert!((s.x - x).abs() < 2e-6 && (s.y - y).abs() < 2e-6, "{set:?}: {s:?}");
            assert!((s.luminance - big_y).abs() < 2e-5, "{set:?}: {s:?}");
        }
    }
}
