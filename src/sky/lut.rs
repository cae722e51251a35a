//! The sky-view LUT: the sky model's radiance (without the sun disc) on a latitude-longitude
//! grid around the sun's azimuth, as Hillaire 2020 does for his sky-view LUT, sampled instead of
//! evaluating the model per pixel or per SH cell.
//!
//! The parameterisation. The Perez/Preetham and Hosek-Wilkie skies depend on a view's
//! elevation and its angle to the sun, so they are symmetric about the sun's vertical plane:
//! the LUT covers the upper hemisphere's half from the sun's azimuth (Δφ = 0) to the opposite
//! one (Δφ = π). Columns are uniform in x = sin(Δφ / 2), denser towards the sun, where the
//! circumsolar brightening is; rows are uniform in y = sqrt(elevation / (π/2)), denser at the
//! horizon, where the sky changes fastest with elevation. Texels sit on the grid's corners
//! (x and y from 0 to 1 inclusive), so bilinear interpolation never leaves the grid. A view
//! below the horizon takes the horizon's value, as the model does.
//!
//! `src/renderer/sky/sky_lut.glsl` (lookup) and `src/renderer/sky/lut.comp` (build) mirror this.

use glam::{DVec3, Vec3};

use crate::sky::colour;
use crate::sky::model::Sky;

/// The LUT's size unless `[sky] lut_size` says otherwise.
pub const DEFAULT_SIZE: [u32; 2] = [256, 128];

#[derive(Debug, Clone, PartialEq)]
pub struct SkyLut {
    pub width: u32,
    pub height: u32,
    /// Row-major from the horizon (row 0) up, columns from the sun's azimuth.
    pub texels: Vec<Vec3>,
    /// The sun's azimuth direction in the horizontal plane (east, north), unit.
    pub sun_horizontal: [f32; 2],
}

/// The horizontal unit direction towards the sun (north when the sun is at the zenith: the
/// sky is then the same at every azimuth).
pub fn sun_horizontal(sun_true: DVec3) -> [f32; 2] {
    let h = glam::DVec2::new(sun_true.x, sun_true.y);
    let h = if h.length() > 1e-12 { h.normalize() } else { glam::DVec2::Y };
    [h.x as f32, h.y as f32]
}

/// The view direction of texel (i, j) (east-north-up).
pub fn texel_direction(i: u32, j: u32, width: u32, height: u32, sun: [f32; 2]) -> Vec3 {
    let x = i as f32 / (width - 1).max(1) as f32;
    let y = j as f32 / (height - 1).max(1) as f32;
    let delta_phi = 2.0 * x.min(1.0).asin();
    let elevation = std::f32::consts::FRAC_PI_2 * y * y;
    let (s, c) = delta_phi.sin_cos();
    // Rotate the sun's horizontal direction by Δφ (either way: the sky is symmetric).
    let h = glam::Vec2::new(sun[0] * c - sun[1] * s, sun[0] * s + sun[1] * c);
    let (se, ce) = elevation.sin_cos();
    Vec3::new(h.x * ce, h.y * ce, se)
}

/// Where a view lands in the LUT, in texels (fractional), as `sky_lut_coordinates` in GLSL.
pub fn coordinates(view: Vec3, width: u32, height: u32, sun: [f32; 2]) -> (f32, f32) {
    let horizontal = glam::Vec2::new(view.x, view.y);
    let len = horizontal.length();
    let cos_dphi = if len > 0.0 { (horizontal.dot(glam::Vec2::from(sun)) / len).clamp(-1.0, 1.0) } else { 1.0 };
    let x = (0.5 - 0.5 * cos_dphi).max(0.0).sqrt();
    let elevation = view.z.clamp(0.0, 1.0).asin();
    let y = (elevation / std::f32::consts::FRAC_PI_2).clamp(0.0, 1.0).sqrt();
    (x * (width - 1) as f32, y * (height - 1) as f32)
}

impl SkyLut {
    /// Evaluates the model at every texel (f64, stored as f32).
    pub fn build(sky: &Sky, size: [u32; 2]) -> Self {
        let [width, height] = size.map(|s| s.max(2));
        let sun = sun_horizontal(sky.sun_true);
        let texels = (0..height)
            .flat_map(|j| (0..width).map(move |i| (i, j)))
            .map(|(i, j)| sky.radiance(texel_direction(i, j, width, height, sun).as_dvec3()).as_vec3())
            .collect();
        SkyLut { width, height, texels, sun_horizontal: sun }
    }

