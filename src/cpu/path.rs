//! The light truth: an unbiased Monte Carlo path tracer over the CPU twin's BVH, for the sky
//! light and bounce light the GPU techniques approximate. The same scene, camera and units as
//! the twin's frame:
//! - the sun by next-event estimation at every vertex (`shading::sun_term`), its visibility a
//!   shadow ray: to the centre (`--sun point`) or to one uniform point of the disc per vertex
//!   (`--sun disc`, an unbiased estimate of the disc's visible fraction);
//! - the sky model's radiance as the environment for rays that leave the scene upwards; rays
//!   that leave below the horizon see nothing, as the SH sky light counts no ground beyond the
//!   scene's own (the ground is geometry: a Lambertian receiver and sender like any other);
//! - diffuse interreflection with cosine-weighted directions, unlimited by default, ended by
//!   Russian roulette after three bounces (unbiased), or capped at `max_bounces`.
//!
//! Each pixel has its own seeded stream, so a render is deterministic whatever the threads.
//! The estimate's standard error is reported per pixel and over the image.

use glam::Vec3;
use rayon::prelude::*;

use crate::cpu::{CpuRenderer, SurfaceSample};
use crate::interrupt;
use crate::profile::Profiler;
use crate::raycast::Footprint;
use crate::renderer::frame::images::FrameImages;
use crate::renderer::shadows::truth::{concentric_disc, facing_visibility, ray_offset, SplitMix64, SunSampling};
use crate::scene::{Aov, Scene};
use crate::shading;
use crate::sky::colour;

/// What the path tracer does.
#[derive(Debug, Clone, Copy)]
pub struct PathSettings {
    pub samples_per_pixel: u32,
    /// Diffuse interreflections: light that reached another surface first. 0 is direct light
    /// (sun and sky) only; None: unlimited, ended by Russian roulette.
    pub max_bounces: Option<u32>,
    pub seed: u64,
    pub sun: SunSampling,
}

impl Default for PathSettings {
    fn default() -> Self {
        PathSettings { samples_per_pixel: 64, max_bounces: None, seed: 1, sun: SunSampling::Point }
    }
}

/// The estimate's own noise: the standard error of each pixel's luminance (its samples'
/// standard deviation over √N), and over the image.
#[derive(Debug, Clone, Default)]
pub struct PathNoise {
    pub per_pixel: Vec<f32>,
    /// Root mean square of the per-pixel standard errors.
    pub rms: f64,
    /// `rms` over the mean luminance of the image.
    pub relative: f64,
}

/// Luminance of linear sRGB (`sky::colour::luminance`).
fn luminance(c: Vec3) -> f64 {
    colour::luminance(c.as_dvec3())
}

/// A direction about `n` with density cos θ / π.
fn cosine_direction(n: Vec3, rng: &mut SplitMix64) -> Vec3 {
    let (x, y) = concentric_disc(rng.next_f32(), rng.next_f32());
    let z = (1.0 - x * x - y * y).max(0.0).sqrt();
    let helper = if n.x.abs() < 0.9 { Vec3::X } else { Vec3::Y };
    let u = n.cross(helper).normalize();
    let v = n.cross(u);
    (u * x + v * y + n * z).normalize()
}

struct Tracer<'a> {
    cpu: &'a CpuRenderer,
    scene: &'a Scene,
    settings: PathSettings,
    to_sun: Vec3,
    sun_up: bool,
    /// The sun disc's basis scaled by tan(angular radius).
    disc: (Vec3, Vec3),
}

impl<'a> Tracer<'a> {
    fn new(cpu: &'a CpuRenderer, scene: &'a Scene, settings: PathSettings) -> Self {
        let l = &scene.lighting;
        let to_sun = l.sun_direction.0;
        let radius = (0.5 * l.sun_angular_diameter_deg).to_radians().tan() as f32;
        let helper = if to_sun.y.abs() < 0.9 { Vec3::Y } else { Vec3::X };
        let u = to_sun.cross(helper).normalize();
        let v = to_sun.cross(u);
        Tracer { cpu, scene, settings, to_sun, sun_up: l.sun_above_horizon(), disc: (u * radius, v * radius) }
    }

    fn offset_origin(s: &SurfaceSample) -> Vec3 {
        s.position + s.geometric_normal * ray_offset(s.position, s.ray_length, s.triangle_extent)
    }

    /// The sun's reflected radiance at a surface, one shadow ray.
    fn direct_sun(&self, s: &SurfaceSample, rng: &mut SplitMix64) -> Vec3 {
        let facing = facing_visibility(true, s.geometric_normal, self.to_sun, self.sun_up);
        if facing == 0.0 {
            return Vec3::ZERO;
        }
        let visibility = if !s.receives {
            facing
        } else {
            let dir = match self.settings.sun {
                SunSampling::Point => self.to_sun,
                SunSampling::Disc { .. } => {
                    let (x, y) = concentric_disc(rng.next_f32(), rng.next_f32());
                    (self.to_sun + self.disc.0 * x + self.disc.1 * y).normalize()
                }
            };
            if self.cpu.occluded(Self::offset_origin(s), dir, f32::INFINITY) {
                0.0
            } else {
                1.0
            }
        };
        let l = &self.scene.lighting;
        shading::sun_term(s.albedo, s.normal, self.to_sun, l.sun_colour, visibility)
    }

