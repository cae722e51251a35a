//! `daylit ar --explain`: the AR frame's graph at the frame size asked for, compiled without a
//! device (the camera frame a grey one): the window's frame, or with `--headless` the
//! headless one.

use ash::vk;

use crate::ar::composite::ExposureMode;
use crate::cli::ar::ArRunArgs;
use crate::overlay::GlyphAtlas;
use crate::renderer::ar;
use crate::renderer::ar::frame::{CameraFrame, CameraLens, FrameOutput, WindowOutput};
use crate::scene::ar_settings::ArExposure;
use crate::scene::Scene;

pub(in crate::cli) fn explain(args: &ArRunArgs, scene: &Scene) -> Result<(), String> {
    let mut renderings = ar::Renderings::scenes(scene)?;
    for s in [&mut renderings.0, &mut renderings.1] {
        s.camera.width = args.width as u32;
        s.camera.height = args.height as u32;
    }
    let (with, without) = &renderings;
    let exposure = match &scene.file.ar {
        Some(a) if a.exposure == ArExposure::Locked => ExposureMode::Locked(scene.lighting.exposure_scale),
        _ => ExposureMode::Estimate { fallback: scene.lighting.exposure_scale },
    };
    let rgb = vec![128u8; 3 * args.width * args.height];
    let lens = match &scene.file.ar {
        Some(a) => {
            let distortion = a.camera.lens()?;
            (!distortion.is_none()).then_some(CameraLens { distortion, k: a.camera.intrinsics()? })
        }
        None => None,
    };
    let camera = CameraFrame { rgb: &rgb, exposure, lens };
    let output = if args.headless { FrameOutput::Host { inputs: false } } else { window_output(args)? };
    let reuse = Default::default();
    let graph = ar::frame::build(with, without, None, (&reuse, &reuse), camera, &output)
        .graph
        .compile(&crate::renderer::effect_policy(with));
    print!("{}", crate::graph::explain(&graph));
    println!("{}", ar::frame::sharing(&graph));
    Ok(())
}

/// A window of the frame's size, with the overlay's first lines as a frame shows them.
fn window_output(args: &ArRunArgs) -> Result<FrameOutput, String> {
    let (width, height) = (args.width as u32, args.height as u32);
    let atlas = GlyphAtlas::new(overlay_px(height))?;
    let lines: Vec<String> = ["frame 0.0 ms", "capture 0.0  detect 0.0  pose 0.00  sky fit 0.0", "H: help"]
        .iter()
        .map(|l| l.to_string())
        .collect();
    let overlay = if args.no_overlay { Vec::new() } else { atlas.layout(&lines, (0, 0), (width, height)) };
    Ok(FrameOutput::Window(WindowOutput {
        width,
        height,
        format: vk::Format::B8G8R8A8_UNORM,
        overlay,
        atlas: (atlas.width, 4 * atlas.words().len() as u64),
        screenshot: false,
    }))
}

/// The overlay's text size for frames `height` rows high: 14 px at 480 rows, readable from
/// 240 to 1080.
pub(in crate::cli) fn overlay_px(height: u32) -> f32 {
    (height as f32 * 14.0 / 480.0).clamp(9.0, 22.0)
}
