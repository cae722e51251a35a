//! Hours of direct sun per receiver over an interval, device-free: the rule that says when a
//! receiver sees the sun (`visible`, which `sun_visibility.comp` mirrors), the sun's positions
//! over the interval (`clock`), the receivers (`receivers`), and the study (`study`): the
//! sun sampled at a step, and every flip of visibility between two steps refined by
//! bisection, so that the hours are exact to the refinement and not to the step. The study
//! asks a `SunVisibility` for its answers: the CPU twin here (`CpuSunVisibility`), the GPU in
//! `renderer::sun_hours`.

pub mod clock;
pub mod light;
pub mod plan;
pub mod receivers;
pub mod study;

use bytemuck::{Pod, Zeroable};
use glam::Vec3;
use rayon::prelude::*;

use crate::renderer::sky_light::twin::bvh::Bvh;
use crate::renderer::sky_light::twin::elements::origin_offset;

/// Mirrors `Receiver` in `src/renderer/sun_hours/sun_visibility.comp`: a point (w: the ray
/// origin's offset along the normal) and the unit normal of the surface it lies on.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct Receiver {
    pub position: [f32; 4],
    pub normal: [f32; 4],
}

impl Receiver {
    pub fn new(position: Vec3, normal: Vec3) -> Self {
        Receiver {
            position: position.extend(origin_offset(position)).to_array(),
            normal: normal.normalize_or(Vec3::Y).extend(0.0).to_array(),
        }
    }

    pub fn point(&self) -> Vec3 {
        Vec3::from_slice(&self.position[..3])
    }

    pub fn normal(&self) -> Vec3 {
        Vec3::from_slice(&self.normal[..3])
    }
}

/// The sun at one instant as the visibility test takes it: the scene-space unit direction
/// towards its centre (apparent, refracted), w 1 when that centre is above the horizon.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct SunSample {
    pub direction: [f32; 4],
}

impl SunSample {
    pub fn above(&self) -> bool {
        self.direction[3] > 0.5
    }

    pub fn dir(&self) -> Vec3 {
        Vec3::from_slice(&self.direction[..3])
    }
}

/// One receiver at one instant (refinement asks each receiver about its own instant). Mirrors
/// `SunQuery` in `sun_visibility.comp`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct SunQuery {
    pub sun: SunSample,
    /// x: the receiver's index.
    pub receiver: [u32; 4],
}

/// Whether `r` sees the sun's centre: above the horizon, in front of its surface, and no
/// shadow caster on the ray towards it. `sun_visibility.comp` is written the same way.
pub fn visible(bvh: &Bvh, r: &Receiver, sun: &SunSample) -> bool {
    if !sun.above() {
        return false;
    }
    let (n, s) = (r.normal(), sun.dir());
    if n.dot(s) <= 0.0 {
        return false;
    }
    let origin = r.point() + n * r.position[3];
    !bvh.occluded_by(origin, s, 0.0, f32::INFINITY, true)
}

/// Answers the study's questions about a fixed set of receivers.
pub trait SunVisibility {
    type Error;
    fn receiver_count(&self) -> usize;
    /// Every receiver against every sun: bit `s % 32` of word `r * words + s / 32` is set when
    /// receiver r sees sun s, with `words = suns.len().div_ceil(32)`.
    fn grid(&mut self, suns: &[SunSample]) -> Result<Vec<u32>, Self::Error>;
    /// One answer per query, 1 where its receiver sees its sun.
    fn queries(&mut self, queries: &[SunQuery]) -> Result<Vec<u32>, Self::Error>;
}

/// The CPU twin: the flat BVH the GPU traverses, traversed the same way.
pub struct CpuSunVisibility<'a> {
    pub bvh: &'a Bvh,
    pub receivers: &'a [Receiver],
}

impl SunVisibility for CpuSunVisibility<'_> {
    type Error = std::convert::Infallible;

    fn receiver_count(&self) -> usize {
        self.receivers.len()
    }

    fn grid(&mut self, suns: &[SunSample]) -> Result<Vec<u32>, Self::Error> {
        let words = suns.len().div_ceil(32);
        let mut bits = vec![0u32; self.receivers.len() * words];
        bits.par_chunks_mut(words.max(1)).zip(self.receivers.par_iter()).for_each(|(row, r)| {
            for (s, sun) in suns.iter().enumerate() {
                if visible(self.bvh, r, sun) {
                    row[s / 32] |= 1 << (s % 32);
                }
            }
        });
        Ok(bits)
    }

    fn queries(&mut self, queries: &[SunQuery]) -> Result<Vec<u32>, Self::Error> {
        Ok(queries
            .par_iter()
            .map(|q| {
                let r = &self.receivers[q.receiver[0] as usize];
                visible(self.bvh, r, &q.sun) as u32
            })
            .collect())
    }
}
