//! The math of filterable shadow maps, written once in Rust and mirrored in
//! `src/renderer/shadows/maps/moments.glsl`: VSM's Chebyshev bound with a minimum variance and
//! light-bleeding reduction, EVSM's exponential warps with exponents clamped to what the
//! storage format can hold, and MSM's four-moment Hamburger reconstruction with moment bias.
//! The functions take f32 as the shaders do; `f16_round` emulates half-float storage so the
//! fp16 paths can be tested here for NaN and Inf without a GPU.

/// Largest finite half float.
pub const F16_MAX: f32 = 65504.0;

/// Rounds to the nearest half float (ties to even, overflow to infinity, subnormals kept), as
/// an RGBA16F store does.
pub fn f16_round(x: f32) -> f32 {
    if !x.is_finite() {
        return x;
    }
    let a = x.abs();
    if a >= 65520.0 {
        return f32::INFINITY.copysign(x);
    }
    if a < 6.103_515_6e-5 {
        // Subnormal halves: multiples of 2^-24.
        let q = a * 16_777_216.0;
        let r = q.round();
        let r = if (q - q.floor() - 0.5).abs() < f32::EPSILON && r % 2.0 == 1.0 { r - 1.0 } else { r };
        return (r / 16_777_216.0).copysign(x);
    }
    // 10 explicit mantissa bits: round the f32 mantissa (23 bits) to 10.
    let bits = x.to_bits();
    let drop = 13;
    let half = 1u32 << (drop - 1);
    let mask = (1u32 << drop) - 1;
    let rest = bits & mask;
    let mut kept = bits & !mask;
    if rest > half || (rest == half && (bits >> drop) & 1 == 1) {
        kept += 1 << drop;
    }
    f32::from_bits(kept)
}

/// A half float's bits to f32 (for reading fp16 images back).
pub fn f16_to_f32(h: u16) -> f32 {
    let sign = if h & 0x8000 != 0 { -1.0 } else { 1.0 };
    let exp = ((h >> 10) & 0x1F) as i32;
    let frac = (h & 0x3FF) as f32;
    match exp {
        0 => sign * frac * 2f32.powi(-24),
        31 => {
            if frac == 0.0 {
                sign * f32::INFINITY
            } else {
                f32::NAN
            }
        }
        _ => sign * (1.0 + frac / 1024.0) * 2f32.powi(exp - 15),
    }
}

/// The moments' storage precision is a scene setting (`[shadows] moment_format`).
pub use crate::scene::shadow_settings::MomentFormat;

/// `linstep(lo, hi, v)`: 0 below lo, 1 above hi, linear between.
pub fn linstep(lo: f32, hi: f32, v: f32) -> f32 {
    ((v - lo) / (hi - lo).max(1e-12)).clamp(0.0, 1.0)
}

/// Chebyshev's one-sided bound on the fraction lit at receiver depth `t`, from moments
/// (E[d], E[d²]), with the variance floored at `min_variance` and light-bleeding reduction
/// `bleed` (0: none; the bound's tail below `bleed` is cut and the rest stretched).
pub fn chebyshev(m1: f32, m2: f32, t: f32, min_variance: f32, bleed: f32) -> f32 {
    if t <= m1 {
        return 1.0;
    }
    let variance = (m2 - m1 * m1).max(min_variance);
    let d = t - m1;
    let p = variance / (variance + d * d);
    linstep(bleed, 1.0, p)
}

/// EVSM exponent limits: the second moment e^(2c) must stay finite in the format. fp32 holds
/// up to 3.4e38 (c < 44.36; 42 is the usual choice), fp16 up to 65504 (c < 5.54).
pub fn max_exponent(format: MomentFormat) -> f32 {
    match format {
        MomentFormat::Fp32 => 42.0,
        MomentFormat::Fp16 => 5.54,
    }
}

/// EVSM warps of a depth in 0..1 (remapped to -1..1): (e^(c+ d), -e^(-c- d)).
pub fn evsm_warp(depth: f32, c_pos: f32, c_neg: f32) -> (f32, f32) {
    let d = 2.0 * depth - 1.0;
    ((c_pos * d).exp(), -(-c_neg * d).exp())
}

