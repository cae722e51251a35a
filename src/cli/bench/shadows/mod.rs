//! `daylit bench shadows`: every shadow technique over a sweep of its parameters on the
//! default scene and a long view (near plane 0.1 m, shadows out to 5 km). Per configuration:
//! the GPU time of the shadow passes (timestamps, median of frames), the shadow resources'
//! memory, wrongly-lit and wrongly-shadowed rates and the RMSE of visibility against the CPU
//! ray-traced truth (point sun for hard techniques, disc sun for soft ones), each split into
//! shadow-edge band and interior, FLIP of the final image against the CPU twin's, and the
//! shimmer along a camera path of sub-texel steps. CSV, JSON, Markdown and a scatter of error
//! against time per scene with the Pareto front marked.

mod generated;
mod report;
pub mod sweep;

use std::path::{Path, PathBuf};

use crate::camera::Camera;
use crate::cli;
use crate::cli::progress::progress;
use crate::cli::render::{check_validation, load_scene, open_gpu, SceneOverrides};
use crate::cli::DeviceArgs;
use crate::cpu::CpuRenderer;
use crate::gpu;
use crate::graph::Effect;
use crate::interrupt;
use crate::metrics::{agreement, flip_mean, shadow_error, shimmer, ShadowError, ShimmerFrame};
use crate::profile::{summarise, Profiler};
use crate::renderer::frame::images::FrameImages;
use crate::renderer::shadows::maps::Plan;
use crate::renderer::shadows::truth::{SunSampling, DISC_STRATA};
use crate::renderer::{compile_for_explain, GpuRenderer};
use crate::scene::description::CameraDesc;
use crate::scene::gltf::GltfError;
use crate::scene::shadow_settings;
use crate::scene::{Aov, Scene, ShadowTechnique};
use sweep::Config;

#[derive(Debug, clap::Args)]
pub struct BenchShadowsArgs {
    /// Scenes: "default" (the bundled scene) and "long-view" (0.1 m to 5 km), comma separated.
    #[arg(long, value_delimiter = ',', default_value = "default,long-view")]
    pub scenes: Vec<String>,
    /// Techniques, comma separated; default: every one that shadows.
    #[arg(long, value_delimiter = ',', value_parser = parse_technique)]
    pub techniques: Vec<ShadowTechnique>,
    /// Each technique at its defaults only, no sweep (a quick look, or a smoke test).
    #[arg(long)]
    pub quick: bool,
    /// Instead of the named scenes: every technique at its defaults on this many generated
    /// scenes (random casters, suns and cameras) against the truth, IoU per technique.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=100000))]
    pub sweep: Option<u32>,
    /// The family of `--sweep`'s scenes: "general" (casters of every kind near a camera on
    /// the ground) or "deck" (thin casters near a camera 10-50 m up, over a city to 5 km).
    #[arg(long, value_enum, default_value = "general")]
    pub family: crate::scene::random_scene::Family,
    /// The first seed of `--sweep` (scenes use seeds S, S+1, ...).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// GPU frames timed per configuration after a warm-up (medians are reported).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub frames: u32,
    /// Frames of the shimmer path (each a one-pixel step of a camera looking straight down).
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(2..=100))]
    pub path_frames: u32,
    #[arg(long, default_value_t = 320, value_parser = clap::value_parser!(u32).range(16..=4096))]
    pub width: u32,
    #[arg(long, default_value_t = 180, value_parser = clap::value_parser!(u32).range(16..=4096))]
    pub height: u32,
    #[command(flatten)]
    pub device: DeviceArgs,
    #[arg(long, default_value = "out/bench")]
    pub output: PathBuf,
}

fn parse_technique(s: &str) -> Result<ShadowTechnique, String> {
    ShadowTechnique::ALL.iter().copied().find(|t| t.name() == s).ok_or_else(|| {
        format!(
            "'{s}': expected one of {}",
            sweep::all_techniques().iter().map(|t| t.name()).collect::<Vec<_>>().join(", ")
        )
    })
}

/// The long view: eye 1.7 m over a 12 km plain, near plane 0.1 m, a crate 2 m away, a car at
/// 17 m, a tower at 420 m and a block 3 km out, shadows to 5 km under a low sun.
const LONG_VIEW: &str = r#"
[site]
latitude = 1.56
longitude = 103.64
[time]
utc = "2011-05-14T02:16:00Z"
[sun]
direction = [-0.7, 0.5, 0.4]
[shadows]
technique = "csm"
max_distance_m = 5000.0
[ground]
size_m = 12000.0
[[object]]
name = "crate"
generate = { shape = "blocks", triangles = 12 }
scale = 0.4
translation = [-0.2, 0.0, -1.8]
[[object]]
name = "car"
generate = { shape = "blocks", triangles = 12 }
scale = 2.0
translation = [3.0, 0.0, -15.0]
[[object]]
name = "tower"
generate = { shape = "blocks", triangles = 12 }
scale = 15.0
translation = [-25.0, 0.0, -405.0]
[[object]]
name = "block"
generate = { shape = "blocks", triangles = 12 }
scale = 120.0
translation = [320.0, 0.0, -2980.0]
[camera]
position = [0.0, 1.7, 0.0]
target = [0.0, 0.0, -6.0]
vfov_deg = 60.0
near_m = 0.1
"#;

