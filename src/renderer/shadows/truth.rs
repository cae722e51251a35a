//! The shadow truth: the visibility of the sun from each visible surface point, by shadow rays
//! through the CPU twin's BVH. Every shadow technique is measured against it.
//!
//! Conventions (the README states them beside the AOV table):
//! - a surface whose geometric normal, on the side the camera sees, has a dot product ≤ 0 with
//!   the sun direction faces away from the sun: visibility 0 (`facing_visibility`);
//! - pixels that see the sky have visibility 1;
//! - only objects that cast shadows occlude; every triangle, and the ground, occludes from both
//!   sides; a surface of an object that does not receive shadows keeps its facing test only;
//! - a shadow ray starts `ray_offset` above the surface along its geometric normal.
//!
//! With `[shadows] technique = "none"` the twin mirrors the GPU: the facing test only.

use glam::Vec3;

use crate::raycast::{SceneRays, SurfaceSample};
use crate::scene;
use crate::scene::Scene;

/// How the sun is sampled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SunSampling {
    /// One ray towards the sun's centre: hard shadows.
    #[default]
    Point,
    /// The sun as a uniform disc of its angular diameter, `strata`² stratified rays jittered
    /// by a generator seeded with `seed` and the pixel (deterministic).
    Disc { strata: u32, seed: u64 },
}

/// Strata per side for `--sun disc`: 16 x 16 = 256 rays. Stratified, the estimate of a
/// straight penumbra edge has a standard error near 0.5 / 256^(3/4) = 0.008; `tests/shadows/truth.rs`
/// measures the RMS difference between two seeds over a penumbra (0.008, so 0.006 per
/// estimate) and holds it below 0.02: far below the 0.5 threshold and the 5% tolerances the
/// shadow tests use.
pub const DISC_STRATA: u32 = 16;

/// The sun-facing test; mirrors `facing_visibility` in `src/renderer/shadows/facing.glsl` operation
/// for operation so both backends take the same branch on the same f32 inputs.
pub fn facing_visibility(hit: bool, geometric_normal: Vec3, to_sun: Vec3, sun_up: bool) -> f32 {
    if !hit {
        return 1.0;
    }
    if !sun_up {
        return 0.0;
    }
    let g = geometric_normal;
    let d = g.x * to_sun.x + g.y * to_sun.y + g.z * to_sun.z;
    if d > 0.0 {
        1.0
    } else {
        0.0
    }
}

/// The shadow-ray origin offset along the geometric normal: 5e-7 of the largest of the point's
/// distance from the origin, the primary ray's length and the hit triangle's longest edge.
/// Those bound the f32 error of the hit point and of the triangle's plane (a few ulps each, 40
/// at most), so the ray never re-hits its own triangle; and being local, the offset stays
/// sub-millimetre near a small caster however large the rest of the scene (a scene-wide
/// measure put 17 cm under a crate beside a 12 km ground and shortened its shadow).
pub fn ray_offset(p: Vec3, ray_length: f32, triangle_extent: f32) -> f32 {
    5e-7 * p.abs().max_element().max(ray_length).max(triangle_extent).max(1.0)
}

pub struct ShadowTracer<'a> {
    cpu: &'a SceneRays,
    to_sun: Vec3,
    sun_up: bool,
    /// Orthonormal basis of the plane perpendicular to the sun, scaled by tan(angular radius).
    disc_u: Vec3,
    disc_v: Vec3,
    sampling: SunSampling,
    /// False when the scene's shadow technique is "none": the twin of `visibility-facing`.
    occlusion: bool,
}

impl<'a> ShadowTracer<'a> {
    pub fn new(cpu: &'a SceneRays, scene: &Scene, sampling: SunSampling) -> Self {
        let to_sun = scene.lighting.sun_direction.0;
        let radius = (0.5 * scene.lighting.sun_angular_diameter_deg).to_radians().tan() as f32;
        let helper = if to_sun.y.abs() < 0.9 { Vec3::Y } else { Vec3::X };
        let u = to_sun.cross(helper).normalize();
        let v = to_sun.cross(u);
        Self {
            cpu,
            to_sun,
            sun_up: scene.lighting.sun_above_horizon(),
            disc_u: u * radius,
            disc_v: v * radius,
            sampling,
            occlusion: scene.file.shadows.technique != scene::ShadowTechnique::None,
        }
    }

