//! The homography between a plane and an image from four or more point pairs: the direct
//! linear transform with Hartley's normalisation (both point sets moved to their centroid and
//! scaled to a mean distance of √2, so the 9×9 normal matrix is well conditioned), solved as
//! the eigenvector of AᵀA with the smallest eigenvalue (Jacobi's method: exact enough and
//! small for 9×9).

use glam::{DMat3, DVec2, DVec3};

use crate::ar::ArError;

/// H with `image ~ H · (plane, 1)`, scaled so that H[2][2] is 1 where it is not near zero.
pub fn fit(plane: &[DVec2], image: &[DVec2]) -> Result<DMat3, ArError> {
    if plane.len() != image.len() || plane.len() < 4 {
        return Err(ArError::Pose(format!(
            "homography: needs four or more point pairs (got {} plane and {} image points)",
            plane.len(),
            image.len()
        )));
    }
    if plane.iter().chain(image).any(|p| !p.is_finite()) {
        return Err(ArError::Pose("homography: a point is not finite".into()));
    }
    let (tp, ti) = (normaliser(plane)?, normaliser(image)?);
    let mut ata = [[0.0f64; 9]; 9];
    for (p, q) in plane.iter().zip(image) {
        let p = tp.transform_point2(*p);
        let q = ti.transform_point2(*q);
        // Two rows of A for each pair: q × (H p) = 0.
        let rows = [
            [p.x, p.y, 1.0, 0.0, 0.0, 0.0, -q.x * p.x, -q.x * p.y, -q.x],
            [0.0, 0.0, 0.0, p.x, p.y, 1.0, -q.y * p.x, -q.y * p.y, -q.y],
        ];
        for r in rows {
            for i in 0..9 {
                for j in 0..9 {
                    ata[i][j] += r[i] * r[j];
                }
            }
        }
    }
    let (values, vectors) = symmetric_eigen(ata);
    let k = (0..9).min_by(|&a, &b| values[a].total_cmp(&values[b])).unwrap_or(0);
    let h: Vec<f64> = (0..9).map(|i| vectors[i][k]).collect();
    // Rows of the normalised H, as columns for glam (column-major).
    let hn = DMat3::from_cols(DVec3::new(h[0], h[3], h[6]), DVec3::new(h[1], h[4], h[7]), DVec3::new(h[2], h[5], h[8]));
    let full = ti.inverse() * hn * tp;
    let scale = full.z_axis.z;
    let out = if scale.abs() > 1e-12 { full * (1.0 / scale) } else { full };
    if !out.is_finite() {
        return Err(ArError::Pose("homography: the points are degenerate (collinear or repeated)".into()));
    }
    Ok(out)
}

/// Where H takes a plane point.
pub fn apply(h: &DMat3, p: DVec2) -> DVec2 {
    let q = *h * p.extend(1.0);
    q.truncate() / q.z
}

/// The similarity moving `points` to their centroid at a mean distance of √2.
fn normaliser(points: &[DVec2]) -> Result<DMat3, ArError> {
    let centre = points.iter().copied().sum::<DVec2>() / points.len() as f64;
    let mean = points.iter().map(|p| p.distance(centre)).sum::<f64>() / points.len() as f64;
    if mean < 1e-12 {
        return Err(ArError::Pose("homography: all points coincide".into()));
    }
    let s = std::f64::consts::SQRT_2 / mean;
    Ok(DMat3::from_cols(
        DVec3::new(s, 0.0, 0.0),
        DVec3::new(0.0, s, 0.0),
        DVec3::new(-s * centre.x, -s * centre.y, 1.0),
    ))
}

/// Eigenvalues and eigenvectors (columns) of a symmetric matrix by cyclic Jacobi rotations.
pub fn symmetric_eigen<const N: usize>(mut a: [[f64; N]; N]) -> ([f64; N], [[f64; N]; N]) {
    let mut v = [[0.0; N]; N];
    for (i, row) in v.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for _sweep in 0..64 {
        let off: f64 = (0..N)
            .flat_map(|i| (0..N).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[i][j] * a[i][j])
            .sum();
        let scale: f64 = (0..N).map(|i| a[i][i] * a[i][i]).sum::<f64>().max(1e-300);
        if off <= 1e-30 * scale {
            break;
        }
        for p in 0..N {
            for q in p + 1..N {
                if a[p][q].abs() < 1e-300 {
                    continue;
                }
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..N {
                    let (akp, akq) = (a[k][p], a[k][q]);
                    a[k][p] = c * akp - s * akq;
                    a[k][q] = s * akp + c * akq;
                }
                for k in 0..N {
                    let (apk, aqk) = (a[p][k], a[q][k]);
                    a[p][k] = c * apk - s * aqk;
                    a[q][k] = s * apk + c * aqk;
                }
                for row in v.iter_mut() {
                    let (vkp, vkq) = (row[p], row[q]);
                    row[p] = c * vkp - s * vkq;
                    row[q] = s * vkp + c * vkq;
                }
            }
        }
    }
    let mut values = [0.0; N];
    for (i, value) in values.iter_mut().enumerate() {
        *value = a[i][i];
    }
    (values, v)
}

#[cfg(test)]
mod tests {
    use crate::ar::homography::*;

    #[test]
    fn a_known_homography_is_recovered_from_its_points() {
        let h = DMat3::from_cols(
            DVec3::new(320.0, 12.0, 0.0002),
            DVec3::new(-25.0, 300.0, 0.0004),
            DVec3::new(640.0, 360.0, 1.0),
        );
        let plane: Vec<DVec2> = [(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5), (0.1, 0.3)]
            .iter()
            .map(|&(x, y)| DVec2::new(x, y))
            .collect();
        let image: Vec<DVec2> = plane.iter().map(|&p| apply(&h, p)).collect();
        let fitted = fit(&plane, &image).unwrap();
        for (p, q) in plane.iter().zip(&image) {
            assert!(apply(&fitted, *p).distance(*q) < 1e-7, "{:?} against {q:?}", apply(&fitted, *p));
        }
        assert!(fit(&plane[..3], &image[..3]).is_err());
        let same = vec![DVec2::ONE; 4];
        assert!(fit(&same, &same).is_err(), "coincident points are refused, not solved");
    }

    #[test]
    fn jacobi_diagonalises_a_symmetric_matrix() {
        let a = [[4.0, 1.0, 0.5], [1.0, 3.0, 0.2], [0.5, 0.2, 1.0]];
        let (values, v) = symmetric_eigen(a);
        for k in 0..3 {
            for i in 0..3 {
                let av: f64 = (0..3).map(|j| a[i][j] * v[j][k]).sum();
                assert!((av - values[k] * v[i][k]).abs() < 1e-12);
            }
        }
    }
}
