//! Tap patterns and light samples: the Poisson disc PCF and PCSS rotate per pixel, and the
//! two sample sets of soft projection shadows over the sun's disc.

use glam::Vec2;

/// `n` points of a Poisson disc of unit radius (dart throwing with a shrinking minimum
/// distance, from a fixed seed: the same set on every run and on both backends).
pub fn poisson_disc(n: usize) -> Vec<Vec2> {
    let mut state = 0x2545_F491_4F6C_DD1Du64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 40) as f32 / (1u64 << 24) as f32
    };
    let mut points: Vec<Vec2> = Vec::with_capacity(n);
    let mut min_dist = 2.0 / (n as f32).sqrt();
    while points.len() < n {
        let mut placed = false;
        for _ in 0..200 {
            let p = Vec2::new(2.0 * next() - 1.0, 2.0 * next() - 1.0);
            if p.length() <= 1.0 && points.iter().all(|q| q.distance(p) >= min_dist) {
                points.push(p);
                placed = true;
                break;
            }
        }
        if !placed {
            min_dist *= 0.9;
        }
    }
    points
}

/// 360 light positions spread evenly over the unit disc: a sunflower (Vogel) spiral, r =
/// sqrt((i + 1/2) / n), turned by the golden angle each step.
pub fn uniform_disc(n: usize) -> Vec<Vec2> {
    let golden = std::f32::consts::PI * (3.0 - 5f32.sqrt());
    (0..n)
        .map(|i| {
            let r = ((i as f32 + 0.5) / n as f32).sqrt();
            let t = i as f32 * golden;
            Vec2::new(r * t.cos(), r * t.sin())
        })
        .collect()
}

/// The seed research's geometric progression: ring k = 0..7 at radius (k + 1) / 8 of the disc
/// with 2^k positions, 1 + 2 + ... + 128 = 255 in all.
pub fn geometric_rings() -> Vec<Vec2> {
    let mut out = Vec::with_capacity(255);
    for k in 0..8u32 {
        let count = 1u32 << k;
        let r = (k + 1) as f32 / 8.0;
        for i in 0..count {
            let t = std::f32::consts::TAU * (i as f32 + 0.5 * (k % 2) as f32) / count as f32;
            out.push(Vec2::new(r * t.cos(), r * t.sin()));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use crate::renderer::shadows::maps::twin::kernels::*;

    #[test]
    fn sample_sets_have_their_sizes_and_stay_in_the_disc() {
        assert_eq!(geometric_rings().len(), 255);
        assert_eq!(uniform_disc(360).len(), 360);
        let p = poisson_disc(64);
        assert_eq!(p.len(), 64);
        for q in p.iter().chain(&uniform_disc(360)).chain(&geometric_rings()) {
            assert!(q.length() <= 1.0 + 1e-6);
        }
        // Uniform: a quarter of the samples within radius 1/2 (equal area).
        let inner = uniform_disc(360).iter().filter(|q| q.length() < 0.5).count();
        assert!((inner as f64 / 360.0 - 0.25).abs() < 0.01);
    }
}
