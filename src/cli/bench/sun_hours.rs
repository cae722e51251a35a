//! `daylit bench sun-hours`: what a sun-hours study costs and how right it is. On one scene,
//! a day studied exactly (rays through the BVH, on the GPU and the CPU twin) at steps of 1, 10
//! and 60 minutes, each with and without refinement, and by frames of the volumes and of a
//! shadow map at 10 and 60 minutes; then a year at 15 minutes. Every row's error is taken per
//! receiver against a reference study (the CPU twin at 1 minute, refined to 0.1 s): median,
//! 95th percentile and worst, in minutes (the year's reference is its own study refined to
//! 0.1 s). CSV, Markdown and the plot of error against time.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use crate::cli::render::{check_validation, load_scene, open_gpu, SceneOverrides};
use crate::cli::{progress, scene_path, Backend, DeviceArgs};
use crate::output::atomic;
use crate::plot::{LineChart, Series};
use crate::profile::Profiler;
use crate::renderer::sky_light::twin::sky_geometry;
use crate::renderer::sun_hours;
use crate::renderer::sun_hours::twin::plan::{PlanOverrides, StudyPlan};
use crate::renderer::sun_hours::twin::receivers::{ground_map, StudyReceivers, Wanted};
use crate::renderer::sun_hours::twin::study::{self, error_minutes as errors, Exposure, Interval};
use crate::renderer::sun_hours::twin::CpuSunVisibility;
use crate::renderer::sun_hours::GpuSunVisibility;
use crate::renderer::GpuRenderer;
use crate::scene::sun_hours_settings::GroundMapDesc;
use crate::scene::{Scene, ShadowTechnique};

#[derive(Debug, clap::Args)]
pub struct BenchSunHoursArgs {
    /// The scene (default: the bundled default scene).
    pub scene: Option<PathBuf>,
    /// The day studied (default: the scene's).
    #[arg(long)]
    pub day: Option<String>,
    /// The year studied at 15 minutes (default: the day's).
    #[arg(long)]
    pub year: Option<i32>,
    /// The shadow map whose frames are timed and measured.
    #[arg(long, value_enum, default_value = "csm")]
    pub map: ShadowTechnique,
    #[arg(long, default_value_t = 160, value_parser = clap::value_parser!(u32).range(8..=4096))]
    pub width: u32,
    #[arg(long, default_value_t = 90, value_parser = clap::value_parser!(u32).range(8..=4096))]
    pub height: u32,
    /// Ground cells per side.
    #[arg(long, default_value_t = 64, value_parser = clap::value_parser!(u32).range(2..=1024))]
    pub ground_cells: u32,
    /// Leave the year out.
    #[arg(long)]
    pub skip_year: bool,
    /// Render the year's frames too (else their time is the day's time per frame times the
    /// year's frames, and says so).
    #[arg(long)]
    pub year_frames: bool,
    #[arg(long, value_enum, value_delimiter = ',', default_value = "gpu,cpu")]
    pub backends: Vec<Backend>,
    #[command(flatten)]
    pub device: DeviceArgs,
    #[arg(long, default_value = "out/bench")]
    pub output: PathBuf,
}

#[derive(Debug, Clone, serde::Serialize)]
struct Row {
    study: String,
    method: String,
    backend: String,
    step_s: f64,
    refine_s: f64,
    sun_positions: usize,
    seconds: f64,
    ms_per_sun_position: f64,
    /// Against the reference, minutes, per receiver (frames: per pixel).
    error_median_min: Option<f64>,
    error_p95_min: Option<f64>,
    error_max_min: Option<f64>,
    extrapolated: bool,
}

struct Bench<'a> {
    scene: &'a Scene,
    receivers: StudyReceivers,
    renderer: Option<GpuRenderer>,
}

