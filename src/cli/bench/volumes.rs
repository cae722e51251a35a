//! `daylit bench shadow-volumes`: shadow volumes over a sweep of triangle counts (a generated
//! mesh on a ground plane under an oblique sun). Per step and silhouette method: the GPU time of
//! culling, extraction, extrusion, caps and the stencil passes, the CPU twin's extraction time,
//! edges tested, silhouettes found, edges per second, and the visibility's agreement with the
//! CPU ray-traced truth. CSV, JSON, Markdown, and a log-log PNG of time against triangles with
//! each pass's fitted exponent.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::cli::progress::progress;
use crate::cli::render::{check_validation, open_gpu};
use crate::cli::report;
use crate::cli::DeviceArgs;
use crate::cpu::CpuRenderer;
use crate::interrupt;
use crate::metrics;
use crate::output::atomic;
use crate::plot::{fitted_exponent, LineChart, Series};
use crate::profile::{summarise, Profiler, Track};
use crate::renderer::shadows::volumes::twin;
use crate::renderer::shadows::volumes::twin::fill::covered_pixels;
use crate::renderer::shadows::volumes::twin::silhouette::{
    extract_per_edge, extract_per_triangle, operations_per_edge,
};
use crate::renderer::shadows::volumes::twin::{cpu_frame, CasterMode};
use crate::scene::generate::Shape;
use crate::scene::gltf::GltfError;
use crate::scene::{Aov, Scene, SilhouetteMethod};

#[derive(Debug, clap::Args)]
pub struct BenchVolumesArgs {
    /// Triangle counts of the generated mesh, comma separated.
    #[arg(long, value_delimiter = ',', default_value = "1000,4000,16000,64000,256000,1000000,4000000")]
    pub triangles: Vec<u32>,
    /// The generated mesh: sphere, terrain or blocks.
    #[arg(long, default_value = "sphere")]
    pub shape: String,
    /// GPU frames per step after one warm-up (medians are reported).
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub frames: u32,
    #[arg(long, default_value_t = 320, value_parser = clap::value_parser!(u32).range(16..=4096))]
    pub width: u32,
    #[arg(long, default_value_t = 180, value_parser = clap::value_parser!(u32).range(16..=4096))]
    pub height: u32,
    #[command(flatten)]
    pub device: DeviceArgs,
    #[arg(long, default_value = "out/bench")]
    pub output: PathBuf,
}

/// The GPU passes of the technique, grouped as the report shows them.
const GROUPS: [(&str, &[&str]); 6] = [
    ("cull", &["volume-reset", "volume-cull"]),
    ("extraction", &["silhouettes", "silhouette-facing", "silhouette-triangle-edges"]),
    ("extrusion", &["volume-extrude-args", "volume-extrude"]),
    ("caps", &["volume-caps"]),
    ("stencil", &["volume-draw-args", "volume-stencil"]),
    ("resolve", &["stencil-readout", "volume-resolve"]),
];

#[derive(Debug, Clone, serde::Serialize)]
struct Row {
    triangles: usize,
    method: &'static str,
    edge_records: usize,
    edges_tested: u32,
    silhouettes: u32,
    /// Median GPU milliseconds per group of passes, in `GROUPS` order.
    gpu_ms: Vec<f64>,
    gpu_total_ms: f64,
    cpu_extraction_ms: f64,
    gpu_edges_per_s: f64,
    predicates_per_edge: f64,
    flops_per_edge: f64,
    loads_per_edge: f64,
    agreement: f64,
    disagree_away_from_edges: usize,
    /// Pixels the stencil pass rasterises (with overdraw), clamped and extruded to infinity.
    fill_clamped_px: f64,
    fill_infinite_px: f64,
}