    /// Visibility of the sun from the surface a primary ray found. `pixel` seeds the disc's jitter.
    pub fn visibility(&self, s: &SurfaceSample, pixel: u64) -> f32 {
        let facing = facing_visibility(s.hit, s.geometric_normal, self.to_sun, self.sun_up);
        if facing == 0.0 || !s.hit || !s.receives || !self.occlusion {
            // A surface facing away (or the sun down), the sky, one that receives no shadows,
            // or a scene that asks for no shadows.
            return facing;
        }
        let origin = s.position + s.geometric_normal * ray_offset(s.position, s.ray_length, s.triangle_extent);
        match self.sampling {
            SunSampling::Point => {
                if self.cpu.occluded(origin, self.to_sun, f32::INFINITY) {
                    0.0
                } else {
                    1.0
                }
            }
            SunSampling::Disc { strata, seed } => {
                let n = strata.max(1);
                let mut rng =
                    SplitMix64(pixel.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ seed.wrapping_mul(0xD1B5_4A32_D192_ED03));
                let mut lit = 0u32;
                for i in 0..n * n {
                    let (sx, sy) = ((i % n) as f32, (i / n) as f32);
                    let a = (sx + rng.next_f32()) / n as f32;
                    let b = (sy + rng.next_f32()) / n as f32;
                    let (x, y) = concentric_disc(a, b);
                    let dir = (self.to_sun + self.disc_u * x + self.disc_v * y).normalize();
                    if !self.cpu.occluded(origin, dir, f32::INFINITY) {
                        lit += 1;
                    }
                }
                lit as f32 / (n * n) as f32
            }
        }
    }
}

/// Shirley & Chiu's concentric map of the unit square onto the unit disc: equal areas, little
/// distortion, so square strata stay compact on the disc.
pub fn concentric_disc(a: f32, b: f32) -> (f32, f32) {
    let (x, y) = (2.0 * a - 1.0, 2.0 * b - 1.0);
    if x == 0.0 && y == 0.0 {
        return (0.0, 0.0);
    }
    let quarter = std::f32::consts::FRAC_PI_4;
    let (r, phi) = if x.abs() > y.abs() { (x, quarter * (y / x)) } else { (y, 2.0 * quarter - quarter * (x / y)) };
    (r * phi.cos(), r * phi.sin())
}

/// A small deterministic generator (SplitMix64): per-pixel streams for the Monte Carlo truths.
pub(crate) struct SplitMix64(pub(crate) u64);

impl SplitMix64 {
    pub(crate) fn next_f32(&mut self) -> f32 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 40) as f32 / (1u64 << 24) as f32
    }
}

#[cfg(test)]
mod tests {
    use crate::renderer::shadows::truth::*;

    #[test]
    fn concentric_map_stays_in_the_disc_and_covers_it_evenly() {
        let n = 64;
        let mut inner = 0;
        for i in 0..n * n {
            let (x, y) =
                concentric_disc((i % n) as f32 / n as f32 + 0.5 / n as f32, (i / n) as f32 / n as f32 + 0.5 / n as f32);
            assert!(x * x + y * y <= 1.0 + 1e-6);
            if x * x + y * y < 0.25 {
                inner += 1;
            }
        }
        // Equal area: a quarter of the samples fall within radius 0.5.
        let f = inner as f64 / (n * n) as f64;
        assert!((f - 0.25).abs() < 0.01, "{f}");
    }

    #[test]
    fn facing_is_zero_in_the_face_plane_and_behind_it() {
        assert_eq!(facing_visibility(true, Vec3::Y, Vec3::X, true), 0.0);
        assert_eq!(facing_visibility(true, Vec3::Y, -Vec3::Y, true), 0.0);
        assert_eq!(facing_visibility(true, Vec3::Y, Vec3::new(0.0, 1e-6, 1.0).normalize(), true), 1.0);
        assert_eq!(facing_visibility(true, Vec3::X, Vec3::X, false), 0.0);
        assert_eq!(facing_visibility(false, Vec3::ZERO, Vec3::Y, true), 1.0);
    }
}
