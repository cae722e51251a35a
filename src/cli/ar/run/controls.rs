//! What the window's keys and mouse do to an AR session (`window::HELP`): only the window
//! reads them.

use crate::ar::composite::ExposureMode;
use crate::cli::ar::run::ArSession;
use crate::scene::ShadowTechnique;
use crate::window;

impl ArSession {
    /// Markerless: moves the camera for a drag or a scroll (false otherwise, or with a marker).
    pub fn adjust_pose(&mut self, input: window::Input) -> bool {
        self.markerless.as_mut().is_some_and(|o| o.apply(input))
    }

    /// Moves the virtual scene's time of day (the camera's world stays as it is).
    pub fn shift_time(&mut self, minutes: i64) -> Result<String, String> {
        if let Some(c) = &mut self.clock {
            c.shift += chrono::Duration::minutes(minutes);
        }
        let instant = self.renderer.with.scene.instant + chrono::Duration::minutes(minutes);
        self.set_instant(instant)
    }

    /// The next shadow technique for the virtual objects' shadows.
    pub fn next_shadow_technique(&mut self) -> ShadowTechnique {
        let next = next_technique(self.renderer.with.scene.file.shadows.technique);
        for s in [&mut self.renderer.with.scene, &mut self.renderer.without.scene] {
            s.file.shadows.technique = next;
        }
        next
    }

    pub fn toggle_exposure(&mut self, scene_exposure: f32) {
        self.exposure_mode = match self.exposure_mode {
            ExposureMode::Estimate { .. } => ExposureMode::Locked(scene_exposure),
            ExposureMode::Locked(_) => ExposureMode::Estimate { fallback: scene_exposure },
        };
    }
}

/// The technique after `t`, in the order `--shadows` lists them.
pub(in crate::cli) fn next_technique(t: ShadowTechnique) -> ShadowTechnique {
    use clap::ValueEnum;
    let all = ShadowTechnique::value_variants();
    let i = all.iter().position(|&x| x == t).unwrap_or(0);
    all[(i + 1) % all.len()]
}
