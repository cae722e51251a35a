//! CPU twin of HSM's cells (`hsm/cells.comp`, `hsm/cells.glsl`) and of the test its lookup
//! makes (`hsm/settle.glsl`): where the cells are, their moments in the shader's order of
//! operations, which cells PCF's kernel reads, and Cantelli's bound on the heights above a
//! receiver plane, with the rounding slack that makes it a proof.

/// What HSM counted (read back for `Captures::shadow_statistics`): the lookups its moments
/// settled lit and settled shadowed, the pixels left to PCF's pass (those the cells could not
/// settle, and those in a cascade's blend band, which takes two lookups), and the cells made.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct HsmStatistics {
    pub settled_lit: u64,
    pub settled_shadowed: u64,
    pub by_pcf: u64,
    /// Cells the receivers marked (moments made).
    pub cells: u64,
}

impl HsmStatistics {
    /// The share of the pixels with a lookup that the moments answered.
    pub fn settled_share(&self) -> f64 {
        let all = self.settled_lit + self.settled_shadowed + self.by_pcf;
        (self.settled_lit + self.settled_shadowed) as f64 / all.max(1) as f64
    }

    /// One line: what the moments settled, what PCF decided, the cells made.
    pub fn describe(&self) -> String {
        format!(
            "the cells' moments settled {:.1}% of {} receiver pixels ({} lit, {} shadowed), PCF the other {} (shadow edges, cascade blend bands); moments in {} cells",
            100.0 * self.settled_share(),
            self.settled_lit + self.settled_shadowed + self.by_pcf,
            self.settled_lit,
            self.settled_shadowed,
            self.by_pcf,
            self.cells
        )
    }
}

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

/// What rounding may move a lookup's heights by, so that the bound stays a proof (the
/// constants of `hsm/cells.glsl`): the mean of 16 depths in [0, 1] summed in f32 is off by at
/// most 15 roundings (1.8e-6), and the plane's depth at the cell's centre and PCF's taps' depths
/// along it, computed in other orders, by a rounding or two each; the variance, built from
/// three terms that can cancel, by a few roundings of the largest (2.4e-6 relative).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Slack {
    pub mean: f32,
    pub variance: f32,
    pub floor: f32,
}

pub const SLACK: Slack = Slack { mean: 4e-6, variance: 1e-5, floor: 1e-12 };
/// The variance of a texel's offset from its cell's centre on one axis (-1.5..1.5).
pub const OFFSET_VARIANCE: f32 = 1.25;

/// A cell's moments in `cells.comp`'s order: the mean of its depths, then about the mean their
/// variance and their covariances with the texel's offset along u (x) and v (y).
pub fn cell_moments(depths: &[f32; CELL_TEXELS]) -> [f32; 4] {
    let mut sum = 0.0f32;
    for &d in depths {
        sum += d;
    }
    let mean = sum / CELL_TEXELS as f32;
    let (mut spread, mut along_u, mut along_v) = (0.0f32, 0.0f32, 0.0f32);
    for (i, &d) in depths.iter().enumerate() {
        let e = d - mean;
        spread += e * e;
        along_u += e * ((i % 4) as f32 - 1.5);
        along_v += e * ((i / 4) as f32 - 1.5);
    }
    let n = CELL_TEXELS as f32;
    [mean, spread / n, along_u / n, along_v / n]
}

/// The 16 depths of a cell from a depth atlas (`atlas_width` wide, row-major), clamped to its
/// cascade's tile as `cells.comp` clamps.
pub fn cell_depths(
    atlas: &[f32],
    atlas_width: usize,
    layout: &CellLayout,
    cascade: u32,
    cell: (u32, u32),
) -> [f32; 16] {
    let top = layout.tile as i64 - 1;
    std::array::from_fn(|i| {
        let x = (cell.0 as i64 * CELL as i64 + (i % 4) as i64).min(top);
        let y = (cell.1 as i64 * CELL as i64 + (i / 4) as i64).min(top);
        atlas[y as usize * atlas_width + cascade as usize * layout.tile as usize + x as usize]
    })
}