    /// The sky's radiance towards `view` (unit, east-north-up), bilinear between texels.
    pub fn sample(&self, view: Vec3) -> Vec3 {
        let (u, v) = coordinates(view, self.width, self.height, self.sun_horizontal);
        let (i, j) = ((u.floor() as u32).min(self.width - 2), (v.floor() as u32).min(self.height - 2));
        let (fu, fv) = (u - i as f32, v - j as f32);
        let at = |i: u32, j: u32| self.texels[(j * self.width + i) as usize];
        let bottom = at(i, j) * (1.0 - fu) + at(i + 1, j) * fu;
        let top = at(i, j + 1) * (1.0 - fu) + at(i + 1, j + 1) * fu;
        bottom * (1.0 - fv) + top * fv
    }

    pub fn bytes(&self) -> Vec<u8> {
        let v: Vec<[f32; 4]> = self.texels.iter().map(|t| t.extend(0.0).to_array()).collect();
        bytemuck::cast_slice(&v).to_vec()
    }
}

/// The sampled sky's relative error of luminance against the model over the visible
/// hemisphere: RMS and worst, above the horizon in three bands: near the horizon (elevation
/// under 10°), around the sun (within 10° of it) and the rest.
#[derive(Debug, Clone, Copy, Default, serde::Serialize)]
pub struct LutError {
    pub rms: f64,
    pub worst: f64,
    pub horizon_rms: f64,
    pub horizon_worst: f64,
    pub sun_rms: f64,
    pub sun_worst: f64,
}

pub fn error(lut: &SkyLut, sky: &Sky, samples: u32) -> LutError {
    let lum = |c: DVec3| colour::luminance(c);
    let mut acc = [(0.0f64, 0.0f64, 0u32); 3];
    let mut all = (0.0f64, 0.0f64, 0u32);
    let n = samples.max(8);
    // A Fibonacci lattice over the upper hemisphere: even coverage without a grid of its own.
    for k in 0..n {
        let z = (k as f64 + 0.5) / n as f64;
        let phi = k as f64 * 2.399_963_229_728_653;
        let s = (1.0 - z * z).sqrt();
        let view = DVec3::new(s * phi.cos(), s * phi.sin(), z);
        let truth = lum(sky.radiance(view));
        if !(truth > 0.0) {
            continue;
        }
        let e = (lum(lut.sample(view.as_vec3()).as_dvec3()) - truth).abs() / truth;
        let band = if view.dot(sky.sun_true).clamp(-1.0, 1.0).acos() < 10f64.to_radians() {
            1
        } else if z < 10f64.to_radians().sin() {
            0
        } else {
            2
        };
        for a in [&mut acc[band], &mut all] {
            a.0 += e * e;
            a.1 = a.1.max(e);
            a.2 += 1;
        }
    }
    let rms = |a: (f64, f64, u32)| (a.0 / a.2.max(1) as f64).sqrt();
    LutError {
        rms: rms(all),
        worst: all.1,
        horizon_rms: rms(acc[0]),
        horizon_worst: acc[0].1,
        sun_rms: rms(acc[1]),
        sun_worst: acc[1].1,
    }
}

#[cfg(test)]
mod tests {
    use crate::sky::lut::*;
    use crate::sky::model::{SkyModel, SkySettings};
    use crate::sun::SunPosition;

    #[test]
    fn texel_directions_land_back_on_their_texels() {
        let sun = sun_horizontal(DVec3::new(0.3, -0.8, 0.5));
        // (The top row is the zenith, the same at every azimuth.)
        for (i, j) in [(0, 0), (17, 3), (255, 126), (128, 64), (1, 126)] {
            let d = texel_direction(i, j, 256, 128, sun);
            let (u, v) = coordinates(d, 256, 128, sun);
            assert!((u - i as f32).abs() < 2e-3 && (v - j as f32).abs() < 2e-3, "({i}, {j}) -> ({u}, {v})");
        }
    }

    #[test]
    fn the_default_lut_is_within_half_a_percent_rms_and_two_percent_worst() {
        for (model, elevation, turbidity) in [
            (SkyModel::Preetham, 35.0, 3.0),
            (SkyModel::Hosek, 8.0, 2.5),
            (SkyModel::Preetham, 70.0, 6.0),
            (SkyModel::Hosek, 50.0, 8.0),
        ] {
            let settings = SkySettings { model, turbidity, ground_albedo: 0.3, constant: DVec3::ONE };
            let sky = Sky::new(settings, &SunPosition::from_elevation_azimuth(elevation, 140.0));
            let lut = SkyLut::build(&sky, DEFAULT_SIZE);
            let e = error(&lut, &sky, 20_000);
            eprintln!("{model:?} sun {elevation} deg, T {turbidity}: {e:?}");
            assert!(e.rms < 0.005 && e.worst < 0.02, "{e:?}");
        }
    }
}
