//! The camera's calibration: OpenCV's pinhole intrinsics and Brown–Conrady lens distortion
//! (k1, k2, p1, p2, k3, OpenCV's order), read from an OpenCV FileStorage YAML file
//! (`camera_matrix` and `distortion_coefficients`, as `cv::FileStorage` and ROS's
//! camera_calibration write them), and the undistortion of frames: everything after capture
//! (detection, pose, the renderer's pinhole camera, composition) sees an ideal pinhole image.

use std::path::Path;

use crate::ar::pose::Intrinsics;
use crate::ar::ArError;

/// What a calibration file says.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    /// fx, fy, cx, cy in pixels.
    pub k: [f64; 4],
    pub distortion: Distortion,
    /// The image size it was calibrated at, if the file says.
    pub size: Option<(u32, u32)>,
}

/// Brown–Conrady distortion on normalised image coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Distortion {
    pub k1: f64,
    pub k2: f64,
    pub p1: f64,
    pub p2: f64,
    pub k3: f64,
}

impl Distortion {
    pub fn from_coefficients(c: &[f64]) -> Result<Self, ArError> {
        if !(4..=5).contains(&c.len()) && c.len() != 8 {
            return Err(ArError::Calibration(format!(
                "{} distortion coefficients; expected k1, k2, p1, p2[, k3]",
                c.len()
            )));
        }
        if c.len() == 8 && c[5..].iter().any(|&v| v != 0.0) {
            return Err(ArError::Calibration(
                "the rational model (k4, k5, k6) is not supported; calibrate with 5 coefficients".into(),
            ));
        }
        if let Some(v) = c.iter().find(|v| !v.is_finite()) {
            return Err(ArError::Calibration(format!("a distortion coefficient of {v}")));
        }
        Ok(Distortion { k1: c[0], k2: c[1], p1: c[2], p2: c[3], k3: c.get(4).copied().unwrap_or(0.0) })
    }

    pub fn is_none(&self) -> bool {
        *self == Distortion::default()
    }

    /// Where the lens puts the ideal normalised point (x, y).
    pub fn distort(&self, x: f64, y: f64) -> (f64, f64) {
        let r2 = x * x + y * y;
        let radial = 1.0 + r2 * (self.k1 + r2 * (self.k2 + r2 * self.k3));
        let xd = x * radial + 2.0 * self.p1 * x * y + self.p2 * (r2 + 2.0 * x * x);
        let yd = y * radial + self.p1 * (r2 + 2.0 * y * y) + 2.0 * self.p2 * x * y;
        (xd, yd)
    }

    /// The ideal point the lens moved to (xd, yd): fixed-point iteration, as OpenCV's
    /// undistortPoints does; enough for the distortions real webcams have.
    pub fn undistort(&self, xd: f64, yd: f64) -> (f64, f64) {
        let (mut x, mut y) = (xd, yd);
        for _ in 0..20 {
            let (dx, dy) = self.distort(x, y);
            (x, y) = (x + (xd - dx), y + (yd - dy));
            if !(x.is_finite() && y.is_finite()) {
                return (xd, yd);
            }
        }
        (x, y)
    }

    /// The pinhole image of a distorted frame: each output pixel samples (bilinearly) where the
    /// lens put its ray; outside the frame is black.
    pub fn undistort_image(&self, rgb: &[u8], width: usize, height: usize, k: &Intrinsics) -> Vec<u8> {
        self.remap(rgb, width, height, k, |x, y| self.distort(x, y))
    }

    /// The distorted frame of a pinhole image: what the lens makes of it (the test clip, filmed
    /// through the calibration's lens).
    pub fn distort_image(&self, rgb: &[u8], width: usize, height: usize, k: &Intrinsics) -> Vec<u8> {
        self.remap(rgb, width, height, k, |x, y| self.undistort(x, y))
    }

    fn remap(
        &self,
        rgb: &[u8],
        width: usize,
        height: usize,
        k: &Intrinsics,
        source_of: impl Fn(f64, f64) -> (f64, f64),
    ) -> Vec<u8> {
        let mut out = vec![0u8; width * height * 3];
        if rgb.len() < width * height * 3 {
            return out;
        }
        for row in 0..height {
            for col in 0..width {
                let (x, y) = ((col as f64 + 0.5 - k.cx) / k.fx, (row as f64 + 0.5 - k.cy) / k.fy);
                let (sx, sy) = source_of(x, y);
                let (u, v) = (sx * k.fx + k.cx - 0.5, sy * k.fy + k.cy - 0.5);
                if let Some(p) = bilinear(rgb, width, height, u, v) {
                    out[3 * (row * width + col)..][..3].copy_from_slice(&p);
                }
            }
        }
        out
    }
}

