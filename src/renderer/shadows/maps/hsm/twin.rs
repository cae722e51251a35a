//! CPU twin of HSM's cells (`hsm/cells.comp`, `hsm/cells.glsl`) and of the test its lookup
//! makes (`hsm/lookup.comp`): where the cells are, their moments in the shader's order of
//! operations, which cells PCF's kernel reads, and Cantelli's bound with the rounding slack
//! that makes it a proof.

use crate::renderer::shadows::maps::twin::filter::{layer_edges, layer_warp};
use crate::renderer::shadows::maps::twin::moments::MomentFormat;

/// Depth texels a cell side.
pub const CELL: u32 = 4;
/// Depth texels a cell.
pub const CELL_TEXELS: usize = (CELL * CELL) as usize;
/// The most cells a side a lookup tests (`HSM_MAX_CELLS`).
pub const MAX_CELLS: i32 = 4;

/// Where cells are: per cascade a square of `side` x `side` cells over its tile, cascades side
/// by side as in the depth atlas, `width` cells across in all.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CellLayout {
    pub tile: u32,
    pub side: u32,
    pub cascades: u32,
    pub width: u32,
}

impl CellLayout {
    pub fn new(resolution: u32, cascades: u32) -> CellLayout {
        let side = resolution.div_ceil(CELL);
        let cascades = cascades.max(1);
        CellLayout { tile: resolution, side, cascades, width: side * cascades }
    }

    /// Cells of every cascade.
    pub fn cells(&self) -> u64 {
        self.width as u64 * self.side as u64
    }

    /// Words of the marks, a bit a cell.
    pub fn mark_words(&self) -> u64 {
        self.cells().div_ceil(32).max(1)
    }

    /// A cell's index (its bit and list entry): row-major over the atlas of cells.
    pub fn index(&self, cascade: u32, cell: (u32, u32)) -> u32 {
        cell.1 * self.width + cascade * self.side + cell.0
    }

    /// The cascade and cell of an index.
    pub fn locate(&self, index: u32) -> (u32, (u32, u32)) {
        let (x, y) = (index % self.width, index / self.width);
        (x / self.side, (x % self.side, y))
    }
}

/// What rounding may move a cell's moments by, so that the bound stays a proof (the
/// constants of `hsm/cells.glsl`). fp32: the mean of 16 warps in [0, 1] summed in f32 is off
/// by at most 15 roundings (1.8e-6), and the warps the cells and the lookup compute of the same
/// depth may differ by a rounding or two; the variance summed about the mean by its own
/// relative rounding (2.4e-6). fp16: both stored to 11 significant bits (4.9e-4 relative), and
/// a variance below half floats' smallest normal keeps only its absolute precision (6e-8).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Slack {
    pub mean: f32,
    pub variance: f32,
    pub floor: f32,
}

impl Slack {
    pub fn of(format: MomentFormat) -> Slack {
        match format {
            MomentFormat::Fp32 => Slack { mean: 4e-6, variance: 1e-5, floor: 1e-30 },
            MomentFormat::Fp16 => Slack { mean: 6e-4, variance: 2e-3, floor: 1e-7 },
        }
    }
}

/// Mean and variance of layer [lo, hi]'s warps (grown by `overlap`) of a cell's depths, in
/// `cell_moments`'s order: the sum, then the squares about the mean.
pub fn cell_moments(depths: &[f32; CELL_TEXELS], lo: f32, hi: f32, overlap: f32) -> [f32; 2] {
    let mut sum = 0.0f32;
    for &d in depths {
        sum += layer_warp(d, lo, hi, overlap);
    }
    let mean = sum / CELL_TEXELS as f32;
    let mut spread = 0.0f32;
    for &d in depths {
        let e = layer_warp(d, lo, hi, overlap) - mean;
        spread += e * e;
    }
    [mean, spread / CELL_TEXELS as f32]
}

/// The 16 depths of a cell from a depth atlas (`atlas_width` wide, row-major), clamped to its
/// cascade's tile as PCF clamps.
pub fn cell_depths(atlas: &[f32], atlas_width: usize, layout: &CellLayout, cascade: u32, cell: (u32, u32)) -> [f32; 16] {
    let top = layout.tile as i64 - 1;
    std::array::from_fn(|i| {
        let x = (cell.0 as i64 * CELL as i64 + (i % 4) as i64).clamp(0, top);
        let y = (cell.1 as i64 * CELL as i64 + (i / 4) as i64).clamp(0, top);
        atlas[y as usize * atlas_width + cascade as usize * layout.tile as usize + x as usize]
    })
}

