//! Tag patterns and boards: the tag36h11 patterns as the AprilTag library itself draws them
//! (`apriltag_to_image`), a board of tags on the ground, and a camera's view of it rendered on
//! the CPU (for tests and the synthetic source: a known pose behind every pixel).

use glam::{DVec2, DVec3};

use crate::ar::pose::{tag_corners, Intrinsics, Pose};
use crate::ar::ArError;

/// One tag's cells, row by row from the top, `true` white; `width` cells a side (for
/// tag36h11: 10, a white border around the 8-cell black-bordered square the tag's size names).
#[derive(Debug, Clone, PartialEq)]
pub struct TagPattern {
    pub id: u32,
    pub width: usize,
    /// Cells across the black-bordered square (the tag's size).
    pub width_at_border: usize,
    pub white: Vec<bool>,
}

/// How many tags tag36h11 has.
pub fn tag36h11_count() -> u32 {
    // SAFETY: the family is alive inside the closure.
    with_tag36h11(|family| unsafe { (*family).ncodes }).unwrap_or(0)
}

/// `f` on the library's tag36h11 family, created before and destroyed after it (the pointer
/// is valid only inside `f`).
fn with_tag36h11<T>(f: impl FnOnce(*mut apriltag_sys::apriltag_family_t) -> T) -> Option<T> {
    // SAFETY: a create/destroy pair on the library's static family tables.
    unsafe {
        let family = apriltag_sys::tag36h11_create();
        if family.is_null() {
            return None;
        }
        let out = f(family);
        apriltag_sys::tag36h11_destroy(family);
        Some(out)
    }
}

/// Tag `id` of tag36h11, drawn by the library.
pub fn tag36h11(id: u32) -> Result<TagPattern, ArError> {
    // SAFETY: the family is alive inside the closure; `apriltag_to_image` returns a fresh
    // image (or null), read within its width, height and stride and then freed.
    with_tag36h11(|family| unsafe {
        let ncodes = (*family).ncodes;
        if id >= ncodes {
            return Err(ArError::Image(format!("tag36h11 has ids 0 to {}; {id} is not one", ncodes.saturating_sub(1))));
        }
        let width_at_border = (*family).width_at_border.max(0) as usize;
        let image = apriltag_sys::apriltag_to_image(family, id as i32);
        if image.is_null() {
            return Err(ArError::Image("tag36h11: the library could not draw the tag".into()));
        }
        let (w, h, stride) = ((*image).width as usize, (*image).height as usize, (*image).stride as usize);
        let pixels = std::slice::from_raw_parts((*image).buf, stride * h);
        let white =
            (0..h).flat_map(|y| (0..w).map(move |x| (y, x))).map(|(y, x)| pixels[y * stride + x] > 127).collect();
        apriltag_sys::image_u8_destroy(image);
        if w == h && w > width_at_border {
            Ok(TagPattern { id, width: w, width_at_border, white })
        } else {
            Err(ArError::Image(format!("tag36h11: the library drew a {w}x{h} tag")))
        }
    })
    .unwrap_or_else(|| Err(ArError::Image("tag36h11: the library could not create the family".into())))
}

/// Tags lying on the ground, in the marker frame (metres): each pattern with its centre.
#[derive(Debug, Clone)]
pub struct Board {
    /// The black-bordered square's side.
    pub tag_size: f64,
    pub tags: Vec<(TagPattern, DVec2)>,
}

impl Board {
    /// A `columns` × `rows` grid of tag36h11 tags from `first_id`, centres `pitch` apart,
    /// centred on the origin; ids run along +x, then rows towards +y.
    pub fn grid(first_id: u32, columns: usize, rows: usize, tag_size: f64, pitch: f64) -> Result<Board, ArError> {
        if !(tag_size > 0.0 && pitch >= tag_size * 1.25 && pitch.is_finite()) {
            return Err(ArError::Image(format!(
                "board: tag size {tag_size} m and pitch {pitch} m (at least 1.25 x the size)"
            )));
        }
        let mut tags = Vec::new();
        for r in 0..rows {
            for c in 0..columns {
                let centre = DVec2::new(
                    (c as f64 - (columns as f64 - 1.0) / 2.0) * pitch,
                    (r as f64 - (rows as f64 - 1.0) / 2.0) * pitch,
                );
                tags.push((tag36h11(first_id + (r * columns + c) as u32)?, centre));
            }
        }
        Ok(Board { tag_size, tags })
    }

    /// The tag with `id`, if on the board: its corners in the marker frame (library order).
    pub fn corners(&self, id: usize) -> Option<[DVec2; 4]> {
        self.tags.iter().find(|(t, _)| t.id as usize == id).map(|(_, c)| tag_corners(self.tag_size, *c))
    }

