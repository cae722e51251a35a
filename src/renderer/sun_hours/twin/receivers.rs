//! The receivers of a study, in one list the visibility test runs over:
//! - probes the scene names (`[sun_hours] probes`);
//! - the sky light's receiver elements, both sides of every surface (`sky_light::twin::elements`:
//!   the scene's surfaces at `[sky_light] patch_size_m`);
//! - a square grid on the ground (y = 0), for the top-down map and the areas' checks;
//! - the surface each pixel of the scene's camera sees, for the image of hours.

use std::ops::Range;

use glam::{DVec2, Vec3};
use rayon::prelude::*;

use crate::raycast::{Footprint, SceneRays};
use crate::renderer::sky_light::twin::sky_geometry;
use crate::renderer::sun_hours::twin::Receiver;
use crate::scene::sun_hours_settings::{AreaDesc, GroundMapDesc, ProbeDesc};
use crate::scene::Scene;

/// The ground grid: `cells` x `cells` receivers over a square of `size_m` centred at
/// `centre` ([x, z]), row-major from the -z edge, each at its cell's centre.
#[derive(Debug, Clone, PartialEq)]
pub struct GroundMap {
    pub centre: [f64; 2],
    pub size_m: f64,
    pub cells: u32,
}

impl GroundMap {
    pub fn cell_centre(&self, i: u32, j: u32) -> DVec2 {
        let cell = self.size_m / self.cells as f64;
        let lo = DVec2::from(self.centre) - 0.5 * self.size_m;
        lo + DVec2::new((i as f64 + 0.5) * cell, (j as f64 + 0.5) * cell)
    }
}

/// Per pixel of the camera's image, the receiver it sees (none where it sees the sky).
#[derive(Debug, Clone, PartialEq)]
pub struct PixelReceivers {
    pub width: u32,
    pub height: u32,
    pub receiver: Vec<Option<u32>>,
}

#[derive(Debug, Clone)]
pub struct StudyReceivers {
    pub receivers: Vec<Receiver>,
    pub probes: Range<usize>,
    pub probe_names: Vec<String>,
    /// Element sides: element e's front at `elements.start + e`, its back `element_count` later.
    pub elements: Range<usize>,
    pub element_count: usize,
    pub ground: Range<usize>,
    pub ground_map: GroundMap,
    pub pixels: PixelReceivers,
}

/// Which receivers to make.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Wanted {
    pub elements: bool,
    pub ground: bool,
    pub pixels: bool,
}

impl Default for Wanted {
    fn default() -> Self {
        Wanted { elements: true, ground: true, pixels: true }
    }
}

/// The ground map's square: as the scene asks, else the casters' extent on the ground plus
/// four times their height (a shadow at 14° elevation), every area inside.
pub fn ground_map(scene: &Scene, desc: &GroundMapDesc, areas: &[AreaDesc]) -> GroundMap {
    let g = &scene.geometry;
    let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
    let mut top: f64 = 0.0;
    for o in g.objects.iter().filter(|o| o.casts_shadows && !o.vertices_are_elements) {
        let range = o.first_index as usize..(o.first_index + o.index_count) as usize;
        for &i in &g.indices[range] {
            let p = g.vertices[i as usize].position;
            lo = lo.min(DVec2::new(p[0] as f64, p[2] as f64));
            hi = hi.max(DVec2::new(p[0] as f64, p[2] as f64));
            top = top.max(p[1] as f64);
        }
    }
    if !lo.is_finite() {
        (lo, hi) = (DVec2::splat(-10.0), DVec2::splat(10.0));
    }
    let reach = 4.0 * top;
    (lo, hi) = (lo - reach, hi + reach);
    for a in areas {
        for p in &a.polygon {
            lo = lo.min(DVec2::from(*p));
            hi = hi.max(DVec2::from(*p));
        }
    }
    let centre = desc.centre.unwrap_or(((lo + hi) * 0.5).to_array());
    let size_m = desc.size_m.unwrap_or_else(|| (hi - lo).max_element().clamp(1.0, 1e5));
    GroundMap { centre, size_m, cells: desc.cells.unwrap_or(200) }
}

impl StudyReceivers {
    pub fn build(scene: &Scene, probes: &[ProbeDesc], ground_map: GroundMap, wanted: Wanted) -> Self {
        let mut receivers: Vec<Receiver> = probes
            .iter()
            .map(|p| {
                let n = p.normal.unwrap_or([0.0, 1.0, 0.0]);
                Receiver::new(Vec3::from(p.position.map(|c| c as f32)), Vec3::from(n.map(|c| c as f32)))
            })
            .collect();
        let probe_range = 0..receivers.len();
        let start = receivers.len();
        let mut element_count = 0;
        if wanted.elements {
            let sky = sky_geometry(scene);
            element_count = sky.elements.elements.len();
            for side in [1.0f32, -1.0] {
                receivers.extend(sky.elements.elements.iter().map(|e| Receiver {
                    position: e.position,
                    normal: (Vec3::from_slice(&e.normal[..3]) * side).extend(0.0).to_array(),
                }));
            }
        }
        let elements = start..receivers.len();
        let start = receivers.len();
        if wanted.ground {
            let n = ground_map.cells;
            for j in 0..n {
                for i in 0..n {
                    let c = ground_map.cell_centre(i, j);
                    receivers.push(Receiver::new(Vec3::new(c.x as f32, 0.0, c.y as f32), Vec3::Y));
                }
            }
        }
        let ground = start..receivers.len();
        let pixels = if wanted.pixels {
            pixel_receivers(scene, &mut receivers)
        } else {
            PixelReceivers { width: 0, height: 0, receiver: Vec::new() }
        };
        StudyReceivers {
            receivers,
            probes: probe_range,
            probe_names: probes.iter().map(|p| p.name.clone()).collect(),
            elements,
            element_count,
            ground,
            ground_map,
            pixels,
        }
    }
}

/// The surface each pixel centre sees (the CPU twin's primary rays, from the near plane as
/// the rasteriser clips), its normal turned towards the camera.
fn pixel_receivers(scene: &Scene, receivers: &mut Vec<Receiver>) -> PixelReceivers {
    let cam = &scene.camera;
    let (w, h) = (cam.width, cam.height);
    let rays = SceneRays::new(scene);
    let footprint = Footprint::Pixel { angle: cam.pixel_angle() };
    let hits: Vec<Option<Receiver>> = (0..w * h)
        .into_par_iter()
        .map(|i| {
            let dir = cam.primary_ray(i % w, i / w);
            let t_near = (cam.near / dir.as_dvec3().dot(cam.forward)) as f32;
            let s = rays.surface(scene, cam.position.as_vec3(), dir, t_near, footprint);
            s.hit.then(|| Receiver::new(s.position, s.geometric_normal))
        })
        .collect();
    let mut receiver = Vec::with_capacity(hits.len());
    for hit in hits {
        receiver.push(hit.map(|r| {
            receivers.push(r);
            (receivers.len() - 1) as u32
        }));
    }
    PixelReceivers { width: w, height: h, receiver }
}
