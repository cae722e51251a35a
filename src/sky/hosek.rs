//! The Hosek-Wilkie 2012 sky model, RGB coefficient set, and its 2013 solar-disc model.
//! Tables: `assets/sky/hosek/` (BSD-3, with their licence), embedded at build time.
//!
//! Units: linear sRGB radiance in W m⁻² sr⁻¹ (no 683 lm/W factor), the unit of the RGB
//! tables. Luminance in cd/m² is 683 × the Y of that RGB.

use std::sync::OnceLock;

use glam::DVec3;

const PARAMS_CSV: &str = include_str!("../../assets/sky/hosek/hosek_rgb_params.csv");
const RADIANCE_CSV: &str = include_str!("../../assets/sky/hosek/hosek_rgb_radiance.csv");
const SOLAR_CSV: &str = include_str!("../../assets/sky/hosek/hosek_solar_rgb.csv");

/// The solar tables times this are in the sky tables' unit.
pub const SOLAR_RGB_SCALE: f64 = 467.069280386;
/// Angular radius of the solar disc used with the solar model (Mitsuba: 0.5358° diameter).
pub const SUN_ANGULAR_RADIUS_DEG: f64 = 0.2679;

struct Tables {
    /// [channel][albedo][turbidity][control point][param]
    params: Vec<f64>,
    /// [channel][albedo][turbidity][control point]
    radiance: Vec<f64>,
    /// [channel][turbidity][segment][elevation power][cos psi power]
    solar: Vec<f64>,
}

fn channel(s: &str) -> usize {
    match s {
        "R" => 0,
        "G" => 1,
        _ => 2,
    }
}

/// Rows carry their own indices, so the layout does not depend on row order.
fn parse(csv: &str, dims: &[usize], first_is_channel: bool) -> Vec<f64> {
    let mut out = vec![f64::NAN; dims.iter().product()];
    for line in csv.lines().skip(1).filter(|l| !l.is_empty()) {
        let cells: Vec<&str> = line.split(',').collect();
        let (idx, value) = cells.split_at(cells.len() - 1);
        let mut flat = 0;
        for (k, cell) in idx.iter().enumerate() {
            let i =
                if k == 0 && first_is_channel { channel(cell) } else { cell.parse::<usize>().expect("table index") };
            flat = flat * dims[k] + i;
        }
        out[flat] = value[0].parse().expect("table value");
    }
    assert!(out.iter().all(|v| v.is_finite()), "Hosek table has gaps");
    out
}

fn tables() -> &'static Tables {
    static T: OnceLock<Tables> = OnceLock::new();
    T.get_or_init(|| Tables {
        params: parse(PARAMS_CSV, &[3, 2, 10, 6, 9], true),
        radiance: parse(RADIANCE_CSV, &[3, 2, 10, 6], true),
        solar: parse(SOLAR_CSV, &[3, 10, 45, 4, 6], true),
    })
}

/// Quintic Bézier over the cube root of elevation, then the two neighbouring turbidity levels.
fn interpolate(table: &[f64], offset_of: impl Fn(usize, usize) -> usize, turbidity: f64, elevation: f64) -> f64 {
    let x = (elevation / std::f64::consts::FRAC_PI_2).clamp(0.0, 1.0).cbrt();
    let binom = [1.0, 5.0, 10.0, 10.0, 5.0, 1.0];
    let bezier = |t_index: usize| -> f64 {
        (0..6).map(|j| binom[j] * x.powi(j as i32) * (1.0 - x).powi(5 - j as i32) * table[offset_of(t_index, j)]).sum()
    };
    let t = turbidity.clamp(1.0, 10.0);
    let t0 = (t.floor() as usize).min(10);
    let f = t - t0 as f64;
    if t0 >= 10 || f == 0.0 {
        bezier(t0 - 1)
    } else {
        (1.0 - f) * bezier(t0 - 1) + f * bezier(t0)
    }
}

/// The sky for one turbidity, albedo and sun elevation: nine parameters and the radiance scale
/// per channel, ready to evaluate for any view.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HosekSky {
    /// [channel][A B C D E F G H I]
    pub params: [[f64; 9]; 3],
    pub radiance: [f64; 3],
    pub turbidity: f64,
    pub sun_elevation: f64,
}

