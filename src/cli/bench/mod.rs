//! `daylit bench`: a scene for N frames on each chosen backend, per-pass medians written as
//! CSV, JSON and a Markdown table. Later techniques add their sweeps here.

mod compare;
mod materials;
mod shadows;
mod sky;
mod sky_light;
mod sky_share;
mod sun;
mod sun_hours;
mod sun_series;
mod volumes;

use std::fmt::Write as _;
use std::path::PathBuf;

use crate::cli::progress::progress;
use crate::cli::render;
use crate::cli::render::{load_scene, open_gpu, render_cpu};
use crate::cli::{parse_aovs, report, scene_path, Backend, DeviceArgs};
use crate::comparison;
use crate::gpu;
use crate::graph::PassMemory;
use crate::interrupt;
use crate::output::atomic;
use crate::profile::{human_bytes, PipelineStatistics, Profiler, Track};
use crate::renderer::frame::images;
use crate::scene;

#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct BenchArgs {
    #[command(subcommand)]
    pub what: Option<BenchWhat>,
    pub scene: Option<PathBuf>,
    #[arg(long, default_value_t = 20, value_parser = clap::value_parser!(u32).range(1..=100000))]
    pub frames: u32,
    /// Backends to time, comma separated.
    #[arg(long, value_enum, value_delimiter = ',', default_value = "gpu,cpu")]
    pub backends: Vec<Backend>,
    #[command(flatten)]
    pub device: DeviceArgs,
    #[arg(long, value_delimiter = ',')]
    pub aov: Vec<String>,
    #[command(flatten)]
    pub scene_overrides: render::SceneOverrides,
    /// Directory for bench.csv, bench.json, bench.md and bench_samples.csv (every frame's time
    /// per span); with `--compare`, for bench_compare.{csv,md,json,png}.
    #[arg(long, default_value = "out/bench")]
    pub output: PathBuf,
    /// Compare two runs instead of timing: BASE and NEW are bench output directories (their
    /// bench_samples.csv) or samples CSVs. Per span the ratio of medians with a bootstrap
    /// confidence interval and a verdict: faster, slower or no change.
    #[arg(long, num_args = 2, value_names = ["BASE", "NEW"])]
    pub compare: Option<Vec<PathBuf>>,
    #[command(flatten)]
    pub comparison: compare::CompareArgs,
}

#[derive(Debug, clap::Subcommand)]
pub enum BenchWhat {
    /// Sun algorithms: error against SPA and nanoseconds per evaluation.
    Sun(sun::BenchSunArgs),
    /// Sky models: GPU and CPU time for a full-frame sky, deviation from CIE clear skies.
    Sky(sky::BenchSkyArgs),
    /// Shadow volumes over triangle counts: pass times, silhouettes, agreement with the truth.
    ShadowVolumes(volumes::BenchVolumesArgs),
    /// Every shadow technique over a sweep of its parameters: GPU time, memory, error against
    /// the truth (edge and interior), FLIP, shimmer, and the Pareto front of error against time.
    Shadows(shadows::BenchShadowsArgs),
    /// Every sky-light mode over its knobs on the default and a dense scene: GPU time, memory,
    /// error against the path-traced truth, the indirect AOV's error, the Pareto front and the
    /// radiosity residual by iteration.
    SkyLight(sky_light::BenchSkyLightArgs),
    /// What textures and alpha masks cost: G-buffer and shadow-map depth pass times of a
    /// generated textured scene with plain, textured and alpha-masked materials, and texture
    /// memory.
    Materials(materials::BenchMaterialsArgs),
    /// Sun-hours studies: time per sun position and per study (a day, a year) exactly on the
    /// GPU and the CPU twin and by frames of the volumes and a shadow map, each with its error
    /// against a refined reference; the plot of error against time.
    SunHours(sun_hours::BenchSunHoursArgs),
}

#[derive(serde::Serialize)]
struct Row {
    backend: String,
    track: String,
    span: String,
    min_ms: f64,
    median_ms: f64,
    max_ms: f64,
    samples: usize,
    /// GPU passes: what the device counted (median frame), where it can count.
    statistics: Option<PipelineStatistics>,
    /// GPU passes: the memory the graph declares for the pass.
    memory: Option<PassMemory>,
}

