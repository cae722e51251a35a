//! Radiosity caster culling (RCC): gather bounce light only at the element sides the image
//! needs. The camera's receivers come from one of four masks, loosest first (after Bittner et
//! al. 2011's shadow caster culling, whose masks the seed research compares):
//!
//! - `bv`: every element of an object whose bounding box meets the view frustum, both sides;
//! - `geometry`: every element of a triangle whose bounds meet the frustum, on the side the
//!   camera faces (both sides for a triangle seen edge-on);
//! - `fragment`: the elements of the cells the camera's pixels see (the G-buffer's `surface`);
//! - `cafrag`: the fragment mask's receivers, with each sender refined by visibility.
//!
//! The senders are the element sides that can light a receiver. For the first three masks a
//! side is a sender if some receiver lies strictly in front of its plane (tested against the
//! receivers' bounds, per object slot): conservative, blind to occlusion. `cafrag` keeps only
//! the sides the receivers' own link rays reach, which is exactly the set the receivers'
//! gathers read. Receivers and senders gather; every other side keeps its direct light
//! (B = ρS) and no bounce, which is where culling can add error: bounce that reaches a
//! receiver only through a culled side's own bounce (third order and up) is left out.
//!
//! Mirrors `src/renderer/sky_light/radiosity/culling/*.comp` (f32 throughout, same tests).

use glam::{DVec3, Vec3};

use crate::camera::Frustum;
use crate::renderer::sky_light::radiosity::twin::Link;
use crate::renderer::sky_light::twin::elements::{self, SkyElements};
use crate::scene::description::CullingMask;
use crate::scene::SceneGeometry;

/// Flags per element side.
pub const RECEIVER: u32 = 1;
pub const SENDER: u32 = 2;
/// Receiver bounds are kept per object slot (object index modulo this): merging objects'
/// bounds only loosens the test.
pub const BOUND_SLOTS: usize = 64;

/// The view volume in f32, as the shaders get it: `n · x + d >= 0` inside.
#[derive(Debug, Clone, Copy)]
pub struct CullingView {
    pub planes: [[f32; 4]; 5],
    pub eye: Vec3,
}

impl CullingView {
    pub fn new(frustum: &Frustum, eye: DVec3) -> Self {
        CullingView {
            planes: frustum.planes.map(|(n, d)| [n.x as f32, n.y as f32, n.z as f32, d as f32]),
            eye: eye.as_vec3(),
        }
    }

    /// False only if the box lies wholly outside one plane, by more than a margin that
    /// covers the f32 rounding of the plane and the box.
    pub fn intersects_box(&self, lo: Vec3, hi: Vec3) -> bool {
        self.planes.iter().all(|p| {
            let n = Vec3::new(p[0], p[1], p[2]);
            let corner = Vec3::select(n.cmpge(Vec3::ZERO), hi, lo);
            n.dot(corner) + p[3] >= -plane_margin(p[3])
        })
    }
}

/// Mirrors `plane_margin` in `src/renderer/sky_light/radiosity/culling/culling.glsl`.
pub fn plane_margin(d: f32) -> f32 {
    1e-3 + 1e-6 * d.abs()
}

/// The own grid elements of a triangle with `steps` steps (besides its three corners).
pub fn own_elements(steps: u32) -> u32 {
    (steps + 1) * (steps + 2) / 2 - 3
}

fn mark_triangle(flags: &mut [u32], e: &SkyElements, corners: [u32; 3], t: usize, sides: [bool; 2]) {
    let count = e.count();
    let grid = e.grids[t];
    let own = grid.offset..grid.offset + own_elements(grid.steps);
    for i in corners.into_iter().chain(own) {
        for (side, &on) in sides.iter().enumerate() {
            if on {
                flags[side * count + i as usize] |= RECEIVER;
            }
        }
    }
}

fn triangle_corners(e: &SkyElements, t: usize) -> [u32; 3] {
    [e.corners[3 * t], e.corners[3 * t + 1], e.corners[3 * t + 2]]
}

/// The `bv` mask's receivers: every element of every object whose bounds meet the frustum.
/// `object_bounds`: per object, (lo, hi).
pub fn receivers_bv(
    g: &SceneGeometry,
    e: &SkyElements,
    view: &CullingView,
    object_bounds: &[(Vec3, Vec3)],
) -> Vec<u32> {
    let mut flags = vec![0; 2 * e.count()];
    for t in 0..g.indices.len() / 3 {
        let (lo, hi) = object_bounds[g.triangle_object[t] as usize];
        if view.intersects_box(lo, hi) {
            mark_triangle(&mut flags, e, triangle_corners(e, t), t, [true, true]);
        }
    }
    flags
}

