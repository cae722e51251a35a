//! The camera's pose relative to a flat marker on the ground from its corners in the image.
//!
//! Frames: the marker frame has x and y in the ground plane (y along the tag's top edge
//! direction, x to its right) and z up, out of the ground; `Pose` maps marker points into the
//! camera frame (x right, y down, z forward): X_c = R·X_m + t.
//!
//! Steps: the homography of all corners (one tag or a board) gives a first pose (K⁻¹H = λ[r₁ r₂
//! t], R orthonormalised); Levenberg–Marquardt refines it on the reprojection error of every
//! corner. A flat target seen small or nearly head-on has two near-equal minima: the second
//! is sought from the first's normal mirrored about the line of sight and refined the same
//! way. `choose` keeps a solution whose ground faces the camera, then the clearly better fit,
//! then (when the two fit alike) the one nearer the previous frame's pose.

use glam::{DMat3, DVec2, DVec3};

use crate::ar::homography;
use crate::ar::ArError;

/// A pinhole camera, in pixels (points are undistorted before they get here).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Intrinsics {
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
}

impl Intrinsics {
    pub fn new(fx: f64, fy: f64, cx: f64, cy: f64) -> Result<Self, ArError> {
        if ![fx, fy, cx, cy].iter().all(|v| v.is_finite()) || fx <= 0.0 || fy <= 0.0 {
            return Err(ArError::Pose(format!(
                "intrinsics: fx {fx}, fy {fy} must be positive and cx {cx}, cy {cy} finite"
            )));
        }
        Ok(Intrinsics { fx, fy, cx, cy })
    }

    /// A camera point's pixel.
    pub fn project(&self, p: DVec3) -> DVec2 {
        DVec2::new(self.fx * p.x / p.z + self.cx, self.fy * p.y / p.z + self.cy)
    }

    /// K as a matrix (column-major).
    pub fn matrix(&self) -> DMat3 {
        DMat3::from_cols(
            DVec3::new(self.fx, 0.0, 0.0),
            DVec3::new(0.0, self.fy, 0.0),
            DVec3::new(self.cx, self.cy, 1.0),
        )
    }
}

/// Marker to camera: X_c = rotation · X_m + translation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    pub rotation: DMat3,
    pub translation: DVec3,
}

impl Pose {
    pub fn to_camera(&self, p: DVec3) -> DVec3 {
        self.rotation * p + self.translation
    }

    /// The ground's up direction in the camera frame.
    pub fn ground_normal(&self) -> DVec3 {
        self.rotation.z_axis
    }

    /// Where the camera is in the marker frame.
    pub fn camera_in_marker(&self) -> DVec3 {
        -(self.rotation.transpose() * self.translation)
    }

    /// Whether the camera sees the marker's top side (the ground from above).
    pub fn faces_camera(&self) -> bool {
        self.ground_normal().dot(-self.translation) > 0.0
    }

    /// A camera at `eye` (marker frame) looking at `target`, its image x level with the
    /// ground (looking straight down, image up is the marker's +y).
    pub fn looking_at(eye: DVec3, target: DVec3) -> Pose {
        let forward = (target - eye).normalize();
        let up_hint = if forward.cross(DVec3::Z).length() < 1e-6 { DVec3::Y } else { DVec3::Z };
        let right = forward.cross(up_hint).normalize();
        let down = forward.cross(right);
        // Rows of R are the camera axes in marker coordinates.
        let rotation = DMat3::from_cols(right, down, forward).transpose();
        Pose { rotation, translation: -(rotation * eye) }
    }

    /// A camera `distance` metres from `target`, `tilt_deg` from straight down, at `yaw_deg`
    /// counter-clockwise from the marker's +x, looking at it.
    pub fn orbiting(target: DVec3, distance: f64, tilt_deg: f64, yaw_deg: f64) -> Pose {
        let (t, y) = (tilt_deg.to_radians(), yaw_deg.to_radians());
        let eye = target + distance * DVec3::new(t.sin() * y.cos(), t.sin() * y.sin(), t.cos());
        Pose::looking_at(eye, target)
    }