/// The mean and variance (with its slack) of a cell's heights above a plane whose depth at the
/// cell's centre is `at` and whose gradient per texel is `grad` (`hsm_heights`).
pub fn heights(m: [f32; 4], at: f32, grad: [f32; 2], slack: Slack) -> [f32; 2] {
    let mean = m[0] - at;
    let cross = 2.0 * (grad[0] * m[2] + grad[1] * m[3]);
    let along = OFFSET_VARIANCE * (grad[0] * grad[0] + grad[1] * grad[1]);
    let variance = (m[1] - cross + along).max(0.0);
    let extra = slack.variance * (m[1] + cross.abs() + along) + slack.floor;
    [mean, variance + extra]
}

/// Whether every height exceeds `margin`: Cantelli's inequality bounds the share at or below
/// by v / (v + (m - margin)²), and a share below one texel's (1/16) is no texel.
pub fn all_above(h: [f32; 2], margin: f32, slack: Slack) -> bool {
    let d = h[0] - margin - slack.mean;
    d > 0.0 && (CELL_TEXELS as f32 - 1.0) * h[1] < d * d
}

/// Whether every height lies below `-margin`.
pub fn all_below(h: [f32; 2], margin: f32, slack: Slack) -> bool {
    let d = -margin - h[0] - slack.mean;
    d > 0.0 && (CELL_TEXELS as f32 - 1.0) * h[1] < d * d
}

/// The cells (first, last inclusive, per axis) holding every depth texel that PCF's kernel of
/// `radius` texels reads around map position `uv` of a `size`-texel tile (`hsm_block`); None
/// where a tap would leave the map, the kernel needs more than `MAX_CELLS` a side, or a cell
/// would overhang the tile.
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
    // A cell overhanging the tile's edge holds clamped texels.
    let whole = (0..2).all(|a| last[a] * CELL as i32 + CELL as i32 - 1 < size as i32);
    (whole && (0..2).all(|a| last[a] - first[a] < MAX_CELLS)).then_some((first, last))
}

#[cfg(test)]
mod tests {
    use crate::renderer::shadows::maps::hsm::twin::*;
    use crate::renderer::shadows::maps::twin::kernels::poisson_disc;
    use crate::rng::SplitMix64;

    /// Cells of every shape the atlas holds, on a plane of random slope: one surface, two close
    /// together, an outlier, a step, empty texels beside a caster.
    fn cells(rng: &mut SplitMix64) -> Vec<([f32; 16], [f32; 2])> {
        let mut out = Vec::new();
        for _ in 0..4000 {
            let base = rng.range_f32(0.05, 0.95);
            let slope = [rng.range_f32(-1e-3, 1e-3), rng.range_f32(-1e-3, 1e-3)];
            let gap = 10f32.powf(rng.range_f32(-7.0, -1.0));
            let shape = rng.below(5);
            let depths = std::array::from_fn(|i| {
                let plane = base + slope[0] * ((i % 4) as f32 - 1.5) + slope[1] * ((i / 4) as f32 - 1.5);
                match shape {
                    0 => plane,
                    1 => plane + if i % 3 == 0 { gap } else { 0.0 },
                    2 => plane + if i == 7 { -gap } else { 0.0 },
                    3 => plane + if i % 4 >= 2 { gap } else { 0.0 },
                    _ => {
                        if i < 5 {
                            plane
                        } else {
                            1.0
                        }
                    }
                }
            });
            out.push((depths, slope));
        }
        out
    }