impl Bench<'_> {
    /// The exact study on `backend`: seconds per receiver, the sun positions above the horizon
    /// and the wall time.
    fn exact(
        &mut self,
        interval: &Interval,
        plan: &StudyPlan,
        backend: Backend,
    ) -> Result<(Vec<f64>, usize, f64), String> {
        let clock = plan.clock().map_err(|e| e.to_string())?;
        let bar = progress::progress(interval.samples() as u64, &format!("exact, {backend:?}"));
        let mut report = |d: u64, t: u64| {
            bar.set_length(t);
            bar.set_position(d);
        };
        let started = Instant::now();
        let (e, stats): (Vec<Exposure>, _) = match (backend, self.renderer.as_mut()) {
            (Backend::Gpu, Some(renderer)) => {
                let mut vis = GpuSunVisibility::new(renderer, self.scene, &self.receivers.receivers)
                    .map_err(|e| e.to_string())?;
                study::run(interval, &clock, &mut vis, &mut report).map_err(|e| e.to_string())?
            }
            _ => {
                let sky = sky_geometry(self.scene);
                let mut vis = CpuSunVisibility { bvh: &sky.bvh, receivers: &self.receivers.receivers };
                match study::run(interval, &clock, &mut vis, &mut report) {
                    Ok(out) => out,
                    Err(never) => match never {},
                }
            }
        };
        bar.finish_and_clear();
        Ok((e.iter().map(|x| x.seconds).collect(), stats.above_horizon, started.elapsed().as_secs_f64()))
    }

    /// Seconds per pixel by `technique`'s frames, the frames and the wall time.
    fn frames(
        &mut self,
        interval: &Interval,
        plan: &StudyPlan,
        technique: ShadowTechnique,
    ) -> Result<(Vec<f64>, usize, f64), String> {
        let clock = plan.clock().map_err(|e| e.to_string())?;
        let mut scene = self.scene.clone();
        scene.file.shadows.technique = technique;
        let renderer = self.renderer.as_mut().ok_or("frames need the GPU")?;
        let bar = progress::progress(interval.samples() as u64, &format!("{} frames", technique.name()));
        let started = Instant::now();
        let mut profiler = Profiler::default();
        let (s, frames) =
            sun_hours::frames::pixel_seconds(renderer, &mut scene, interval, &clock, &mut profiler, &mut |d, _| {
                bar.set_position(d)
            })
            .map_err(|e| e.to_string())?;
        bar.finish_and_clear();
        Ok((s, frames, started.elapsed().as_secs_f64()))
    }

    /// The pixels' entries of a per-receiver list, in pixel order (pixels that see a surface).
    fn pixels_of(&self, per_receiver: &[f64]) -> Vec<f64> {
        self.receivers.pixels.receiver.iter().flatten().map(|&i| per_receiver[i as usize]).collect()
    }

    /// A per-pixel image's entries at the pixels that see a surface.
    fn seen(&self, per_pixel: &[f64]) -> Vec<f64> {
        self.receivers.pixels.receiver.iter().zip(per_pixel).filter(|(r, _)| r.is_some()).map(|(_, s)| *s).collect()
    }
}

fn plan_for(scene: &Scene, from: &str, to: &str, step: f64, refine: f64) -> Result<StudyPlan, String> {
    let o = PlanOverrides {
        from: Some(from.into()),
        to: Some(to.into()),
        step: Some(format!("{step}s")),
        refine: Some(refine),
        shadows: Some(ShadowTechnique::Volumes),
    };
    StudyPlan::new(scene, &o).map_err(|e| e.to_string())
}

