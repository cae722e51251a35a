use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::cli::progress;
use crate::cli::{parse_aovs, report, scene_path, Backend, DeviceArgs};
use crate::cpu::path::PathSettings;
use crate::cpu::CpuRenderer;
use crate::gpu;
use crate::gpu::{Device, GpuError, Instance, ValidationSettings};
use crate::graph;
use crate::interrupt;
use crate::output;
use crate::output::atomic;
use crate::profile::Profiler;
use crate::renderer;
use crate::renderer::frame::images::FrameImages;
use crate::renderer::shadows::truth;
use crate::renderer::shadows::truth::SunSampling;
use crate::renderer::shadows::volumes::twin;
use crate::renderer::shadows::volumes::twin::mesh;
use crate::renderer::GpuRenderer;
use crate::scene;
use crate::scene::description;
use crate::scene::{Aov, Scene, ShadowTechnique};
use crate::sky::colour;
use crate::sky::sh;

#[derive(Debug, clap::Args)]
pub struct RenderArgs {
    /// Scene file (TOML); default: the bundled default scene.
    pub scene: Option<PathBuf>,
    #[arg(long, value_enum, default_value = "gpu")]
    pub backend: Backend,
    #[command(flatten)]
    pub device: DeviceArgs,
    /// Print each pass of the frame graph as scheduled or skipped, with the reason.
    #[arg(long)]
    pub explain: bool,
    /// After the frames, print per GPU pass the pipeline statistics the device counted
    /// (vertex, fragment and compute invocations, primitives in and out of clipping) and the
    /// memory its graph declares (read, written, transient alive), and the frame's peak.
    #[arg(long)]
    pub stats: bool,
    /// Capture a frame with RenderDoc (Debian's librenderdoc, loaded at run time) into the
    /// output directory; open it in qrenderdoc. Every frame then runs its passes.
    #[arg(long)]
    pub renderdoc: bool,
    /// The frame `--renderdoc` captures, counting from 0.
    #[arg(long, requires = "renderdoc", default_value_t = 0)]
    pub capture_frame: u32,
    /// Render this many frames and report per-pass min/median/max.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=100000))]
    pub frames: u32,
    /// Write a Chrome trace-event JSON file (open it in Perfetto).
    #[arg(long)]
    pub trace: Option<PathBuf>,
    /// Extra AOVs, comma separated: depth, normal, albedo, visibility.
    #[arg(long, value_delimiter = ',')]
    pub aov: Vec<String>,
    /// Output directory; files are named after the scene.
    #[arg(long, default_value = "out")]
    pub output: PathBuf,
    #[command(flatten)]
    pub scene_overrides: SceneOverrides,
    /// The CPU twin's sun for the visibility truth: one ray to its centre (hard shadows) or
    /// its disc (256 stratified rays; soft shadows). Only with `--backend cpu`.
    #[arg(long, value_enum)]
    pub sun: Option<SunModel>,
    /// The CPU twin's light: `direct` (the sun and the SH sky light, as the GPU) or `path`
    /// (the path-traced truth: sky, sun and every bounce). Only with `--backend cpu`.
    #[arg(long, value_enum)]
    pub gi: Option<GiMode>,
    /// Path tracing: samples per pixel.
    #[arg(long, default_value_t = 64, value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    pub spp: u32,
    /// Path tracing: at most this many diffuse interreflections (0: the sun and the sky light
    /// at the first surface only; default: unlimited, ended by Russian roulette, so the
    /// estimate is unbiased).
    #[arg(long, value_parser = clap::value_parser!(u32).range(0..=10_000))]
    pub bounces: Option<u32>,
    /// Path tracing: the random seed (a render is deterministic for a seed).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum GiMode {
    Direct,
    Path,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SunModel {
    Point,
    Disc,
}

/// Changes to the scene file that `render` and `bench` take from the command line.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct SceneOverrides {
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub width: Option<u32>,
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub height: Option<u32>,
    /// Shadow technique, overriding `[shadows] technique`.
    #[arg(long, value_enum)]
    pub shadows: Option<scene::ShadowTechnique>,
    /// How sky light reaches surfaces, overriding `[sky_light] mode`: `unoccluded` (the SH
    /// irradiance at the normal), `occluded` (only the sky each surface sees) or `radiosity`
    /// (that and the light surfaces pass on to each other).
    #[arg(long, value_enum)]
    pub sky_light: Option<description::SkyLightMode>,
    /// The sky from its LUT (`on`) or evaluated per pixel (`off`), overriding `[sky] lut`.
    #[arg(long, value_enum)]
    pub sky_lut: Option<description::SkyLutMode>,
}