    /// Radiance of the sky model for a ray leaving the scene (nothing below the horizon).
    fn environment(&self, dir: Vec3) -> Vec3 {
        let l = &self.scene.lighting;
        let enu = l.scene_to_enu(dir);
        if enu.z <= 0.0 {
            return Vec3::ZERO;
        }
        l.sky.radiance(enu).as_vec3()
    }

    /// One path's estimate of the radiance leaving `first` towards the camera.
    fn radiance(&self, first: &SurfaceSample, rng: &mut SplitMix64) -> Vec3 {
        let mut s = *first;
        let mut throughput = Vec3::ONE;
        let mut sum = Vec3::ZERO;
        let mut bounce = 0u32;
        loop {
            // What the surface emits is light like the sun's: counted at every vertex.
            sum += throughput * (self.direct_sun(&s, rng) + s.emission);
            let dir = cosine_direction(s.normal, rng);
            // A shading normal that leans past the face can pick a direction into the surface.
            if dir.dot(s.geometric_normal) <= 0.0 {
                break;
            }
            throughput *= s.albedo;
            let next = self.cpu.surface(self.scene, Self::offset_origin(&s), dir, 0.0, Footprint::Point);
            if !next.hit {
                // The sky is a light source: reaching it is direct light, counted at every
                // vertex, bounce cap or not.
                sum += throughput * self.environment(dir);
                break;
            }
            if self.settings.max_bounces.is_some_and(|k| bounce >= k) {
                break;
            }
            bounce += 1;
            s = next;
            if bounce >= 3 && self.settings.max_bounces.is_none() {
                let p = throughput.max_element().clamp(0.05, 0.95);
                if rng.next_f32() >= p {
                    break;
                }
                throughput /= p;
            }
        }
        sum
    }
}

impl CpuRenderer {
    /// Renders the scene with path-traced light: the HDR image is the estimate's mean, the
    /// AOVs those of the twin's frame (visibility: the point or disc shadow truth).
    /// `progress` is told of each finished row; with Ctrl-C the remaining rows are skipped
    /// and None comes back.
    pub fn path_trace(
        &self,
        scene: &Scene,
        aovs: &[Aov],
        settings: PathSettings,
        progress: &(dyn Fn() + Sync),
        profiler: &mut Profiler,
    ) -> Option<(FrameImages, PathNoise)> {
        let mut frame = self.render_with(scene, aovs, settings.sun, profiler);
        let (w, h) = (scene.camera.width, scene.camera.height);
        let n = settings.samples_per_pixel.max(1);
        let tracer = Tracer::new(self, scene, settings);
        let sky_seen: Vec<[f32; 4]> = frame.hdr.clone();
        let rows: Vec<Vec<(Vec3, f32)>> = profiler.cpu("cpu path tracing", |_| {
            (0..h)
                .into_par_iter()
                .map(|y| {
                    if interrupt::requested() {
                        return Vec::new();
                    }
                    let row = (0..w).map(|x| self.pixel(&tracer, scene, x, y, n, &sky_seen)).collect();
                    progress();
                    row
                })
                .collect()
        });
        if interrupt::requested() || rows.iter().any(|r| r.len() != w as usize) {
            return None;
        }
        let exposure = scene.lighting.exposure_scale;
        let mut noise = PathNoise::default();
        let (mut sq, mut lum) = (0.0f64, 0.0f64);
        for (k, (c, se)) in rows.iter().flatten().enumerate() {
            frame.hdr[k] = c.extend(1.0).to_array();
            let [r, g, b] = shading::tonemap(*c, exposure);
            frame.ldr[k] = [r, g, b, 255];
            noise.per_pixel.push(*se);
            sq += (*se as f64).powi(2);
            lum += luminance(*c);
        }
        let count = noise.per_pixel.len().max(1) as f64;
        noise.rms = (sq / count).sqrt();
        noise.relative = noise.rms / (lum / count).max(1e-12);
        Some((frame, noise))
    }

    /// One pixel's mean radiance over `n` paths and the standard error of its luminance.
    fn pixel(&self, tracer: &Tracer, scene: &Scene, x: u32, y: u32, n: u32, sky_seen: &[[f32; 4]]) -> (Vec3, f32) {
        let i = (y * scene.camera.width + x) as usize;
        let first = self.sample(scene, x, y);
        if !first.hit {
            // The sky seen directly: the twin's deterministic value, no noise.
            let p = sky_seen[i];
            return (Vec3::new(p[0], p[1], p[2]), 0.0);
        }
        let seed = tracer.settings.seed;
        let mut rng =
            SplitMix64((i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ seed.wrapping_mul(0xD1B5_4A32_D192_ED03));
        let (mut sum, mut sum_y, mut sum_y2) = (Vec3::ZERO, 0.0f64, 0.0f64);
        for _ in 0..n {
            let l = tracer.radiance(&first, &mut rng);
            sum += l;
            let y = luminance(l);
            sum_y += y;
            sum_y2 += y * y;
        }
        let nf = n as f64;
        let mean_y = sum_y / nf;
        let variance = if n > 1 { ((sum_y2 - nf * mean_y * mean_y) / (nf - 1.0)).max(0.0) } else { 0.0 };
        (sum / n as f32, (variance / nf).sqrt() as f32)
    }
}