    /// The angle between two poses' rotations, degrees.
    pub fn rotation_difference_deg(&self, other: &Pose) -> f64 {
        let r = self.rotation.transpose() * other.rotation;
        let cos = ((r.x_axis.x + r.y_axis.y + r.z_axis.z - 1.0) / 2.0).clamp(-1.0, 1.0);
        cos.acos().to_degrees()
    }
}

/// The corners of a square tag of side `size` (metres) centred at `centre` in the marker
/// frame, in the AprilTag library's order (counter-clockwise from the bottom left, seen from
/// above).
pub fn tag_corners(size: f64, centre: DVec2) -> [DVec2; 4] {
    let h = size / 2.0;
    [DVec2::new(-h, -h), DVec2::new(h, -h), DVec2::new(h, h), DVec2::new(-h, h)].map(|c| c + centre)
}

/// A refined pose and its RMS reprojection error, pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fit {
    pub pose: Pose,
    pub rms_px: f64,
}

/// Both solutions of a flat target (the second only where it is a distinct minimum), best
/// first.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidates {
    pub fits: Vec<Fit>,
}

/// The pose candidates for marker-plane points `plane` (z = 0) seen at pixels `image`: the
/// two rotations IPPE gives (Collins & Bartoli 2014: from the homography's Jacobian at the
/// points' centroid, the two rotations whose first two columns project to it), each with its
/// least-squares translation, refined by LM; the second is kept where it is a distinct
/// minimum. The homography's own pose is a third start, for views where IPPE's
/// first-order picture is poor.
pub fn estimate(k: &Intrinsics, plane: &[DVec2], image: &[DVec2]) -> Result<Candidates, ArError> {
    let h = homography::fit(plane, image)?;
    let mut starts = vec![from_homography(k, &h)?];
    starts.extend(ippe_rotations(k, plane, image)?.into_iter().filter_map(|r| {
        let t = translation_for(k, plane, image, &r)?;
        Some(Pose { rotation: r, translation: t })
    }));
    let mut fits: Vec<Fit> = Vec::new();
    for start in starts {
        let fit = refine(k, plane, image, start);
        if !fit.rms_px.is_finite() || fit.pose.translation.z <= 0.0 {
            continue;
        }
        if fits.iter().all(|f| f.pose.rotation_difference_deg(&fit.pose) > 0.5) {
            fits.push(fit);
        }
    }
    fits.sort_by(|a, b| a.rms_px.total_cmp(&b.rms_px));
    fits.truncate(2);
    if fits.is_empty() {
        return Err(ArError::Pose("pose: no pose puts the marker in front of the camera".into()));
    }
    Ok(Candidates { fits })
}

