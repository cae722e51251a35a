//! The shading model, written once in Rust for the CPU twin and mirrored line for line in
//! `src/renderer/glsl/shading.glsl` for the GPU. Keep the two in step: the backend agreement test
//! compares them pixel by pixel.

use glam::Vec3;

/// Light that reaches every surface regardless of orientation (the constant ambient term,
/// until sky irradiance replaces it).
pub fn ambient_term(albedo: Vec3, ambient: Vec3) -> Vec3 {
    albedo * ambient
}

/// Lambertian response to the sun. `visibility` is the fraction of the sun's disc seen from
/// the point (1 with no shadow technique).
pub fn sun_term(albedo: Vec3, normal: Vec3, to_sun: Vec3, sun_colour: Vec3, visibility: f32) -> Vec3 {
    albedo * sun_colour * (normal.dot(to_sun).max(0.0) * visibility)
}

/// Narkowicz's fit of the ACES filmic curve, applied per channel after exposure.
pub fn aces_fitted(x: f32) -> f32 {
    let (a, b, c, d, e) = (2.51, 0.03, 2.43, 0.59, 0.14);
    ((x * (a * x + b)) / (x * (c * x + d) + e)).clamp(0.0, 1.0)
}

/// IEC 61966-2-1 sRGB transfer function.
pub fn srgb_encode(linear: f32) -> f32 {
    if linear <= 0.0031308 {
        12.92 * linear
    } else {
        1.055 * linear.powf(1.0 / 2.4) - 0.055
    }
}

/// The inverse of `srgb_encode`: an sRGB value (0..1) to linear.
pub fn srgb_decode(encoded: f32) -> f32 {
    if encoded <= 0.04045 {
        encoded / 12.92
    } else {
        ((encoded + 0.055) / 1.055).powf(2.4)
    }
}

/// HDR radiance times `exposure_scale` to an 8-bit sRGB value. NaN or negative input maps to
/// black, so a bad pixel can never poison the PNG.
pub fn tonemap(hdr: Vec3, exposure_scale: f32) -> [u8; 3] {
    let scale = exposure_scale;
    let px = |v: f32| {
        let v = if v.is_finite() { (v * scale).max(0.0) } else { 0.0 };
        (srgb_encode(aces_fitted(v)) * 255.0 + 0.5).floor().clamp(0.0, 255.0) as u8
    };
    [px(hdr.x), px(hdr.y), px(hdr.z)]
}

#[cfg(test)]
mod tests {
    use crate::shading::*;

    #[test]
    fn tonemap_maps_non_finite_and_negative_to_black() {
        assert_eq!(tonemap(Vec3::new(f32::NAN, -1.0, f32::INFINITY), 1.0), [0, 0, 0]);
    }

    #[test]
    fn sun_term_is_zero_facing_away() {
        let t = sun_term(Vec3::ONE, Vec3::Y, -Vec3::Y, Vec3::ONE, 1.0);
        assert_eq!(t, Vec3::ZERO);
    }
}