pub fn run(args: BenchSunHoursArgs) -> Result<(), String> {
    let path = scene_path(args.scene.clone());
    let overrides = SceneOverrides { width: Some(args.width), height: Some(args.height), ..Default::default() };
    let scene = load_scene(&path, &overrides)?;
    let base = StudyPlan::new(&scene, &PlanOverrides::default()).map_err(|e| e.to_string())?;
    let local_day = match base.zone {
        Some(z) => scene.instant.with_timezone(&z).date_naive(),
        None => scene.instant.date_naive(),
    };
    let day = args.day.clone().unwrap_or(local_day.to_string());
    let year = args.year.unwrap_or_else(|| day.get(..4).and_then(|y| y.parse().ok()).unwrap_or(2026));
    let ground = GroundMapDesc { cells: Some(args.ground_cells), ..Default::default() };
    let desc = &base.desc;
    let receivers = StudyReceivers::build(
        &scene,
        &desc.probes,
        ground_map(&scene, &ground, &desc.areas),
        Wanted { elements: false, ground: true, pixels: true },
    );
    let gpu = args.backends.contains(&Backend::Gpu);
    let (instance, renderer) = if gpu {
        let (i, r) = open_gpu(&args.device, &scene)?;
        (Some(i), Some(r))
    } else {
        (None, None)
    };
    let mut bench = Bench { scene: &scene, receivers, renderer };
    eprintln!(
        "bench sun-hours: {} receivers ({} pixels of {}x{}, {} ground cells, {} probes); day {day}, year {year}",
        bench.receivers.receivers.len(),
        bench.receivers.pixels.receiver.iter().flatten().count(),
        args.width,
        args.height,
        bench.receivers.ground.len(),
        bench.receivers.probes.len()
    );
    let mut rows = Vec::new();
    // The reference: the twin at a minute, refined to 0.1 s.
    let reference_plan = plan_for(&scene, &day, &day, 60.0, 0.1)?;
    let (reference, ref_suns, ref_s) = bench.exact(&reference_plan.interval, &reference_plan, Backend::Cpu)?;
    rows.push(row("day", "reference (exact)", "cpu", &reference_plan.interval, ref_suns, ref_s, None, false));
    for step in [60.0, 600.0, 3600.0] {
        for refine in [0.0, 1.0] {
            let plan = plan_for(&scene, &day, &day, step, refine)?;
            for &backend in &args.backends {
                let (s, suns, t) = bench.exact(&plan.interval, &plan, backend)?;
                let name = if refine > 0.0 { "exact, refined" } else { "exact, unrefined" };
                let b = format!("{backend:?}").to_lowercase();
                rows.push(row("day", name, &b, &plan.interval, suns, t, Some(errors(&s, &reference)), false));
            }
        }
    }
    let mut per_frame = std::collections::BTreeMap::new();
    if gpu {
        let ref_pixels = bench.pixels_of(&reference);
        for technique in [ShadowTechnique::Volumes, args.map] {
            for step in [600.0, 3600.0] {
                let plan = plan_for(&scene, &day, &day, step, 0.0)?;
                let (s, frames, t) = bench.frames(&plan.interval, &plan, technique)?;
                let e = errors(&bench.seen(&s), &ref_pixels);
                per_frame.insert(technique.name(), t / frames.max(1) as f64);
                let name = format!("frames, {}", technique.name());
                rows.push(row("day", &name, "gpu", &plan.interval, frames, t, Some(e), false));
            }
        }
    }
    if !args.skip_year {
        let (from, to) = (format!("{year}-01-01"), format!("{year}-12-31"));
        // The year's reference: its own study refined to 0.1 s on the twin (a minute's step
        // over a year would take the twin hours).
        let reference_plan = plan_for(&scene, &from, &to, 900.0, 0.1)?;
        let (reference, suns, t) = bench.exact(&reference_plan.interval, &reference_plan, Backend::Cpu)?;
        rows.push(row("year", "reference (exact, 0.1 s)", "cpu", &reference_plan.interval, suns, t, None, false));
        for refine in [0.0, 1.0] {
            let plan = plan_for(&scene, &from, &to, 900.0, refine)?;
            for &backend in &args.backends {
                let (s, suns, t) = bench.exact(&plan.interval, &plan, backend)?;
                let name = if refine > 0.0 { "exact, refined" } else { "exact, unrefined" };
                let b = format!("{backend:?}").to_lowercase();
                rows.push(row("year", name, &b, &plan.interval, suns, t, Some(errors(&s, &reference)), false));
            }
        }
        if gpu {
            let plan = plan_for(&scene, &from, &to, 900.0, 0.0)?;
            let clock = plan.clock().map_err(|e| e.to_string())?;
            let up = (0..plan.interval.samples())
                .filter(|&k| clock.position(plan.interval.at(k)).apparent_elevation_deg() > 0.0)
                .count();
            for technique in [ShadowTechnique::Volumes, args.map] {
                let name = format!("frames, {}", technique.name());
                if args.year_frames {
                    let (_, frames, t) = bench.frames(&plan.interval, &plan, technique)?;
                    rows.push(row("year", &name, "gpu", &plan.interval, frames, t, None, false));
                } else if let Some(&each) = per_frame.get(technique.name()) {
                    rows.push(row("year", &name, "gpu", &plan.interval, up, each * up as f64, None, true));
                }
            }
        }
    }
    drop(bench);
    if let Some(instance) = instance {
        check_validation(&instance)?;
    }
    write(&args, &rows)
}