/// IPPE's two rotations for the plane points about their centroid.
fn ippe_rotations(k: &Intrinsics, plane: &[DVec2], image: &[DVec2]) -> Result<Vec<DMat3>, ArError> {
    let centre = plane.iter().copied().sum::<DVec2>() / plane.len() as f64;
    let centred: Vec<DVec2> = plane.iter().map(|p| *p - centre).collect();
    let normalised: Vec<DVec2> = image.iter().map(|q| DVec2::new((q.x - k.cx) / k.fx, (q.y - k.cy) / k.fy)).collect();
    let h = homography::fit(&centred, &normalised)?.to_cols_array_2d();
    // h[c][r]: column c, row r. The centroid's image v and the Jacobian there.
    let (h00, h01, h02) = (h[0][0], h[1][0], h[2][0]);
    let (h10, h11, h12) = (h[0][1], h[1][1], h[2][1]);
    let (h20, h21, h22) = (h[0][2], h[1][2], h[2][2]);
    let v = DVec2::new(h02 / h22, h12 / h22);
    let j = [[(h00 - h20 * v.x) / h22, (h01 - h21 * v.x) / h22], [(h10 - h20 * v.y) / h22, (h11 - h21 * v.y) / h22]];
    // Rv turns the z axis onto the ray through v.
    let ray = v.extend(1.0).normalize();
    let axis = DVec3::Z.cross(ray);
    let rv = if axis.length() > 1e-12 {
        DMat3::from_axis_angle(axis.normalize(), ray.z.clamp(-1.0, 1.0).acos())
    } else {
        DMat3::IDENTITY
    };
    // B = [I | -v] · Rv[:, 0..2], A = B⁻¹ J.
    let c0 = rv.x_axis;
    let c1 = rv.y_axis;
    let b = [[c0.x - v.x * c0.z, c1.x - v.x * c1.z], [c0.y - v.y * c0.z, c1.y - v.y * c1.z]];
    let det = b[0][0] * b[1][1] - b[0][1] * b[1][0];
    if det.abs() < 1e-15 {
        return Ok(Vec::new());
    }
    let bi = [[b[1][1] / det, -b[0][1] / det], [-b[1][0] / det, b[0][0] / det]];
    let a = [
        [bi[0][0] * j[0][0] + bi[0][1] * j[1][0], bi[0][0] * j[0][1] + bi[0][1] * j[1][1]],
        [bi[1][0] * j[0][0] + bi[1][1] * j[1][0], bi[1][0] * j[0][1] + bi[1][1] * j[1][1]],
    ];
    // The largest singular value of A is 1/depth: R22 = A / γ is the rotation's 2×2 corner.
    let frob = a[0][0].powi(2) + a[0][1].powi(2) + a[1][0].powi(2) + a[1][1].powi(2);
    let det_a = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    let gamma = ((frob + (frob * frob - 4.0 * det_a * det_a).max(0.0).sqrt()) / 2.0).sqrt();
    if gamma.is_nan() || gamma <= 1e-15 {
        return Ok(Vec::new());
    }
    let r = a.map(|row| row.map(|x| x / gamma));
    let b0 = (1.0 - r[0][0] * r[0][0] - r[1][0] * r[1][0]).max(0.0).sqrt();
    let b1_abs = (1.0 - r[0][1] * r[0][1] - r[1][1] * r[1][1]).max(0.0).sqrt();
    // The columns are orthogonal: b0·b1 = −(R22's column dot product).
    let dot = r[0][0] * r[0][1] + r[1][0] * r[1][1];
    let b1 = if dot > 0.0 { -b1_abs } else { b1_abs };
    Ok([1.0, -1.0]
        .iter()
        .map(|&sign| {
            let r1 = DVec3::new(r[0][0], r[1][0], sign * b0);
            let r2 = DVec3::new(r[0][1], r[1][1], sign * b1);
            rv * nearest_rotation(DMat3::from_cols(r1, r2, r1.cross(r2)))
        })
        .collect())
}

/// The translation that best puts `plane` on the rays through `image` for a given rotation
/// (linear least squares on the cross product of each ray with the camera point).
fn translation_for(k: &Intrinsics, plane: &[DVec2], image: &[DVec2], rotation: &DMat3) -> Option<DVec3> {
    let mut ata = [[0.0f64; 3]; 3];
    let mut atb = [0.0f64; 3];
    for (p, q) in plane.iter().zip(image) {
        let (x, y) = ((q.x - k.cx) / k.fx, (q.y - k.cy) / k.fy);
        let rp = *rotation * p.extend(0.0);
        for (row, rhs) in [([1.0, 0.0, -x], x * rp.z - rp.x), ([0.0, 1.0, -y], y * rp.z - rp.y)] {
            for i in 0..3 {
                atb[i] += row[i] * rhs;
                for j in 0..3 {
                    ata[i][j] += row[i] * row[j];
                }
            }
        }
    }
    let m = DMat3::from_cols_array_2d(&ata).transpose();
    (m.determinant().abs() > 1e-18).then(|| m.inverse() * DVec3::from_array(atb)).filter(|t| t.is_finite())
}

