//! `daylit bench sky`'s share section: `sky-background`'s GPU time against the sky's share of
//! the image, for the raster pass (only sky pixels run the shader) and the compute pass (every
//! pixel does), in one run.

use std::fmt::Write as _;

use crate::camera::Camera;
use crate::cli::render::{self, open_gpu};
use crate::cli::DeviceArgs;
use crate::profile::{summarise, Profiler, Track};
use crate::scene::description::{CameraDesc, SkyBackgroundMode};
use crate::scene::{Aov, Scene};

/// Camera pitches (degrees above the horizon) that give about 10% and 90% sky over the default
/// scene's ground, looking away from its objects.
const VIEWS: [(&str, f64); 2] = [("mostly ground", -25.0), ("mostly sky", 15.0)];

/// The median GPU ms of `sky-background` and the sky's share of the pixels (from the depth AOV:
/// no surface hit) for `scene`.
fn background_ms(device: &DeviceArgs, frames: u32, scene: &Scene) -> Result<(f64, f64), String> {
    let (instance, mut renderer) = open_gpu(device, scene)?;
    // Every frame is timed: each runs every pass.
    renderer.reuse_unchanged_frames = false;
    let mut profiler = Profiler::default();
    let rendered = renderer
        .render(scene, &[Aov::Depth], 1, &mut Profiler::default())
        .and_then(|first| renderer.render(scene, &[], frames, &mut profiler).map(|_| first));
    drop(renderer);
    render::check_validation(&instance)?;
    let first = rendered.map_err(|e| e.to_string())?;
    let depth = first.aovs.get(&Aov::Depth).ok_or("the depth AOV was not read back")?;
    let share = depth.iter().filter(|d| **d <= 0.0).count() as f64 / depth.len().max(1) as f64;
    let durations = profiler.durations_ms();
    let ms = durations.get(&(Track::Gpu, "sky-background".to_string())).map_or(f64::NAN, |v| summarise(v).median);
    Ok((ms, share))
}

/// Per background pass and view: the sky's share, the pass's time (median of `frames`) and its
/// ratio to the mostly-sky view's, at `base`'s output size.
pub fn share_section(
    device: &DeviceArgs,
    frames: u32,
    base: &Scene,
    md: &mut String,
    csv: &mut String,
) -> Result<(), String> {
    let (width, height) = (base.camera.width, base.camera.height);
    writeln!(md, "\n## Sky share\n\n`sky-background` on the default scene at {}x{} (shadows off), median of {frames} frames, from a camera 1.7 m over the ground looking away from the objects, pitched down and up. The raster pass runs the shader only where the G-buffer drew nothing; the compute pass runs it everywhere.\n\n| pass | view | sky share | sky-background ms | against the mostly-sky view |\n|---|---|---:|---:|---:|", width, height).unwrap();
    csv.push_str("\npass,view,sky_share,background_ms,ratio\n");
    for (mode, label) in [(SkyBackgroundMode::Raster, "raster"), (SkyBackgroundMode::Compute, "compute")] {
        let mut rows = Vec::new();
        for (view, pitch) in VIEWS {
            let mut scene = base.clone();
            scene.file.sky.background_pass = mode;
            let position = [0.0, 1.7, 80.0];
            let target = [0.0, 1.7 + pitch.to_radians().tan() * 10.0, 90.0];
            let desc = CameraDesc {
                position,
                target,
                vfov_deg: 50.0,
                intrinsics: None,
                near_m: Some(0.05),
                gltf_camera: None,
            };
            scene.camera = Camera::from_desc(&desc, width, height)?;
            let (ms, share) = background_ms(device, frames, &scene)?;
            rows.push((view, share, ms));
        }
        let sky_ms = rows.last().map_or(f64::NAN, |r| r.2);
        for (view, share, ms) in rows {
            let ratio = ms / sky_ms.max(1e-9);
            writeln!(md, "| {label} | {view} | {:.1}% | {ms:.2} | {ratio:.2}x |", share * 100.0).unwrap();
            writeln!(csv, "{label},{view},{share},{ms},{ratio}").unwrap();
        }
    }
    Ok(())
}
