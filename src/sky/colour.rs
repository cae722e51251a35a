//! CIE xyY, XYZ and linear sRGB (IEC 61966-2-1, D65 white).

use glam::DVec3;

/// xyY to XYZ. Y may be any photometric unit; X and Z come out in the same one.
pub fn xyy_to_xyz(x: f64, y: f64, big_y: f64) -> DVec3 {
    DVec3::new(x * big_y / y, big_y, (1.0 - x - y) * big_y / y)
}

/// The IEC 61966-2-1 matrix at the 4-decimal precision the standard prints.
pub fn xyz_to_linear_srgb(xyz: DVec3) -> DVec3 {
    DVec3::new(
        3.2406 * xyz.x - 1.5372 * xyz.y - 0.4986 * xyz.z,
        -0.9689 * xyz.x + 1.8758 * xyz.y + 0.0415 * xyz.z,
        0.0557 * xyz.x - 0.2040 * xyz.y + 1.0570 * xyz.z,
    )
}

/// Linear sRGB (Rec. 709 primaries, D65) to XYZ.
pub fn linear_srgb_to_xyz(rgb: DVec3) -> DVec3 {
    DVec3::new(
        0.4124564 * rgb.x + 0.3575761 * rgb.y + 0.1804375 * rgb.z,
        0.2126729 * rgb.x + 0.7151522 * rgb.y + 0.0721750 * rgb.z,
        0.0193339 * rgb.x + 0.1191920 * rgb.y + 0.9503041 * rgb.z,
    )
}

pub fn luminance(rgb: DVec3) -> f64 {
    0.2126729 * rgb.x + 0.7151522 * rgb.y + 0.0721750 * rgb.z
}

/// Brings an out-of-gamut colour into gamut at constant luminance, by mixing it towards the
/// grey of the same luminance just enough that no channel is negative. Clamping channels
/// instead would change both hue and luminance.
pub fn gamut_map_constant_luminance(rgb: DVec3) -> DVec3 {
    let y = luminance(rgb);
    if !y.is_finite() || y <= 0.0 {
        return DVec3::ZERO;
    }
    let min = rgb.min_element();
    if min >= 0.0 {
        return rgb;
    }
    let grey = DVec3::splat(y);
    // rgb + t (grey - rgb) has its smallest channel at zero for t = min / (min - y).
    let t = (min / (min - y)).clamp(0.0, 1.0);
    (rgb + t * (grey - rgb)).max(DVec3::ZERO)
}

#[cfg(test)]
mod tests {
    use crate::sky::colour::*;

    #[test]
    fn gamut_mapping_keeps_luminance_and_removes_negatives() {
        let rgb = DVec3::new(1.2, 0.8, -0.15);
        let m = gamut_map_constant_luminance(rgb);
        assert!(m.min_element() >= -1e-12);
        // The luminance row of the matrix sums to 1 + 1e-7, so grey keeps luminance to ~1e-7.
        assert!((luminance(m) - luminance(rgb)).abs() < 1e-6);
    }

    #[test]
    fn d65_white_maps_to_equal_channels() {
        let rgb = xyz_to_linear_srgb(xyy_to_xyz(0.3127, 0.3290, 1.0));
        assert!((rgb.x - 1.0).abs() < 2e-3 && (rgb.y - 1.0).abs() < 2e-3 && (rgb.z - 1.0).abs() < 2e-3, "{rgb}");
    }
}