/// The candidate to keep: one whose ground faces the camera; of those, the clearly better
/// fit (its RMS under 1/`CLEARLY_BETTER` of the other's, less a pixel-noise allowance: a
/// difference below the corners' noise says nothing), else the one nearer `previous`
/// (continuity over frames), else the better fit.
pub fn choose<'a>(candidates: &'a Candidates, previous: Option<&Pose>) -> Option<&'a Fit> {
    const CLEARLY_BETTER: f64 = 2.0;
    const NOISE_PX: f64 = 0.5;
    let facing: Vec<&Fit> = candidates.fits.iter().filter(|f| f.pose.faces_camera()).collect();
    let pool = if facing.is_empty() { candidates.fits.iter().collect() } else { facing };
    let best = *pool.iter().min_by(|a, b| a.rms_px.total_cmp(&b.rms_px))?;
    let Some(previous) = previous else { return Some(best) };
    let alike: Vec<&Fit> = pool.into_iter().filter(|f| f.rms_px <= CLEARLY_BETTER * best.rms_px + NOISE_PX).collect();
    alike
        .into_iter()
        .min_by(|a, b| a.pose.rotation_difference_deg(previous).total_cmp(&b.pose.rotation_difference_deg(previous)))
}

/// The pose a homography (pixels from marker-plane metres) implies: K⁻¹H = λ[r₁ r₂ t] with
/// λ from the mean length of the first two columns, the target in front (t_z > 0), and the
/// rotation orthonormalised (the nearest rotation, by the polar decomposition).
pub fn from_homography(k: &Intrinsics, h: &DMat3) -> Result<Pose, ArError> {
    let m = k.matrix().inverse() * *h;
    let norm = m.x_axis.length() + m.y_axis.length();
    if !(norm > 1e-12 && norm.is_finite()) {
        return Err(ArError::Pose("pose: the homography is degenerate".into()));
    }
    let mut lambda = 2.0 / norm;
    if (m.z_axis * lambda).z < 0.0 {
        lambda = -lambda;
    }
    let (r1, r2, t) = (m.x_axis * lambda, m.y_axis * lambda, m.z_axis * lambda);
    let rotation = nearest_rotation(DMat3::from_cols(r1, r2, r1.cross(r2)));
    Ok(Pose { rotation, translation: t })
}

/// The rotation nearest `m` (Frobenius): m (mᵀm)^(-1/2).
pub fn nearest_rotation(m: DMat3) -> DMat3 {
    let mtm = m.transpose() * m;
    let a = mtm.to_cols_array_2d();
    let (values, v) = homography::symmetric_eigen(a);
    let v = DMat3::from_cols_array_2d(&v).transpose();
    let inv_sqrt = DMat3::from_diagonal(DVec3::from_array(values.map(|x| 1.0 / x.max(1e-300).sqrt())));
    m * (v * inv_sqrt * v.transpose())
}

fn residuals(k: &Intrinsics, plane: &[DVec2], image: &[DVec2], pose: &Pose) -> Vec<f64> {
    plane
        .iter()
        .zip(image)
        .flat_map(|(p, q)| {
            let c = pose.to_camera(p.extend(0.0));
            let r = k.project(c) - *q;
            [r.x, r.y]
        })
        .collect()
}

fn rms(r: &[f64]) -> f64 {
    (r.iter().map(|x| x * x).sum::<f64>() / (r.len() / 2).max(1) as f64).sqrt()
}

/// A pose moved by six parameters: a rotation vector applied on the left, then a translation.
fn perturbed(pose: &Pose, d: &[f64; 6]) -> Pose {
    let w = DVec3::new(d[0], d[1], d[2]);
    let angle = w.length();
    let turn = if angle > 0.0 { DMat3::from_axis_angle(w / angle, angle) } else { DMat3::IDENTITY };
    Pose { rotation: turn * pose.rotation, translation: pose.translation + DVec3::new(d[3], d[4], d[5]) }
}

