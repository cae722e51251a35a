//! Sky occlusion: per receiver element, the transfer vector of its visible sky onto the 9 SH
//! coefficients (precomputed radiance transfer, Sloan et al. 2002, with diffuse reflection):
//!
//!   T_k = ∫ Y_k(ω) V(ω) max(n·ω, 0) dω,   E = max(Σ_k T_k L_k, 0),
//!
//! with V = 0 where a ray from the element towards the sky above the horizon meets any
//! triangle. T depends on the geometry
//! alone, so it is computed once and reused while the sun and sky change; E follows the sky's
//! SH (L_k) every frame. The estimate subtracts the blocked rays from the exact unoccluded
//! transfer (Funk-Hecke: Â_l Y_k(n)), a control variate that leaves an open element exactly as
//! `unoccluded` lights it:
//!
//!   T_k ≈ Â_l Y_k(n) - (π / N) Σ_{blocked j} Y_k(ω_j),   ω_j cosine-distributed about n.
//!
//! `src/renderer/sky_light/occlusion/occlusion.comp` is the GPU twin and mirrors `ray_direction` and
//! `transfer` here line for line (f32 throughout).

use glam::{DVec3, Vec3};
use rayon::prelude::*;

use crate::renderer::sky_light::twin::bvh::Bvh;
use crate::renderer::sky_light::twin::elements::SkyElement;
use crate::sky::sh;

/// Coefficients per element.
pub const COEFFICIENTS: usize = 9;

/// The golden ratio's fractional part: the azimuth of ray j advances by it (a rank-1 lattice
/// with the stratified cos² θ, as a Fibonacci sphere does).
const GOLDEN: f32 = 0.618_034;

/// The real SH basis (`sky::sh::basis`) rounded to f32, as the shader evaluates it.
pub fn basis(d: Vec3) -> [f32; 9] {
    sh::basis(d.as_dvec3()).map(|y| y as f32)
}

/// Â_l of the clamped cosine per coefficient.
const COSINE_LOBE: [f32; 9] = {
    const PI: f32 = std::f32::consts::PI;
    let (a0, a1, a2) = (PI, 2.0 * PI / 3.0, PI / 4.0);
    [a0, a1, a1, a1, a2, a2, a2, a2, a2]
};

/// A 32-bit integer hash (PCG's output permutation): the element's azimuth offset.
pub fn hash(mut x: u32) -> u32 {
    x = x.wrapping_mul(747_796_405).wrapping_add(2_891_336_453);
    let word = ((x >> ((x >> 28) + 4)) ^ x).wrapping_mul(277_803_737);
    (word >> 22) ^ word
}

/// Orthonormal tangents of a unit normal.
pub fn tangents(n: Vec3) -> (Vec3, Vec3) {
    let helper = if n.x.abs() < 0.9 { Vec3::X } else { Vec3::Y };
    let t = n.cross(helper).normalize();
    (t, n.cross(t))
}

/// Ray j of `rays` from an element with this normal and index: cosine-distributed about n,
/// stratified in cos² θ, the azimuth a golden-ratio lattice offset per element.
pub fn ray_direction(n: Vec3, element: u32, j: u32, rays: u32) -> Vec3 {
    let u1 = (j as f32 + 0.5) / rays as f32;
    let offset = hash(element) as f32 * (1.0 / 4_294_967_296.0);
    let u2 = (j as f32 * GOLDEN + offset).fract();
    let r = u1.sqrt();
    let phi = std::f32::consts::TAU * u2;
    let (t, b) = tangents(n);
    (t * (r * phi.cos()) + b * (r * phi.sin()) + n * (1.0 - u1).max(0.0).sqrt()).normalize()
}

/// Scene space to the SH's east-north-up frame.
#[derive(Debug, Clone, Copy)]
pub struct EnuFrame {
    pub east: Vec3,
    pub north: Vec3,
}

impl EnuFrame {
    pub fn to_enu(&self, v: Vec3) -> Vec3 {
        Vec3::new(v.dot(self.east), v.dot(self.north), v.y)
    }
}

/// Whether a ray (origin, unit direction) from an element meets any triangle.
pub trait Occluder: Sync {
    fn blocks(&self, origin: Vec3, dir: Vec3) -> bool;
}

impl Occluder for Bvh {
    fn blocks(&self, origin: Vec3, dir: Vec3) -> bool {
        self.occluded(origin, dir, 0.0, f32::INFINITY)
    }
}

/// The transfer of one element (`side` 1: the element facing the other way), and how many
/// of its rays were blocked.
pub fn transfer(
    occluder: &impl Occluder,
    e: &SkyElement,
    index: u32,
    side: u32,
    rays: u32,
    frame: EnuFrame,
) -> ([f32; 9], u32) {
    let sign = if side == 0 { 1.0 } else { -1.0 };
    let n = Vec3::new(e.normal[0], e.normal[1], e.normal[2]) * sign;
    let p = Vec3::new(e.position[0], e.position[1], e.position[2]);
    let origin = p + n * e.position[3];
    let y = basis(frame.to_enu(n));
    let mut t: [f32; 9] = std::array::from_fn(|k| COSINE_LOBE[k] * y[k]);
    let mut blocked = 0u32;
    let weight = std::f32::consts::PI / rays as f32;
    for j in 0..rays {
        let dir = ray_direction(n, index, j, rays);
        let enu = frame.to_enu(dir);
        // Only sky above the horizon can be blocked. Below it the sky sends nothing, and what
        // the 9 coefficients hold there is the above-horizon sky smoothed across the horizon:
        // removing it would darken every wall by the part of the sky SH9 moved below.
        if enu.z > 0.0 && occluder.blocks(origin, dir) {
            blocked += 1;
            let yj = basis(enu);
            for k in 0..COEFFICIENTS {
                t[k] -= weight * yj[k];
            }
        }
    }
    (t, blocked)
}

/// Transfers of every element, front sides then back sides: `2 · elements.len()` × 9.
pub fn transfers(occluder: &impl Occluder, elements: &[SkyElement], rays: u32, frame: EnuFrame) -> Vec<[f32; 9]> {
    let count = elements.len() as u32;
    (0..2 * count)
        .into_par_iter()
        .map(|k| {
            let (side, index) = (k / count.max(1), k % count.max(1));
            transfer(occluder, &elements[index as usize], k, side, rays, frame).0
        })
        .collect()
}

/// E = max(Σ T_k L_k, 0) per channel, from the sky's SH (east-north-up). Mirrors
/// `src/renderer/sky_light/occlusion/element_irradiance.comp`.
pub fn irradiance(t: &[f32; 9], sky_sh: &[DVec3; 9]) -> Vec3 {
    let mut e = Vec3::ZERO;
    for k in 0..COEFFICIENTS {
        e += sky_sh[k].as_vec3() * t[k];
    }
    e.max(Vec3::ZERO)
}
