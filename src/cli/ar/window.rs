//! `daylit ar` in a window: the session's composited frames presented through the swapchain,
//! the keys of `window::HELP`, an overlay with the last frame's stage and GPU pass times. The
//! run ends at Esc, at the end of the source, or after `--frames` frames; `--screenshot-at`
//! and `--resize-at` script what a user would do by hand (the tests use them).
//!
//! With the GPU composition (the default) a frame is composed into the swapchain image by the
//! last passes of its frame graph, the overlay drawn over it by a pass, and nothing is read
//! back (screenshots aside). A frame without a pose, and the CPU composition, reach the
//! window through a staging upload, the overlay drawn on the CPU.

use std::io::Write as _;
use std::time::Instant;

use crate::cli::ar::explain::overlay_px;
use crate::cli::ar::run::{ms_since, summary, ArFrame, ArSession, StageTimes};
use crate::cli::ar::run::{Pixels, WindowTarget};
use crate::cli::ar::ArRunArgs;
use crate::cli::render::{check_validation, validation_for};
use crate::gpu;
use crate::output;
use crate::output::atomic::AtomicFile;
use crate::overlay::Overlay;
use crate::renderer::ar::executor::WindowFrame;
use crate::renderer::frame::present_target::fit;
use crate::scene::Scene;
use crate::window;
use crate::window::present::{Presented, Presenter};
use crate::window::{Input, Window};

pub fn run(args: &ArRunArgs, scene: Scene) -> Result<(), String> {
    let (w, h) = (args.width as u32, args.height as u32);
    let (mut window, instance, device) =
        window::open_gpu("daylit ar", w, h, validation_for(&args.device), args.device.device)?;
    let result = run_window(args, &scene, &mut window, &instance, &device);
    drop(device);
    check_validation(&instance)?;
    result
}

/// `--resize-at FRAME:WxH`.
pub fn parse_resize(s: &str) -> Result<(usize, u32, u32), String> {
    let bad = || format!("--resize-at {s}: expected FRAME:WIDTHxHEIGHT, e.g. 60:800x600");
    let (frame, size) = s.split_once(':').ok_or_else(bad)?;
    let (width, height) = size.split_once('x').ok_or_else(bad)?;
    let (frame, width, height) = (
        frame.parse().map_err(|_| bad())?,
        width.parse::<u32>().map_err(|_| bad())?,
        height.parse::<u32>().map_err(|_| bad())?,
    );
    if !(16..=8192).contains(&width) || !(16..=8192).contains(&height) {
        return Err(format!("--resize-at {s}: each side must be 16..8192"));
    }
    Ok((frame, width, height))
}

/// The overlay's lines: frame time, the stages and the slowest GPU passes of the last frame
/// shown (none before the first), the last message.
fn overlay_lines(f: Option<&ArFrame>, frame_ms: f64, present_ms: f64, paused: bool, message: &str) -> Vec<String> {
    let mut lines = vec![format!("frame {:.1} ms{}", frame_ms, if paused { "  (paused)" } else { "" })];
    if let Some(f) = f {
        lines.extend(stage_lines(f, present_ms));
    }
    if !message.is_empty() {
        lines.push(message.to_string());
    }
    lines.push("H: help".into());
    lines
}

fn stage_lines(f: &ArFrame, present_ms: f64) -> Vec<String> {
    let t = &f.times;
    let mut lines = vec![
        format!("capture {:.1}  detect {:.1}  pose {:.2}  sky fit {:.1}", t.capture, t.detection, t.pose, t.sky_fit),
        format!(
            "render {:.1} (GPU {:.1})  composite {:.1}  present {:.1}",
            t.render, t.render_gpu, t.composition, present_ms
        ),
    ];
    let mut passes: Vec<(&String, &f64)> = f.passes.iter().collect();
    passes.sort_by(|a, b| b.1.total_cmp(a.1));
    for (name, ms) in passes.into_iter().take(6) {
        lines.push(format!("  {name} {ms:.2} ms"));
    }
    lines
}

