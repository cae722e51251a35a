//! Hours per pixel from the frame's own shadow technique (a shadow map, the volumes, the
//! projection): the scene rendered at every sample with the sun's centre above the horizon
//! and its `visibility` image (the technique's, the facing test included) integrated over the
//! interval by the trapezoid rule. A frame answers every pixel at once, so nothing is refined:
//! a crossing is found to half a step. What that costs in accuracy is measured against the
//! exact, refined study (`daylit sun-hours --shadows csm` reports it; `bench sun-hours` plots
//! it against the time).

use crate::gpu::GpuError;
use crate::profile::Profiler;
use crate::renderer::sun_hours::twin::clock::SunClock;
use crate::renderer::sun_hours::twin::study::Interval;
use crate::renderer::GpuRenderer;
use crate::scene::{Aov, Scene};

/// Seconds of sun per pixel (row-major, the scene camera's size) and the frames rendered.
pub fn pixel_seconds(
    renderer: &mut GpuRenderer,
    scene: &mut Scene,
    interval: &Interval,
    clock: &SunClock,
    profiler: &mut Profiler,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<(Vec<f64>, usize), GpuError> {
    let n = (scene.camera.width * scene.camera.height) as usize;
    let mut seconds = vec![0.0f64; n];
    let mut previous: Option<(f64, Vec<f32>)> = None;
    let mut frames = 0;
    let samples = interval.samples();
    for k in 0..samples {
        let t = interval.at(k);
        let sun = clock.position(t);
        let visibility = if sun.apparent_elevation_deg() > 0.0 {
            scene.set_sun(sun);
            let frame = renderer.render(scene, &[Aov::Visibility], 1, profiler)?;
            frames += 1;
            frame.aovs.get(&Aov::Visibility).cloned().unwrap_or_else(|| vec![0.0; n])
        } else {
            vec![0.0; n]
        };
        if let Some((t0, v0)) = &previous {
            let dt = t - t0;
            for ((s, a), b) in seconds.iter_mut().zip(v0).zip(&visibility) {
                *s += 0.5 * dt * (a.clamp(0.0, 1.0) + b.clamp(0.0, 1.0)) as f64;
            }
        }
        previous = Some((t, visibility));
        progress(k as u64 + 1, samples as u64);
    }
    Ok((seconds, frames))
}
