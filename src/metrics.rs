//! How right a shadow technique is: its visibility image against the CPU ray-traced truth at
//! the same pixels. Plain math on f32 planes, shared by the tests and the benchmarks.

/// Agreement of a technique's visibility with the truth, thresholded at 0.5.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct Agreement {
    pub pixels: usize,
    pub disagreeing: usize,
    /// Disagreeing pixels with no visibility change in the truth within one pixel (3 x 3).
    pub away_from_edges: usize,
    /// Pixels the truth has in shadow (visibility below 0.5).
    pub shadowed: usize,
}

impl Agreement {
    pub fn fraction(&self) -> f64 {
        1.0 - self.disagreeing as f64 / self.pixels.max(1) as f64
    }
}

pub fn agreement(technique: &[f32], truth: &[f32], width: u32, height: u32) -> Agreement {
    let (w, h) = (width as i64, height as i64);
    let lit = |v: &[f32], x: i64, y: i64| v[(y * w + x) as usize] >= 0.5;
    let mut a = Agreement { pixels: (w * h) as usize, disagreeing: 0, away_from_edges: 0, shadowed: 0 };
    for y in 0..h {
        for x in 0..w {
            let t = lit(truth, x, y);
            if !t {
                a.shadowed += 1;
            }
            if lit(technique, x, y) == t {
                continue;
            }
            a.disagreeing += 1;
            let near_edge = (-1..=1).any(|dy| {
                (-1..=1).any(|dx| {
                    let (nx, ny) = (x + dx, y + dy);
                    nx >= 0 && ny >= 0 && nx < w && ny < h && lit(truth, nx, ny) != t
                })
            });
            if !near_edge {
                a.away_from_edges += 1;
            }
        }
    }
    a
}

/// A technique's visibility error against the truth: wrongly-lit and wrongly-shadowed pixel
/// rates (thresholded at 0.5; light leaks, peter-panning and bleeding against acne and
/// over-darkening), and the RMSE of visibility, each split into the band within `band` pixels
/// of a shadow edge in the truth (aliasing, softness) and the interior (acne, leaks). Rates
/// are fractions of all pixels of the split.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct ShadowError {
    pub wrongly_lit: f64,
    pub wrongly_shadowed: f64,
    pub wrongly_lit_edge: f64,
    pub wrongly_lit_interior: f64,
    pub wrongly_shadowed_edge: f64,
    pub wrongly_shadowed_interior: f64,
    pub rmse: f64,
    pub rmse_edge: f64,
    pub rmse_interior: f64,
    pub edge_pixels: usize,
    pub interior_pixels: usize,
}

pub fn shadow_error(technique: &[f32], truth: &[f32], width: u32, height: u32, band: i64) -> ShadowError {
    let (w, h) = (width as i64, height as i64);
    let lit = |v: &[f32], x: i64, y: i64| v[(y * w + x) as usize] >= 0.5;
    // Edge band: a truth change within `band` pixels (Chebyshev distance).
    let mut edge = vec![false; (w * h) as usize];
    for y in 0..h {
        for x in 0..w {
            let t = lit(truth, x, y);
            'search: for dy in -band..=band {
                for dx in -band..=band {
                    let (nx, ny) = (x + dx, y + dy);
                    if nx >= 0 && ny >= 0 && nx < w && ny < h && lit(truth, nx, ny) != t {
                        edge[(y * w + x) as usize] = true;
                        break 'search;
                    }
                }
            }
        }
    }
    #[derive(Default)]
    struct Acc {
        n: usize,
        lit: usize,
        shadowed: usize,
        sq: f64,
    }
    let (mut e, mut i) = (Acc::default(), Acc::default());
    for k in 0..(w * h) as usize {
        let a = if edge[k] { &mut e } else { &mut i };
        a.n += 1;
        let (tv, gv) = (truth[k], technique[k]);
        if gv >= 0.5 && tv < 0.5 {
            a.lit += 1;
        }
        if gv < 0.5 && tv >= 0.5 {
            a.shadowed += 1;
        }
        a.sq += ((gv - tv) as f64).powi(2);
    }
    let rate = |x: usize, n: usize| x as f64 / n.max(1) as f64;
    let all = e.n + i.n;
    ShadowError {
        wrongly_lit: rate(e.lit + i.lit, all),
        wrongly_shadowed: rate(e.shadowed + i.shadowed, all),
        wrongly_lit_edge: rate(e.lit, e.n),
        wrongly_lit_interior: rate(i.lit, i.n),
        wrongly_shadowed_edge: rate(e.shadowed, e.n),
        wrongly_shadowed_interior: rate(i.shadowed, i.n),
        rmse: ((e.sq + i.sq) / all.max(1) as f64).sqrt(),
        rmse_edge: (e.sq / e.n.max(1) as f64).sqrt(),
        rmse_interior: (i.sq / i.n.max(1) as f64).sqrt(),
        edge_pixels: e.n,
        interior_pixels: i.n,
    }
}

