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

use crate::cli::progress::progress;
use crate::cli::render::{check_validation, open_gpu};
use crate::cli::report;
use crate::cli::DeviceArgs;
use crate::cpu::path::PathSettings;
use crate::cpu::CpuRenderer;
use crate::gpu;
use crate::interrupt;
use crate::metrics::{flip_mean, pareto_front};
use crate::output::atomic;
use crate::plot::{LineChart, Series};
use crate::profile::{summarise, Profiler, Track};
use crate::renderer::frame::images::FrameImages;
use crate::renderer::shadows::truth::SunSampling;
use crate::renderer::sky_light::twin;
use crate::renderer::GpuRenderer;
use crate::scene::description::{CullingMask, SkyLightDesc, SkyLightMode};
use crate::scene::{Aov, Scene};
use crate::sky::colour;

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
        with("radiosity-culled", &|s| s.mode = SkyLightMode::RadiosityCulled),
    ];
    if !quick {
        for mask in [CullingMask::Bv, CullingMask::Geometry, CullingMask::Fragment] {
            out.push(with(&format!("radiosity-culled mask={}", mask.name()), &|s| {
                s.mode = SkyLightMode::RadiosityCulled;
                s.mask = mask;
            }));
        }
        for tolerance in [1e-2, 1e-3] {
            out.push(with(&format!("radiosity tolerance={tolerance:e}"), &|s| {
                s.mode = SkyLightMode::Radiosity;
                s.tolerance = tolerance;
            }));
        }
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
    /// The still frame: everything from nothing to the converged solve.
    first_frame_ms: f64,
    /// Its parts: culling's masks (`radiosity-culling-*`) and the solve (gathers and residual sums).
    mask_ms: f64,
    solve_ms: f64,
    iterations: usize,
    /// Later frames with nothing changed (the converged solve reused).
    frame_ms: f64,
    receivers: Option<u32>,
    senders: Option<u32>,
    gathered: Option<u32>,
    /// Sides (and, as every side has the same links, form factors) culled.
    culled_fraction: Option<f64>,
    relative_error: f64,
    rmse: f64,
    flip_mean: f64,
    indirect_error: f64,
    /// Per iteration of the still frame: max|ΔB| / max|B| and the GPU ms since the solve began.
    residuals: Option<Vec<f64>>,
    residual_ms: Option<Vec<f64>>,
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
    colour::luminance(glam::Vec3::new(p[0], p[1], p[2]).as_dvec3())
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

/// The sky light's GPU passes (effects sky light and sky occlusion, by name).
fn is_sky_light_pass(name: &str) -> bool {
    ["sky-occlusion", "sky-element-irradiance", "ambient-", "radiosity-", "indirect-none"]
        .iter()
        .any(|p| name.starts_with(p))
}

/// GPU ms after each of the still frame's iterations, from the start of its solve.
fn residual_times(profiler: &Profiler, iterations: usize) -> Vec<f64> {
    let durations = profiler.durations_ms();
    let ms = |name: String| -> f64 { durations.get(&(Track::Gpu, name)).map_or(0.0, |d| d.iter().sum()) };
    let mut t = 0.0;
    (1..=iterations)
        .map(|i| {
            t += ms(format!("radiosity-gather-{i}")) + ms(format!("radiosity-residual-{i}"));
            t
        })
        .collect()
}

fn memory(scene: &Scene) -> u64 {
    let s = &scene.file.sky_light;
    if s.mode == SkyLightMode::Unoccluded {
        return 0;
    }
    let sky = twin::sky_geometry(scene);
    let sides = 2 * sky.elements.count() as u64;
    let mut bytes = (sky.elements.count() * 32 + sky.triangles.len() * 80) as u64
        + (sky.bvh.nodes.len() * 32 + sky.bvh.triangles.len() * 48) as u64
        + crate::renderer::sky_light::occlusion::visibility_bytes(scene)
        + crate::renderer::sky_light::occlusion::irradiance_bytes(scene)
        + sides * 32;
    if s.mode.radiosity() {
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
    // Every frame is timed: each runs every pass.
    renderer.reuse_unchanged_frames = false;
    let aovs = [Aov::Depth, Aov::Indirect];
    let gpu = |e: gpu::GpuError| format!("{name} {}: {e}", config.label);
    let mut first = Profiler::default();
    let first_frame = renderer.render(&scene, &aovs, 1, &mut first).map_err(gpu)?;
    let mut profiler = Profiler::default();
    let frame = renderer.render(&scene, &aovs, args.frames, &mut profiler).map_err(gpu)?;
    drop(renderer);
    check_validation(&instance)?;
    if let Some((what, x, y)) = frame.find_non_finite() {
        return Err(format!("{name} {}: non-finite {what} at pixel ({x}, {y})", config.label));
    }
    let still = first_frame.radiosity.clone();
    let (relative_error, rmse) = image_error(&frame, &truth.full);
    let sum = |v: Vec<f64>| v.iter().sum::<f64>() + 0.0;
    let culling = still.as_ref().and_then(|r| r.culling);
    let iterations = still.as_ref().map_or(0, |r| r.residuals.len());
    Ok(Row {
        scene: name.to_string(),
        config: config.label.clone(),
        mode: config.sky_light.mode.name(),
        elements: if config.sky_light.mode == SkyLightMode::Unoccluded {
            0
        } else {
            twin::sky_geometry(&scene).elements.count()
        },
        memory_bytes: memory(&scene),
        first_frame_ms: sum(first.gpu_ms_per_frame_where(is_sky_light_pass)),
        mask_ms: sum(first.gpu_ms_per_frame_where(|n| n.starts_with("radiosity-culling-"))),
        solve_ms: sum(
            first.gpu_ms_per_frame_where(|n| n.starts_with("radiosity-gather") || n.starts_with("radiosity-residual"))
        ),
        iterations,
        frame_ms: summarise(&profiler.gpu_ms_per_frame_where(is_sky_light_pass)).median,
        receivers: culling.map(|c| c.receivers),
        senders: culling.map(|c| c.senders),
        gathered: culling.map(|c| c.gathered),
        culled_fraction: culling.map(|c| c.culled_fraction()),
        relative_error,
        rmse,
        flip_mean: flip_mean(&truth.full.ldr, &frame.ldr, frame.width, frame.height),
        indirect_error: indirect_error(&frame, truth),
        residuals: still.as_ref().map(|r| r.residuals.iter().zip(&r.totals).map(|(a, t)| a / t.max(1e-30)).collect()),
        residual_ms: still.as_ref().map(|_| residual_times(&first, iterations)),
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
        let t = truth(&scene, args.spp).ok_or(interrupt::MESSAGE)?;
        noise.push((name.clone(), t.noise));
        let bar = progress(configs.len() as u64, name);
        for config in &configs {
            if interrupt::requested() {
                return Err(interrupt::MESSAGE.into());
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
        "scene,config,mode,elements,memory_bytes,first_frame_ms,mask_ms,solve_ms,iterations,frame_ms,receivers,senders,gathered,culled_fraction,relative_error,rmse,flip_mean,indirect_error,pareto\n",
    );
    let mut md = format!(
        "# daylit bench sky-light\n\n{}x{}. GPU ms: the sky-light passes' timestamps (effects sky light and sky occlusion). Still frame (to convergence): a fresh renderer's first frame, with the geometry-only precomputations (occlusion transfers, radiosity links), culling's masks and the solve to its tolerance; of it, mask ms (the `radiosity-culling-*` passes) and solve ms (gathers and residual sums). Frame: median of {} later frames with nothing changed (a converged solve is reused). Culled: the fraction of element sides that do not gather; every side has the same number of links, so it is also the fraction of form factors skipped. Truth: the CPU path tracer, every bounce, {} samples per pixel (relative noise {}). Errors over the pixels that see a surface: mean relative error and RMSE of HDR luminance, LDR-FLIP; indirect: mean |indirect AOV - truth's bounce| over the truth's mean.\n",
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
        let points: Vec<(f64, f64)> =
            of.iter().map(|r| (r.first_frame_ms.max(1e-3), r.relative_error.max(1e-5))).collect();
        let front = pareto_front(&points);
        writeln!(md, "\n## {scene}\n\n| config | elements | MiB | still frame ms | mask ms | solve ms | iterations | frame ms | culled | relative error | RMSE | FLIP | indirect error | front |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|:---:|").unwrap();
        for (i, r) in of.iter().enumerate() {
            let on = front.contains(&i);
            let opt = |v: Option<u32>| v.map_or(String::new(), |v| v.to_string());
            writeln!(
                csv,
                "{},{},{},{},{},{:.3},{:.3},{:.3},{},{:.3},{},{},{},{},{:.6},{:.6},{:.5},{:.6},{}",
                r.scene,
                r.config,
                r.mode,
                r.elements,
                r.memory_bytes,
                r.first_frame_ms,
                r.mask_ms,
                r.solve_ms,
                r.iterations,
                r.frame_ms,
                opt(r.receivers),
                opt(r.senders),
                opt(r.gathered),
                r.culled_fraction.map_or(String::new(), |c| format!("{c:.4}")),
                r.relative_error,
                r.rmse,
                r.flip_mean,
                r.indirect_error,
                on
            )
            .unwrap();
            writeln!(
                md,
                "| {} | {} | {:.1} | {:.2} | {:.2} | {:.2} | {} | {:.2} | {} | {:.4} | {:.4} | {:.4} | {:.4} | {} |",
                r.config,
                r.elements,
                r.memory_bytes as f64 / (1024.0 * 1024.0),
                r.first_frame_ms,
                r.mask_ms,
                r.solve_ms,
                r.iterations,
                r.frame_ms,
                r.culled_fraction.map_or(String::new(), |c| format!("{:.1}%", 100.0 * c)),
                r.relative_error,
                r.rmse,
                r.flip_mean,
                r.indirect_error,
                if on { "*" } else { "" }
            )
            .unwrap();
        }
        writeln!(md, "\nPareto front (relative error against still-frame ms, fastest first):\n").unwrap();
        for &i in &front {
            writeln!(md, "- {}: {:.2} ms, error {:.4}", of[i].config, of[i].first_frame_ms, of[i].relative_error)
                .unwrap();
        }
        if let Some(full) = of.iter().find(|r| r.config == "radiosity") {
            writeln!(md, "\nRadiosity caster culling against `radiosity` ({:.2} ms solve, error {:.4}):\n\n| mask | build ms | receivers | senders | gathered sides | culled (sides = form factors) | solve speed-up | still-frame speed-up | error added |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|", full.solve_ms, full.relative_error).unwrap();
            for r in of.iter().filter(|r| r.mode == "radiosity-culled") {
                writeln!(
                    md,
                    "| {} | {:.2} | {} | {} | {} | {:.1}% | {:.2}x | {:.2}x | {:+.2}% |",
                    r.config,
                    r.mask_ms,
                    r.receivers.unwrap_or(0),
                    r.senders.unwrap_or(0),
                    r.gathered.unwrap_or(0),
                    100.0 * r.culled_fraction.unwrap_or(0.0),
                    full.solve_ms / r.solve_ms.max(1e-9),
                    full.first_frame_ms / r.first_frame_ms.max(1e-9),
                    100.0 * (r.relative_error / full.relative_error.max(1e-12) - 1.0)
                )
                .unwrap();
            }
        }
        if let (Some(u), Some(r)) =
            (of.iter().find(|r| r.config == "unoccluded"), of.iter().find(|r| r.config == "radiosity"))
        {
            writeln!(
                md,
                "\nradiosity against unoccluded: error {:.2}x lower, {:.2}x the still-frame time",
                u.relative_error / r.relative_error.max(1e-12),
                r.first_frame_ms / u.first_frame_ms.max(1e-9)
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
            x_label: "GPU ms of a still frame (sky-light passes, to convergence)",
            y_label: "mean relative error against the path-traced truth",
            log_log: true,
            series,
            points_only: true,
            front: front.iter().map(|&i| points[i]).collect(),
        }
        .write_png(&png, 1000, 650)?;
        eprintln!("wrote {}", png.display());
        // Convergence: the residual of each radiosity solve against iterations and GPU time.
        let solves: Vec<&&Row> = of.iter().filter(|r| r.residuals.as_ref().is_some_and(|v| !v.is_empty())).collect();
        if !solves.is_empty() {
            let by = |x: &dyn Fn(&Row, usize) -> f64| -> Vec<Series> {
                solves
                    .iter()
                    .map(|r| Series {
                        name: r.config.clone(),
                        points: r
                            .residuals
                            .as_ref()
                            .unwrap()
                            .iter()
                            .enumerate()
                            .map(|(k, v)| (x(r, k), v.max(1e-12)))
                            .collect(),
                    })
                    .collect()
            };
            let iterations = by(&|_, k| (k + 1) as f64);
            let times = by(&|r, k| r.residual_ms.as_ref().map_or(0.0, |t| t[k]).max(1e-3));
            for (suffix, x_label, series) in
                [("iterations", "iteration", iterations), ("time", "GPU ms since the solve began", times)]
            {
                let png = dir.join(format!("bench_sky_light_{scene}_convergence_{suffix}.png"));
                let title = format!("radiosity on {scene}: residual against {suffix}");
                LineChart {
                    title: &title,
                    x_label,
                    y_label: "residual: sum |dB| / sum |B|",
                    log_log: true,
                    series,
                    points_only: false,
                    front: Vec::new(),
                }
                .write_png(&png, 1000, 650)?;
            }
            if let Some(r) = of.iter().find(|r| r.config == "radiosity") {
                let res = r.residuals.as_deref().unwrap_or_default();
                writeln!(
                    md,
                    "\nRadiosity residual by iteration (sum |dB| / sum |B|, until the tolerance): {}",
                    res.iter().map(|r| format!("{r:.2e}")).collect::<Vec<_>>().join(", ")
                )
                .unwrap();
            }
        }
    }
    if !skipped.is_empty() {
        writeln!(md, "\nSkipped (past the device's limits):\n").unwrap();
        for e in skipped {
            writeln!(md, "- {e}").unwrap();
        }
    }
    let json = serde_json::json!({ "skipped": skipped, "width": args.width, "height": args.height, "frames": args.frames, "spp": args.spp, "rows": rows });
    atomic::write(
        &dir.join("bench_sky_light.json"),
        serde_json::to_string_pretty(&json).unwrap_or_default().as_bytes(),
    )?;
    report::write_report(dir, "bench_sky_light", &csv, &md)
}