pub fn run(args: BenchArgs) -> Result<(), String> {
    match args.what {
        Some(BenchWhat::Sun(a)) => return sun::run(a),
        Some(BenchWhat::Sky(a)) => return sky::run(a),
        Some(BenchWhat::ShadowVolumes(a)) => return volumes::run(a),
        Some(BenchWhat::Shadows(a)) => return shadows::run(a),
        Some(BenchWhat::SkyLight(a)) => return sky_light::run(a),
        Some(BenchWhat::Materials(a)) => return materials::run(a),
        Some(BenchWhat::SunHours(a)) => return sun_hours::run(a),
        None => {}
    }
    if let Some(runs) = &args.compare {
        return compare::run(&runs[0], &runs[1], &args.comparison, &args.output);
    }
    let path = scene_path(args.scene.clone());
    let scene = load_scene(&path, &args.scene_overrides)?;
    let aovs = parse_aovs(&args.aov)?;
    let mut rows = Vec::new();
    let mut device_name = String::from("-");
    let mut last_frames = Vec::new();
    let mut samples = comparison::Samples::new();
    for &backend in &args.backends {
        let mut profiler = Profiler::default();
        let name = match backend {
            Backend::Gpu => {
                let (instance, mut renderer) = open_gpu(&args.device, &scene)?;
                // Every frame is timed: each runs every pass.
                renderer.reuse_unchanged_frames = false;
                device_name = renderer.device.info.name.clone();
                // One warm-up frame creates the transient images and pipelines' first use, then
                // one frame at a time: on lavapipe the "GPU" is the CPU, and overlapping the next
                // frame's recording with this one's execution would blur the per-pass times.
                let bar = progress(args.frames as u64, "gpu frames");
                let frames = renderer.render(&scene, &aovs, 1, &mut Profiler::default()).and_then(|_| {
                    let mut frame = None;
                    for _ in 0..args.frames {
                        if interrupt::requested() {
                            return Err(gpu::GpuError::Interrupted);
                        }
                        frame = Some(renderer.render(&scene, &aovs, 1, &mut profiler)?);
                        bar.inc(1);
                    }
                    Ok(frame)
                });
                bar.finish_and_clear();
                // On success, error or Ctrl-C alike: every object destroyed, validation checked.
                drop(renderer);
                render::check_validation(&instance)?;
                last_frames.extend(frames.map_err(|e| e.to_string())?.map(|f| ("gpu", f)));
                add_gpu_frame_totals(&mut profiler);
                "gpu"
            }
            Backend::Cpu => {
                last_frames.push(("cpu", render_cpu(&scene, &aovs, args.frames, Default::default(), &mut profiler)?));
                "cpu"
            }
        };
        let statistics = profiler.median_statistics();
        let memory = profiler.last_memory();
        for (track, span, s) in report::timing_rows(&profiler) {
            let on_gpu = track == Track::Gpu;
            let track = match track {
                Track::Cpu => "cpu",
                Track::Gpu => "gpu",
            };
            rows.push(Row {
                backend: name.into(),
                track: track.into(),
                statistics: statistics.get(&span).copied().filter(|_| on_gpu),
                memory: memory.and_then(|m| m.pass(&span)).copied().filter(|_| on_gpu),
                span,
                min_ms: s.min,
                median_ms: s.median,
                max_ms: s.max,
                samples: s.count,
            });
        }
        for sp in &profiler.spans {
            let track = match sp.track {
                Track::Cpu => "cpu",
                Track::Gpu => "gpu",
            };
            let key = (name.to_string(), track.to_string(), sp.name.clone());
            samples.entry(key).or_default().push(sp.duration_ns as f64 * 1e-6);
        }
    }
    let accuracy = compare_with_twin(&last_frames);
    write_files(&args, &path, &scene, &device_name, &rows, accuracy)?;
    let samples_path = args.output.join("bench_samples.csv");
    atomic::write(&samples_path, comparison::samples_csv(&samples).as_bytes())?;
    eprintln!("wrote {} (every frame's time per span, for bench --compare)", samples_path.display());
    Ok(())
}

/// How far the GPU frame is from the CPU twin's (the ground truth), per pixel: the largest
/// relative error of its three HDR channels (relative to the channel, floored at 1e-3 of the
/// frame's peak so black pixels do not divide by zero).
#[derive(Debug, Clone, Copy, serde::Serialize)]
struct TwinError {
    median: f64,
    p999: f64,
    max: f64,
    pixels_beyond_half_percent: usize,
    pixels: usize,
}

fn compare_with_twin(frames: &[(&str, images::FrameImages)]) -> Option<TwinError> {
    let gpu = &frames.iter().find(|f| f.0 == "gpu")?.1;
    let cpu = &frames.iter().find(|f| f.0 == "cpu")?.1;
    let peak = cpu.hdr.iter().flat_map(|p| p[..3].iter()).fold(0f32, |m, v| m.max(*v)) as f64;
    let mut errors: Vec<f64> = gpu
        .hdr
        .iter()
        .zip(&cpu.hdr)
        .map(|(g, c)| {
            (0..3).map(|k| (g[k] as f64 - c[k] as f64).abs() / (c[k] as f64).abs().max(1e-3 * peak)).fold(0.0, f64::max)
        })
        .collect();
    errors.sort_by(|a, b| a.total_cmp(b));
    let at = |q: f64| errors[((errors.len() - 1) as f64 * q) as usize];
    Some(TwinError {
        median: at(0.5),
        p999: at(0.999),
        max: at(1.0),
        pixels_beyond_half_percent: errors.iter().filter(|&&e| e > 5e-3).count(),
        pixels: errors.len(),
    })
}