/// Which sides of a triangle the camera may see: the front where the eye lies in front of the
/// face (by the scene's face normal, as the G-buffer's `back` flag), both when nearly edge-on.
pub fn facing_sides(face_normal: Vec3, v0: Vec3, eye: Vec3) -> [bool; 2] {
    let to_eye = eye - v0;
    let s = face_normal.dot(to_eye);
    let edge_on = s.abs() <= 1e-4 * to_eye.length();
    [s > 0.0 || edge_on, s < 0.0 || edge_on]
}

/// The `geometry` mask's receivers: the elements of every triangle whose bounds meet the
/// frustum, on the sides the camera faces.
pub fn receivers_geometry(g: &SceneGeometry, e: &SkyElements, view: &CullingView) -> Vec<u32> {
    let mut flags = vec![0; 2 * e.count()];
    for t in 0..g.indices.len() / 3 {
        let c = triangle_corners(e, t);
        let p = [0, 1, 2].map(|k| Vec3::from(g.vertices[g.indices[3 * t + k] as usize].position));
        let (lo, hi) = (p[0].min(p[1]).min(p[2]), p[0].max(p[1]).max(p[2]));
        if view.intersects_box(lo, hi) {
            let n = Vec3::from_slice(&g.face_normals[t][..3]);
            mark_triangle(&mut flags, e, c, t, facing_sides(n, p[0], view.eye));
        }
    }
    flags
}

/// What a pixel of the camera sees, as the G-buffer's `surface` attachment holds it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeenSurface {
    pub triangle: u32,
    pub u: f32,
    pub v: f32,
    pub back: bool,
}

/// The `fragment` mask's receivers: the elements of the cell each pixel sees, on its side.
pub fn receivers_fragment(e: &SkyElements, pixels: &[SeenSurface]) -> Vec<u32> {
    let mut flags = vec![0; 2 * e.count()];
    for s in pixels {
        let t = s.triangle as usize;
        let (cell, _) = elements::cell(s.u, s.v, e.grids[t], triangle_corners(e, t));
        let side = if s.back { e.count() } else { 0 };
        for i in cell {
            flags[side + i as usize] |= RECEIVER;
        }
    }
    flags
}

/// Per bound slot the receivers' bounds, encoded as the shaders keep them (atomic max of
/// `!ordered(min)` and `ordered(max)`; all zero: no receiver).
pub fn receiver_bounds(e: &SkyElements, flags: &[u32]) -> Vec<[u32; 6]> {
    let count = e.count();
    let mut bounds = vec![[0u32; 6]; BOUND_SLOTS];
    for (k, &f) in flags.iter().enumerate() {
        if f & RECEIVER == 0 {
            continue;
        }
        let slot = e.objects[k % count] as usize % BOUND_SLOTS;
        let p = e.elements[k % count].position;
        for a in 0..3 {
            bounds[slot][a] = bounds[slot][a].max(!ordered(p[a]));
            bounds[slot][3 + a] = bounds[slot][3 + a].max(ordered(p[a]));
        }
    }
    bounds
}

/// f32 bits in an order that unsigned comparison keeps (mirrors `ordered` in the shaders).
pub fn ordered(x: f32) -> u32 {
    let b = x.to_bits();
    if b & 0x8000_0000 != 0 {
        !b
    } else {
        b | 0x8000_0000
    }
}

pub fn from_ordered(o: u32) -> f32 {
    f32::from_bits(if o & 0x8000_0000 != 0 { o & 0x7FFF_FFFF } else { !o })
}

/// The senders of the bounds masks: each side with some receiver bound's corner strictly in
/// front of its plane (further than its ray offset).
pub fn senders_by_bounds(e: &SkyElements, flags: &mut [u32], bounds: &[[u32; 6]]) {
    let count = e.count();
    let boxes: Vec<(Vec3, Vec3)> = bounds
        .iter()
        .filter(|b| b[3] != 0)
        .map(|b| {
            let lo = Vec3::new(from_ordered(!b[0]), from_ordered(!b[1]), from_ordered(!b[2]));
            (lo, Vec3::new(from_ordered(b[3]), from_ordered(b[4]), from_ordered(b[5])))
        })
        .collect();
    for (k, f) in flags.iter_mut().enumerate() {
        let el = &e.elements[k % count];
        let sign = if k < count { 1.0 } else { -1.0 };
        let n = Vec3::new(el.normal[0], el.normal[1], el.normal[2]) * sign;
        let p = Vec3::new(el.position[0], el.position[1], el.position[2]);
        // The corner furthest along n.
        let reaches =
            boxes.iter().any(|&(lo, hi)| n.dot(Vec3::select(n.cmpge(Vec3::ZERO), hi, lo) - p) > el.position[3]);
        if reaches {
            *f |= SENDER;
        }
    }
}

