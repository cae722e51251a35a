//! `daylit bench sky-light`: each sky-light mode over its knobs, on the default scene and a
//! dense one (blocks close together, a building, a torus and a pole beside them). Per
//! configuration: the GPU time of the sky-light passes per frame (median after the first
//! frame, which also runs the geometry-only precomputations) and of that first frame, the
//! buffers' memory, the mean relative error and RMSE of the HDR image and FLIP of the LDR
//! image against the path-traced truth (every bounce), and the error of the `indirect` AOV
//! against the truth's bounce light (full path tracing minus the direct light). CSV, JSON,
//! Markdown, a scatter of error against time with the Pareto front, and the radiosity
//! residual against iterations.

use std::fmt::Write as _;
use std::path::PathBuf;

use super::bench::progress;
use super::render::{check_validation, open_gpu};
use super::DeviceArgs;
use crate::cpu::path::PathSettings;
use crate::cpu::shadow::SunSampling;
use crate::cpu::CpuRenderer;
use crate::frame::FrameImages;
use crate::graph::Effect;
use crate::metrics::{flip_mean, pareto_front};
use crate::plot::{LineChart, Series};
use crate::profile::{summarise, Profiler};
use crate::renderer::{compile_for_explain, GpuRenderer};
use crate::scene::description::{SkyLightDesc, SkyLightMode};
use crate::scene::{Aov, Scene};

#[derive(Debug, clap::Args)]
pub struct BenchSkyLightArgs {
    /// Scenes: "default" and "dense", comma separated.
    #[arg(long, value_delimiter = ',', default_value = "default,dense")]
    pub scenes: Vec<String>,
    /// Each mode at its defaults only.
    #[arg(long)]
    pub quick: bool,
    /// GPU frames timed per configuration after the first.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub frames: u32,
    /// Samples per pixel of the path-traced truth.
    #[arg(long, default_value_t = 512, value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    pub spp: u32,
    #[arg(long, default_value_t = 160, value_parser = clap::value_parser!(u32).range(16..=4096))]
    pub width: u32,
    #[arg(long, default_value_t = 90, value_parser = clap::value_parser!(u32).range(16..=4096))]
    pub height: u32,
    #[command(flatten)]
    pub device: DeviceArgs,
    #[arg(long, default_value = "out/bench")]
    pub output: PathBuf,
}

/// Blocks close to each other and to the ground, with the default scene's building, torus and
/// pole among them: narrow streets, an overhang, concave corners.
const DENSE: &str = r#"
[site]
latitude = 1.56
longitude = 103.64
[time]
utc = "2011-05-14T02:16:00Z"
[shadows]
technique = "volumes"
[ground]
size_m = 120.0
[[object]]
name = "blocks"
generate = { shape = "blocks", triangles = 2000 }
translation = [0.0, 0.0, 0.0]
scale = 2.0
[[object]]
name = "building"
gltf = "models/building.gltf"
translation = [14.0, 0.0, -6.0]
[[object]]
name = "torus"
gltf = "models/torus.gltf"
translation = [-12.0, 0.0, 4.0]
[[object]]
name = "pole"
gltf = "models/pole.gltf"
translation = [6.0, 0.0, 12.0]
[camera]
position = [24.0, 14.0, 26.0]
target = [0.0, 1.5, 0.0]
vfov_deg = 55.0
"#;

fn load(name: &str, width: u32, height: u32) -> Result<Scene, String> {
    let assets = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    let mut scene = match name {
        "default" => Scene::load(&assets.join("scenes/default.toml")).map_err(|e| e.to_string())?,
        "dense" => Scene::from_toml(&assets.join("dense.toml"), DENSE).map_err(|e| e.to_string())?,
        other => return Err(format!("--scenes: unknown scene '{other}' (expected default or dense)")),
    };
    scene.set_output_size(width, height);
    Ok(scene)
}

/// One configuration: a mode and its knobs.
struct Config {
    label: String,
    sky_light: SkyLightDesc,
}