    #[test]
    fn the_bound_settles_a_cell_only_where_every_texel_clears_the_plane() {
        let mut rng = SplitMix64(35);
        let (mut settled, mut tried) = (0, 0);
        for (depths, slope) in cells(&mut rng) {
            let m = cell_moments(&depths);
            for _ in 0..8 {
                // Receiver planes through and around the cell's own depths, where rounding
                // decides: the cell's slope or another, shifted by a little or a lot.
                let grad =
                    if rng.below(2) == 0 { slope } else { [rng.range_f32(-1e-3, 1e-3), rng.range_f32(-1e-3, 1e-3)] };
                let shift = 10f32.powf(rng.range_f32(-8.0, -1.0)) * if rng.below(2) == 0 { 1.0 } else { -1.0 };
                let at = depths[rng.below(16)] + shift;
                let margin = grad[0].abs() + grad[1].abs();
                let exact: Vec<f64> = (0..16)
                    .map(|i| {
                        let plane = at as f64
                            + grad[0] as f64 * ((i % 4) as f64 - 1.5)
                            + grad[1] as f64 * ((i / 4) as f64 - 1.5);
                        depths[i] as f64 - plane
                    })
                    .collect();
                let h = heights(m, at, grad, SLACK);
                tried += 1;
                if all_above(h, margin, SLACK) {
                    settled += 1;
                    assert!(exact.iter().all(|&e| e > margin as f64), "{depths:?} above {at} {grad:?}: {exact:?}");
                }
                if all_below(h, margin, SLACK) {
                    settled += 1;
                    assert!(exact.iter().all(|&e| e < -margin as f64), "{depths:?} below {at} {grad:?}: {exact:?}");
                }
            }
        }
        // Not vacuous: a good share of planes clear of their cells settle.
        assert!(settled * 5 > tried, "{settled} of {tried} settled");
    }

    #[test]
    fn a_sloped_surface_settles_against_its_own_plane_and_not_against_a_flat_one() {
        // Ground rising 1e-4 a texel along u, seen from its own plane 1.2e-4 in front (a bias):
        // every texel clears it by more than the plane's rise over a texel, and it settles. A
        // flat plane at the same centre depth has the cell's lowest texels 3e-5 in front.
        let slope = [1e-4f32, 0.0];
        let depths: [f32; 16] = std::array::from_fn(|i| 0.5 + slope[0] * ((i % 4) as f32 - 1.5));
        let m = cell_moments(&depths);
        assert!(all_above(heights(m, 0.5 - 1.2e-4, slope, SLACK), slope[0], SLACK));
        assert!(!all_above(heights(m, 0.5 - 1.2e-4, [0.0, 0.0], SLACK), 0.0, SLACK));
        // A caster 1e-4 in front of its receiver's surface in a third of the cell, at depth
        // ~0.6: E[d²] - E[d]² cancels to rounding noise in f32; the sums about the mean keep it,
        // and a plane between the two surfaces is settled neither way.
        let depths: [f32; 16] = std::array::from_fn(|i| if i % 3 == 0 { 0.6 } else { 0.6001 });
        let m = cell_moments(&depths);
        let exact = {
            let mean: f64 = depths.iter().map(|&d| d as f64).sum::<f64>() / 16.0;
            depths.iter().map(|&d| (d as f64 - mean).powi(2)).sum::<f64>() / 16.0
        };
        assert!(((m[1] as f64) / exact - 1.0).abs() < 1e-3, "{} against {exact}", m[1]);
        let raw = depths.iter().map(|d| d * d).sum::<f32>() / 16.0 - m[0] * m[0];
        assert!((raw as f64 / exact - 1.0).abs() > 0.05, "raw moments kept it: {raw} against {exact}");
        let h = heights(m, 0.60005, [0.0, 0.0], SLACK);
        assert!(!all_above(h, 0.0, SLACK) && !all_below(h, 0.0, SLACK));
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
                        // And the tap lies within a texel of that texel's centre.
                        let centre = texel as f32 + 0.5;
                        assert!((t + 0.5 - centre).abs() <= 1.0 + 1e-3, "tap {t} far from texel {texel}");
                    }
                }
            }
        }
        // A kernel of 1.5 texels needs at most 2 x 2 cells; one of 16, more than the lookup tests.
        assert!(block([0.5, 0.5], 2048.0, 1.5).is_some_and(|(f, l)| l[0] - f[0] <= 1 && l[1] - f[1] <= 1));
        assert!(block([0.5, 0.5], 2048.0, 16.0).is_none());
        assert!(block([0.0001, 0.5], 2048.0, 1.5).is_none(), "a tap off the map is PCF's");
        assert!(block([0.9995, 0.5], 1002.0, 1.5).is_none(), "the overhanging cell is PCF's");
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