/// Levenberg–Marquardt on the reprojection error over every corner (Jacobian by central
/// differences; six unknowns).
pub fn refine(k: &Intrinsics, plane: &[DVec2], image: &[DVec2], start: Pose) -> Fit {
    let mut pose = start;
    let mut r = residuals(k, plane, image, &pose);
    let mut cost: f64 = r.iter().map(|x| x * x).sum();
    let mut mu = 1e-3;
    let scale = pose.translation.length().max(1e-3);
    for _ in 0..100 {
        // J: residuals by each parameter (rotation in radians, translation relative to range).
        let steps = [1e-6, 1e-6, 1e-6, 1e-6 * scale, 1e-6 * scale, 1e-6 * scale];
        let mut jac = vec![[0.0f64; 6]; r.len()];
        for (j, &h) in steps.iter().enumerate() {
            let mut d = [0.0; 6];
            d[j] = h;
            let plus = residuals(k, plane, image, &perturbed(&pose, &d));
            d[j] = -h;
            let minus = residuals(k, plane, image, &perturbed(&pose, &d));
            for (row, (a, b)) in jac.iter_mut().zip(plus.iter().zip(&minus)) {
                row[j] = (a - b) / (2.0 * h);
            }
        }
        let mut jtj = [[0.0f64; 6]; 6];
        let mut jtr = [0.0f64; 6];
        for (row, ri) in jac.iter().zip(&r) {
            for a in 0..6 {
                jtr[a] += row[a] * ri;
                for b in 0..6 {
                    jtj[a][b] += row[a] * row[b];
                }
            }
        }
        let mut improved = false;
        for _ in 0..10 {
            let mut m = jtj;
            for (a, row) in m.iter_mut().enumerate() {
                row[a] += mu * jtj[a][a].max(1e-12);
            }
            let Some(step) = solve6(m, jtr.map(|x| -x)) else { break };
            let candidate = perturbed(&pose, &step);
            let rc = residuals(k, plane, image, &candidate);
            let c: f64 = rc.iter().map(|x| x * x).sum();
            if c.is_finite() && c < cost {
                let relative = (cost - c) / cost.max(1e-300);
                (pose, r, cost) = (candidate, rc, c);
                mu = (mu * 0.3).max(1e-12);
                improved = relative > 1e-14;
                break;
            }
            mu *= 10.0;
        }
        if !improved {
            break;
        }
    }
    Fit { pose, rms_px: rms(&r) }
}