/// EVSM4 lookup: the smaller of the two Chebyshev bounds on the warped moments
/// (pos, pos², neg, neg²). The minimum variance is scaled by each warp's slope at `t`.
pub fn evsm(m: [f32; 4], t: f32, c_pos: f32, c_neg: f32, min_variance: f32, bleed: f32) -> f32 {
    let (wp, wn) = evsm_warp(t, c_pos, c_neg);
    let dp = c_pos * wp;
    let dn = c_neg * wn;
    let p = chebyshev(m[0], m[1], wp, min_variance * dp * dp, bleed);
    let n = chebyshev(m[2], m[3], wn, min_variance * dn * dn, bleed);
    p.min(n)
}

/// MSM moments of a depth in 0..1: (d, d², d³, d⁴).
pub fn msm_moments(d: f32) -> [f32; 4] {
    let d2 = d * d;
    [d, d2, d2 * d, d2 * d2]
}

/// Hamburger four-moment shadow mapping (Peters & Klein, I3D 2015, algorithm 2): the lit
/// fraction at depth `z` is bounded below by the smallest shadow intensity any distribution
/// with the moments `b` allows. The moments are first biased towards (0.5, 0.5, 0.5, 0.5) by
/// `alpha`, which keeps the Hankel matrix positive definite (and absorbs quantisation).
/// Mirrors `msm_hamburger` in `src/renderer/shadows/maps/moments.glsl`.
pub fn msm_hamburger(moments: [f32; 4], z: f32, alpha: f32) -> f32 {
    let b: [f32; 4] = std::array::from_fn(|k| moments[k] * (1.0 - alpha) + 0.5 * alpha);
    // Cholesky factorisation of the Hankel matrix [[1, b0, b1], [b0, b1, b2], [b1, b2, b3]].
    let l32_d22 = -b[0] * b[1] + b[2];
    let d22 = -b[0] * b[0] + b[1];
    let squared_depth_variance = -b[1] * b[1] + b[3];
    let d33_d22 = squared_depth_variance * d22 - l32_d22 * l32_d22;
    if d22 <= 0.0 || d33_d22 <= 0.0 {
        // Degenerate moments: one depth, so compare with it.
        return if z <= b[0] { 1.0 } else { 0.0 };
    }
    let inv_d22 = 1.0 / d22;
    let l32 = l32_d22 * inv_d22;
    // Solve B c = (1, z, z²) by forward substitution, scaling and back substitution.
    let mut c = [1.0, z, z * z];
    c[1] -= b[0];
    c[2] -= b[1] + l32 * c[1];
    c[1] *= inv_d22;
    c[2] *= d22 / d33_d22;
    c[1] -= l32 * c[2];
    c[0] -= c[1] * b[0] + c[2] * b[1];
    // The other two support points: roots of c0 + c1 x + c2 x².
    let p = c[1] / c[2];
    let q = c[0] / c[2];
    let r = (p * p * 0.25 - q).max(0.0).sqrt();
    let (z1, z2) = (-p * 0.5 - r, -p * 0.5 + r);
    let (s0, s1, s2, s3) = if z2 < z {
        (z1, z, 1.0, 1.0)
    } else if z1 < z {
        (z, z1, 0.0, 1.0)
    } else {
        (0.0, 0.0, 0.0, 0.0)
    };
    let quotient = (s0 * z2 - b[0] * (s0 + z2) + b[1]) / ((z2 - s1) * (z - z1));
    let intensity = s2 + s3 * quotient;
    let lit = 1.0 - intensity.clamp(0.0, 1.0);
    if lit.is_finite() {
        lit
    } else {
        // 0/0 where the support points coincide: the receiver sits on the occluder.
        if z <= b[0] {
            1.0
        } else {
            0.0
        }
    }
}

/// Default moment bias for MSM per storage format.
pub fn msm_bias(format: MomentFormat) -> f32 {
    match format {
        MomentFormat::Fp32 => 3e-6,
        // Raw moments in half floats (no optimised quantisation) need a larger bias to stay
        // positive definite: the tests sweep 3e-7..3e-3 and take the smallest that holds.
        MomentFormat::Fp16 => 1e-3,
    }
}

#[cfg(test)]
mod tests {
    use crate::renderer::shadows::maps::twin::moments::*;

    #[test]
    fn half_bits_decode() {
        assert_eq!(f16_to_f32(0x3C00), 1.0);
        assert_eq!(f16_to_f32(0x7BFF), 65504.0);
        assert_eq!(f16_to_f32(0xC000), -2.0);
        assert!(f16_to_f32(0x7C00).is_infinite());
    }