/// Sum of the GPU pass times of each frame, as one more span.
fn add_gpu_frame_totals(profiler: &mut Profiler) {
    let mut per_frame: std::collections::BTreeMap<u32, (u64, u64)> = Default::default();
    for s in profiler.spans.iter().filter(|s| s.track == Track::Gpu) {
        let e = per_frame.entry(s.frame).or_insert((u64::MAX, 0));
        e.0 = e.0.min(s.start_ns);
        e.1 = e.1.max(s.start_ns + s.duration_ns);
    }
    for (frame, (start, end)) in per_frame {
        profiler.frame = frame;
        profiler.record(comparison::FRAME_TOTAL, Track::Gpu, start, end - start);
    }
}

fn write_files(
    args: &BenchArgs,
    path: &std::path::Path,
    scene: &scene::Scene,
    device: &str,
    rows: &[Row],
    accuracy: Option<TwinError>,
) -> Result<(), String> {
    let dir = &args.output;
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut csv = String::from("backend,track,span,min_ms,median_ms,max_ms,samples");
    let counters = PipelineStatistics::default().named().map(|(n, _)| n);
    for c in counters {
        write!(csv, ",{c}").unwrap();
    }
    csv.push_str(",bytes_read,bytes_written,transient_alive_bytes,persistent_bytes\n");
    for r in rows {
        write!(
            csv,
            "{},{},{},{:.4},{:.4},{:.4},{}",
            r.backend, r.track, r.span, r.min_ms, r.median_ms, r.max_ms, r.samples
        )
        .unwrap();
        // Empty where not counted (CPU spans, a device without statistics).
        match r.statistics {
            Some(st) => st.named().iter().for_each(|(_, v)| write!(csv, ",{v}").unwrap()),
            None => counters.iter().for_each(|_| csv.push(',')),
        }
        match r.memory {
            Some(m) => writeln!(csv, ",{},{},{},{}", m.read, m.written, m.transient_alive, m.persistent).unwrap(),
            None => csv.push_str(",,,,\n"),
        }
    }
    let csv_path = dir.join("bench.csv");
    atomic::write(&csv_path, csv.as_bytes())?;
    let json = serde_json::json!({
        "scene": path.display().to_string(),
        "width": scene.camera.width,
        "height": scene.camera.height,
        "frames": args.frames,
        "device": device,
        "rows": rows,
        "gpu_vs_cpu_twin": accuracy,
    });
    let json_path = dir.join("bench.json");
    atomic::write(&json_path, serde_json::to_string_pretty(&json).unwrap_or_default().as_bytes())?;
    let mut md = format!(
        "# daylit bench\n\nScene `{}` at {}x{}, {} frames, GPU device: {}.\n\n| backend | track | span | min ms | median ms | max ms | invocations | declared |\n|---|---|---|---:|---:|---:|---:|---:|\n",
        path.display(),
        scene.camera.width,
        scene.camera.height,
        args.frames,
        device
    );
    for r in rows {
        let invocations = r
            .statistics
            .map(|s| (s.vertex_invocations + s.fragment_invocations + s.compute_invocations).to_string())
            .unwrap_or_default();
        let declared = r.memory.map(|m| human_bytes(m.read + m.written)).unwrap_or_default();
        writeln!(
            md,
            "| {} | {} | {} | {:.3} | {:.3} | {:.3} | {invocations} | {declared} |",
            r.backend, r.track, r.span, r.min_ms, r.median_ms, r.max_ms
        )
        .unwrap();
    }
    writeln!(
        md,
        "\nInvocations: vertex + fragment + compute shader invocations the device counted (pipeline statistics, the median frame; per counter in bench.csv). Declared: the bytes of the resources the pass declares it reads and writes (an upper bound: a declaration names a whole resource)."
    )
    .unwrap();
    if let Some(e) = accuracy {
        writeln!(
            md,
            "\nGPU against the CPU twin (ground truth), HDR colour, per-pixel relative error: median {:.1e}, 99.9th percentile {:.1e}, max {:.2} ({} of {} pixels beyond 0.5%: silhouette pixels where the rasteriser and the ray caster pick different triangles).",
            e.median, e.p999, e.max, e.pixels_beyond_half_percent, e.pixels
        )
        .unwrap();
    }
    let md_path = dir.join("bench.md");
    atomic::write(&md_path, md.as_bytes())?;
    print!("{md}");
    eprintln!("wrote {}, {}, {}", csv_path.display(), json_path.display(), md_path.display());
    Ok(())
}