/// Validation is always on in debug builds and on request in release builds.
pub fn validation_for(args: &DeviceArgs) -> ValidationSettings {
    ValidationSettings { enabled: args.validate || cfg!(debug_assertions), synchronization: args.validate }
}

pub fn load_scene(path: &Path, o: &SceneOverrides) -> Result<Scene, String> {
    let mut scene = Scene::load(path).map_err(|e| e.to_string())?;
    if o.width.is_some() || o.height.is_some() {
        let w = o.width.unwrap_or(scene.camera.width);
        let h = o.height.unwrap_or(scene.camera.height);
        scene.set_output_size(w, h);
    }
    if let Some(t) = o.shadows {
        scene.file.shadows.technique = t;
    }
    if let Some(m) = o.sky_light {
        scene.file.sky_light.mode = m;
    }
    if let Some(m) = o.sky_lut {
        scene.file.sky.lut = m;
        // The lighting (LUT and SH) follows the setting.
        scene.relight();
    }
    if scene.file.shadows.technique == scene::ShadowTechnique::Volumes {
        for line in mesh::describe(&twin::volume_mesh(&scene)) {
            eprintln!("{line}");
        }
    }
    let solid = renderer::shadows::alpha_rule::solid_casters(&scene);
    for line in renderer::shadows::maps::reach::beyond_reach(&scene).into_iter().chain(solid) {
        eprintln!("warning: {line}");
    }
    Ok(scene)
}

/// Opens the GPU: instance (with validation when asked), device, renderer.
pub fn open_gpu(args: &DeviceArgs, scene: &Scene) -> Result<(Arc<Instance>, GpuRenderer), String> {
    let (instance, device) = open_device(args)?;
    let mut renderer = GpuRenderer::new(device, scene).map_err(|e| e.to_string())?;
    renderer.reuse_unchanged_frames = !args.recompute;
    Ok((instance, renderer))
}

/// Opens the GPU: instance (with validation when asked) and device.
pub fn open_device(args: &DeviceArgs) -> Result<(Arc<Instance>, Arc<gpu::Device>), String> {
    let settings = validation_for(args);
    let instance = match Instance::new(settings) {
        // A debug build without the layer installed still renders, but says so.
        Err(GpuError::NoValidationLayer) if !args.validate => {
            eprintln!("warning: {}", GpuError::NoValidationLayer);
            Instance::new(ValidationSettings::default())
        }
        other => other,
    }
    .map_err(|e| e.to_string())?;
    let instance = Arc::new(instance);
    let device = Device::new(instance.clone(), args.device).map_err(|e| e.to_string())?;
    eprintln!("device: {} ({})", device.info.name, device.info.driver.trim());
    Ok((instance, device))
}

/// Under validation, any message the layer reported fails the command (after the GPU objects
/// are gone, so their destruction is covered too).
pub fn check_validation(instance: &Instance) -> Result<(), String> {
    if !instance.settings.enabled {
        return Ok(());
    }
    let n = instance.validation.count();
    eprintln!("validation: {n} message(s)");
    if n > 0 {
        return Err(format!("the Vulkan validation layer reported {n} message(s); see above"));
    }
    Ok(())
}

