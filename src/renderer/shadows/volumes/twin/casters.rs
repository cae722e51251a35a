//! Which casters need a shadow volume this frame, and how each is counted: the CPU twin of
//! `src/renderer/shadows/volumes/cull.comp`, and what `--explain` prints per caster.
//!
//! A caster's volume is its bounding box swept away from the sun. It is culled when that swept
//! box misses the view frustum or the box of the receivers in view (nothing it could shadow is
//! seen). It is clamped where the sweep leaves the receivers' box (Lloyd et al. 2004, CC
//! shadow volumes): beyond that no receiver can be inside it, so the quads stop there and a
//! dark cap closes them, saving the fill of the rest of the way to infinity. It is counted by
//! depth-pass when the camera's near-plane rectangle provably lies outside it, by depth-fail
//! (Carmack's reverse, with caps) otherwise.

use glam::{DVec3, Vec3};

use crate::camera::Camera;

/// How a caster's volume is counted this frame. The numbers are the GPU's codes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CasterMode {
    Culled = 0,
    DepthPass = 1,
    DepthFail = 2,
}

/// Why a caster is culled or counted as it is. The numbers are the GPU's codes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reason {
    OutsideFrustum = 1,
    MissesReceivers = 2,
    NearPlaneOutside = 3,
    NearPlaneInside = 4,
    Forced = 5,
}