fn configurations(quick: bool) -> Vec<Config> {
    let base = SkyLightDesc::default();
    let with = |label: &str, f: &dyn Fn(&mut SkyLightDesc)| {
        let mut s = base.clone();
        f(&mut s);
        Config { label: label.to_string(), sky_light: s }
    };
    let mut out = vec![
        with("unoccluded", &|s| s.mode = SkyLightMode::Unoccluded),
        with("occluded", &|s| s.mode = SkyLightMode::Occluded),
        with("radiosity", &|s| s.mode = SkyLightMode::Radiosity),
    ];
    if !quick {
        for rays in [32, 512] {
            out.push(with(&format!("occluded rays={rays}"), &|s| {
                s.mode = SkyLightMode::Occluded;
                s.rays = rays;
            }));
        }
        out.push(with("occluded patch=1.0", &|s| {
            s.mode = SkyLightMode::Occluded;
            s.patch_size_m = 1.0;
        }));
        for bounce_rays in [4, 8, 32] {
            out.push(with(&format!("radiosity bounce_rays={bounce_rays}"), &|s| {
                s.mode = SkyLightMode::Radiosity;
                s.bounce_rays = bounce_rays;
            }));
        }
        for iterations in [1, 2, 4, 8] {
            out.push(with(&format!("radiosity iterations={iterations}"), &|s| {
                s.mode = SkyLightMode::Radiosity;
                s.iterations = iterations;
            }));
        }
        out.push(with("radiosity patch=1.0", &|s| {
            s.mode = SkyLightMode::Radiosity;
            s.patch_size_m = 1.0;
        }));
    }
    out
}

#[derive(serde::Serialize)]
struct Row {
    scene: String,
    config: String,
    mode: &'static str,
    elements: usize,
    memory_bytes: u64,
    first_frame_ms: f64,
    frame_ms: f64,
    relative_error: f64,
    rmse: f64,
    flip_mean: f64,
    indirect_error: f64,
    residuals: Option<Vec<f64>>,
}

struct Truth {
    full: FrameImages,
    /// Full minus direct light, per pixel: the bounce light.
    bounce: Vec<f32>,
    noise: f64,
}

/// The truth, or None when Ctrl-C stopped it.
fn truth(scene: &Scene, spp: u32) -> Option<Truth> {
    let cpu = CpuRenderer::new(scene);
    let run = |bounces| {
        let settings = PathSettings { samples_per_pixel: spp, max_bounces: bounces, seed: 1, sun: SunSampling::Point };
        cpu.path_trace(scene, &[Aov::Depth], settings, &|| {}, &mut Profiler::default())
    };
    let (full, noise) = run(None)?;
    let (direct, _) = run(Some(0))?;
    let bounce = full.hdr.iter().zip(&direct.hdr).flat_map(|(f, d)| [f[0] - d[0], f[1] - d[1], f[2] - d[2]]).collect();
    Some(Truth { full, bounce, noise: noise.relative })
}

fn luminance(p: &[f32]) -> f64 {
    crate::sky::colour::luminance(glam::Vec3::new(p[0], p[1], p[2]).as_dvec3())
}

/// Mean relative error and RMSE of the HDR luminance over the pixels that see a surface.
fn image_error(image: &FrameImages, truth: &FrameImages) -> (f64, f64) {
    let depth = &truth.aovs[&Aov::Depth];
    let pixels: Vec<usize> = (0..depth.len()).filter(|&i| depth[i] > 0.0).collect();
    let n = pixels.len().max(1) as f64;
    let (mut rel, mut sq) = (0.0, 0.0);
    for &i in &pixels {
        let (a, t) = (luminance(&image.hdr[i]), luminance(&truth.hdr[i]));
        rel += (a - t).abs() / t.max(1e-6);
        sq += (a - t).powi(2);
    }
    (rel / n, (sq / n).sqrt())
}

/// Mean |indirect - truth's bounce| over the mean of the truth's full image (luminance).
fn indirect_error(image: &FrameImages, truth: &Truth) -> f64 {
    let ind = &image.aovs[&Aov::Indirect];
    let n = truth.full.hdr.len();
    let diff: f64 = (0..n).map(|i| (luminance(&ind[3 * i..]) - luminance(&truth.bounce[3 * i..])).abs()).sum();
    let mean: f64 = truth.full.hdr.iter().map(|p| luminance(p)).sum();
    diff / mean.max(1e-12)
}

fn sky_light_passes(scene: &Scene) -> Vec<String> {
    compile_for_explain(scene, &[])
        .scheduled
        .iter()
        .filter(|p| matches!(p.effect, Effect::SkyLight | Effect::SkyOcclusion))
        .map(|p| p.name.clone())
        .collect()
}

fn memory(scene: &Scene) -> u64 {
    let s = &scene.file.sky_light;
    if s.mode == SkyLightMode::Unoccluded {
        return 0;
    }
    let sky = scene.sky_geometry();
    let sides = 2 * sky.elements.count() as u64;
    let mut bytes = (sky.elements.count() * 32 + sky.triangles.len() * 80) as u64
        + (sky.bvh.nodes.len() * 32 + sky.bvh.triangles.len() * 48) as u64
        + sides * (36 + 16);
    if s.mode == SkyLightMode::Radiosity {
        bytes += sides * s.bounce_rays as u64 * 16 + sides * 16 * 4 + (sky.bvh.ids.len() * 4) as u64;
    }
    bytes
}