pub fn run(args: RenderArgs) -> Result<(), String> {
    let path = scene_path(args.scene.clone());
    let mut profiler = Profiler::default();
    if args.sun.is_some() && args.backend != Backend::Cpu {
        return Err(
            "--sun chooses the CPU twin's shadow truth (--backend cpu); on the GPU the shadow technique decides".into(),
        );
    }
    if args.gi.is_some() && args.backend != Backend::Cpu {
        return Err("--gi chooses the CPU twin's light (--backend cpu)".into());
    }
    let scene = profiler.cpu("load scene", |_| load_scene(&path, &args.scene_overrides))?;
    let mut aovs = scene.aovs.clone();
    for a in parse_aovs(&args.aov)? {
        if !aovs.contains(&a) {
            aovs.push(a);
        }
    }
    eprintln!(
        "scene: {} ({} triangles), {}x{}, sun elevation {:.2} deg, azimuth {:.2} deg",
        path.display(),
        scene.geometry.triangle_count(),
        scene.camera.width,
        scene.camera.height,
        scene.lighting.sun.apparent_elevation_deg(),
        scene.lighting.sun.azimuth_deg
    );
    warn_unresolved(&scene, &mut Vec::new());
    let l = &scene.lighting;
    let e_sky = colour::luminance(sh::irradiance(&l.sky_sh, glam::DVec3::Z));
    eprintln!(
        "light: {} sky (T {}), sun {:.1} klux at normal incidence, sky {:.1} klux on the ground, exposure x{:.4}",
        scene.file.sky.model.name(),
        scene.file.sky.turbidity,
        colour::luminance(l.sun_colour.as_dvec3()) * std::f64::consts::PI,
        e_sky,
        l.exposure_scale
    );
    if args.explain {
        let compiled = renderer::compile_for_explain(&scene, &aovs);
        print!("{}", graph::explain(&compiled));
    }
    if args.renderdoc && args.backend != Backend::Gpu {
        return Err("--renderdoc captures the GPU's frame (--backend gpu)".into());
    }
    if args.renderdoc && args.capture_frame >= args.frames {
        return Err(format!(
            "--capture-frame {} is past the last frame (--frames {} renders frames 0 to {})",
            args.capture_frame,
            args.frames,
            args.frames - 1
        ));
    }
    let frame = match args.backend {
        Backend::Gpu => {
            // RenderDoc first: its layer only wraps instances created after it is loaded.
            let mut capture = match args.renderdoc {
                true => Some(load_renderdoc(&args.output, &path)?),
                false => None,
            };
            let (instance, mut renderer) = open_gpu(&args.device, &scene)?;
            // What a technique counts of its own work (HSM: the lookups its moments settled).
            renderer.captures.shadow_statistics = args.stats;
            let frame = match &mut capture {
                None => renderer.render(&scene, &aovs, args.frames, &mut profiler),
                Some(rd) => {
                    renderer.reuse_unchanged_frames = false;
                    render_with_capture(&mut renderer, rd, &instance, &scene, &aovs, &args, &mut profiler)
                }
            };
            // Whatever the frame's outcome, every object goes and validation has its say.
            drop(renderer);
            check_validation(&instance)?;
            frame.map_err(|e| e.to_string())?
        }
        Backend::Cpu => {
            let sun = match args.sun.unwrap_or(SunModel::Point) {
                SunModel::Point => SunSampling::Point,
                SunModel::Disc => SunSampling::Disc { strata: truth::DISC_STRATA, seed: 1 },
            };
            if args.gi == Some(GiMode::Path) {
                let settings =
                    PathSettings { samples_per_pixel: args.spp, max_bounces: args.bounces, seed: args.seed, sun };
                path_trace(&scene, &aovs, settings, &mut profiler)?
            } else {
                render_cpu(&scene, &aovs, args.frames, sun, &mut profiler)?
            }
        }
    };
    write_outputs(&frame, &args.output, &path, &mut profiler)?;
    println!("{}", report::timing_table(&profiler));
    if args.stats {
        println!("{}", report::statistics_table(&profiler));
        if let Some(h) = frame.hsm_statistics {
            println!("hsm: {}", h.describe());
        }
    }
    if let Some(trace) = &args.trace {
        let json = serde_json::to_string(&profiler.chrome_trace()).map_err(|e| e.to_string())?;
        atomic::write(trace, json.as_bytes())?;
        eprintln!("trace: {}", trace.display());
    }
    Ok(())
}

fn load_renderdoc(dir: &Path, scene_path: &Path) -> Result<gpu::renderdoc::RenderDoc, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let stem = scene_path.file_stem().and_then(|s| s.to_str()).unwrap_or("frame");
    let rd = gpu::renderdoc::RenderDoc::load(&dir.join(stem)).map_err(|e| e.to_string())?;
    eprintln!("renderdoc: {} loaded", rd.version());
    Ok(rd)
}

