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

#[cfg(test)]
mod tests {
    use super::*;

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
}