fn scene_text(shape: &str, triangles: u32, width: u32, height: u32) -> String {
    // The mesh is about 2 m across on a 40 m ground; the sun throws its shadow towards the
    // camera's right so both the object and its shadow fill much of the view.
    format!(
        r#"
[site]
latitude = 1.56
longitude = 103.64
[time]
utc = "2011-05-14T02:16:00Z"
[sun]
direction = [-0.6, 1.0, 0.35]
[shadows]
technique = "volumes"
[ground]
size_m = 40.0
[[object]]
name = "{shape}"
generate = {{ shape = "{shape}", triangles = {triangles} }}
scale = {scale}
[camera]
position = [4.0, 3.5, 5.0]
target = [0.6, 0.6, 0.0]
[output]
width = {width}
height = {height}
"#,
        scale = if shape == "sphere" { 1.0 } else { 0.25 },
    )
}

fn median_ms(profiler: &Profiler, names: &[&str]) -> f64 {
    // Per frame, the sum of the group's passes; then the median over frames.
    let mut per_frame: std::collections::BTreeMap<u32, f64> = Default::default();
    for s in profiler.spans.iter().filter(|s| s.track == Track::Gpu && names.contains(&s.name.as_str())) {
        *per_frame.entry(s.frame).or_default() += s.duration_ns as f64 * 1e-6;
    }
    summarise(&per_frame.into_values().collect::<Vec<_>>()).median
}

