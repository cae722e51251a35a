//! Bounce light by radiosity over the sky light's elements, gathered (Jacobi): each element
//! side k has R links, the surfaces its cosine-distributed rays first meet (the Monte Carlo
//! form factors with visibility, traced once while the geometry stays), and each iteration
//!
//!   G_k = H_k · mean B(hit_kj) over the links that meet a surface,   B_k = ρ_k (S_k + G_k),
//!
//! with S_k the element's direct light (the sun through its shadow ray, the occluded sky), H_k
//! the fraction of its occlusion rays that meet a surface (`occlusion::twin`: the sky in S and
//! the share the bounce fills come from the same rays) and B(hit) interpolated over the hit's
//! element cell. B and G are radiances in the renderer's unit. With ρ ≤ 1 and some rays
//! escaping, the iteration contracts: the residual max|ΔB| falls geometrically (in the
//! maximum norm) and B stays below the sources'. `src/renderer/sky_light/radiosity/*.comp` are
//! the GPU twins and mirror `links`, `sources` and `gather` (f32 throughout).

use glam::Vec3;
use rayon::prelude::*;

use crate::renderer::sky_light::occlusion::twin::{self as occlusion, hash, ray_direction};
use crate::renderer::sky_light::twin::bvh::{Bvh, CASTS};
use crate::renderer::sky_light::twin::elements::{self, SkyElements};
use crate::sky::colour;

/// Where a link's ray first met a surface: triangle + 1 (0: it escaped to the sky), the
/// barycentrics of the triangle's corners 1 and 2 (f32 bits), 1 where it met the back.
/// Mirrors `RadiosityLink` in the shaders (16 bytes).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, bytemuck::Pod, bytemuck::Zeroable, PartialEq, Eq)]
pub struct Link {
    pub triangle: u32,
    pub u: u32,
    pub v: u32,
    pub back: u32,
}

/// Ray queries the links and sources need.
pub trait Tracer: Sync {
    /// The first surface along the ray: (triangle, u, v, back).
    fn closest(&self, origin: Vec3, dir: Vec3) -> Option<(u32, f32, f32, bool)>;
    /// Whether something that casts shadows lies along the ray.
    fn shadowed(&self, origin: Vec3, dir: Vec3) -> bool;
}

/// The sky light's own BVH, walked as the GPU walks it (`bvh.glsl`): the twin's links and shadow
/// rays meet what the GPU's do.
impl Tracer for Bvh {
    fn closest(&self, origin: Vec3, dir: Vec3) -> Option<(u32, f32, f32, bool)> {
        let (k, _) = Bvh::closest(self, origin, dir)?;
        let (u, v) = self.barycentric(k, origin, dir);
        let t = &self.triangles[k];
        let corner = |c: [f32; 4]| Vec3::new(c[0], c[1], c[2]);
        let face = (corner(t.v1) - corner(t.v0)).cross(corner(t.v2) - corner(t.v0));
        Some((self.ids[k] & !CASTS, u, v, face.dot(dir) > 0.0))
    }
    fn shadowed(&self, origin: Vec3, dir: Vec3) -> bool {
        self.occluded_by(origin, dir, 0.0, f32::INFINITY, true)
    }
}

/// The seed of element side k's link rays: apart from its occlusion rays'.
pub fn link_seed(k: u32) -> u32 {
    hash(k ^ 0x5bd1_e995)
}

/// Element side k's ray origin and normal (the back sides follow the front ones).
fn side_normal(e: &SkyElements, k: usize) -> (Vec3, Vec3) {
    let count = e.count();
    occlusion::side_of(&e.elements[k % count], (k / count) as u32)
}

/// R links per element side, front sides then back sides.
pub fn links(tracer: &impl Tracer, e: &SkyElements, rays: u32) -> Vec<Link> {
    (0..2 * e.count())
        .into_par_iter()
        .flat_map_iter(|k| {
            let (origin, n) = side_normal(e, k);
            let count = e.count();
            let face = occlusion::side_face(&e.elements[k % count], (k / count) as u32);
            (0..rays).map(move |j| {
                let dir = ray_direction(n, link_seed(k as u32), j, rays);
                // Into its own surface: it meets nothing (`sky_light::occlusion::twin`).
                if dir.dot(face) <= 0.0 {
                    return Link::default();
                }
                match tracer.closest(origin, dir) {
                    Some((t, u, v, back)) => {
                        Link { triangle: t + 1, u: u.to_bits(), v: v.to_bits(), back: back as u32 }
                    }
                    None => Link::default(),
                }
            })
        })
        .collect()
}

/// Each element side's direct light S_k (radiance before the albedo): the sun
/// (`sun_colour` · cos · visibility, a shadow ray where the object receives shadows) plus the
/// occluded sky irradiance / π.
pub fn sources(
    tracer: &impl Tracer,
    e: &SkyElements,
    sky_irradiance: &[Vec3],
    to_sun: Vec3,
    sun_colour: Vec3,
    sun_up: bool,
) -> Vec<Vec3> {
    let count = e.count();
    (0..2 * count)
        .into_par_iter()
        .map(|k| {
            let (origin, n) = side_normal(e, k);
            let cos = n.dot(to_sun);
            let receives = e.materials[k % count][3] > 0.5;
            let lit = sun_up && cos > 0.0 && !(receives && tracer.shadowed(origin, to_sun));
            let sun = if lit { sun_colour * cos } else { Vec3::ZERO };
            sun + sky_irradiance[k] / std::f32::consts::PI
        })
        .collect()
}