fn load(name: &str, width: u32, height: u32) -> Result<Scene, String> {
    let mut scene = match name {
        "default" => load_scene(Path::new(cli::DEFAULT_SCENE), &SceneOverrides::default())?,
        "long-view" => {
            let no_files = |p: &Path, _: &crate::scene::gltf::NodeFilter| -> Result<_, GltfError> {
                Err(GltfError::File(format!("{}: the long-view scene reads no files", p.display())))
            };
            Scene::from_toml_with(Path::new("bench-long-view.toml"), LONG_VIEW, &no_files).map_err(|e| e.to_string())?
        }
        other => return Err(format!("--scenes: unknown scene '{other}' (expected default or long-view)")),
    };
    scene.set_output_size(width, height);
    Ok(scene)
}

/// One measured configuration.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Row {
    pub scene: String,
    pub technique: &'static str,
    pub label: String,
    /// "point" or "disc": the truth it is measured against.
    pub truth: &'static str,
    pub resolution: u32,
    pub cascades: u32,
    pub layers: u32,
    /// Bytes of the shadow-map resources (None for techniques without a map).
    pub memory_bytes: Option<u64>,
    pub gpu_shadow_ms: f64,
    pub agreement: f64,
    pub error: ShadowError,
    pub flip_mean: f64,
    /// None when the path saw no ground.
    pub shimmer: Option<f64>,
    /// `projection-soft`: the sample set over the sun's disc and its size.
    pub sun_sample_set: Option<&'static str>,
    pub sun_samples: Option<u32>,
}

/// The path for the shimmer measure: a camera straight above the ground beside the caster
/// nearest the view's camera (so its shadow is in view), as high as the camera is from that
/// caster, stepping one ground pixel to its right per frame.
struct ShimmerPath {
    scenes: Vec<Scene>,
    truth: Vec<Vec<f32>>,
    tracked: Vec<Vec<bool>>,
}

fn shimmer_path(scene: &Scene, frames: u32) -> Result<ShimmerPath, String> {
    let c = &scene.camera;
    let g = &scene.geometry;
    let nearest = g
        .objects
        .iter()
        .filter(|o| o.casts_shadows && o.index_count > 0)
        .map(|o| g.object_bounds(o))
        .map(|(lo, hi)| ((lo + hi).as_dvec3() * 0.5, (hi - lo).length() as f64))
        .min_by(|a, b| (a.0 - c.position).length().total_cmp(&(b.0 - c.position).length()))
        .ok_or("the scene has no casters to measure shimmer on")?;
    let ground = glam::DVec3::new(nearest.0.x, 0.0, nearest.0.z);
    let height = (c.position - ground).length().max(3.0 * nearest.1).max(2.0);
    let vfov = 2.0 * (0.5 * c.height as f64 / c.fy).atan().to_degrees();
    let desc = |offset: glam::DVec3| CameraDesc {
        position: (ground + glam::DVec3::Y * height + offset).to_array(),
        target: (ground + offset).to_array(),
        vfov_deg: vfov,
        intrinsics: None,
        near_m: Some(c.near),
        gltf_camera: None,
    };
    let first = Camera::from_desc(&desc(glam::DVec3::ZERO), c.width, c.height).map_err(|e| e.to_string())?;
    let step = first.right * (height / first.fx);
    let mut out = ShimmerPath { scenes: Vec::new(), truth: Vec::new(), tracked: Vec::new() };
    let cpu = CpuRenderer::new(scene);
    for k in 0..frames {
        let mut s = scene.clone();
        s.camera = Camera::from_desc(&desc(step * k as f64), c.width, c.height).map_err(|e| e.to_string())?;
        let t = cpu.render(&s, &[Aov::Visibility, Aov::Depth], &mut Profiler::default());
        let tol = 1e-4 * height as f32;
        out.tracked.push(t.aovs[&Aov::Depth].iter().map(|d| (d - height as f32).abs() < tol).collect());
        out.truth.push(t.aovs[&Aov::Visibility].clone());
        out.scenes.push(s);
    }
    Ok(out)
}

/// Median over frames of the summed GPU time of the passes named.
fn median_ms(profiler: &Profiler, names: &[String]) -> f64 {
    summarise(&profiler.gpu_ms_per_frame(names)).median
}

/// The passes the technique schedules for its shadows (the graph's "shadows" and "visibility"
/// effects): what the bench times.
fn shadow_passes(scene: &Scene, aovs: &[Aov]) -> Vec<String> {
    compile_for_explain(scene, aovs)
        .scheduled
        .iter()
        .filter(|p| matches!(p.effect, Effect::Shadows | Effect::Visibility))
        .map(|p| p.name.clone())
        .collect()
}

struct Truths {
    point: FrameImages,
    disc: FrameImages,
}