/// `cafrag`'s senders: the sides a receiver's link rays reach (their hit cells).
pub fn senders_by_links(e: &SkyElements, corners: &[u32], flags: &mut [u32], links: &[Link], rays: u32) {
    let count = e.count();
    let receivers: Vec<usize> = (0..flags.len()).filter(|&k| flags[k] & RECEIVER != 0).collect();
    for k in receivers {
        for l in &links[k * rays as usize..(k + 1) * rays as usize] {
            if l.triangle == 0 {
                continue;
            }
            let t = (l.triangle - 1) as usize;
            let c = [corners[3 * t], corners[3 * t + 1], corners[3 * t + 2]];
            let (cell, _) = elements::cell(f32::from_bits(l.u), f32::from_bits(l.v), e.grids[t], c);
            let side = if l.back != 0 { count } else { 0 };
            for i in cell {
                flags[side + i as usize] |= SENDER;
            }
        }
    }
}

/// What the camera needs, for a mask.
pub struct CullingInputs<'a> {
    pub geometry: &'a SceneGeometry,
    pub view: CullingView,
    pub object_bounds: Vec<(Vec3, Vec3)>,
    pub pixels: &'a [SeenSurface],
    pub links: &'a [Link],
    pub rays: u32,
}

/// The flags of every element side under `mask`.
pub fn mask(e: &SkyElements, mask: CullingMask, inputs: &CullingInputs) -> Vec<u32> {
    let g = inputs.geometry;
    let mut flags = match mask {
        CullingMask::Bv => receivers_bv(g, e, &inputs.view, &inputs.object_bounds),
        CullingMask::Geometry => receivers_geometry(g, e, &inputs.view),
        CullingMask::Fragment | CullingMask::Cafrag => receivers_fragment(e, inputs.pixels),
    };
    if mask == CullingMask::Cafrag {
        senders_by_links(e, &e.corners, &mut flags, inputs.links, inputs.rays);
    } else {
        let bounds = receiver_bounds(e, &flags);
        senders_by_bounds(e, &mut flags, &bounds);
    }
    flags
}

/// Counts of a mask: receivers, senders, sides that gather, of all sides.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct CullingCounts {
    pub receivers: u32,
    pub senders: u32,
    pub gathered: u32,
    pub sides: u32,
}

impl CullingCounts {
    pub fn of(flags: &[u32]) -> Self {
        CullingCounts {
            receivers: flags.iter().filter(|&&f| f & RECEIVER != 0).count() as u32,
            senders: flags.iter().filter(|&&f| f & SENDER != 0).count() as u32,
            gathered: flags.iter().filter(|&&f| f != 0).count() as u32,
            sides: flags.len() as u32,
        }
    }

    /// The fraction of sides that do not gather (their form factors are skipped too).
    pub fn culled_fraction(&self) -> f64 {
        1.0 - self.gathered as f64 / self.sides.max(1) as f64
    }
}

#[cfg(test)]
mod tests {
    use crate::renderer::sky_light::radiosity::culling::twin::*;

    #[test]
    fn ordered_bits_sort_like_the_floats_and_round_trip() {
        let xs = [-1e9f32, -2.5, -1e-30, -0.0, 0.0, 1e-30, 0.5, 3.0, 1e9];
        for w in xs.windows(2) {
            assert!(ordered(w[0]) <= ordered(w[1]), "{} {}", w[0], w[1]);
        }
        for x in xs {
            assert_eq!(from_ordered(ordered(x)).to_bits(), x.to_bits());
            assert!(ordered(x) != 0 && !ordered(x) != 0);
        }
    }

    #[test]
    fn own_element_counts_match_the_grid() {
        assert_eq!(own_elements(1), 0);
        assert_eq!(own_elements(2), 3);
        assert_eq!(own_elements(4), 12);
    }

    #[test]
    fn facing_picks_the_side_the_eye_is_on() {
        let n = Vec3::Y;
        assert_eq!(facing_sides(n, Vec3::ZERO, Vec3::new(0.0, 2.0, 1.0)), [true, false]);
        assert_eq!(facing_sides(n, Vec3::ZERO, Vec3::new(0.0, -2.0, 1.0)), [false, true]);
        assert_eq!(facing_sides(n, Vec3::ZERO, Vec3::new(5.0, 0.0, 1.0)), [true, true]);
    }
}