    /// The ground's brightness at a marker-frame point: a tag's cell (white 1, black 0), or the
    /// ground's own grey.
    pub fn shade(&self, p: DVec2, ground: f64) -> f64 {
        for (tag, centre) in &self.tags {
            let cell = self.tag_size / tag.width_at_border as f64;
            let half = cell * tag.width as f64 / 2.0;
            let local = p - *centre;
            if local.x.abs() < half && local.y.abs() < half {
                // Row 0 is the tag's top (+y), column 0 its left (-x).
                let col = ((local.x + half) / cell).floor() as usize;
                let row = ((half - local.y) / cell).floor() as usize;
                let (col, row) = (col.min(tag.width - 1), row.min(tag.width - 1));
                return if tag.white[row * tag.width + col] { 1.0 } else { 0.0 };
            }
        }
        ground
    }
}

/// A camera's 8-bit grey view of `board` on a ground of brightness `ground` (0..1), pixel
/// centres at (x + 0.5, y + 0.5), `samples`² samples a pixel (anti-aliasing). Sky above the
/// horizon is white.
pub fn render_view(
    k: &Intrinsics,
    pose: &Pose,
    width: usize,
    height: usize,
    board: &Board,
    ground: f64,
    samples: usize,
) -> Vec<u8> {
    let camera = pose.camera_in_marker();
    let to_marker = pose.rotation.transpose();
    let n = samples.max(1);
    let mut out = vec![0u8; width * height];
    for (i, px) in out.iter_mut().enumerate() {
        let (x, y) = ((i % width) as f64, (i / width) as f64);
        let mut sum = 0.0;
        for s in 0..n * n {
            let u = x + (0.5 + (s % n) as f64) / n as f64;
            let v = y + (0.5 + (s / n) as f64) / n as f64;
            let ray = to_marker * DVec3::new((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
            sum += if ray.z < -1e-12 {
                let t = -camera.z / ray.z;
                board.shade((camera + t * ray).truncate(), ground)
            } else {
                1.0
            };
        }
        *px = (255.0 * sum / (n * n) as f64).round().clamp(0.0, 255.0) as u8;
    }
    out
}

#[cfg(test)]
mod tests {
    use crate::ar::detect::{detect_grey, DetectOptions};
    use crate::ar::pose;
    use crate::ar::tags::*;

    #[test]
    fn the_library_draws_tag36h11_with_its_borders() {
        assert_eq!(tag36h11_count(), 587);
        let t = tag36h11(0).unwrap();
        assert_eq!((t.width, t.width_at_border), (10, 8));
        // The outer ring is white, the next one black.
        for i in 0..10 {
            assert!(t.white[i] && t.white[90 + i] && t.white[i * 10] && t.white[i * 10 + 9]);
        }
        for i in 1..9 {
            assert!(!t.white[10 + i] && !t.white[80 + i] && !t.white[i * 10 + 1] && !t.white[i * 10 + 8]);
        }
        assert_ne!(tag36h11(1).unwrap().white, t.white);
        assert!(tag36h11(587).is_err());
    }

    /// The must-show's test source in small: a board at a known pose, rendered, detected and
    /// posed within 0.5° and 1% of the camera distance.
    #[test]
    fn rendered_boards_are_detected_and_posed_within_half_a_degree_and_one_percent() {
        let k = Intrinsics::new(700.0, 700.0, 320.0, 240.0).unwrap();
        let board = Board::grid(0, 2, 2, 0.12, 0.18).unwrap();
        let mut worst = (0.0f64, 0.0f64);
        for (distance, tilt, yaw) in [(1.2, 30.0, 20.0), (1.6, 45.0, 140.0), (2.0, 55.0, 250.0), (1.0, 15.0, 300.0)] {
            let truth = Pose::orbiting(DVec3::ZERO, distance, tilt, yaw);
            let image = render_view(&k, &truth, 640, 480, &board, 0.45, 3);
            let tags = detect_grey(640, 480, 640, &image, &DetectOptions::default()).unwrap();
            assert_eq!(tags.len(), 4, "every tag found at {distance} m, {tilt} deg");
            let (mut plane, mut pixels) = (Vec::new(), Vec::new());
            for t in &tags {
                plane.extend(board.corners(t.id).unwrap());
                pixels.extend(t.corners.iter().map(|c| DVec2::new(c[0], c[1])));
            }
            let c = pose::estimate(&k, &plane, &pixels).unwrap();
            let fit = pose::choose(&c, None).unwrap();
            let rotation_error = fit.pose.rotation_difference_deg(&truth);
            let translation_error = fit.pose.translation.distance(truth.translation) / distance;
            worst = (worst.0.max(rotation_error), worst.1.max(translation_error));
        }
        eprintln!("rendered boards: worst rotation {:.3} deg, translation {:.3}%", worst.0, worst.1 * 100.0);
        assert!(worst.0 < 0.5 && worst.1 < 0.01, "{worst:?}");
    }
}
