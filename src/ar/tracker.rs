//! The pose over frames: each frame's candidates are chosen by continuity with the last
//! tracked pose (`pose::choose`), then blended with it (`weight` of the new measurement:
//! 1 follows every frame exactly, lower smooths jitter at the cost of lag). A frame without
//! the marker keeps the last pose for `hold_frames` frames, then forgets it.

use glam::DQuat;

use crate::ar::pose::{self, Candidates, Fit, Pose};
use crate::ar::ArError;

#[derive(Debug, Clone)]
pub struct PoseTracker {
    pub weight: f64,
    pub hold_frames: u32,
    last: Option<Pose>,
    missed: u32,
}

impl PoseTracker {
    pub fn new(weight: f64, hold_frames: u32) -> Result<Self, ArError> {
        if !(weight > 0.0 && weight <= 1.0) {
            return Err(ArError::Pose(format!("pose tracker: weight {weight} is outside (0, 1]")));
        }
        Ok(PoseTracker { weight, hold_frames, last: None, missed: 0 })
    }

    /// The tracked pose after a frame's candidates (None: the marker was not seen).
    pub fn update(&mut self, candidates: Option<&Candidates>) -> Option<Pose> {
        let Some(fit) = candidates.and_then(|c| pose::choose(c, self.last.as_ref())) else {
            self.missed += 1;
            if self.missed > self.hold_frames {
                self.last = None;
            }
            return self.last;
        };
        self.missed = 0;
        let pose = match self.last {
            Some(last) => blend(&last, fit, self.weight),
            None => fit.pose,
        };
        self.last = Some(pose);
        self.last
    }

    pub fn last(&self) -> Option<Pose> {
        self.last
    }
}

/// `weight` of the way from `last` to the new fit: slerp of the rotation, lerp of the
/// translation.
fn blend(last: &Pose, fit: &Fit, weight: f64) -> Pose {
    let (a, b) = (DQuat::from_mat3(&last.rotation), DQuat::from_mat3(&fit.pose.rotation));
    let rotation = glam::DMat3::from_quat(a.slerp(b, weight).normalize());
    Pose { rotation, translation: last.translation.lerp(fit.pose.translation, weight) }
}

#[cfg(test)]
mod tests {
    use crate::ar::pose::{estimate, tag_corners, Intrinsics};
    use crate::ar::tracker::*;
    use glam::{DVec2, DVec3};

    const K: Intrinsics = Intrinsics { fx: 800.0, fy: 800.0, cx: 320.0, cy: 240.0 };

    #[test]
    fn continuity_holds_the_true_branch_and_smoothing_lowers_jitter() {
        let plane = tag_corners(0.1, DVec2::ZERO).to_vec();
        let mut seed = 3u64;
        let mut noise = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.8
        };
        let truth = Pose::looking_at(DVec3::new(0.4, 0.2, 2.5), DVec3::ZERO);
        let (mut raw, mut smooth) = (PoseTracker::new(1.0, 2).unwrap(), PoseTracker::new(0.3, 2).unwrap());
        // The first frame is given the true branch (as a clear view or a board would).
        raw.last = Some(truth);
        smooth.last = Some(truth);
        let (mut raw_err, mut smooth_err, mut two) = (Vec::new(), Vec::new(), 0);
        for _ in 0..60 {
            let image: Vec<DVec2> = plane
                .iter()
                .map(|p| K.project(truth.to_camera(p.extend(0.0))) + DVec2::new(noise(), noise()))
                .collect();
            let c = estimate(&K, &plane, &image).unwrap();
            let tracked = raw.update(Some(&c)).unwrap();
            // Where the frame has both minima and one is clearly the mirror (8° further from
            // the truth), the track follows the true one.
            if let [a, b] = &c.fits[..] {
                let (ea, eb) = (a.pose.rotation_difference_deg(&truth), b.pose.rotation_difference_deg(&truth));
                if (ea - eb).abs() > 8.0 {
                    assert!(tracked.rotation_difference_deg(&truth) <= ea.min(eb) + 1e-9, "{ea} {eb}");
                    two += 1;
                }
            }
            raw_err.push(tracked.rotation_difference_deg(&truth));
            smooth_err.push(smooth.update(Some(&c)).unwrap().rotation_difference_deg(&truth));
        }
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        eprintln!("mean rotation error: raw {:.2} deg, smoothed {:.2} deg", mean(&raw_err), mean(&smooth_err));
        assert!(two >= 20, "many frames show a clear mirror: {two}");
        assert!(mean(&smooth_err) < mean(&raw_err));
        // Missed frames: held, then forgotten.
        assert!(smooth.update(None).is_some() && smooth.update(None).is_some());
        assert!(smooth.update(None).is_none());
        assert!(PoseTracker::new(0.0, 1).is_err() && PoseTracker::new(f64::NAN, 1).is_err());
    }
}