fn measure(base: &Scene, name: &str, config: &Config, truth: &Truth, args: &BenchSkyLightArgs) -> Result<Row, String> {
    let mut scene = base.clone();
    scene.file.sky_light = config.sky_light.clone();
    // Elements follow the patch size (the ground keeps the grid it was loaded with).
    let geometry = scene.geometry.clone();
    scene.set_geometry(geometry);
    let (instance, mut renderer): (_, GpuRenderer) = open_gpu(&args.device, &scene)?;
    let aovs = [Aov::Depth, Aov::Indirect];
    let gpu = |e: crate::gpu::GpuError| format!("{name} {}: {e}", config.label);
    let mut first = Profiler::default();
    renderer.render(&scene, &aovs, 1, &mut first).map_err(gpu)?;
    let mut profiler = Profiler::default();
    let frame = renderer.render(&scene, &aovs, args.frames, &mut profiler).map_err(gpu)?;
    drop(renderer);
    check_validation(&instance)?;
    if let Some((what, x, y)) = frame.find_non_finite() {
        return Err(format!("{name} {}: non-finite {what} at pixel ({x}, {y})", config.label));
    }
    let passes = sky_light_passes(&scene);
    let (relative_error, rmse) = image_error(&frame, &truth.full);
    Ok(Row {
        scene: name.to_string(),
        config: config.label.clone(),
        mode: config.sky_light.mode.name(),
        elements: if config.sky_light.mode == SkyLightMode::Unoccluded {
            0
        } else {
            scene.sky_geometry().elements.count()
        },
        memory_bytes: memory(&scene),
        first_frame_ms: first.gpu_ms_per_frame(&passes).iter().sum(),
        frame_ms: summarise(&profiler.gpu_ms_per_frame(&passes)).median,
        relative_error,
        rmse,
        flip_mean: flip_mean(&truth.full.ldr, &frame.ldr, frame.width, frame.height),
        indirect_error: indirect_error(&frame, truth),
        residuals: frame.radiosity_residuals.clone(),
    })
}

pub fn run(args: BenchSkyLightArgs) -> Result<(), String> {
    let configs = configurations(args.quick);
    let mut rows = Vec::new();
    let mut noise = Vec::new();
    // Configurations the device cannot run (a buffer past its limits), with the reason.
    let mut skipped: Vec<String> = Vec::new();
    for name in &args.scenes {
        let scene = load(name, args.width, args.height)?;
        eprintln!("{name}: path tracing the truth ({} samples per pixel, every bounce and direct only)", args.spp);
        let t = truth(&scene, args.spp).ok_or(crate::interrupt::MESSAGE)?;
        noise.push((name.clone(), t.noise));
        let bar = progress(configs.len() as u64, name);
        for config in &configs {
            if crate::interrupt::requested() {
                return Err(crate::interrupt::MESSAGE.into());
            }
            match measure(&scene, name, config, &t, &args) {
                Ok(row) => rows.push(row),
                Err(e) if e.contains("the device allows at most") => {
                    bar.println(format!("skipped: {e}"));
                    skipped.push(e);
                }
                Err(e) => return Err(e),
            }
            bar.inc(1);
        }
        bar.finish_and_clear();
    }
    write(&args, &rows, &noise, &skipped)
}