impl HosekSky {
    /// `albedo` per channel in 0..1, `sun_elevation` in radians (clamped to 0..π/2, the fitted
    /// range), `turbidity` clamped to 1..10.
    pub fn new(turbidity: f64, albedo: [f64; 3], sun_elevation: f64) -> Self {
        let t = tables();
        let eta = sun_elevation.clamp(0.0, std::f64::consts::FRAC_PI_2);
        let mut params = [[0.0; 9]; 3];
        let mut radiance = [0.0; 3];
        for c in 0..3 {
            let a = albedo[c].clamp(0.0, 1.0);
            for p in 0..9 {
                let at = |ai: usize| {
                    interpolate(&t.params, |ti, cp| (((c * 2 + ai) * 10 + ti) * 6 + cp) * 9 + p, turbidity, eta)
                };
                // The tables store I (index 7) before H (index 8); keep the letters in order.
                let letter = match p {
                    7 => 8,
                    8 => 7,
                    other => other,
                };
                params[c][letter] = (1.0 - a) * at(0) + a * at(1);
            }
            let at = |ai: usize| interpolate(&t.radiance, |ti, cp| ((c * 2 + ai) * 10 + ti) * 6 + cp, turbidity, eta);
            radiance[c] = (1.0 - a) * at(0) + a * at(1);
        }
        Self { params, radiance, turbidity: turbidity.clamp(1.0, 10.0), sun_elevation: eta }
    }

    /// Sky radiance, linear sRGB W m⁻² sr⁻¹, for view zenith θ and view-sun angle γ (radians).
    /// As published: defined for θ ≤ π/2, may be slightly negative at the horizon.
    pub fn radiance(&self, theta: f64, gamma: f64) -> DVec3 {
        let ct = theta.cos();
        let cg = gamma.cos();
        let mut out = [0.0; 3];
        for (c, o) in out.iter_mut().enumerate() {
            let [a, b, cc, d, e, f, g, h, i] = self.params[c];
            let chi = (1.0 + cg * cg) / (1.0 + h * h - 2.0 * h * cg).powf(1.5);
            *o = self.radiance[c]
                * (1.0 + a * (b / (ct + 0.01)).exp())
                * (cc + d * (e * gamma).exp() + f * cg * cg + g * chi + i * ct.max(0.0).sqrt());
        }
        DVec3::from_array(out)
    }
}

/// The 3 x 4 x 6 solar polynomial coefficients of one segment, mixed between turbidity levels
/// as `solar_radiance` does ([channel][elevation power][cos psi power], flattened).
pub fn solar_segment(turbidity: f64, segment: usize) -> [f64; 72] {
    let t = tables();
    let tt = turbidity.clamp(1.0, 10.0);
    let t0 = (tt.floor() as usize).min(10);
    let f = if t0 >= 10 { 0.0 } else { tt - t0 as f64 };
    let mut out = [0.0; 72];
    for c in 0..3 {
        for k in 0..4 {
            for j in 0..6 {
                let at = |ti: usize| t.solar[(((c * 10 + ti) * 45 + segment) * 4 + k) * 6 + j];
                let v = if f == 0.0 { at(t0 - 1) } else { (1.0 - f) * at(t0 - 1) + f * at(t0) };
                out[(c * 4 + k) * 6 + j] = v;
            }
        }
    }
    out
}

/// The solar disc's radiance in the sky tables' unit for a view at elevation `h` (radians)
/// that is `gamma` from the sun's centre; zero outside the disc.
pub fn solar_radiance(turbidity: f64, h: f64, gamma: f64) -> DVec3 {
    let rho = SUN_ANGULAR_RADIUS_DEG.to_radians();
    if gamma > rho || h < 0.0 {
        return DVec3::ZERO;
    }
    let t = tables();
    let h = h.min(std::f64::consts::FRAC_PI_2);
    let segment = ((45.0 * (2.0 * h / std::f64::consts::PI).cbrt()).floor() as usize).min(44);
    let x = h - std::f64::consts::FRAC_PI_2 * (segment as f64 / 45.0).powi(3);
    let cos_psi = (1.0 - gamma.sin().powi(2) / rho.sin().powi(2)).max(0.0).sqrt();
    let eval = |c: usize, ti: usize| -> f64 {
        let mut sum = 0.0;
        for k in 0..4 {
            for j in 0..6 {
                sum += t.solar[(((c * 10 + ti) * 45 + segment) * 4 + k) * 6 + j]
                    * x.powi(k as i32)
                    * cos_psi.powi(j as i32);
            }
        }
        sum
    };
    let tt = turbidity.clamp(1.0, 10.0);
    let t0 = (tt.floor() as usize).min(10);
    let f = tt - t0 as f64;
    let mut out = [0.0; 3];
    for (c, o) in out.iter_mut().enumerate() {
        let v = if t0 >= 10 || f == 0.0 { eval(c, t0 - 1) } else { (1.0 - f) * eval(c, t0 - 1) + f * eval(c, t0) };
        *o = v * SOLAR_RGB_SCALE;
    }
    DVec3::from_array(out)
}