fn measure(
    renderer: &mut GpuRenderer,
    scene: &Scene,
    name: &str,
    config: &Config,
    truths: &Truths,
    path: &ShimmerPath,
    frames: u32,
) -> Result<Row, String> {
    let aovs = [Aov::Visibility];
    let mut s = scene.clone();
    s.file.shadows = config.shadows.clone();
    let gpu = |e: gpu::GpuError| format!("{} {}: {e}", config.technique.name(), config.label);
    renderer.render(&s, &aovs, 1, &mut Profiler::default()).map_err(gpu)?;
    let mut profiler = Profiler::default();
    let frame = renderer.render(&s, &aovs, frames, &mut profiler).map_err(gpu)?;
    if let Some((what, x, y)) = frame.find_non_finite() {
        return Err(format!("{} {}: non-finite {what} at pixel ({x}, {y})", config.technique.name(), config.label));
    }
    let soft = config.technique.soft();
    let truth = if soft { &truths.disc } else { &truths.point };
    let (v, t) = (&frame.aovs[&Aov::Visibility], &truth.aovs[&Aov::Visibility]);
    let error = shadow_error(v, t, frame.width, frame.height, 1);
    let a = agreement(v, t, frame.width, frame.height).fraction();
    let flip = flip_mean(&truth.ldr, &frame.ldr, frame.width, frame.height);
    let mut visibility = Vec::new();
    for p in &path.scenes {
        let mut ps = p.clone();
        ps.file.shadows = config.shadows.clone();
        let f = renderer.render(&ps, &aovs, 1, &mut Profiler::default()).map_err(gpu)?;
        visibility.push(f.aovs[&Aov::Visibility].clone());
    }
    let steps: Vec<ShimmerFrame> = visibility
        .iter()
        .zip(&path.truth)
        .zip(&path.tracked)
        .map(|((v, t), tracked)| ShimmerFrame { visibility: v, truth: t, tracked })
        .collect();
    let plan = Plan::for_scene(&s);
    let sh = &config.shadows;
    Ok(Row {
        scene: name.to_string(),
        technique: config.technique.name(),
        label: config.label.clone(),
        truth: if soft { "disc" } else { "point" },
        resolution: sh.resolution,
        cascades: plan.map_or(0, |p| p.cascades),
        layers: plan.map_or(0, |p| p.layers),
        memory_bytes: plan.map(|p| p.memory_bytes(sh.resolution, sh.moment_format)),
        gpu_shadow_ms: median_ms(&profiler, &shadow_passes(&s, &aovs)),
        agreement: a,
        error,
        flip_mean: flip,
        shimmer: shimmer(&steps, frame.width, frame.height),
        sun_sample_set: (config.technique == ShadowTechnique::ProjectionSoft)
            .then(|| sweep::sample_set_name(sh.projection_soft)),
        sun_samples: (config.technique == ShadowTechnique::ProjectionSoft).then_some(match sh.projection_soft {
            shadow_settings::SoftProjection::Uniform => 360,
            shadow_settings::SoftProjection::Geometric => 255,
        }),
    })
}

pub fn run(args: BenchShadowsArgs) -> Result<(), String> {
    if let Some(count) = args.sweep {
        return generated::run(&args, count, args.seed);
    }
    let techniques = if args.techniques.is_empty() { sweep::all_techniques() } else { args.techniques.clone() };
    let mut rows = Vec::new();
    let mut device_name = String::from("-");
    for name in &args.scenes {
        let scene = load(name, args.width, args.height)?;
        let configs = sweep::configurations(&scene.file.shadows, &techniques, args.quick);
        eprintln!(
            "{name}: {} configurations; tracing the truth (point and disc sun) and the shimmer path",
            configs.len()
        );
        let cpu = CpuRenderer::new(&scene);
        let all = [Aov::Visibility];
        let truths = Truths {
            point: cpu.render_with(&scene, &all, SunSampling::Point, &mut Profiler::default()),
            disc: cpu.render_with(
                &scene,
                &all,
                SunSampling::Disc { strata: DISC_STRATA, seed: 1 },
                &mut Profiler::default(),
            ),
        };
        let path = shimmer_path(&scene, args.path_frames)?;
        let (instance, mut renderer) = open_gpu(&args.device, &scene)?;
        // Every frame is timed: each runs every pass.
        renderer.reuse_unchanged_frames = false;
        device_name = renderer.device.info.name.clone();
        let bar = progress(configs.len() as u64, name);
        let mut result = Ok(());
        let mut warned = Vec::new();
        for config in &configs {
            if interrupt::requested() {
                result = Err(interrupt::MESSAGE.to_string());
                break;
            }
            let mut s = scene.clone();
            s.file.shadows = config.shadows.clone();
            bar.suspend(|| crate::cli::render::warn_unresolved(&s, &mut warned));
            match measure(&mut renderer, &scene, name, config, &truths, &path, args.frames) {
                Ok(row) => rows.push(row),
                Err(e) => {
                    result = Err(e);
                    break;
                }
            }
            bar.inc(1);
        }
        bar.finish_and_clear();
        drop(renderer);
        check_validation(&instance)?;
        result?;
    }
    report::write(&args, &device_name, &rows)
}