fn write(args: &BenchSkyLightArgs, rows: &[Row], noise: &[(String, f64)], skipped: &[String]) -> Result<(), String> {
    let dir = &args.output;
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut csv = String::from(
        "scene,config,mode,elements,memory_bytes,first_frame_ms,frame_ms,relative_error,rmse,flip_mean,indirect_error,pareto\n",
    );
    let mut md = format!(
        "# daylit bench sky-light\n\n{}x{}. GPU ms: the sky-light passes' timestamps (effects sky light and sky occlusion); first frame: with the geometry-only precomputations (occlusion transfers, radiosity links); frame: median of {} later frames. Truth: the CPU path tracer, every bounce, {} samples per pixel (relative noise {}). Errors over the pixels that see a surface: mean relative error and RMSE of HDR luminance, LDR-FLIP; indirect: mean |indirect AOV - truth's bounce| over the truth's mean.\n",
        args.width,
        args.height,
        args.frames,
        args.spp,
        noise.iter().map(|(n, v)| format!("{n} {v:.4}")).collect::<Vec<_>>().join(", ")
    );
    let mut scenes: Vec<&str> = rows.iter().map(|r| r.scene.as_str()).collect();
    scenes.dedup();
    for scene in scenes {
        let of: Vec<&Row> = rows.iter().filter(|r| r.scene == scene).collect();
        let points: Vec<(f64, f64)> = of.iter().map(|r| (r.frame_ms.max(1e-3), r.relative_error.max(1e-5))).collect();
        let front = pareto_front(&points);
        writeln!(md, "\n## {scene}\n\n| config | elements | MiB | first frame ms | frame ms | relative error | RMSE | FLIP | indirect error | front |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|:---:|").unwrap();
        for (i, r) in of.iter().enumerate() {
            let on = front.contains(&i);
            writeln!(
                csv,
                "{},{},{},{},{},{:.3},{:.3},{:.6},{:.6},{:.5},{:.6},{}",
                r.scene,
                r.config,
                r.mode,
                r.elements,
                r.memory_bytes,
                r.first_frame_ms,
                r.frame_ms,
                r.relative_error,
                r.rmse,
                r.flip_mean,
                r.indirect_error,
                on
            )
            .unwrap();
            writeln!(
                md,
                "| {} | {} | {:.1} | {:.2} | {:.2} | {:.4} | {:.4} | {:.4} | {:.4} | {} |",
                r.config,
                r.elements,
                r.memory_bytes as f64 / (1024.0 * 1024.0),
                r.first_frame_ms,
                r.frame_ms,
                r.relative_error,
                r.rmse,
                r.flip_mean,
                r.indirect_error,
                if on { "*" } else { "" }
            )
            .unwrap();
        }
        writeln!(md, "\nPareto front (relative error against frame ms, fastest first):\n").unwrap();
        for &i in &front {
            writeln!(md, "- {}: {:.2} ms, error {:.4}", of[i].config, of[i].frame_ms, of[i].relative_error).unwrap();
        }
        if let (Some(u), Some(r)) =
            (of.iter().find(|r| r.config == "unoccluded"), of.iter().find(|r| r.config == "radiosity"))
        {
            writeln!(
                md,
                "\nradiosity against unoccluded: error {:.2}x lower, {:.2}x the frame time",
                u.relative_error / r.relative_error.max(1e-12),
                r.frame_ms / u.frame_ms.max(1e-9)
            )
            .unwrap();
        }
        let mut series: Vec<Series> = Vec::new();
        for (r, p) in of.iter().zip(&points) {
            match series.iter_mut().find(|s| s.name == r.mode) {
                Some(s) => s.points.push(*p),
                None => series.push(Series { name: r.mode.to_string(), points: vec![*p] }),
            }
        }
        let png = dir.join(format!("bench_sky_light_{scene}.png"));
        let title = format!("sky light on {scene}: error against time");
        LineChart {
            title: &title,
            x_label: "GPU ms per frame (sky-light passes)",
            y_label: "mean relative error against the path-traced truth",
            log_log: true,
            series,
            points_only: true,
            front: front.iter().map(|&i| points[i]).collect(),
        }
        .write_png(&png, 1000, 650)?;
        eprintln!("wrote {}", png.display());
        // Convergence: the residual of the default radiosity solve against iterations.
        if let Some(res) = of.iter().find(|r| r.config == "radiosity").and_then(|r| r.residuals.as_ref()) {
            let start = res.first().copied().unwrap_or(1.0).max(1e-30);
            let series = vec![Series {
                name: "residual / first".into(),
                points: res.iter().enumerate().map(|(k, r)| ((k + 1) as f64, (r / start).max(1e-12))).collect(),
            }];
            let png = dir.join(format!("bench_sky_light_{scene}_convergence.png"));
            let title = format!("radiosity on {scene}: residual against iterations");
            LineChart {
                title: &title,
                x_label: "iteration",
                y_label: "residual (sum |dB|) over the first",
                log_log: true,
                series,
                points_only: false,
                front: Vec::new(),
            }
            .write_png(&png, 1000, 650)?;
            writeln!(
                md,
                "\nRadiosity residual by iteration (over the first): {}",
                res.iter().map(|r| format!("{:.2e}", r / start)).collect::<Vec<_>>().join(", ")
            )
            .unwrap();
        }
    }
    if !skipped.is_empty() {
        writeln!(md, "\nSkipped (past the device's limits):\n").unwrap();
        for e in skipped {
            writeln!(md, "- {e}").unwrap();
        }
    }
    let json = serde_json::json!({ "skipped": skipped, "width": args.width, "height": args.height, "frames": args.frames, "spp": args.spp, "rows": rows });
    crate::output::atomic::write(
        &dir.join("bench_sky_light.json"),
        serde_json::to_string_pretty(&json).unwrap_or_default().as_bytes(),
    )?;
    super::report::write_report(dir, "bench_sky_light", &csv, &md)
}
