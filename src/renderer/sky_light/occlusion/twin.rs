//! Sky occlusion: per receiver element side, which of its rays see the sky, and its sky
//! irradiance under the frame's sky from them.
//!
//! The rays ω_j (j < N) are cosine-distributed about the side's normal, stratified in cos² θ
//! with a golden-ratio azimuth lattice per element. Two bits per ray (`visibility`), from the
//! geometry alone, so they are traced once and kept while the sun and the sky change: ray j
//! sees the sky (it leaves above the horizon and meets no triangle), or it meets a surface
//! (with radiosity, below the horizon too: the ground sends bounce light there). Each frame the
//! irradiance comes from those bits and the sky model's radiance L along each ray:
//!
//! - `occluded`: the visible share of the sky over the rays, times the open sky's exact
//!   irradiance (SH9, Funk-Hecke: what `unoccluded` gives), per channel:
//!
//!     E = (Σ_k Â_l Y_k(n) L_k) · Σ_{j sees the sky} L(ω_j) / Σ_{j above the horizon} L(ω_j);
//!
//!   an open side gets exactly `unoccluded`'s light and a closed one none. The share is
//!   weighted by the sky's own radiance, not its 9 coefficients: SH9 smooths the sky across the
//!   horizon, so a wall that sees only the sky near the horizon (the back wall of an open box)
//!   got a share 17% too small from SH-weighted rays, and subtracting the blocked rays' SH sky
//!   from the open sky (the estimator before that) left +60% on the walls inside the box.
//! - radiosity (`sky_light::radiosity`): the Monte Carlo estimate over the same rays, and the
//!   fraction of them that meet a surface,
//!
//!     E = (π / N) Σ_{j sees the sky} L(ω_j),   H = (1 / N) #{j meets a surface},
//!
//!   so that the gather's bounce G = H · mean B over the link rays that meet a surface splits
//!   each ray's light between sky and bounce as the rays do: a side's radiance is a mean of
//!   what it sees, never more than the brightest of it (in a white furnace exactly the sky's).
//!   Sky and bounce from different rays (the 128 occlusion rays' sky, the 16 link rays' mean B)
//!   made the inside of a white box 23% brighter than the sky. The link rays only say which
//!   surfaces are met; how much of the view they fill comes from the finer ray set.
//!
//! Shading normals: the rays spread about the side's shading normal (an imported smooth mesh
//! interpolates its vertex normals), and a ray at or below the side's geometric normal goes
//! into the surface: it sees no sky and meets no surface, it brings nothing, as the path tracer
//! ends a path that turns into its surface. So no light comes through a surface, and the
//! twins and the path tracer lose the same light to a normal that leans past its face.
//!
//! `occlusion.comp` (the bits) and `element_irradiance.comp` (E) are the GPU twins and mirror
//! `ray_direction`, `visibility` and `irradiance` here line for line (f32 throughout; the sky
//! model is evaluated in f64 here, f32 there).

use glam::{DVec3, Vec3};
use rayon::prelude::*;

use crate::renderer::sky_light::twin::bvh::Bvh;
use crate::renderer::sky_light::twin::elements::{face_normal, SkyElement};
use crate::sky::sh;

/// Coefficients of the sky's SH.
pub const COEFFICIENTS: usize = 9;

/// Rays per visibility word: a side's ray j is bit j % 32 of its words j / 32.
pub const RAYS_PER_WORD: u32 = 32;

/// Words of one bit per ray for `rays` rays.
pub fn words_per_bit(rays: u32) -> usize {
    rays.div_ceil(RAYS_PER_WORD) as usize
}

/// Visibility words per element side for `rays` rays: the sky bits, then the surface bits.
pub fn words_per_side(rays: u32) -> usize {
    2 * words_per_bit(rays)
}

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

/// An element side: the ray origin and its normal (`side` 1: the element facing the other way).
pub fn side_of(e: &SkyElement, side: u32) -> (Vec3, Vec3) {
    let sign = if side == 0 { 1.0 } else { -1.0 };
    let n = Vec3::new(e.normal[0], e.normal[1], e.normal[2]) * sign;
    let p = Vec3::new(e.position[0], e.position[1], e.position[2]);
    (p + n * e.position[3], n)
}

/// The geometric normal of an element side: a ray at or below it goes into the surface, and
/// brings nothing (the path tracer ends such a path too; `sky_light::twin::elements::pack_face`).
pub fn side_face(e: &SkyElement, side: u32) -> Vec3 {
    face_normal(e) * if side == 0 { 1.0 } else { -1.0 }
}