fn run_window(
    args: &ArRunArgs,
    scene: &Scene,
    window: &mut Window,
    instance: &gpu::Instance,
    device: &std::sync::Arc<gpu::Device>,
) -> Result<(), String> {
    let resize = args.resize_at.as_deref().map(parse_resize).transpose()?;
    let surface = window.create_surface(instance)?;
    let mut presenter =
        Presenter::new(device, surface, window.framebuffer_size(), args.present).map_err(|e| e.to_string())?;
    let mut session = ArSession::new(args, scene, device)?;
    let overlay = Overlay::new(overlay_px(args.height as u32))?;
    let gpu = session.composes_on_gpu();
    if gpu {
        session.keep_overlay_atlas(&overlay.atlas)?;
    }
    let atlas = (overlay.atlas.width, 4 * overlay.atlas.words().len() as u64);
    std::fs::create_dir_all(&args.output).map_err(|e| format!("{}: {e}", args.output.display()))?;
    let out_path = args.output.join("frames.jsonl");
    let (mut out, guard) = AtomicFile::create(&out_path)?;
    eprintln!("daylit ar: {} from {} in a window (H for help)", session.describe(), scene.path.display());
    let (mut shown, mut paused, mut help, mut shot_wanted) = (None::<ArFrame>, false, false, false);
    let (mut presented, mut message, mut last_present) = (0usize, String::new(), Instant::now());
    let mut last_present_ms = 0.0;
    let mut stages: Vec<StageTimes> = Vec::new();
    'frames: while presented < args.frames {
        for input in window.poll() {
            match input {
                Input::Quit => break 'frames,
                Input::Resized(w, h) => presenter.resized(w, h),
                Input::TogglePause => paused = !paused,
                Input::ToggleHelp => help = !help,
                Input::Screenshot => shot_wanted = true,
                Input::ShiftTime(minutes) => message = session.shift_time(minutes)?,
                Input::NextShadowTechnique => {
                    message = format!("shadows: {:?}", session.next_shadow_technique()).to_lowercase();
                }
                Input::ToggleExposure => {
                    session.toggle_exposure(scene.lighting.exposure_scale);
                    message = format!("exposure: {:?}", session.exposure_mode);
                }
                other @ (Input::Drag(..) | Input::Scroll(_)) => {
                    session.adjust_pose(other);
                }
            }
        }
        if let Some((at, w, h)) = resize {
            if presented == at {
                window.set_size(w, h);
            }
        }
        shot_wanted |= args.screenshot_at.contains(&presented);
        let t = Instant::now();
        let mut lines = Vec::new();
        if !args.no_overlay {
            lines = overlay_lines(shown.as_ref(), ms_since(last_present), last_present_ms, paused, &message);
            if help {
                lines.extend(window::HELP.iter().map(|l| l.to_string()));
            }
        }
        // The overlay's quads on the window's pixels, over the frame fitted into it.
        let extent = presenter.prepare().map_err(|e| e.to_string())?;
        let window_frame = extent.filter(|_| gpu).map(|e| {
            let (x0, y0, ..) = fit(args.width as u32, args.height as u32, e.width, e.height);
            let quads = overlay.atlas.layout(&lines, (x0, y0), (e.width, e.height));
            WindowFrame { overlay: quads, atlas, screenshot: shot_wanted }
        });
        let layout_ms = ms_since(t);
        let mut acquire = |slot: usize| presenter.acquire(slot);
        let target = window_frame.map(|frame| WindowTarget { frame, acquire: &mut acquire });
        let fresh = !paused || shown.is_none();
        if fresh {
            match session.step(target)? {
                Some(f) => shown = Some(f),
                None => break,
            }
        } else if let Some(f) = shown.as_mut() {
            session.recompose(f, target)?;
        }
        let Some(f) = shown.as_mut() else { break };
        last_present = Instant::now();
        let (t, cpu) = (Instant::now(), crate::profile::thread_cpu_ms());
        let (result, shot) = match &mut f.pixels {
            Pixels::Window { shown: false, .. } => (Presented::Skipped, None),
            Pixels::Window { shown: true, screenshot } => {
                let bytes = screenshot.take();
                let result = presenter.present_acquired().map_err(|e| e.to_string())?;
                f.times.composition = layout_ms;
                (result, bytes.map(|b| presenter.screenshot_of(&b)))
            }
            pixels => {
                let mut rgba = pixels.rgba().into_owned();
                let (fw, fh) = (f.frame.width as u32, f.frame.height as u32);
                overlay.draw(&mut rgba, fw, fh, &lines);
                presenter.present(&rgba, fw, fh, shot_wanted).map_err(|e| e.to_string())?
            }
        };
        f.times.output = ms_since(t);
        // Of that, the host's own work: a driver may wait there for the frame to be drawn
        // (lavapipe's does), which is time, not work.
        let present_cpu_ms = crate::profile::thread_cpu_ms() - cpu;
        last_present_ms = f.times.output;
        if let Some((sw, sh, rgb)) = shot {
            let path = args.output.join(format!("screenshot_{presented:04}.png"));
            output::write_rgb_png(sw, sh, &rgb, &path)?;
            eprintln!("daylit ar: screenshot {}", path.display());
            shot_wanted = false;
        }
        if result == Presented::Shown {
            if fresh {
                let mut line = f.json(session.exposure_mode);
                line["presented"] = presented.into();
                line["present_cpu_ms"] = present_cpu_ms.into();
                line["window"] = serde_json::json!([presenter.extent.width, presenter.extent.height]);
                writeln!(out, "{line}").map_err(|e| format!("{}: {e}", out_path.display()))?;
                stages.push(f.times);
            }
            presented += 1;
        }
    }
    guard.commit(out)?;
    eprintln!(
        "daylit ar: presented {presented} frames ({:?}); median ms: {}; wrote {}",
        presenter.mode,
        summary(&stages),
        out_path.display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use crate::cli::ar::window::parse_resize;

    #[test]
    fn resize_scripts_are_read_and_checked() {
        assert_eq!(parse_resize("60:800x600"), Ok((60, 800, 600)));
        for bad in ["60", "60:800", "x:800x600", "60:8x600", "60:800x-1"] {
            assert!(parse_resize(bad).is_err(), "{bad}");
        }
    }
}