/// A cell's texels in the cells image, one per two layers (layer j in texel j / 2, channels
/// 2 (j % 2)..), from the cascade's layer bounds.
pub fn cell_texels(depths: &[f32; 16], bounds: [f32; 4], layers: u32, overlap: f32) -> Vec<[f32; 4]> {
    let edges = layer_edges(bounds, layers);
    let moments: Vec<[f32; 2]> = edges.windows(2).map(|e| cell_moments(depths, e[0], e[1], overlap)).collect();
    moments
        .chunks(2)
        .map(|pair| {
            let second = pair.get(1).copied().unwrap_or([0.0; 2]);
            [pair[0][0], pair[0][1], second[0], second[1]]
        })
        .collect()
}

/// Whether no texel of a cell warps to `w` or below, from its warps' mean and variance:
/// Cantelli's inequality bounds the share at or below `w` by v / (v + (m - w)²), and a share
/// below one texel's (1/16) is no texel.
pub fn none_at_or_below(moments: [f32; 2], w: f32, slack: Slack) -> bool {
    let d = moments[0] - w - slack.mean;
    let v = moments[1] * (1.0 + slack.variance) + slack.floor;
    d > 0.0 && (CELL_TEXELS as f32 - 1.0) * v < d * d
}

/// Whether no texel of a cell warps to `w` or above.
pub fn none_at_or_above(moments: [f32; 2], w: f32, slack: Slack) -> bool {
    let d = w - moments[0] - slack.mean;
    let v = moments[1] * (1.0 + slack.variance) + slack.floor;
    d > 0.0 && (CELL_TEXELS as f32 - 1.0) * v < d * d
}

/// The cells (first, last inclusive, per axis) holding every depth texel that PCF's kernel of
/// `radius` texels reads around map position `uv` of a `size`-texel tile (`hsm_block`); None
/// where a tap would leave the map or the kernel needs more than `MAX_CELLS` a side.
pub fn block(uv: [f32; 2], size: f32, radius: f32) -> Option<([i32; 2], [i32; 2])> {
    let reach = radius * (1.0 + 1e-5) + 1e-3;
    if uv.iter().any(|&u| u - reach / size < 0.0 || u + reach / size > 1.0) {
        return None;
    }
    let top = size as i32 - 1;
    let lo = uv.map(|u| ((u * size - 0.5 - reach).floor() as i32).clamp(0, top));
    let hi = uv.map(|u| ((u * size - 0.5 + reach).floor() as i32 + 1).clamp(0, top));
    let first = lo.map(|t| t / CELL as i32);
    let last = hi.map(|t| t / CELL as i32);
    (0..2).all(|a| last[a] - first[a] < MAX_CELLS).then_some((first, last))
}

#[cfg(test)]
mod tests {
    use crate::renderer::shadows::maps::hsm::twin::*;
    use crate::renderer::shadows::maps::twin::kernels::poisson_disc;
    use crate::renderer::shadows::maps::twin::moments::f16_round;
    use crate::rng::SplitMix64;

    /// Cells of every shape the atlas holds: one surface, two close together, an outlier, a
    /// slope, empty texels beside a caster.
    fn cells(rng: &mut SplitMix64) -> Vec<[f32; 16]> {
        let mut out = Vec::new();
        for _ in 0..4000 {
            let base = rng.range_f32(0.0, 1.0);
            let gap = 10f32.powf(rng.range_f32(-7.0, -1.0));
            let shape = rng.below(5);
            out.push(std::array::from_fn(|i| match shape {
                0 => base,
                1 => base + if i % 3 == 0 { gap } else { 0.0 },
                2 => base + if i == 7 { -gap } else { 0.0 },
                3 => base + gap * i as f32,
                _ => if i < 5 { base } else { 1.0 },
            }));
        }
        out
    }