/// One frame of a camera path for `shimmer`: the technique's visibility, the truth's, and
/// which pixels show the tracked surface (a plane parallel to the image, so that a sideways
/// step of one pixel's footprint moves its image by exactly one pixel).
#[derive(Clone, Copy)]
pub struct ShimmerFrame<'a> {
    pub visibility: &'a [f32],
    pub truth: &'a [f32],
    pub tracked: &'a [bool],
}

/// Temporal instability along a camera path whose frames each step one pixel's footprint to
/// the right (the tracked surface's image moves one pixel left): the mean |E_t - E_(t-1)| of
/// the error E = V - T at fixed points of the surface, where frame t's pixel x shows what
/// frame t-1's pixel x + 1 showed. Comparing fixed points of the world, not fixed pixels,
/// tells a shadow that crawls over the surface (unstable cascades) from one that merely moves
/// with the image; no resampling is needed because the step is one whole pixel. None when no
/// tracked point is seen in two consecutive frames.
pub fn shimmer(frames: &[ShimmerFrame], width: u32, height: u32) -> Option<f64> {
    let (w, h) = (width as usize, height as usize);
    let (mut sum, mut n) = (0.0f64, 0usize);
    for pair in frames.windows(2) {
        let (a, b) = (&pair[0], &pair[1]);
        for y in 0..h {
            for x in 0..w.saturating_sub(1) {
                let (k1, k0) = (y * w + x, y * w + x + 1);
                if a.tracked[k0] && b.tracked[k1] {
                    let (e0, e1) = (a.visibility[k0] - a.truth[k0], b.visibility[k1] - b.truth[k1]);
                    sum += (e1 - e0).abs() as f64;
                    n += 1;
                }
            }
        }
    }
    (n > 0).then(|| sum / n as f64)
}

/// The mean of FLIP (Andersson et al. 2020, NVIDIA's reference implementation through the
/// `nv-flip` crate, LDR variant at its default 67 pixels per degree) between two RGBA8 sRGB
/// images: 0 for identical images, towards 1 where a viewer flipping between them sees them
/// differ most.
pub fn flip_mean(reference: &[[u8; 4]], test: &[[u8; 4]], width: u32, height: u32) -> f64 {
    let rgb = |img: &[[u8; 4]]| -> Vec<u8> { img.iter().flat_map(|p| [p[0], p[1], p[2]]).collect() };
    let r = nv_flip::FlipImageRgb8::with_data(width, height, &rgb(reference));
    let t = nv_flip::FlipImageRgb8::with_data(width, height, &rgb(test));
    let error = nv_flip::flip(r, t, nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    nv_flip::FlipPool::from_image(&error).mean() as f64
}

/// Indices of the points no other point beats in both coordinates (lower is better in each),
/// ordered by the first: the Pareto front of (time, error).
pub fn pareto_front(points: &[(f64, f64)]) -> Vec<usize> {
    let mut order: Vec<usize> =
        (0..points.len()).filter(|&i| points[i].0.is_finite() && points[i].1.is_finite()).collect();
    order.sort_by(|&a, &b| points[a].0.total_cmp(&points[b].0).then(points[a].1.total_cmp(&points[b].1)));
    let mut front = Vec::new();
    let mut best = f64::INFINITY;
    for i in order {
        if points[i].1 < best {
            best = points[i].1;
            front.push(i);
        }
    }
    front
}

/// Pixels on a shadow edge of `truth`: a 3 x 3 neighbourhood that holds both a lit and a
/// shadowed pixel (thresholded at 0.5), where a one-pixel shift of the edge is a mismatch.
pub fn shadow_edge_pixels(truth: &[f32], width: u32, height: u32) -> Vec<bool> {
    let (w, h) = (width as i64, height as i64);
    let lit = |x: i64, y: i64| truth[(y * w + x) as usize] >= 0.5;
    (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            let me = lit(x, y);
            (-1..=1).any(|dy| {
                (-1..=1).any(|dx| {
                    let (nx, ny) = (x + dx, y + dy);
                    nx >= 0 && ny >= 0 && nx < w && ny < h && lit(nx, ny) != me
                })
            })
        })
        .collect()
}

/// Intersection over union of the shadowed pixels (visibility below 0.5) of a technique and
/// the truth, over the pixels `counted` selects; None where neither has a shadow there (no
/// shadow to get right).
pub fn shadow_iou(technique: &[f32], truth: &[f32], counted: impl Fn(usize) -> bool) -> Option<f64> {
    let (mut both, mut either) = (0usize, 0usize);
    for (i, (&v, &t)) in technique.iter().zip(truth).enumerate() {
        if !counted(i) {
            continue;
        }
        let (a, b) = (v < 0.5, t < 0.5);
        both += (a && b) as usize;
        either += (a || b) as usize;
    }
    (either > 0).then(|| both as f64 / either as f64)
}

#[cfg(test)]
mod tests {
    use crate::metrics::*;