/// B at a link's hit, interpolated over its element cell (0 for an escaped ray).
pub fn at_link(link: &Link, e: &SkyElements, corners: &[u32], b: &[Vec3]) -> Vec3 {
    if link.triangle == 0 {
        return Vec3::ZERO;
    }
    let t = (link.triangle - 1) as usize;
    let c = [corners[3 * t], corners[3 * t + 1], corners[3 * t + 2]];
    let (cell, w) = elements::cell(f32::from_bits(link.u), f32::from_bits(link.v), e.grids[t], c);
    let side = if link.back != 0 { e.count() } else { 0 };
    cell.iter().zip(w).map(|(&i, w)| b[side + i as usize] * w).sum()
}

/// The links a solve gathers through, and how much of each side's view they stand for.
pub struct Solved<'a> {
    pub links: &'a [Link],
    /// Links per element side.
    pub rays: u32,
    /// Per element side: the fraction of its occlusion rays that meet a surface.
    pub hit_fraction: &'a [f32],
}

/// One Jacobi iteration: the new B and G from the old B, and this iteration's residual
/// max|ΔB| and total max|B'| (luminance) over the sides that gather. The maximum, not the sum:
/// Jacobi contracts in the maximum norm (each side's row sums to at most ρ ≤ 1), so the
/// residual never grows, and one bright sky-lit expanse (a 20 km ground, converged after one
/// gather) cannot outweigh a box whose walls still exchange light. With `flags`
/// (`sky_light::radiosity::culling::twin`) only the sides with a flag gather; the others keep
/// their direct light (B = ρS) and no bounce.
pub fn gather(
    solved: &Solved,
    e: &SkyElements,
    corners: &[u32],
    sources: &[Vec3],
    b: &[Vec3],
    flags: Option<&[u32]>,
) -> (Vec<Vec3>, Vec<Vec3>, f64, f64) {
    let count = e.count();
    let r = solved.rays as usize;
    let (b_new, g): (Vec<Vec3>, Vec<Vec3>) = (0..2 * count)
        .into_par_iter()
        .map(|k| {
            let m = e.materials[k % count];
            let albedo = Vec3::new(m[0], m[1], m[2]);
            if !gathers(flags, k) {
                return (albedo * sources[k], Vec3::ZERO);
            }
            let (mut sum, mut hits) = (Vec3::ZERO, 0u32);
            for l in solved.links[k * r..(k + 1) * r].iter().filter(|l| l.triangle != 0) {
                sum += at_link(l, e, corners, b);
                hits += 1;
            }
            let g = if hits > 0 { sum * (solved.hit_fraction[k] / hits as f32) } else { Vec3::ZERO };
            (albedo * (sources[k] + g), g)
        })
        .unzip();
    let (residual, total) = (0..2 * count)
        .into_par_iter()
        .filter(|&k| gathers(flags, k))
        .map(|k| (luminance((b_new[k] - b[k]).abs()), luminance(b_new[k].abs())))
        .reduce(|| (0.0, 0.0), |a, b| (a.0.max(b.0), a.1.max(b.1)));
    (b_new, g, residual, total)
}

fn gathers(flags: Option<&[u32]>, k: usize) -> bool {
    flags.is_none_or(|f| f[k] != 0)
}

fn luminance(c: Vec3) -> f64 {
    colour::luminance(c.as_dvec3())
}

/// How long a solve runs: at most `max_iterations` gathers, stopping after the first whose
/// change max|ΔB| is at most `tolerance` · max|B| (0: never early).
#[derive(Debug, Clone, Copy)]
pub struct SolveSettings {
    pub max_iterations: u32,
    pub tolerance: f64,
}

impl SolveSettings {
    pub fn converged(&self, residual: f64, total: f64) -> bool {
        residual <= self.tolerance * total
    }
}

/// The solve: B from `start` (zero for a fresh solve; the last solution for a warm restart
/// after the sun or sky changed), Jacobi gathers until converged; the residual and total of
/// each.
pub struct Solution {
    pub b: Vec<Vec3>,
    /// The bounce radiance arriving at each element side (what shading interpolates).
    pub g: Vec<Vec3>,
    pub residuals: Vec<f64>,
    pub totals: Vec<f64>,
    pub converged: bool,
}

pub fn solve(
    solved: &Solved,
    e: &SkyElements,
    corners: &[u32],
    sources: &[Vec3],
    flags: Option<&[u32]>,
    start: Option<Vec<Vec3>>,
    settings: SolveSettings,
) -> Solution {
    let count = e.count();
    let mut b = start.unwrap_or_else(|| vec![Vec3::ZERO; 2 * count]);
    let mut g = vec![Vec3::ZERO; 2 * count];
    // Culled sides hold their direct light from the start (as the GPU's compaction writes it).
    for k in (0..2 * count).filter(|&k| !gathers(flags, k)) {
        let m = e.materials[k % count];
        b[k] = Vec3::new(m[0], m[1], m[2]) * sources[k];
    }
    let mut out =
        Solution { b: Vec::new(), g: Vec::new(), residuals: Vec::new(), totals: Vec::new(), converged: false };
    for _ in 0..settings.max_iterations {
        let (b_new, g_new, r, t) = gather(solved, e, corners, sources, &b, flags);
        b = b_new;
        g = g_new;
        out.residuals.push(r);
        out.totals.push(t);
        if settings.converged(r, t) {
            out.converged = true;
            break;
        }
    }
    out.b = b;
    out.g = g;
    out
}
