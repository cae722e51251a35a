//! The sky model fitted to the sky a camera sees: turbidity, exposure and white balance.
//!
//! Sky pixels are chosen by position (their ray more than 2° above the horizon, more than 8°
//! from the sun, which the model's disc and the camera's bloom make unreliable) and by
//! colour (neither clipped nor black). For a trial turbidity the model gives each pixel's
//! radiance m; the camera's linear values y are modelled as k_c · m_c per channel, whose
//! least-squares k_c is closed-form. The turbidity minimising the relative residual is found
//! on a grid and refined by golden-section search. Pixels the fit explains worst (clouds,
//! trees, buildings: what the model is not) are dropped once and the fit repeated. Exposure is
//! k_g, white balance k_c / k_g.

use glam::{DMat3, DVec3};

use crate::ar::calibration::Distortion;
use crate::ar::pose::Intrinsics;
use crate::ar::ArError;
use crate::camera::Camera;
use crate::shading::srgb_decode;
use crate::sky::model::{Sky, SkyModel, SkySettings};
use crate::sun::SunPosition;

/// One sky pixel: where it looks (east-north-up) and what the camera saw (linear RGB).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SkySample {
    pub view_enu: DVec3,
    pub linear: DVec3,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SkyFit {
    pub turbidity: f64,
    /// Scene radiance (kcd/m²) to the camera's linear green.
    pub exposure: f64,
    /// The camera's gains relative to green: [r, 1, b].
    pub white_balance: [f64; 3],
    /// RMS of (y − k m) over RMS of y, over the pixels kept.
    pub residual: f64,
    pub pixels: usize,
}

/// Fewer sky pixels than this say too little to fit.
pub const MIN_PIXELS: usize = 200;

/// The sky pixels of an 8-bit sRGB frame seen by `camera`, about `max` of them spread over the
/// frame. `scene_to_enu` turns the camera's scene-space rays into east-north-up; `sun_enu` is
/// the apparent sun.
pub fn sky_samples(rgb: &[u8], camera: &Camera, scene_to_enu: DMat3, sun_enu: DVec3, max: usize) -> Vec<SkySample> {
    let (w, h) = (camera.width as usize, camera.height as usize);
    if rgb.len() != 3 * w * h || w == 0 {
        return Vec::new();
    }
    let pixel = |x: usize, y: usize| Some([rgb[3 * (y * w + x)], rgb[3 * (y * w + x) + 1], rgb[3 * (y * w + x) + 2]]);
    sky_samples_at(pixel, camera, scene_to_enu, sun_enu, max)
}

/// `sky_samples` of a frame still distorted by `lens` (whose intrinsics are `k`): each
/// pinhole pixel's value is read, nearest, where the lens put its ray; outside the frame
/// there is none.
pub fn sky_samples_through(
    rgb: &[u8],
    (lens, k): (&Distortion, &Intrinsics),
    camera: &Camera,
    scene_to_enu: DMat3,
    sun_enu: DVec3,
    max: usize,
) -> Vec<SkySample> {
    let (w, h) = (camera.width as usize, camera.height as usize);
    if rgb.len() != 3 * w * h || w == 0 {
        return Vec::new();
    }
    let pixel = |x: usize, y: usize| {
        let (sx, sy) = lens.distort((x as f64 + 0.5 - k.cx) / k.fx, (y as f64 + 0.5 - k.cy) / k.fy);
        let (u, v) = ((sx * k.fx + k.cx).floor(), (sy * k.fy + k.cy).floor());
        if !(u >= 0.0 && v >= 0.0 && u < w as f64 && v < h as f64) {
            return None;
        }
        let at = 3 * (v as usize * w + u as usize);
        Some([rgb[at], rgb[at + 1], rgb[at + 2]])
    };
    sky_samples_at(pixel, camera, scene_to_enu, sun_enu, max)
}

