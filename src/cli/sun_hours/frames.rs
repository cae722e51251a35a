//! The camera's image of hours by a frame technique (`renderer::sun_hours::frames`), and its
//! error against the exact, refined image per pixel.

use crate::cli::progress;
use crate::cli::render::{check_validation, open_gpu};
use crate::cli::sun_hours::StudyResult;
use crate::cli::DeviceArgs;
use crate::profile::Profiler;
use crate::renderer::sun_hours;
use crate::renderer::sun_hours::twin::study::error_minutes;
use crate::scene::{Scene, ShadowTechnique};

/// Hours per pixel by `technique` and how far they are from the exact study's.
pub struct FrameHours {
    pub technique: ShadowTechnique,
    /// Per pixel, None where the exact study's camera ray met nothing.
    pub hours: Vec<Option<f64>>,
    pub frames: usize,
    pub seconds: f64,
    /// |technique - exact| over the pixels both see, minutes: median, 95th percentile, largest.
    pub error_minutes: [f64; 3],
}

pub fn render(
    scene: &Scene,
    result: &StudyResult,
    technique: ShadowTechnique,
    device: &DeviceArgs,
) -> Result<FrameHours, String> {
    let mut scene = scene.clone();
    scene.file.shadows.technique = technique;
    let clock = result.plan.clock().map_err(|e| e.to_string())?;
    let (instance, mut renderer) = open_gpu(device, &scene)?;
    let bar = progress::progress(result.plan.interval.samples() as u64, &format!("{} frames", technique.name()));
    let started = std::time::Instant::now();
    let mut profiler = Profiler::default();
    let (seconds, frames) = sun_hours::frames::pixel_seconds(
        &mut renderer,
        &mut scene,
        &result.plan.interval,
        &clock,
        &mut profiler,
        &mut |done, _| bar.set_position(done),
    )
    .map_err(|e| e.to_string())?;
    let elapsed = started.elapsed().as_secs_f64();
    bar.finish_and_clear();
    drop(renderer);
    check_validation(&instance)?;
    let px = &result.receivers.pixels;
    let hours: Vec<Option<f64>> = px.receiver.iter().zip(&seconds).map(|(r, s)| r.map(|_| s / 3600.0)).collect();
    // The pixels both see: the exact study's receiver and the frames' value there.
    let (ours, exact): (Vec<f64>, Vec<f64>) = px
        .receiver
        .iter()
        .zip(&seconds)
        .filter_map(|(r, s)| r.map(|i| (*s, result.exposure[i as usize].seconds)))
        .unzip();
    let error_minutes = error_minutes(&ours, &exact);
    println!(
        "{}: {frames} frames in {elapsed:.2} s; against the exact study, per pixel: median {:.2} min, 95th \
         percentile {:.2} min, worst {:.1} min",
        technique.name(),
        error_minutes[0],
        error_minutes[1],
        error_minutes[2]
    );
    Ok(FrameHours { technique, hours, frames, seconds: elapsed, error_minutes })
}