    #[test]
    fn half_rounding_matches_known_values() {
        assert_eq!(f16_round(1.0), 1.0);
        assert_eq!(f16_round(65504.0), 65504.0);
        assert!(f16_round(70000.0).is_infinite());
        assert_eq!(f16_round(1.0 + 1.0 / 2048.0), 1.0); // ties to even
        assert_eq!(f16_round(1.0 + 3.0 / 2048.0), 1.0 + 2.0 / 1024.0);
        // Subnormals: multiples of 2^-24.
        assert_eq!(f16_round(3.0 * 2f32.powi(-24)), 3.0 * 2f32.powi(-24));
        assert_eq!(f16_round(2.4 * 2f32.powi(-24)), 2.0 * 2f32.powi(-24));
    }

    #[test]
    fn chebyshev_is_lit_in_front_and_falls_behind_a_single_occluder() {
        let (d, var) = (0.4f32, 1e-6f32);
        let (m1, m2) = (d, d * d + var);
        assert_eq!(chebyshev(m1, m2, 0.3, 1e-7, 0.0), 1.0);
        assert!(chebyshev(m1, m2, 0.5, 1e-7, 0.0) < 0.01);
        // Light-bleeding reduction cuts the tail.
        assert_eq!(chebyshev(m1, m2, 0.41, 1e-7, 0.5), linstep(0.5, 1.0, var / (var + 0.01f32.powi(2))));
    }

    #[test]
    fn evsm_exponents_keep_moments_finite_in_their_format_and_overflow_past_the_limit() {
        for (format, round) in [(MomentFormat::Fp32, (|x| x) as fn(f32) -> f32), (MomentFormat::Fp16, f16_round)] {
            let c = max_exponent(format);
            for depth in [0.0, 0.5, 1.0] {
                let (p, n) = evsm_warp(depth, c, c);
                for v in [p, p * p, n, n * n] {
                    assert!(round(v).is_finite(), "{format:?} depth {depth}: {v}");
                }
            }
            // 10% past the limit the second moment overflows the format.
            let (p, _) = evsm_warp(1.0, c * 1.1, c);
            assert!(!round(p * p).is_finite(), "{format:?}: {}", p * p);
        }
    }

    #[test]
    fn evsm_and_msm_sweeps_never_give_nan_or_inf() {
        for format in [MomentFormat::Fp32, MomentFormat::Fp16] {
            let round = |x: f32| if format == MomentFormat::Fp16 { f16_round(x) } else { x };
            let c = max_exponent(format);
            for i in 0..=40 {
                for j in 0..=40 {
                    let (occ, t) = (i as f32 / 40.0, j as f32 / 40.0);
                    // A filtered mix of an occluder at `occ` and one at 1.
                    let (p1, n1) = evsm_warp(occ, c, c);
                    let (p2, n2) = evsm_warp(1.0, c, c);
                    let m = [0.5 * (p1 + p2), 0.5 * (p1 * p1 + p2 * p2), 0.5 * (n1 + n2), 0.5 * (n1 * n1 + n2 * n2)]
                        .map(round);
                    let v = evsm(m, t, c, c, 1e-5, 0.2);
                    assert!(v.is_finite() && (0.0..=1.0).contains(&v), "EVSM {format:?} {occ} {t}: {v}");
                    for alpha in [3e-7, 3e-6, 3e-5] {
                        let (a, b) = (msm_moments(occ), msm_moments(1.0));
                        let mix: [f32; 4] = std::array::from_fn(|k| round(0.5 * (a[k] + b[k])));
                        let v = msm_hamburger(mix, t, alpha);
                        assert!(v.is_finite() && (0.0..=1.0).contains(&v), "MSM {format:?} {occ} {t} {alpha}: {v}");
                    }
                }
            }
        }
    }

    #[test]
    fn msm_lights_in_front_and_shadows_behind_one_occluder() {
        let m = msm_moments(0.4);
        assert!(msm_hamburger(m, 0.3, 3e-6) > 0.99);
        assert!(msm_hamburger(m, 0.6, 3e-6) < 0.05);
        // Half covered at 0.4, half at 1.0: a receiver at 0.7 sees about half the light.
        let (a, b) = (msm_moments(0.4), msm_moments(1.0));
        let mix: [f32; 4] = std::array::from_fn(|k| 0.5 * (a[k] + b[k]));
        let v = msm_hamburger(mix, 0.7, 3e-6);
        assert!((0.35..=0.65).contains(&v), "{v}");
    }
}