fn sky_samples_at(
    pixel: impl Fn(usize, usize) -> Option<[u8; 3]>,
    camera: &Camera,
    scene_to_enu: DMat3,
    sun_enu: DVec3,
    max: usize,
) -> Vec<SkySample> {
    let (w, h) = (camera.width as usize, camera.height as usize);
    let stride = (((w * h) as f64 / max.max(1) as f64).sqrt().floor() as usize).max(1);
    let (min_up, max_sun_cos) = (2f64.to_radians().sin(), 8f64.to_radians().cos());
    let mut out = Vec::new();
    for y in (stride / 2..h).step_by(stride) {
        for x in (stride / 2..w).step_by(stride) {
            let ray = camera.forward + (x as f64 + 0.5 - camera.cx) / camera.fx * camera.right
                - (y as f64 + 0.5 - camera.cy) / camera.fy * camera.up;
            let view = (scene_to_enu * ray).normalize();
            let Some(p) = pixel(x, y) else { continue };
            let usable = p.iter().all(|&c| c < 250) && p.iter().any(|&c| c > 5);
            if view.z > min_up && view.dot(sun_enu) < max_sun_cos && usable {
                let linear = DVec3::from_array([0, 1, 2].map(|c| f64::from(srgb_decode(f32::from(p[c]) / 255.0))));
                out.push(SkySample { view_enu: view, linear });
            }
        }
    }
    out
}

/// The channel gains and relative residual for one turbidity, over `keep`.
fn gains(samples: &[SkySample], keep: &[bool], sky: &Sky) -> (DVec3, f64) {
    let (mut ym, mut mm, mut yy) = (DVec3::ZERO, DVec3::ZERO, 0.0);
    let models: Vec<DVec3> = samples.iter().map(|s| sky.radiance(s.view_enu)).collect();
    for ((s, m), _) in samples.iter().zip(&models).zip(keep).filter(|(_, &k)| k) {
        ym += s.linear * *m;
        mm += *m * *m;
        yy += s.linear.length_squared();
    }
    let k = DVec3::new(safe_div(ym.x, mm.x), safe_div(ym.y, mm.y), safe_div(ym.z, mm.z));
    // Σ (y − k m)² = Σ y² − 2 k Σ y m + k² Σ m², per channel.
    let err = (yy - 2.0 * k.dot(ym) + (k * k).dot(mm)).max(0.0);
    (k, if yy > 0.0 { (err / yy).sqrt() } else { f64::INFINITY })
}

fn safe_div(a: f64, b: f64) -> f64 {
    if b > 0.0 && a.is_finite() {
        a / b
    } else {
        0.0
    }
}

fn sky_at(model: SkyModel, turbidity: f64, ground_albedo: f64, sun: &SunPosition) -> Sky {
    Sky::new(SkySettings { model, turbidity, ground_albedo, constant: DVec3::ZERO }, sun)
}

/// The turbidity in `range` with the least residual: a grid, then golden-section search in
/// the best cell.
fn best_turbidity(range: (f64, f64), residual_at: &dyn Fn(f64) -> f64) -> f64 {
    let n = 16;
    let step = (range.1 - range.0) / n as f64;
    let grid: Vec<(f64, f64)> = (0..=n).map(|i| range.0 + step * i as f64).map(|t| (t, residual_at(t))).collect();
    let best = grid.iter().enumerate().min_by(|a, b| a.1 .1.total_cmp(&b.1 .1)).map_or(0, |(i, _)| i);
    let (mut a, mut b) = (grid[best.saturating_sub(1)].0, grid[(best + 1).min(n)].0);
    let phi = (5f64.sqrt() - 1.0) / 2.0;
    let (mut c, mut d) = (b - phi * (b - a), a + phi * (b - a));
    let (mut fc, mut fd) = (residual_at(c), residual_at(d));
    for _ in 0..30 {
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - phi * (b - a);
            fc = residual_at(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + phi * (b - a);
            fd = residual_at(d);
        }
    }
    (a + b) / 2.0
}

