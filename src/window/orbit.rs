//! The mouse orbit camera of `daylit view` and of markerless `daylit ar`: it circles the scene
//! camera's target, a drag turning it (yaw, pitch) and the wheel moving it nearer or farther.

use glam::DVec3;

use crate::scene::Scene;
use crate::window::Input;

/// The camera circling the scene camera's target.
pub struct Orbit {
    pub target: DVec3,
    pub distance: f64,
    pub yaw: f64,
    pub pitch: f64,
}

impl Orbit {
    pub fn of(scene: &Scene) -> Orbit {
        let target = DVec3::from_array(scene.file.camera.target);
        let offset = DVec3::from_array(scene.file.camera.position) - target;
        let distance = offset.length().max(1e-3);
        Orbit { target, distance, yaw: offset.x.atan2(offset.z), pitch: (offset.y / distance).clamp(-1.0, 1.0).asin() }
    }

    /// Moves the camera for a drag or a scroll; false for other input.
    pub fn apply(&mut self, input: Input) -> bool {
        match input {
            Input::Drag(dx, dy) => {
                self.yaw -= dx * 0.005;
                self.pitch = (self.pitch + dy * 0.005).clamp(-1.45, 1.45);
            }
            Input::Scroll(dy) => self.distance = (self.distance * 0.9f64.powf(dy)).clamp(0.1, 1e5),
            _ => return false,
        }
        true
    }

    pub fn position(&self) -> DVec3 {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        self.target + self.distance * DVec3::new(sy * cp, sp, cy * cp)
    }
}