fn bilinear(rgb: &[u8], width: usize, height: usize, u: f64, v: f64) -> Option<[u8; 3]> {
    if !(u >= 0.0 && v >= 0.0 && u <= (width - 1) as f64 && v <= (height - 1) as f64) {
        return None;
    }
    let (x0, y0) = (u.floor() as usize, v.floor() as usize);
    let (x1, y1) = ((x0 + 1).min(width - 1), (y0 + 1).min(height - 1));
    let (fx, fy) = (u - x0 as f64, v - y0 as f64);
    let at = |x: usize, y: usize, c: usize| f64::from(rgb[3 * (y * width + x) + c]);
    Some([0, 1, 2].map(|c| {
        let top = at(x0, y0, c) * (1.0 - fx) + at(x1, y0, c) * fx;
        let bottom = at(x0, y1, c) * (1.0 - fx) + at(x1, y1, c) * fx;
        (top * (1.0 - fy) + bottom * fy).round().clamp(0.0, 255.0) as u8
    }))
}

/// Reads an OpenCV FileStorage YAML calibration.
pub fn read(path: &Path) -> Result<Calibration, ArError> {
    let text = std::fs::read_to_string(path).map_err(|e| ArError::Calibration(format!("{}: {e}", path.display())))?;
    parse(&text).map_err(|e| ArError::Calibration(format!("{}: {e}", path.display())))
}

