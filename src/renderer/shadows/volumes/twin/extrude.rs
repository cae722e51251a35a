//! Volume geometry from silhouettes and caps: the CPU twin of `volume_extrude.comp` and
//! `volume_caps.comp`.
//!
//! A side quad over edge (a, b) runs from the edge to its copy moved by -L·D (D the caster's
//! clamp) or, unclamped, to the points at infinity (-L, 0): with the renderer's reversed-Z,
//! infinite-far projection those land at depth exactly 0 and are never clipped. The quad
//! (a, b, b', a') has normal L x (b - a); a triangle that faces the sun and runs a -> b needs
//! the opposite orientation to face out of its volume, so a positive multiplicity draws the
//! reversed quad and a negative one the quad as it is, |m| times.
//!
//! Caps: for a closed caster, the light-facing triangles (near cap) and the same triangles
//! moved by -L·D and reversed (dark cap); for an open one, every triangle that is not edge-on,
//! turned towards the light (near) and away from it (dark). Near caps are drawn only for
//! depth-fail casters (depth-pass needs none); dark caps only for clamped ones that need them
//! (`CasterState::dark_caps`; at infinity they collapse to a point).

use glam::{Vec3, Vec4};

use crate::renderer::shadows::volumes::twin::casters::{CasterMode, CasterState};
use crate::renderer::shadows::volumes::twin::mesh::VolumeMesh;
use crate::renderer::shadows::volumes::twin::silhouette::{triangle_facing, Silhouette};

/// One side-quad triangle list entry: 6 vertices (two triangles), homogeneous.
pub type Quad = [Vec4; 6];

#[derive(Debug, Clone, Default, PartialEq)]
pub struct VolumeGeometry {
    pub depth_pass_quads: Vec<Quad>,
    pub depth_fail_quads: Vec<Quad>,
    /// Near caps (depth-fail casters), oriented towards the light: welded vertex indices.
    pub near_caps: Vec<[u32; 3]>,
    /// Dark caps (clamped casters), oriented away from the light.
    pub dark_caps: Vec<[u32; 3]>,
}

/// A vertex moved away from the sun by the caster's clamp, or sent to infinity.
pub fn extruded(p: Vec3, to_sun: Vec3, clamp: f32) -> Vec4 {
    if clamp.is_finite() {
        (p - to_sun * clamp).extend(1.0)
    } else {
        (-to_sun).extend(0.0)
    }
}

/// The side quad of an edge with its orientation; mirrors `volume_extrude.comp`.
pub fn side_quad(a: Vec3, b: Vec3, to_sun: Vec3, clamp: f32, reversed: bool) -> Quad {
    let (a1, b1) = (a.extend(1.0), b.extend(1.0));
    let (a2, b2) = (extruded(a, to_sun, clamp), extruded(b, to_sun, clamp));
    if reversed {
        [a1, a2, b2, a1, b2, b1]
    } else {
        [a1, b1, b2, a1, b2, a2]
    }
}

pub fn extrude(mesh: &VolumeMesh, silhouettes: &[Silhouette], states: &[CasterState], to_sun: Vec3) -> VolumeGeometry {
    let mut out = VolumeGeometry::default();
    for s in silhouettes {
        let r = s.record as usize;
        let caster = mesh.edge_caster[r] as usize;
        let state = states[caster];
        let e = mesh.edges[r];
        let quad = side_quad(mesh.position(e.a), mesh.position(e.b), to_sun, state.clamp, s.multiplicity > 0);
        let list = match state.mode {
            CasterMode::DepthPass => &mut out.depth_pass_quads,
            CasterMode::DepthFail => &mut out.depth_fail_quads,
            CasterMode::Culled => continue,
        };
        for _ in 0..s.multiplicity.unsigned_abs() {
            list.push(quad);
        }
    }
    for t in &mesh.triangles {
        let caster = t[3] as usize;
        let state = states[caster];
        if state.mode == CasterMode::Culled {
            continue;
        }
        let f = triangle_facing(mesh, t[0], t[1], t[2], to_sun);
        let closed = mesh.casters[caster].closed();
        if f == 0 || (closed && f < 0) {
            continue;
        }
        let towards = if f > 0 { [t[0], t[1], t[2]] } else { [t[0], t[2], t[1]] };
        let away = [towards[0], towards[2], towards[1]];
        if state.mode == CasterMode::DepthFail {
            out.near_caps.push(towards);
        }
        if state.dark_caps {
            out.dark_caps.push(away);
        }
    }
    out
}