/// Renders `args.frames` frames one at a time, capturing `args.capture_frame` with RenderDoc.
fn render_with_capture(
    renderer: &mut GpuRenderer,
    rd: &mut gpu::renderdoc::RenderDoc,
    instance: &Instance,
    scene: &Scene,
    aovs: &[Aov],
    args: &RenderArgs,
    profiler: &mut Profiler,
) -> Result<FrameImages, GpuError> {
    let mut last = None;
    for i in 0..args.frames {
        if i > 0 && interrupt::requested() {
            return Err(GpuError::Interrupted);
        }
        if i == args.capture_frame {
            rd.start(&instance.raw);
            let frame = renderer.render(scene, aovs, 1, profiler);
            let written = rd.end(&instance.raw, i);
            last = Some(frame?);
            eprintln!("renderdoc: frame {i} captured in {}", written?.display());
        } else {
            last = Some(renderer.render(scene, aovs, 1, profiler)?);
        }
    }
    last.ok_or(GpuError::Interrupted)
}

/// The path-traced truth, with a progress bar over rows and its noise reported.
fn path_trace(
    scene: &Scene,
    aovs: &[Aov],
    settings: PathSettings,
    profiler: &mut Profiler,
) -> Result<FrameImages, String> {
    let cpu = profiler.cpu("cpu build bvh", |_| CpuRenderer::new(scene));
    let bar = progress::progress(scene.camera.height as u64, "path tracing rows");
    let tick = || bar.inc(1);
    let result = cpu.path_trace(scene, aovs, settings, &tick, profiler);
    bar.finish_and_clear();
    let (frame, noise) = result.ok_or(interrupt::MESSAGE)?;
    eprintln!(
        "path tracing: {} samples per pixel, bounces {}; standard error of luminance {:.4} rms over pixels ({:.2}% of the mean)",
        settings.samples_per_pixel,
        settings.max_bounces.map_or("unlimited (Russian roulette)".to_string(), |k| format!("at most {k}")),
        noise.rms,
        100.0 * noise.relative
    );
    Ok(frame)
}

/// Renders `frames` frames on the CPU twin; Ctrl-C stops between frames.
pub fn render_cpu(
    scene: &Scene,
    aovs: &[Aov],
    frames: u32,
    sun: SunSampling,
    profiler: &mut Profiler,
) -> Result<FrameImages, String> {
    let cpu = profiler.cpu("cpu build bvh", |_| CpuRenderer::new(scene));
    let bar = progress::progress(frames as u64, "cpu frames");
    let mut frame = profiler.cpu("cpu frame", |p| cpu.render_with(scene, aovs, sun, p));
    bar.inc(1);
    for i in 1..frames {
        if interrupt::requested() {
            return Err(interrupt::MESSAGE.into());
        }
        profiler.frame = i;
        frame = profiler.cpu("cpu frame", |p| cpu.render_with(scene, aovs, sun, p));
        bar.inc(1);
    }
    bar.finish_and_clear();
    Ok(frame)
}

fn write_outputs(frame: &FrameImages, dir: &Path, scene_path: &Path, profiler: &mut Profiler) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let stem = scene_path.file_stem().and_then(|s| s.to_str()).unwrap_or("frame");
    let png = dir.join(format!("{stem}.png"));
    let exr = dir.join(format!("{stem}.exr"));
    profiler.cpu("write exr", |_| output::write_exr(frame, &exr))?;
    profiler.cpu("write png", |_| output::write_png(frame, &png))?;
    eprintln!("wrote {} and {}", png.display(), exr.display());
    Ok(())
}

/// Says, once per technique in `warned`, where the scene's shadow map cannot resolve the
/// casters near the camera (`shadows::maps::resolution`).
pub fn warn_unresolved(scene: &Scene, warned: &mut Vec<ShadowTechnique>) {
    let t = scene.file.shadows.technique;
    if warned.contains(&t) {
        return;
    }
    warned.push(t);
    if let Some(u) = crate::renderer::shadows::maps::resolution::check(scene) {
        eprintln!("{}", u.message());
    }
}
