//! Bounce light by radiosity over the sky light's elements, gathered (Jacobi): each element
//! side k has R links, the surfaces its cosine-distributed rays first meet (the Monte Carlo
//! form factors with visibility, traced once while the geometry stays), and each iteration
//!
//!   G_k = (1/R) Σ_j B(hit_kj),   B_k = ρ_k (S_k + G_k),
//!
//! with S_k the element's direct light (the sun through its shadow ray, the occluded sky) and
//! B(hit) interpolated over the hit's element cell. B and G are radiances in the renderer's
//! unit. With ρ ≤ 1 and some rays escaping, the iteration contracts: the residual Σ|ΔB| falls
//! geometrically and B stays below the sources'. `shaders/sky_light/radiosity_*.comp` are
//! the GPU twins and mirror `links`, `sources` and `gather` (f32 throughout).

use glam::Vec3;
use rayon::prelude::*;

use super::elements::{self, SkyElements};
use super::occlusion::{hash, ray_direction};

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

/// The seed of element side k's link rays: apart from its occlusion rays'.
pub fn link_seed(k: u32) -> u32 {
    hash(k ^ 0x5bd1_e995)
}

fn side_normal(e: &SkyElements, k: usize) -> (Vec3, Vec3) {
    let count = e.count();
    let el = &e.elements[k % count];
    let sign = if k < count { 1.0 } else { -1.0 };
    let n = Vec3::new(el.normal[0], el.normal[1], el.normal[2]) * sign;
    let p = Vec3::new(el.position[0], el.position[1], el.position[2]);
    (p + n * el.position[3], n)
}

/// R links per element side, front sides then back sides.
pub fn links(tracer: &impl Tracer, e: &SkyElements, rays: u32) -> Vec<Link> {
    (0..2 * e.count())
        .into_par_iter()
        .flat_map_iter(|k| {
            let (origin, n) = side_normal(e, k);
            (0..rays).map(move |j| {
                let dir = ray_direction(n, link_seed(k as u32), j, rays);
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

/// One Jacobi iteration: the new B and G from the old B, and the residual Σ|ΔB| (luminance).
pub fn gather(
    links: &[Link],
    rays: u32,
    e: &SkyElements,
    corners: &[u32],
    sources: &[Vec3],
    b: &[Vec3],
) -> (Vec<Vec3>, Vec<Vec3>, f64) {
    let count = e.count();
    let r = rays as usize;
    let (b_new, g): (Vec<Vec3>, Vec<Vec3>) = (0..2 * count)
        .into_par_iter()
        .map(|k| {
            let sum: Vec3 = links[k * r..(k + 1) * r].iter().map(|l| at_link(l, e, corners, b)).sum();
            let g = sum / rays as f32;
            let m = e.materials[k % count];
            (Vec3::new(m[0], m[1], m[2]) * (sources[k] + g), g)
        })
        .unzip();
    let residual = b_new.iter().zip(b).map(|(n, o)| luminance((*n - *o).abs())).sum();
    (b_new, g, residual)
}

fn luminance(c: Vec3) -> f64 {
    crate::sky::colour::luminance(c.as_dvec3())
}

/// The solve: B from zero, `iterations` Jacobi steps; the residual after each.
pub struct Solution {
    pub b: Vec<Vec3>,
    /// The bounce radiance arriving at each element side (what shading interpolates).
    pub g: Vec<Vec3>,
    pub residuals: Vec<f64>,
}

pub fn solve(
    links: &[Link],
    rays: u32,
    e: &SkyElements,
    corners: &[u32],
    sources: &[Vec3],
    iterations: u32,
) -> Solution {
    let mut b = vec![Vec3::ZERO; 2 * e.count()];
    let mut g = b.clone();
    let mut residuals = Vec::new();
    for _ in 0..iterations {
        let (b_new, g_new, r) = gather(links, rays, e, corners, sources, &b);
        b = b_new;
        g = g_new;
        residuals.push(r);
    }
    Solution { b, g, residuals }
}