/// A 6×6 linear system by Gaussian elimination with partial pivoting.
fn solve6(mut a: [[f64; 6]; 6], mut b: [f64; 6]) -> Option<[f64; 6]> {
    for col in 0..6 {
        let pivot = (col..6).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[pivot][col].abs() < 1e-300 {
            return None;
        }
        a.swap(col, pivot);
        b.swap(col, pivot);
        for row in col + 1..6 {
            let f = a[row][col] / a[col][col];
            for c in col..6 {
                a[row][c] -= f * a[col][c];
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = [0.0; 6];
    for row in (0..6).rev() {
        let s: f64 = (row + 1..6).map(|c| a[row][c] * x[c]).sum();
        x[row] = (b[row] - s) / a[row][row];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

#[cfg(test)]
mod tests {
    use crate::ar::pose::*;

    struct Noise(u64);
    impl Noise {
        fn gauss(&mut self) -> f64 {
            let mut u = || {
                self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
            };
            let (a, b) = (u(), u());
            (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
        }
    }

    fn board(size: f64) -> Vec<DVec2> {
        [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
            .iter()
            .flat_map(|&(x, y)| tag_corners(size, DVec2::new(x, y) * size * 0.75))
            .collect()
    }

    const K: Intrinsics = Intrinsics { fx: 800.0, fy: 800.0, cx: 320.0, cy: 240.0 };

    #[test]
    fn noise_free_corners_give_the_pose_exactly() {
        let truth = Pose::orbiting(DVec3::ZERO, 2.0, 40.0, 30.0);
        let plane = board(0.16);
        let image: Vec<DVec2> = plane.iter().map(|p| K.project(truth.to_camera(p.extend(0.0)))).collect();
        let c = estimate(&K, &plane, &image).unwrap();
        let best = choose(&c, None).unwrap();
        assert!(best.rms_px < 1e-6, "{}", best.rms_px);
        assert!(best.pose.rotation_difference_deg(&truth) < 1e-6);
        assert!(best.pose.translation.distance(truth.translation) < 1e-8);
        assert!(best.pose.faces_camera());
    }

    #[test]
    fn noisy_boards_stay_within_half_a_degree_and_one_percent() {
        let mut noise = Noise(7);
        let plane = board(0.16);
        let mut worst = (0.0f64, 0.0f64);
        for i in 0..60 {
            let distance = 1.0 + 0.05 * i as f64;
            let truth = Pose::orbiting(DVec3::new(0.05, -0.03, 0.0), distance, 15.0 + i as f64, 6.0 * i as f64);
            let image: Vec<DVec2> = plane
                .iter()
                .map(|p| K.project(truth.to_camera(p.extend(0.0))) + 0.2 * DVec2::new(noise.gauss(), noise.gauss()))
                .collect();
            let c = estimate(&K, &plane, &image).unwrap();
            let best = choose(&c, None).unwrap();
            let rotation = best.pose.rotation_difference_deg(&truth);
            let translation = best.pose.translation.distance(truth.translation) / truth.translation.length();
            worst = (worst.0.max(rotation), worst.1.max(translation));
        }
        eprintln!("worst rotation {:.3} deg, translation {:.3}%", worst.0, worst.1 * 100.0);
        assert!(worst.0 < 0.5 && worst.1 < 0.01, "{worst:?}");
    }

    #[test]
    fn a_small_head_on_tag_keeps_both_solutions_and_continuity_picks_the_true_one() {
        // One 10 cm tag 3 m away, nearly head-on: the mirrored pose fits almost as well.
        let plane = tag_corners(0.1, DVec2::ZERO).to_vec();
        let mut noise = Noise(11);
        let mut two = 0;
        for i in 0..20 {
            let truth = Pose::orbiting(DVec3::ZERO, 3.0, 8.0 + 0.3 * i as f64, 40.0 + 9.0 * i as f64);
            let image: Vec<DVec2> = plane
                .iter()
                .map(|p| K.project(truth.to_camera(p.extend(0.0))) + 0.3 * DVec2::new(noise.gauss(), noise.gauss()))
                .collect();
            let c = estimate(&K, &plane, &image).unwrap();
            // Noise can flatten the second minimum away; where both remain, they differ.
            if c.fits.len() == 2 {
                two += 1;
                let apart = c.fits[0].pose.rotation_difference_deg(&c.fits[1].pose);
                assert!(apart > 1.0, "{apart}");
            }
            // Given the previous frame (the truth, slightly off), the near one is kept.
            let previous = Pose { rotation: DMat3::from_rotation_z(0.01) * truth.rotation, ..truth };
            let chosen = choose(&c, Some(&previous)).unwrap();
            if let Some(other) = c.fits.iter().find(|f| *f != chosen) {
                assert!(
                    chosen.pose.rotation_difference_deg(&truth) < other.pose.rotation_difference_deg(&truth),
                    "continuity keeps the solution nearer the truth"
                );
            }
        }
        eprintln!("two minima in {two} of 20 views");
        assert!(two >= 15, "the flat ambiguity shows in most of these views: {two}");
    }

    #[test]
    fn bad_input_is_an_error_not_a_panic() {
        assert!(Intrinsics::new(0.0, 1.0, 0.0, 0.0).is_err());
        assert!(Intrinsics::new(f64::NAN, 1.0, 0.0, 0.0).is_err());
        let plane = tag_corners(0.1, DVec2::ZERO).to_vec();
        assert!(estimate(&K, &plane, &[DVec2::ZERO; 4]).is_err(), "all corners on one pixel");
        assert!(estimate(&K, &plane[..3], &plane[..3]).is_err());
        let nan = vec![DVec2::new(f64::NAN, 0.0); 4];
        assert!(estimate(&K, &plane, &nan).is_err());
    }
}
