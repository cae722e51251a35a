//! The viewer's window loop: events, the orbit camera, frames, the overlay, screenshots.

use std::time::Instant;

use crate::cli;
use crate::cli::render::{check_validation, validation_for};
use crate::cli::view::ViewArgs;
use crate::output;
use crate::overlay::Overlay;
use crate::profile::{Profiler, Track};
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
    let mut image = None;
    let mut last_passes: Vec<(String, f64)> = Vec::new();
    eprintln!("daylit view: {} (drag to turn, scroll to zoom, H for help)", scene.path.display());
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
        let mut profiler = Profiler::default();
        if !paused || image.is_none() {
            let frame = renderer.render(scene, &[], 1, &mut profiler).map_err(|e| e.to_string())?;
            image = Some(frame);
        }
        let Some(frame) = image.as_ref() else { break };
        let mut rgba: Vec<u8> = frame.ldr.iter().flat_map(|p| *p).collect();
        let passes: Vec<(String, f64)> = profiler
            .spans
            .iter()
            .filter(|s| s.track == Track::Gpu)
            .map(|s| (s.name.clone(), s.duration_ns as f64 * 1e-6))
            .collect();
        let reused = passes.is_empty();
        if !reused {
            last_passes = passes;
            last_passes.sort_by(|a, b| b.1.total_cmp(&a.1));
        }
        if !args.no_overlay {
            let gpu: f64 = last_passes.iter().map(|p| p.1).sum();
            let mut lines =
                vec![format!("frame {:.1} ms, GPU {gpu:.1} ms{}", ms(last), if paused { " (paused)" } else { "" })];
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
            overlay.draw(&mut rgba, frame.width, frame.height, &lines);
        }
        last = Instant::now();
        let (result, shot) =
            presenter.present(&rgba, frame.width, frame.height, shot_wanted).map_err(|e| e.to_string())?;
        if let Some((sw, sh, rgb)) = shot {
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