#[allow(clippy::too_many_arguments)]
fn row(
    study: &str,
    method: &str,
    backend: &str,
    i: &Interval,
    suns: usize,
    seconds: f64,
    e: Option<[f64; 3]>,
    extrapolated: bool,
) -> Row {
    Row {
        study: study.into(),
        method: method.into(),
        backend: backend.into(),
        step_s: i.step_s,
        refine_s: i.refine_s,
        sun_positions: suns,
        seconds,
        ms_per_sun_position: 1e3 * seconds / suns.max(1) as f64,
        error_median_min: e.map(|e| e[0]),
        error_p95_min: e.map(|e| e[1]),
        error_max_min: e.map(|e| e[2]),
        extrapolated,
    }
}

fn write(args: &BenchSunHoursArgs, rows: &[Row]) -> Result<(), String> {
    std::fs::create_dir_all(&args.output).map_err(|e| format!("{}: {e}", args.output.display()))?;
    let mut csv = csv::Writer::from_writer(Vec::new());
    for r in rows {
        csv.serialize(r).map_err(|e| e.to_string())?;
    }
    let bytes = csv.into_inner().map_err(|e| e.to_string())?;
    atomic::write(&args.output.join("bench_sun_hours.csv"), &bytes).map_err(|e| e.to_string())?;
    let opt = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.3}"));
    let mut md = String::from(
        "| study | method | backend | step (s) | refine (s) | sun positions | time (s) | ms per position | error median (min) | p95 (min) | worst (min) |\n|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for r in rows {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {:.3}{} | {:.3} | {} | {} | {} |",
            r.study,
            r.method,
            r.backend,
            r.step_s,
            r.refine_s,
            r.sun_positions,
            r.seconds,
            if r.extrapolated { " (extrapolated)" } else { "" },
            r.ms_per_sun_position,
            opt(r.error_median_min),
            opt(r.error_p95_min),
            opt(r.error_max_min)
        );
    }
    atomic::write(&args.output.join("bench_sun_hours.md"), md.as_bytes()).map_err(|e| e.to_string())?;
    print!("{md}");
    let mut series: Vec<Series> = Vec::new();
    for r in rows.iter().filter(|r| r.study == "day") {
        let Some(e) = r.error_p95_min else { continue };
        let name = format!("{} ({})", r.method, r.backend);
        let point = (r.seconds, e.max(1e-3));
        match series.iter_mut().find(|s| s.name == name) {
            Some(s) => s.points.push(point),
            None => series.push(Series { name, points: vec![point] }),
        }
    }
    LineChart {
        title: "Sun hours over a day: error against time",
        x_label: "study time (s)",
        y_label: "95th-percentile error per receiver (min; 0 drawn at 0.001)",
        log_log: true,
        series,
        points_only: true,
        front: Vec::new(),
    }
    .write_png(&args.output.join("bench_sun_hours.png"), 900, 600)
    .map_err(|e| e.to_string())?;
    eprintln!("wrote {}", args.output.join("bench_sun_hours.{csv,md,png}").display());
    Ok(())
}