/// Fits the sky model to `samples` under the sun at `sun`.
pub fn fit(samples: &[SkySample], model: SkyModel, ground_albedo: f64, sun: &SunPosition) -> Result<SkyFit, ArError> {
    if model == SkyModel::Constant {
        return Err(ArError::Image("the constant sky has no turbidity to fit".into()));
    }
    if samples.len() < MIN_PIXELS {
        return Err(ArError::Image(format!("{} sky pixels; the fit needs {MIN_PIXELS}", samples.len())));
    }
    if sun.apparent_elevation_deg() <= 0.0 {
        return Err(ArError::Image("the sun is below the horizon: the daylight models do not hold".into()));
    }
    let range = if model == SkyModel::Hosek { (1.0, 10.0) } else { (2.0, 10.0) };
    let mut keep = vec![true; samples.len()];
    let mut turbidity = range.0;
    for round in 0..2 {
        let residual_at = |t: f64| gains(samples, &keep, &sky_at(model, t, ground_albedo, sun)).1;
        turbidity = best_turbidity(range, &residual_at);
        if round == 0 {
            // Drop what the model explains worst: more than 3× the median error (and 5%).
            let sky = sky_at(model, turbidity, ground_albedo, sun);
            let (k, _) = gains(samples, &keep, &sky);
            let errors: Vec<f64> = samples
                .iter()
                .map(|s| (s.linear - k * sky.radiance(s.view_enu)).length() / s.linear.length().max(1e-9))
                .collect();
            let mut sorted = errors.clone();
            sorted.sort_by(f64::total_cmp);
            let limit = (3.0 * sorted[sorted.len() / 2]).max(0.05);
            keep = errors.iter().map(|&e| e <= limit).collect();
            if keep.iter().filter(|&&k| k).count() < MIN_PIXELS {
                return Err(ArError::Image("too few sky pixels agree with any sky model (clouds, or not sky)".into()));
            }
        }
    }
    let (k, residual) = gains(samples, &keep, &sky_at(model, turbidity, ground_albedo, sun));
    if !(k.y > 0.0 && k.is_finite()) {
        return Err(ArError::Image("the sky pixels fit no positive exposure".into()));
    }
    Ok(SkyFit {
        turbidity,
        exposure: k.y,
        white_balance: [k.x / k.y, 1.0, k.z / k.y],
        residual,
        pixels: keep.iter().filter(|&&k| k).count(),
    })
}

#[cfg(test)]
mod tests {
    use crate::ar::sky_fit::*;

    /// Samples of the model itself at turbidity `t`, seen through gains `k`, some replaced by
    /// "cloud" (grey, bright).
    fn synthetic(t: f64, k: DVec3, sun: &SunPosition, clouds: usize) -> Vec<SkySample> {
        let sky = sky_at(SkyModel::Preetham, t, 0.2, sun);
        let mut out = Vec::new();
        for i in 0..40 {
            for j in 0..12 {
                let az = (i as f64 * 9.0).to_radians();
                let el = (3.0 + j as f64 * 7.0).to_radians();
                let v = DVec3::new(az.sin() * el.cos(), az.cos() * el.cos(), el.sin());
                let linear = if out.len() < clouds { DVec3::splat(0.9) } else { k * sky.radiance(v) };
                out.push(SkySample { view_enu: v, linear });
            }
        }
        out
    }

    #[test]
    fn the_turbidity_exposure_and_white_balance_of_a_model_sky_are_recovered() {
        let sun = SunPosition::from_elevation_azimuth(30.0, 240.0);
        for t in [2.5, 4.5, 7.0] {
            let k = DVec3::new(0.11, 0.1, 0.08);
            let f = fit(&synthetic(t, k, &sun, 40), SkyModel::Preetham, 0.2, &sun).unwrap();
            assert!((f.turbidity - t).abs() < 0.05, "T {t}: {f:?}");
            assert!((f.exposure / 0.1 - 1.0).abs() < 0.01 && (f.white_balance[0] - 1.1).abs() < 0.01, "{f:?}");
            assert!(f.residual < 0.01 && f.pixels >= 440, "the clouds are dropped: {f:?}");
        }
    }

    #[test]
    fn too_little_sky_or_no_sun_is_an_error_not_a_guess() {
        let sun = SunPosition::from_elevation_azimuth(30.0, 240.0);
        let few: Vec<SkySample> = synthetic(3.0, DVec3::ONE, &sun, 0).into_iter().take(50).collect();
        assert!(fit(&few, SkyModel::Preetham, 0.2, &sun).unwrap_err().to_string().contains("50 sky pixels"));
        let night = SunPosition::from_elevation_azimuth(-3.0, 240.0);
        assert!(fit(&synthetic(3.0, DVec3::ONE, &sun, 0), SkyModel::Preetham, 0.2, &night).is_err());
        assert!(fit(&synthetic(3.0, DVec3::ONE, &sun, 0), SkyModel::Constant, 0.2, &sun).is_err());
    }
}