/// Which of one element side's rays see the sky and which meet a surface
/// (`words_per_side(rays)` words: the sky bits, then the surface bits), and how many rays above
/// the horizon were blocked. Ray j of side k is `ray_direction(n, k, j, rays)`. Rays below the
/// horizon see no sky; they are traced for the surfaces they meet only with `below`.
pub fn visibility(
    occluder: &impl Occluder,
    e: &SkyElement,
    index: u32,
    side: u32,
    rays: u32,
    frame: EnuFrame,
    below: bool,
) -> (Vec<u32>, u32) {
    let (origin, n) = side_of(e, side);
    let face = side_face(e, side);
    let w = words_per_bit(rays);
    let mut words = vec![0u32; 2 * w];
    let mut blocked = 0u32;
    for j in 0..rays {
        let dir = ray_direction(n, index, j, rays);
        let above = frame.to_enu(dir).z > 0.0;
        // Into the surface (a shading normal leaning past the face): neither sky nor surface.
        if (!above && !below) || dir.dot(face) <= 0.0 {
            continue;
        }
        let (word, bit) = ((j / RAYS_PER_WORD) as usize, 1 << (j % RAYS_PER_WORD));
        if occluder.blocks(origin, dir) {
            blocked += u32::from(above);
            words[w + word] |= bit;
        } else if above {
            words[word] |= bit;
        }
    }
    (words, blocked)
}

/// The visibility of every element, front sides then back sides: `2 · elements.len()` ×
/// `words_per_side(rays)` words.
pub fn visibilities(
    occluder: &impl Occluder,
    elements: &[SkyElement],
    rays: u32,
    frame: EnuFrame,
    below: bool,
) -> Vec<u32> {
    let count = elements.len() as u32;
    (0..2 * count)
        .into_par_iter()
        .flat_map_iter(|k| {
            let (side, index) = (k / count.max(1), k % count.max(1));
            visibility(occluder, &elements[index as usize], k, side, rays, frame, below).0
        })
        .collect()
}

/// How a side's irradiance is estimated from its rays (the module's comment).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Estimator {
    /// `occluded`: the open sky's SH irradiance times the visible share of the rays' sky.
    VisibleShare,
    /// Radiosity: π/N times the sky radiance of the rays that see it.
    MonteCarlo,
}

/// One side's sky irradiance (per channel) from its visibility words, and the fraction of its
/// rays that meet a surface. Ray j goes along `ray_direction(n, k, j, rays)`; `sky` is the sky
/// model's radiance for an east-north-up direction.
#[allow(clippy::too_many_arguments)]
pub fn irradiance(
    n: Vec3,
    k: u32,
    rays: u32,
    frame: EnuFrame,
    sky_sh: &[DVec3; 9],
    sky: &impl Fn(Vec3) -> Vec3,
    words: &[u32],
    estimator: Estimator,
) -> (Vec3, f32) {
    let w = words_per_bit(rays);
    let bit = |word: usize, j: u32| words[word + (j / RAYS_PER_WORD) as usize] & (1 << (j % RAYS_PER_WORD)) != 0;
    let (mut seen, mut above, mut hits) = (Vec3::ZERO, Vec3::ZERO, 0u32);
    for j in 0..rays {
        hits += u32::from(bit(w, j));
        let enu = frame.to_enu(ray_direction(n, k, j, rays));
        if enu.z <= 0.0 {
            continue;
        }
        let l = sky(enu);
        above += l;
        if bit(0, j) {
            seen += l;
        }
    }
    let hit_fraction = hits as f32 / rays as f32;
    let e = match estimator {
        Estimator::MonteCarlo => seen * (std::f32::consts::PI / rays as f32),
        Estimator::VisibleShare => {
            let y = basis(frame.to_enu(n));
            let mut open = Vec3::ZERO;
            for c in 0..COEFFICIENTS {
                open += sky_sh[c].as_vec3() * (COSINE_LOBE[c] * y[c]);
            }
            let share = |s: f32, a: f32| if a > 0.0 { (s / a).clamp(0.0, 1.0) } else { 0.0 };
            open.max(Vec3::ZERO) * Vec3::new(share(seen.x, above.x), share(seen.y, above.y), share(seen.z, above.z))
        }
    };
    (e, hit_fraction)
}