/// Parses `camera_matrix` (3×3, row-major `data`), `distortion_coefficients` (optional) and
/// `image_width`/`image_height` (optional); errors name the line.
pub fn parse(text: &str) -> Result<Calibration, ArError> {
    let matrix = |key: &str| -> Result<Option<(usize, Vec<f64>)>, ArError> {
        let Some((line, start)) = text.lines().enumerate().find(|(_, l)| top_level_key(l) == Some(key)) else {
            return Ok(None);
        };
        // The block's `data: [ ... ]`, which may run over several lines.
        let rest: Vec<(usize, &str)> = text.lines().enumerate().skip(line + 1).collect();
        let mut data = String::new();
        let mut data_line = None;
        for &(n, l) in &rest {
            if top_level_key(l).is_some() {
                break;
            }
            if data_line.is_none() {
                if let Some(d) = l.trim().strip_prefix("data:") {
                    data_line = Some(n);
                    data.push_str(d);
                }
            } else {
                data.push_str(l);
            }
            if data_line.is_some() && data.contains(']') {
                break;
            }
        }
        let n = data_line.ok_or_else(|| {
            ArError::Calibration(format!("line {}: {key} ({}) has no data: [...]", line + 1, start.trim()))
        })?;
        let inner = data
            .trim()
            .strip_prefix('[')
            .and_then(|d| d.split(']').next())
            .ok_or_else(|| ArError::Calibration(format!("line {}: {key}: data must be a [...] list", n + 1)))?;
        let values = inner
            .split(',')
            .map(str::trim)
            .filter(|v| !v.is_empty())
            .map(|v| {
                v.parse::<f64>()
                    .map_err(|_| ArError::Calibration(format!("line {}: {key}: `{v}` is not a number", n + 1)))
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Some((n + 1, values)))
    };
    let (line, m) = matrix("camera_matrix")?
        .ok_or(ArError::Calibration("no camera_matrix (an OpenCV calibration has one)".into()))?;
    if m.len() != 9 {
        return Err(ArError::Calibration(format!(
            "line {line}: camera_matrix has {} values; expected 9 (3x3)",
            m.len()
        )));
    }
    let k = [m[0], m[4], m[2], m[5]];
    if m[1].abs() > 1e-9 * m[0].abs() || m[3] != 0.0 || m[6] != 0.0 || m[7] != 0.0 || (m[8] - 1.0).abs() > 1e-12 {
        return Err(ArError::Calibration(format!(
            "line {line}: camera_matrix must be [fx 0 cx; 0 fy cy; 0 0 1] (no skew)"
        )));
    }
    Intrinsics::new(k[0], k[1], k[2], k[3])
        .map_err(|e| ArError::Calibration(format!("line {line}: camera_matrix: {e}")))?;
    let distortion = match matrix("distortion_coefficients")? {
        Some((line, d)) => {
            Distortion::from_coefficients(&d).map_err(|e| ArError::Calibration(format!("line {line}: {e}")))?
        }
        None => Distortion::default(),
    };
    let scalar = |key: &str| -> Result<Option<u32>, ArError> {
        for (n, l) in text.lines().enumerate() {
            if top_level_key(l) == Some(key) {
                let v = l.split_once(':').map(|(_, v)| v.trim()).unwrap_or("");
                return v
                    .parse()
                    .map(Some)
                    .map_err(|_| ArError::Calibration(format!("line {}: {key}: `{v}` is not a pixel count", n + 1)));
            }
        }
        Ok(None)
    };
    let size = match (scalar("image_width")?, scalar("image_height")?) {
        (Some(w), Some(h)) => Some((w, h)),
        _ => None,
    };
    Ok(Calibration { k, distortion, size })
}

/// `key` of a line `key: ...` that starts in the first column.
fn top_level_key(line: &str) -> Option<&str> {
    if line.starts_with([' ', '\t', '#', '%', '-']) {
        return None;
    }
    let (key, _) = line.split_once(':')?;
    Some(key.trim())
}

#[cfg(test)]
mod tests {
    use crate::ar::calibration::*;

    const OPENCV: &str = "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\ncamera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 7.0e+02, 0., 3.2e+02, 0., 7.1e+02,\n       2.4e+02, 0., 0., 1. ]\ndistortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ -0.25, 0.08, 1.0e-03, -5.0e-04, 0. ]\n";

    #[test]
    fn an_opencv_calibration_file_is_read() {
        let c = parse(OPENCV).unwrap();
        assert_eq!(c.k, [700.0, 710.0, 320.0, 240.0]);
        assert_eq!(c.distortion, Distortion { k1: -0.25, k2: 0.08, p1: 1e-3, p2: -5e-4, k3: 0.0 });
        assert_eq!(c.size, Some((640, 480)));
        let e = parse(&OPENCV.replace("7.1e+02", "seven")).unwrap_err();
        assert!(matches!(e, ArError::Calibration(_)), "{e:?}");
        let e = e.to_string();
        assert!(e.contains("line 9") && e.contains("`seven`"), "{e}");
        assert!(parse("image_width: 640\n").unwrap_err().to_string().contains("no camera_matrix"));
        let e = parse(&OPENCV.replace(
            "   data: [ 7.0e+02, 0., 3.2e+02, 0., 7.1e+02,\n       2.4e+02, 0., 0., 1. ]",
            "   data: [ 1., 2. ]",
        ))
        .unwrap_err()
        .to_string();
        assert!(e.contains("2 values"), "{e}");
    }

    #[test]
    fn undistortion_inverts_the_lens() {
        let d = Distortion { k1: -0.25, k2: 0.08, p1: 1e-3, p2: -5e-4, k3: 0.0 };
        for (x, y) in [(0.0, 0.0), (0.3, -0.2), (-0.45, 0.34), (0.1, 0.4)] {
            let (xd, yd) = d.distort(x, y);
            let (ux, uy) = d.undistort(xd, yd);
            assert!((ux - x).abs() < 1e-9 && (uy - y).abs() < 1e-9, "({x}, {y}) -> ({ux}, {uy})");
        }
        // An image through the lens and back: the same inside, where nothing left the frame.
        let k = Intrinsics::new(100.0, 100.0, 32.0, 24.0).unwrap();
        let (w, h) = (64, 48);
        let rgb: Vec<u8> = (0..w * h)
            .flat_map(|i| {
                let (x, y) = (i % w, i / w);
                [(x * 4) as u8, (y * 5) as u8, 128]
            })
            .collect();
        let back = d.undistort_image(&d.distort_image(&rgb, w, h, &k), w, h, &k);
        let mut worst = 0;
        for y in 8..40 {
            for x in 8..56 {
                for c in 0..3 {
                    let i = 3 * (y * w + x) + c;
                    worst = worst.max((i32::from(back[i]) - i32::from(rgb[i])).abs());
                }
            }
        }
        assert!(worst <= 2, "{worst}");
    }
}
