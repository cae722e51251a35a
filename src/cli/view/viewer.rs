//! The viewer's window loop: events, the orbit camera, frames drawn into the window's image
//! by the renderer (`GpuRenderer::present`: the tone map and the overlay are its passes,
//! nothing is read back), screenshots.

use std::time::Instant;

use crate::cli;
use crate::cli::render::{check_validation, validation_for};
use crate::cli::view::ViewArgs;
use crate::output;
use crate::overlay::Overlay;
use crate::profile::{Profiler, Track};
use crate::renderer::frame::present_target::WindowFrame;
use crate::renderer::frame::window::WindowRefresh;
use crate::renderer::GpuRenderer;
use crate::scene::{Camera, Scene};
use crate::window;
use crate::window::orbit::Orbit;
use crate::window::present::{Presented, Presenter};
use crate::window::{Input, Window};

pub fn run(args: ViewArgs) -> Result<(), String> {
    let path = cli::scene_path(args.scene.clone());
    let mut scene = Scene::load(&path).map_err(|e| e.to_string())?;
    let (mut window, instance, device) =
        window::open_gpu("daylit view", args.width, args.height, validation_for(&args.device), args.device.device)?;
    let (w, h) = window.framebuffer_size();
    scene.set_output_size(w.max(1), h.max(1));
    let result = (|| {
        let surface = window.create_surface(&instance)?;
        let mut presenter = Presenter::new(&device, surface, (w, h), args.present).map_err(|e| e.to_string())?;
        let mut renderer = GpuRenderer::new(device.clone(), &scene).map_err(|e| e.to_string())?;
        view_loop(&args, &mut scene, &mut window, &mut presenter, &mut renderer)
    })();
    drop(device);
    check_validation(&instance)?;
    result
}