impl Reason {
    pub fn text(self) -> &'static str {
        match self {
            Reason::OutsideFrustum => "its volume misses the view frustum",
            Reason::MissesReceivers => "its volume misses every receiver in view",
            Reason::NearPlaneOutside => "the near-plane rectangle lies outside its volume",
            Reason::NearPlaneInside => {
                "the near-plane rectangle may lie inside its volume (camera in shadow or the near plane cuts it)"
            }
            Reason::Forced => "forced by shadows.volume_counting",
        }
    }
    pub fn from_code(code: u32) -> Option<Reason> {
        Some(match code {
            1 => Reason::OutsideFrustum,
            2 => Reason::MissesReceivers,
            3 => Reason::NearPlaneOutside,
            4 => Reason::NearPlaneInside,
            5 => Reason::Forced,
            _ => return None,
        })
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CasterState {
    pub mode: CasterMode,
    pub reason: Reason,
    /// Extrusion length along -L in metres, or infinity (w = 0) when not clamped.
    pub clamp: f32,
    /// Whether the clamped volume needs its dark cap. Depth-fail always does (rays beyond the
    /// surface may leave the receivers). Depth-pass counts only between the eye and surfaces
    /// in the receivers' box, so a dark cap outside the box around those and the near plane
    /// can never be crossed and is left out (for a dense caster it is as many triangles again).
    pub dark_caps: bool,
}

/// What the classification needs of the frame: the same values the GPU pass reads.
#[derive(Debug, Clone, Copy)]
pub struct FrameVolumes {
    pub to_sun: Vec3,
    pub planes: [(Vec3, f32); 5],
    pub receivers_lo: Vec3,
    pub receivers_hi: Vec3,
    pub near_lo: Vec3,
    pub near_hi: Vec3,
    /// The box holding every eye-to-surface segment depth-pass counts along: the receivers'
    /// box and the near-plane rectangle's.
    pub view_lo: Vec3,
    pub view_hi: Vec3,
    pub clamp: bool,
    /// Count every caster this way instead of choosing (comparisons); `None`: choose.
    pub force: Option<CasterMode>,
}

impl FrameVolumes {
    /// From the camera, the sun and the bounds of the receivers in view. The near rectangle's
    /// box is grown by a hair so a volume that grazes it counts as touching.
    pub fn new(camera: &Camera, to_sun: Vec3, receivers: (Vec3, Vec3), clamp: bool) -> Self {
        let f = camera.frustum();
        let planes = f.planes.map(|(n, d)| (n.as_vec3(), d as f32));
        let (w, h) = (camera.width as f64, camera.height as f64);
        let corner = |u: f64, v: f64| {
            let d =
                camera.forward + (u - camera.cx) / camera.fx * camera.right - (v - camera.cy) / camera.fy * camera.up;
            camera.position + d * camera.near
        };
        let corners = [corner(0.0, 0.0), corner(w, 0.0), corner(0.0, h), corner(w, h)];
        let lo = corners.iter().fold(DVec3::splat(f64::MAX), |a, b| a.min(*b));
        let hi = corners.iter().fold(DVec3::splat(f64::MIN), |a, b| a.max(*b));
        let grow = DVec3::splat(1e-4 * camera.near + 1e-6 * camera.position.abs().max_element());
        let (near_lo, near_hi) = ((lo - grow).as_vec3(), (hi + grow).as_vec3());
        FrameVolumes {
            to_sun,
            planes,
            receivers_lo: receivers.0,
            receivers_hi: receivers.1,
            near_lo,
            near_hi,
            view_lo: receivers.0.min(near_lo),
            view_hi: receivers.1.max(near_hi),
            clamp,
            force: None,
        }
    }
}

/// The range of t >= 0 for which box `c` moved by -t·L overlaps box `r`, as (t0, t1); None if
/// it never does. Per axis the overlap is a linear condition on t; the axes intersect.
pub fn sweep_overlap(c_lo: Vec3, c_hi: Vec3, l: Vec3, r_lo: Vec3, r_hi: Vec3) -> Option<(f32, f32)> {
    let (mut t0, mut t1) = (0.0f32, f32::INFINITY);
    for k in 0..3 {
        // Overlap on axis k at t: c_lo - t l <= r_hi and c_hi - t l >= r_lo, i.e.
        // t l >= c_lo - r_hi and t l <= c_hi - r_lo.
        let (lo, hi, lk) = (c_lo[k] - r_hi[k], c_hi[k] - r_lo[k], l[k]);
        if lk == 0.0 {
            if lo > 0.0 || hi < 0.0 {
                return None;
            }
        } else {
            let (a, b) = (lo / lk, hi / lk);
            let (a, b) = if lk > 0.0 { (a, b) } else { (b, a) };
            t0 = t0.max(a);
            t1 = t1.min(b);
        }
    }
    (t0 <= t1).then_some((t0, t1))
}

/// Classifies one caster with bounds `lo`..`hi`. Mirrors `volume_cull.comp`.
pub fn classify(lo: Vec3, hi: Vec3, f: &FrameVolumes) -> CasterState {
    let l = f.to_sun;
    let culled = |reason| CasterState { mode: CasterMode::Culled, reason, clamp: 0.0, dark_caps: false };
    let Some((_, t_exit)) = sweep_overlap(lo, hi, l, f.receivers_lo, f.receivers_hi) else {
        return culled(Reason::MissesReceivers);
    };
    // A little past the last overlap, so the dark cap lies strictly outside every receiver.
    let extent = (hi - lo).max_element() + (f.receivers_hi - f.receivers_lo).max_element();
    let clamp = if f.clamp { t_exit + 1e-3 * extent + 1e-3 } else { f32::INFINITY };
    for &(n, d) in &f.planes {
        // The box's corner furthest inside the plane, then the sweep's best gain along -L.
        let corner = Vec3::new(
            if n.x >= 0.0 { hi.x } else { lo.x },
            if n.y >= 0.0 { hi.y } else { lo.y },
            if n.z >= 0.0 { hi.z } else { lo.z },
        );
        let best = n.dot(corner) + d;
        let gain = -n.dot(l);
        let reach = if gain > 0.0 { best + gain * clamp } else { best };
        if reach < 0.0 {
            return culled(Reason::OutsideFrustum);
        }
    }
    let inside_near = sweep_overlap(lo, hi, l, f.near_lo, f.near_hi).is_some_and(|(t0, _)| t0 <= clamp);
    let (mode, reason) = match f.force {
        Some(CasterMode::DepthPass) => (CasterMode::DepthPass, Reason::Forced),
        Some(CasterMode::DepthFail) => (CasterMode::DepthFail, Reason::Forced),
        _ if inside_near => (CasterMode::DepthFail, Reason::NearPlaneInside),
        _ => (CasterMode::DepthPass, Reason::NearPlaneOutside),
    };
    // The dark cap lies within the caster's box moved by -L times the clamp.
    let (cap_lo, cap_hi) = (lo - l * clamp, hi - l * clamp);
    let cap_seen = cap_lo.cmple(f.view_hi).all() && cap_hi.cmpge(f.view_lo).all();
    let dark_caps = clamp.is_finite() && (mode == CasterMode::DepthFail || cap_seen);
    CasterState { mode, reason, clamp, dark_caps }
}

#[cfg(test)]
mod tests {
    use crate::renderer::shadows::volumes::twin::casters::*;

    #[test]
    fn a_box_swept_down_meets_the_ground_box_below_it_and_not_one_beside_it() {
        let l = Vec3::new(0.0, 1.0, 0.0); // sun overhead: the sweep goes down
        let c = (Vec3::new(-1.0, 2.0, -1.0), Vec3::new(1.0, 4.0, 1.0));
        let ground = (Vec3::new(-10.0, -0.1, -10.0), Vec3::new(10.0, 0.0, 10.0));
        let (t0, t1) = sweep_overlap(c.0, c.1, l, ground.0, ground.1).unwrap();
        assert!((t0 - 2.0).abs() < 1e-6 && (t1 - 4.1).abs() < 1e-6, "{t0} {t1}");
        let beside = (Vec3::new(20.0, -0.1, -10.0), Vec3::new(30.0, 0.0, 10.0));
        assert!(sweep_overlap(c.0, c.1, l, beside.0, beside.1).is_none());
        // The sun below the box's underside never sweeps it upwards.
        let above = (Vec3::new(-10.0, 10.0, -10.0), Vec3::new(10.0, 11.0, 10.0));
        assert!(sweep_overlap(c.0, c.1, l, above.0, above.1).is_none());
    }
}