    #[test]
    fn the_bound_settles_a_cell_only_where_every_texel_agrees() {
        let mut rng = SplitMix64(35);
        let (lo, hi, overlap) = (0.2, 0.8, 0.05);
        let (mut settled, mut tried) = (0, 0);
        for format in [MomentFormat::Fp32, MomentFormat::Fp16] {
            let slack = Slack::of(format);
            for depths in cells(&mut rng) {
                let mut m = cell_moments(&depths, lo, hi, overlap);
                if format == MomentFormat::Fp16 {
                    m = m.map(f16_round);
                }
                let warps = depths.map(|d| layer_warp(d, lo, hi, overlap));
                for _ in 0..8 {
                    // Receivers at and around the cell's own depths, where rounding decides.
                    let pick = depths[rng.below(16)];
                    let z = pick + 10f32.powf(rng.range_f32(-8.0, -1.0)) * if rng.below(2) == 0 { 1.0 } else { -1.0 };
                    let w = layer_warp(z, lo, hi, overlap);
                    tried += 1;
                    if none_at_or_below(m, w, slack) {
                        settled += 1;
                        assert!(warps.iter().all(|&x| x > w), "{format:?}: {depths:?} at {z}: a texel in front");
                        assert!(depths.iter().all(|&d| d > z), "{format:?}: {depths:?} at {z}: a texel in front");
                    }
                    if none_at_or_above(m, w, slack) {
                        settled += 1;
                        assert!(depths.iter().all(|&d| d < z), "{format:?}: {depths:?} at {z}: a texel behind");
                    }
                }
            }
        }
        // Not vacuous: a good share of receivers clear of their cells settle.
        assert!(settled * 5 > tried, "{settled} of {tried} settled");
    }

    #[test]
    fn moments_summed_about_the_mean_keep_the_variance_that_raw_moments_lose() {
        // A caster 1e-4 in front of its receiver's surface in a third of the cell, at w ~ 0.6:
        // E[w²] - E[w]² cancels to rounding noise in f32, and a bound built on it would call
        // a receiver between the two surfaces settled.
        let depths: [f32; 16] = std::array::from_fn(|i| if i % 3 == 0 { 0.6 } else { 0.6001 });
        let [mean, variance] = cell_moments(&depths, 0.0, 1.0, 0.0);
        let exact = {
            let m: f64 = depths.iter().map(|&d| d as f64).sum::<f64>() / 16.0;
            depths.iter().map(|&d| (d as f64 - m).powi(2)).sum::<f64>() / 16.0
        };
        assert!(((variance as f64) / exact - 1.0).abs() < 1e-3, "{variance} against {exact}");
        let raw = depths.iter().map(|d| d * d).sum::<f32>() / 16.0 - mean * mean;
        assert!((raw as f64 / exact - 1.0).abs() > 0.05, "raw moments kept it: {raw} against {exact}");
        // A receiver at 0.60005 (between the two) is not settled either way.
        let slack = Slack::of(MomentFormat::Fp32);
        assert!(!none_at_or_below([mean, variance], 0.60005, slack));
        assert!(!none_at_or_above([mean, variance], 0.60005, slack));
    }

    #[test]
    fn a_block_holds_every_texel_pcf_reads() {
        let disc = poisson_disc(64);
        let mut rng = SplitMix64(7);
        for _ in 0..3000 {
            let size = [64.0f32, 2048.0, 1000.0][rng.below(3)];
            let radius = rng.range_f32(0.0, 3.0);
            let uv = [rng.range_f32(0.0, 1.0), rng.range_f32(0.0, 1.0)];
            let Some((first, last)) = block(uv, size, radius) else { continue };
            let angle = rng.range_f32(0.0, std::f32::consts::TAU);
            let (c, s) = (angle.cos(), angle.sin());
            for d in disc.iter().take(16) {
                let o = [(c * d.x - s * d.y) * radius, (s * d.x + c * d.y) * radius];
                for a in 0..2 {
                    let t = (uv[a] + o[a] * (1.0 / size)) * size - 0.5;
                    for texel in [t.floor() as i32, t.floor() as i32 + 1] {
                        let texel = texel.clamp(0, size as i32 - 1);
                        let cell = texel / CELL as i32;
                        assert!(cell >= first[a] && cell <= last[a], "uv {uv:?} r {radius}: texel {texel} outside");
                    }
                }
            }
        }
        // A kernel of 1.5 texels needs at most 2 x 2 cells; one of 16, more than the lookup tests.
        assert!(block([0.5, 0.5], 2048.0, 1.5).is_some_and(|(f, l)| l[0] - f[0] <= 1 && l[1] - f[1] <= 1));
        assert!(block([0.5, 0.5], 2048.0, 16.0).is_none());
        assert!(block([0.0001, 0.5], 2048.0, 1.5).is_none(), "a tap off the map is PCF's");
    }

    #[test]
    fn cells_lie_in_the_atlas_and_indices_round_trip() {
        let l = CellLayout::new(1001, 3);
        assert_eq!((l.side, l.width), (251, 753));
        for index in [0, 1, 250, 251, 752, 753, (l.cells() - 1) as u32] {
            let (c, cell) = l.locate(index);
            assert_eq!(l.index(c, cell), index);
            assert!(c < 3 && cell.0 < l.side && cell.1 < l.side);
        }
    }
}