    #[test]
    fn errors_split_into_edge_band_and_interior() {
        // Truth: left half lit (1), right half shadowed (0), 8 x 4.
        let truth: Vec<f32> = (0..32).map(|i| if i % 8 < 4 { 1.0 } else { 0.0 }).collect();
        let mut t = truth.clone();
        t[7] = 1.0; // far from the edge: wrongly lit, interior
        t[3] = 0.0; // on the edge: wrongly shadowed, edge band
        let e = shadow_error(&t, &truth, 8, 4, 1);
        // Columns 3 and 4 lie within a pixel of the edge.
        assert_eq!((e.edge_pixels, e.interior_pixels), (8, 24));
        assert!((e.wrongly_lit_interior - 1.0 / 24.0).abs() < 1e-12 && e.wrongly_lit_edge == 0.0);
        assert!((e.wrongly_shadowed_edge - 1.0 / 8.0).abs() < 1e-12 && e.wrongly_shadowed_interior == 0.0);
        assert!((e.rmse - (2.0f64 / 32.0).sqrt()).abs() < 1e-12);
        // An error that moves one pixel left with the image has no shimmer; one that stays on
        // its pixel while the image moves has.
        let shifted = |v: &[f32]| -> Vec<f32> { (0..32).map(|i| if i % 8 < 7 { v[i + 1] } else { v[i] }).collect() };
        let all = vec![true; 32];
        let (v1, t1) = (shifted(&t), shifted(&truth));
        let moving = [
            ShimmerFrame { visibility: &t, truth: &truth, tracked: &all },
            ShimmerFrame { visibility: &v1, truth: &t1, tracked: &all },
        ];
        assert_eq!(shimmer(&moving, 8, 4), Some(0.0));
        let crawling = [
            ShimmerFrame { visibility: &t, truth: &truth, tracked: &all },
            ShimmerFrame { visibility: &t, truth: &t1, tracked: &all },
        ];
        assert!(shimmer(&crawling, 8, 4) > Some(0.0));
        let none = vec![false; 32];
        assert_eq!(shimmer(&[ShimmerFrame { visibility: &t, truth: &truth, tracked: &none }; 2], 8, 4), None);
    }

    #[test]
    fn the_pareto_front_keeps_what_nothing_beats_in_both() {
        let pts = [(1.0, 0.5), (2.0, 0.2), (2.5, 0.3), (3.0, 0.1), (0.5, 0.9), (4.0, 0.1), (f64::NAN, 0.0)];
        assert_eq!(pareto_front(&pts), vec![4, 0, 1, 3]);
    }

    #[test]
    fn flip_is_zero_for_equal_images_and_grows_with_the_difference() {
        let (w, h) = (64u32, 48u32);
        let base: Vec<[u8; 4]> = (0..w * h).map(|i| [(i % 251) as u8, (i / w * 5) as u8, 90, 255]).collect();
        assert_eq!(flip_mean(&base, &base, w, h), 0.0);
        let darken = |k: u8| -> Vec<[u8; 4]> {
            base.iter().map(|p| [p[0].saturating_sub(k), p[1].saturating_sub(k), p[2].saturating_sub(k), 255]).collect()
        };
        let (small, large) = (flip_mean(&base, &darken(8), w, h), flip_mean(&base, &darken(64), w, h));
        assert!(0.0 < small && small < large && large <= 1.0, "{small} {large}");
    }

    #[test]
    fn disagreement_on_an_edge_is_told_from_one_inside_a_region() {
        // Truth: left half lit, right half shadowed (4 x 3).
        let truth = [1.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0];
        let mut t = truth;
        t[2] = 1.0; // at the edge
        let a = agreement(&t, &truth, 4, 3);
        assert_eq!((a.disagreeing, a.away_from_edges, a.shadowed), (1, 0, 6));
        let mut t = truth;
        t[11] = 1.0; // column 3: its neighbours (columns 2, 3) are all shadowed in the truth
        let a = agreement(&t, &truth, 4, 3);
        assert_eq!((a.disagreeing, a.away_from_edges), (1, 1));
    }

    #[test]
    fn iou_counts_only_selected_pixels_and_is_none_without_shadow() {
        let truth = [0.0, 0.0, 1.0, 1.0];
        let technique = [0.0, 1.0, 0.0, 1.0];
        assert_eq!(super::shadow_iou(&technique, &truth, |_| true), Some(1.0 / 3.0));
        assert_eq!(super::shadow_iou(&technique, &truth, |i| i == 0), Some(1.0));
        assert_eq!(super::shadow_iou(&technique, &truth, |i| i == 3), None);
    }

    #[test]
    fn edge_pixels_are_those_beside_the_other_state() {
        // 4 x 1: lit, lit, shadow, shadow: the two middle pixels are on the edge.
        let edges = super::shadow_edge_pixels(&[1.0, 1.0, 0.0, 0.0], 4, 1);
        assert_eq!(edges, vec![false, true, true, false]);
    }
}
