//! CPU twins of the shadow maps' compute filters (`src/renderer/shadows/maps/moments_gen.comp`,
//! `blur.glsl`), on an atlas of `tiles` square tiles
//! side by side (cascades in x; layers stacked in y for moments). The operations run in the
//! shaders' order, so the results agree to f32 rounding.

use crate::renderer::shadows::maps::twin::moments::{evsm_warp, msm_moments};

/// What the moments pass writes per texel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MomentKind {
    Vsm = 0,
    Evsm = 1,
    Msm = 2,
    Layered = 3,
}

/// Layer j's warp of a normalised depth, the layer grown by `overlap` of its range each side.
pub fn layer_warp(d: f32, lo: f32, hi: f32, overlap: f32) -> f32 {
    let e = overlap * (hi - lo);
    ((d - (lo - e)) / ((hi + e) - (lo - e)).max(1e-9)).clamp(0.0, 1.0)
}

/// Layer edges 0, b1, .., 1 from a cascade's interior bounds.
pub fn layer_edges(bounds: [f32; 4], layers: u32) -> Vec<f32> {
    let mut e = vec![0.0, bounds[0], bounds[1], bounds[2], 1.0];
    e.truncate(layers.max(1) as usize + 1);
    *e.last_mut().unwrap() = 1.0;
    e
}

/// Rows of `tile`-high blocks a layered map needs: two layers per texel (each layer's two
/// warped moments take two channels), so layer j lives in block j / 2, channels 2 (j % 2)..
pub fn layer_blocks(layers: u32) -> u32 {
    layers.max(1).div_ceil(2)
}

/// Moments of a depth atlas `width` x `tile` (row-major), into an atlas `width` x (`tile` x
/// `layer_blocks(layers)`) for layered maps, `width` x `tile` otherwise.
#[allow(clippy::too_many_arguments)]
pub fn moments(
    depth: &[f32],
    width: usize,
    tile: usize,
    kind: MomentKind,
    layers: u32,
    bounds: &[[f32; 4]],
    c_pos: f32,
    c_neg: f32,
    overlap: f32,
) -> Vec<[f32; 4]> {
    let rows = if kind == MomentKind::Layered { tile * layer_blocks(layers) as usize } else { tile };
    let mut out = vec![[0.0; 4]; width * rows];
    for y in 0..tile {
        for x in 0..width {
            let d = depth[y * width + x];
            match kind {
                MomentKind::Vsm => out[y * width + x] = [d, d * d, 0.0, 0.0],
                MomentKind::Evsm => {
                    let (p, n) = evsm_warp(d, c_pos, c_neg);
                    out[y * width + x] = [p, p * p, n, n * n];
                }
                MomentKind::Msm => out[y * width + x] = msm_moments(d),
                MomentKind::Layered => {
                    let edges = layer_edges(bounds[x / tile], layers);
                    for j in 0..edges.len() - 1 {
                        let w = layer_warp(d, edges[j], edges[j + 1], overlap);
                        let texel = &mut out[(y + (j / 2) * tile) * width + x];
                        texel[2 * (j % 2)] = w;
                        texel[2 * (j % 2) + 1] = w * w;
                    }
                }
            }
        }
    }
    out
}

/// Normalised Gaussian weights for taps -radius..=radius.
pub fn gaussian_weights(radius: u32, sigma: f32) -> Vec<f32> {
    let r = radius as i32;
    let g = |k: i32| (-((k * k) as f32) / (2.0 * sigma * sigma)).exp();
    let total: f32 = (-r..=r).map(g).sum();
    (-r..=r).map(|k| g(k) / total).collect()
}

/// One direction of the separable blur, clamped inside each `tile` x `tile` square.
pub fn blur(
    src: &[[f32; 4]],
    width: usize,
    height: usize,
    tile: usize,
    radius: u32,
    sigma: f32,
    horizontal: bool,
) -> Vec<[f32; 4]> {
    let weights = gaussian_weights(radius, sigma);
    let r = radius as i64;
    let mut out = vec![[0.0; 4]; src.len()];
    for y in 0..height {
        for x in 0..width {
            let (ox, oy) = ((x / tile * tile) as i64, (y / tile * tile) as i64);
            let mut sum = [0.0f32; 4];
            for k in -r..=r {
                let (qx, qy) = if horizontal { (x as i64 + k, y as i64) } else { (x as i64, y as i64 + k) };
                let qx = qx.clamp(ox, ox + tile as i64 - 1) as usize;
                let qy = qy.clamp(oy, oy + tile as i64 - 1) as usize;
                let w = weights[(k + r) as usize];
                let v = src[qy * width + qx];
                for c in 0..4 {
                    sum[c] += w * v[c];
                }
            }
            out[y * width + x] = sum;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use crate::renderer::shadows::maps::twin::filter::*;

    #[test]
    fn blur_keeps_a_constant_tile_constant_and_does_not_bleed_between_tiles() {
        let (tile, width, height) = (8, 16, 8);
        let src: Vec<[f32; 4]> =
            (0..width * height).map(|i| if i % width < tile { [1.0; 4] } else { [5.0; 4] }).collect();
        for horizontal in [true, false] {
            let out = blur(&src, width, height, tile, 3, 1.5, horizontal);
            for (a, b) in out.iter().zip(&src) {
                assert!((a[0] - b[0]).abs() < 1e-5, "{a:?} vs {b:?}");
            }
        }
        let w = gaussian_weights(3, 1.5);
        assert!((w.iter().sum::<f32>() - 1.0).abs() < 1e-6 && w[3] > w[2]);
    }

    #[test]
    fn two_layers_share_a_texel() {
        assert_eq!([1, 2, 3, 4].map(layer_blocks), [1, 1, 2, 2]);
        let bounds = [[0.5, 0.7, 0.9, 1.0]];
        let m = moments(&[0.6], 1, 1, MomentKind::Layered, 3, &bounds, 0.0, 0.0, 0.0);
        assert_eq!(m.len(), 2);
        // Layer 0 (0..0.5) sees 0.6 behind it, layer 1 (0.5..0.7) half way, layer 2 in front.
        assert_eq!((m[0][0], m[0][2], m[1][0]), (1.0, layer_warp(0.6, 0.5, 0.7, 0.0), 0.0));
    }

    #[test]
    fn layer_warps_are_zero_in_front_and_one_behind() {
        assert_eq!(layer_warp(0.1, 0.3, 0.6, 0.0), 0.0);
        assert_eq!(layer_warp(0.9, 0.3, 0.6, 0.0), 1.0);
        assert!((layer_warp(0.45, 0.3, 0.6, 0.0) - 0.5).abs() < 1e-6);
    }
}