pub fn run(args: BenchVolumesArgs) -> Result<(), String> {
    let shape: Shape = serde_json::from_value(serde_json::Value::String(args.shape.clone()))
        .map_err(|_| format!("--shape '{}': expected sphere, terrain or blocks", args.shape))?;
    let _ = shape;
    let mut rows = Vec::new();
    let mut device_name = String::from("-");
    let bar = progress(args.triangles.len() as u64, "triangle counts");
    for &n in &args.triangles {
        if !(12..=16_000_000).contains(&n) {
            return Err(format!("--triangles {n} is outside 12..16000000"));
        }
        if interrupt::requested() {
            return Err(interrupt::MESSAGE.into());
        }
        let text = scene_text(&args.shape, n, args.width, args.height);
        let no_files = |p: &Path, _: &crate::scene::gltf::NodeFilter| -> Result<_, GltfError> {
            Err(GltfError::File(format!("{}: the bench scene reads no files", p.display())))
        };
        let scene = Scene::from_toml_with(Path::new("bench-shadow-volumes.toml"), &text, &no_files)
            .map_err(|e| e.to_string())?;
        let mesh = twin::volume_mesh(&scene);
        let truth = CpuRenderer::new(&scene).render(&scene, &[Aov::Visibility], &mut Profiler::default());
        let fill = |clamp: bool| {
            let mut s = scene.clone();
            s.file.shadows.volume_clamp = clamp;
            let v = cpu_frame(&s, &mesh);
            covered_pixels(&v.geometry, &mesh, &v.states, s.lighting.sun_direction.0, &s.camera)
        };
        let (fill_clamped_px, fill_infinite_px) = (fill(true), fill(false));
        for method in [SilhouetteMethod::PerEdge, SilhouetteMethod::PerTriangle] {
            let mut scene = scene.clone();
            scene.file.shadows.silhouette = method;
            let (instance, mut renderer) = open_gpu(&args.device, &scene)?;
            // Every frame is timed: each runs every pass.
            renderer.reuse_unchanged_frames = false;
            device_name = renderer.device.info.name.clone();
            let mut profiler = Profiler::default();
            let result = renderer.render(&scene, &[Aov::Visibility], 1, &mut Profiler::default()).and_then(|_| {
                let mut last = None;
                for _ in 0..args.frames {
                    last = Some(renderer.render(&scene, &[Aov::Visibility], 1, &mut profiler)?);
                }
                Ok(last)
            });
            drop(renderer);
            check_validation(&instance)?;
            let frame = result.map_err(|e| e.to_string())?.ok_or("no frame")?;
            let stats = frame.volume_stats.unwrap_or_default();
            let gpu_ms: Vec<f64> = GROUPS.iter().map(|(_, names)| median_ms(&profiler, names)).collect();
            let all: Vec<&str> = GROUPS.iter().flat_map(|(_, n)| n.iter().copied()).collect();
            let gpu_total_ms = median_ms(&profiler, &all);
            // The CPU twin's extraction, median of three after a warm-up (the thread pool's first
            // use), over the casters the frame keeps.
            let states = cpu_frame(&scene, &mesh).states;
            let active = |c: u32| states[c as usize].mode != CasterMode::Culled;
            let l = scene.lighting.sun_direction.0;
            let cpu_ms: Vec<f64> = (0..4)
                .map(|_| {
                    let t = Instant::now();
                    let s = match method {
                        SilhouetteMethod::PerEdge => extract_per_edge(&mesh, l, active),
                        SilhouetteMethod::PerTriangle => extract_per_triangle(&mesh, l, active),
                    };
                    std::hint::black_box(s);
                    t.elapsed().as_secs_f64() * 1e3
                })
                .skip(1)
                .collect();
            let a = metrics::agreement(
                &frame.aovs[&Aov::Visibility],
                &truth.aovs[&Aov::Visibility],
                frame.width,
                frame.height,
            );
            let ops =
                operations_per_edge(mesh.triangles.len(), mesh.edges.len(), method == SilhouetteMethod::PerTriangle);
            let extraction_ms = gpu_ms[1];
            rows.push(Row {
                triangles: scene.geometry.triangle_count() - 2,
                method: match method {
                    SilhouetteMethod::PerEdge => "per-edge",
                    SilhouetteMethod::PerTriangle => "per-triangle",
                },
                edge_records: mesh.edges.len(),
                edges_tested: stats.edges_tested,
                silhouettes: stats.silhouettes,
                gpu_ms,
                gpu_total_ms,
                cpu_extraction_ms: summarise(&cpu_ms).median,
                gpu_edges_per_s: if extraction_ms > 0.0 {
                    stats.edges_tested as f64 / (extraction_ms * 1e-3)
                } else {
                    0.0
                },
                predicates_per_edge: ops.predicates_per_edge,
                flops_per_edge: ops.flops_per_edge,
                loads_per_edge: ops.loads_per_edge,
                agreement: a.fraction(),
                disagree_away_from_edges: a.away_from_edges,
                fill_clamped_px,
                fill_infinite_px,
            });
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    write_reports(&args, &device_name, &rows)
}

fn write_reports(args: &BenchVolumesArgs, device: &str, rows: &[Row]) -> Result<(), String> {
    let dir = &args.output;
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut csv = String::from("triangles,method,edge_records,edges_tested,silhouettes");
    for (g, _) in GROUPS {
        write!(csv, ",gpu_{g}_ms").unwrap();
    }
    csv.push_str(",gpu_total_ms,cpu_extraction_ms,gpu_edges_per_s,predicates_per_edge,flops_per_edge,loads_per_edge,agreement,disagree_away_from_edges,fill_clamped_px,fill_infinite_px\n");
    for r in rows {
        write!(csv, "{},{},{},{},{}", r.triangles, r.method, r.edge_records, r.edges_tested, r.silhouettes).unwrap();
        for v in &r.gpu_ms {
            write!(csv, ",{v:.4}").unwrap();
        }
        writeln!(
            csv,
            ",{:.4},{:.4},{:.0},{:.3},{:.2},{:.3},{:.6},{},{:.0},{:.0}",
            r.gpu_total_ms,
            r.cpu_extraction_ms,
            r.gpu_edges_per_s,
            r.predicates_per_edge,
            r.flops_per_edge,
            r.loads_per_edge,
            r.agreement,
            r.disagree_away_from_edges,
            r.fill_clamped_px,
            r.fill_infinite_px
        )
        .unwrap();
    }
    let mut md = format!(
        "# daylit bench shadow-volumes\n\nGenerated {} on a ground plane, {}x{}, median of {} GPU frames after a warm-up, GPU device: {device}. CPU: the twin's extraction, median of 3 (all cores). Agreement: visibility thresholded at 0.5 against the CPU ray-traced truth (point sun).\n\n| triangles | method | edges tested | silhouettes | cull ms | extraction ms | extrusion ms | caps ms | stencil ms | resolve ms | GPU total ms | CPU extraction ms | edges/s (GPU) | agree | off-edge | fill clamped / infinite px |\n|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
        args.shape, args.width, args.height, args.frames
    );
    for r in rows {
        write!(md, "| {} | {} | {} | {} |", r.triangles, r.method, r.edges_tested, r.silhouettes).unwrap();
        for v in &r.gpu_ms {
            write!(md, " {v:.2} |").unwrap();
        }
        writeln!(
            md,
            " {:.2} | {:.2} | {:.3e} | {:.4}% | {} | {:.0} / {:.0} |",
            r.gpu_total_ms,
            r.cpu_extraction_ms,
            r.gpu_edges_per_s,
            100.0 * r.agreement,
            r.disagree_away_from_edges,
            r.fill_clamped_px,
            r.fill_infinite_px
        )
        .unwrap();
    }
    md.push_str("\nGrowth with triangle count (least-squares exponent k of time ~ triangles^k):\n\n| series | k |\n|---|---:|\n");
    let mut series = Vec::new();
    for method in ["per-edge", "per-triangle"] {
        let of = |f: &dyn Fn(&Row) -> f64| -> Vec<(f64, f64)> {
            rows.iter().filter(|r| r.method == method).map(|r| (r.triangles as f64, f(r))).collect()
        };
        let mut add = |name: String, pts: Vec<(f64, f64)>| {
            if let Some(k) = fitted_exponent(&pts) {
                writeln!(md, "| {name} | {k:.2} |").unwrap();
            }
            series.push(Series { name, points: pts });
        };
        if method == "per-edge" {
            for (i, (g, _)) in GROUPS.iter().enumerate() {
                add(format!("GPU {g}"), of(&|r: &Row| r.gpu_ms[i]));
            }
        } else {
            add("GPU extraction (per-triangle)".into(), of(&|r: &Row| r.gpu_ms[1]));
        }
        add(format!("CPU extraction ({method})"), of(&|r: &Row| r.cpu_extraction_ms));
    }
    md.push_str("\nOperations counted per edge record (from the code; the per-triangle figures amortise each triangle's test over its edges):\n\n| method | predicates | flops | vertex or facing loads |\n|---|---:|---:|---:|\n");
    for method in ["per-edge", "per-triangle"] {
        if let Some(r) = rows.iter().rev().find(|r| r.method == method) {
            writeln!(
                md,
                "| {method} | {:.2} | {:.1} | {:.2} |",
                r.predicates_per_edge, r.flops_per_edge, r.loads_per_edge
            )
            .unwrap();
        }
    }
    let json = serde_json::json!({ "device": device, "shape": args.shape, "width": args.width, "height": args.height, "frames": args.frames, "groups": GROUPS.iter().map(|g| g.0).collect::<Vec<_>>(), "rows": rows });
    let png = dir.join("bench_shadow_volumes.png");
    LineChart {
        title: "shadow volumes: time against triangles",
        x_label: "triangles",
        y_label: "ms",
        log_log: true,
        series,
        points_only: false,
        front: Vec::new(),
    }
    .write_png(&png, 900, 600)?;
    atomic::write(
        &dir.join("bench_shadow_volumes.json"),
        serde_json::to_string_pretty(&json).unwrap_or_default().as_bytes(),
    )?;
    report::write_report(dir, "bench_shadow_volumes", &csv, &md)?;
    eprintln!("wrote {}", png.display());
    Ok(())
}
