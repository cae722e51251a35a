//! Order-2 (9-coefficient) real spherical harmonics: projection of the sky's radiance and the
//! irradiance it gives a surface (Ramamoorthi & Hanrahan 2001). The GPU pass
//! `src/renderer/sky/sh.comp` does the same projection over the same sample grid.

use glam::DVec3;

/// Sample grid: equal-area cells, uniform in cos θ (`SH_ROWS`) and in azimuth (`SH_COLUMNS`).
pub const SH_ROWS: u32 = 64;
pub const SH_COLUMNS: u32 = 128;

/// Real SH basis Y_lm for l ≤ 2 at a unit direction, in the usual order.
pub fn basis(d: DVec3) -> [f64; 9] {
    let (x, y, z) = (d.x, d.y, d.z);
    [
        0.282095,
        0.488603 * y,
        0.488603 * z,
        0.488603 * x,
        1.092548 * x * y,
        1.092548 * y * z,
        0.315392 * (3.0 * z * z - 1.0),
        1.092548 * x * z,
        0.546274 * (x * x - y * y),
    ]
}

/// Direction of the centre of grid cell (row, column): rows run from cos θ = 1 to -1.
pub fn cell_direction(row: u32, column: u32) -> DVec3 {
    let u = 1.0 - 2.0 * (row as f64 + 0.5) / SH_ROWS as f64;
    let phi = (column as f64 + 0.5) / SH_COLUMNS as f64 * std::f64::consts::TAU;
    let s = (1.0 - u * u).max(0.0).sqrt();
    DVec3::new(s * phi.cos(), s * phi.sin(), u)
}

/// Projects `radiance(direction)` (east-north-up) onto the basis.
pub fn project(radiance: impl Fn(DVec3) -> DVec3) -> [DVec3; 9] {
    let d_omega = 4.0 * std::f64::consts::PI / (SH_ROWS * SH_COLUMNS) as f64;
    let mut c = [DVec3::ZERO; 9];
    for row in 0..SH_ROWS {
        for column in 0..SH_COLUMNS {
            let d = cell_direction(row, column);
            let l = radiance(d);
            for (k, y) in basis(d).iter().enumerate() {
                c[k] += l * (*y * d_omega);
            }
        }
    }
    c
}

/// Irradiance on a surface with unit normal `n` (east-north-up) from projected radiance.
pub fn irradiance(c: &[DVec3; 9], n: DVec3) -> DVec3 {
    let a = [std::f64::consts::PI, 2.0 * std::f64::consts::PI / 3.0, std::f64::consts::PI / 4.0];
    let band = [0, 1, 1, 1, 2, 2, 2, 2, 2];
    let y = basis(n);
    let mut e = DVec3::ZERO;
    for k in 0..9 {
        e += c[k] * (a[band[k]] * y[k]);
    }
    e.max(DVec3::ZERO)
}

#[cfg(test)]
mod tests {
    use crate::sky::sh::*;

    #[test]
    fn uniform_upper_hemisphere_gives_pi_on_an_upward_surface() {
        let c = project(|d| if d.z > 0.0 { DVec3::ONE } else { DVec3::ZERO });
        let e = irradiance(&c, DVec3::Z);
        // Order-2 SH rings on a hemisphere step; the known result is within a few percent of π.
        assert!((e.x - std::f64::consts::PI).abs() < 0.1 * std::f64::consts::PI, "{e}");
        let down = irradiance(&c, -DVec3::Z);
        assert!(down.x < 0.15 * std::f64::consts::PI, "{down}");
    }
}