fn view_loop(
    args: &ViewArgs,
    scene: &mut Scene,
    window: &mut Window,
    presenter: &mut Presenter,
    renderer: &mut GpuRenderer,
) -> Result<(), String> {
    let resize = args.resize_at.as_deref().map(crate::cli::ar::window::parse_resize).transpose()?;
    let overlay = Overlay::new((scene.camera.height as f32 * 14.0 / 480.0).clamp(9.0, 22.0))?;
    let mut orbit = Orbit::of(scene);
    let auto_exposure = scene.lighting.exposure_scale;
    let (mut ev, mut paused, mut help, mut shot_wanted) = (0i32, false, false, false);
    let (mut presented, mut message, mut last) = (0usize, String::new(), Instant::now());
    let mut reused = false;
    let mut last_passes: Vec<(String, f64)> = Vec::new();
    renderer.keep_overlay_atlas(&overlay.atlas).map_err(|e| e.to_string())?;
    let atlas = (overlay.atlas.width, 4 * overlay.atlas.words().len() as u64);
    eprintln!("daylit view: {} (drag to turn, scroll to zoom, H for help)", scene.path.display());
    let mut warned = Vec::new();
    crate::cli::render::warn_unresolved(scene, &mut warned);
    while args.frames == 0 || presented < args.frames {
        let mut camera_moved = false;
        for input in window.poll() {
            match input {
                Input::Quit => return Ok(()),
                Input::Resized(w, h) => {
                    presenter.resized(w, h);
                    if w > 0 && h > 0 {
                        scene.set_output_size(w, h);
                    }
                }
                Input::TogglePause => paused = !paused,
                Input::ToggleHelp => help = !help,
                Input::Screenshot => shot_wanted = true,
                Input::ShiftTime(minutes) => {
                    let instant = scene.instant + chrono::Duration::minutes(minutes);
                    scene.set_instant(instant).map_err(|e| e.to_string())?;
                    let el = scene.lighting.sun.apparent_elevation_deg();
                    message = format!("{} UTC, sun {el:.1} deg up", instant.format("%Y-%m-%d %H:%M"));
                }
                Input::NextShadowTechnique => {
                    scene.file.shadows.technique =
                        crate::cli::ar::run::controls::next_technique(scene.file.shadows.technique);
                    message = format!("shadows: {:?}", scene.file.shadows.technique).to_lowercase();
                    crate::cli::render::warn_unresolved(scene, &mut warned);
                }
                Input::ToggleExposure => {
                    ev = if ev >= 2 { -2 } else { ev + 1 };
                    message = format!("exposure {ev:+} EV");
                }
                other => camera_moved |= orbit.apply(other),
            }
        }
        if camera_moved {
            scene.file.camera.position = orbit.position().to_array();
            let (w, h) = (scene.camera.width, scene.camera.height);
            scene.camera = Camera::from_desc(&scene.file.camera, w, h)?;
        }
        scene.lighting.exposure_scale = auto_exposure * 2f32.powi(ev);
        if let Some((at, w, h)) = resize {
            if presented == at {
                window.set_size(w, h);
            }
        }
        shot_wanted |= args.screenshot_at.contains(&presented);
        // The frame at the swapchain's size (which the surface may clamp the window's to).
        let Some(extent) = presenter.prepare().map_err(|e| e.to_string())? else {
            // Minimised: nothing to draw on; wait for the window to come back.
            std::thread::sleep(std::time::Duration::from_millis(16));
            continue;
        };
        if (extent.width, extent.height) != (scene.camera.width, scene.camera.height) {
            scene.set_output_size(extent.width, extent.height);
        }
        // The passes' GPU times arrive when their frame retires, two frames on.
        let mut profiler = Profiler::default();
        let mut lines = Vec::new();
        if !args.no_overlay {
            let gpu: f64 = last_passes.iter().map(|p| p.1).sum();
            lines.push(format!("frame {:.1} ms, GPU {gpu:.1} ms{}", ms(last), if paused { " (paused)" } else { "" }));
            lines.extend(last_passes.iter().take(8).map(|(n, t)| format!("  {n} {t:.2} ms")));
            if reused {
                lines.push("  (nothing changed: the last frame's image is shown)".into());
            }
            if !message.is_empty() {
                lines.push(message.clone());
            }
            lines.push("H: help".into());
            if help {
                lines.extend(window::HELP.iter().map(|l| l.to_string()));
                lines.push("drag: orbit, scroll: zoom".into());
            }
        }
        let frame = WindowFrame {
            overlay: overlay.atlas.layout(&lines, (0, 0), (extent.width, extent.height)),
            atlas,
            screenshot: shot_wanted,
        };
        let refresh = if paused { WindowRefresh::Hold } else { WindowRefresh::IfChanged };
        last = Instant::now();
        let mut acquire = |slot: usize| presenter.acquire(slot);
        let shown = renderer.present(scene, frame, refresh, &mut acquire, &mut profiler).map_err(|e| e.to_string())?;
        let retired: Vec<(String, f64)> = profiler
            .spans
            .iter()
            .filter(|s| s.track == Track::Gpu)
            .map(|s| (s.name.clone(), s.duration_ns as f64 * 1e-6))
            .collect();
        // A frame that reran only the copy of the last one's image keeps the times of the
        // last frame that rendered.
        if !retired.is_empty() && !retired.iter().any(|(n, _)| n == "reuse-frame") {
            last_passes = retired;
            last_passes.sort_by(|a, b| b.1.total_cmp(&a.1));
        }
        let Some(shown) = shown else { continue };
        reused = shown.reused;
        let result = presenter.present_acquired().map_err(|e| e.to_string())?;
        if let Some(bytes) = shown.presented {
            let (sw, sh, rgb) = presenter.screenshot_of(&bytes);
            std::fs::create_dir_all(&args.output).map_err(|e| format!("{}: {e}", args.output.display()))?;
            let path = args.output.join(format!("screenshot_{presented:04}.png"));
            output::write_rgb_png(sw, sh, &rgb, &path)?;
            eprintln!("daylit view: screenshot {}", path.display());
            shot_wanted = false;
        }
        if result == Presented::Shown {
            presented += 1;
        }
    }
    eprintln!("daylit view: presented {presented} frames ({:?})", presenter.mode);
    Ok(())
}

fn ms(since: Instant) -> f64 {
    since.elapsed().as_secs_f64() * 1e3
}
