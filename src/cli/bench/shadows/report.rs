//! What `bench shadows` writes: `bench_shadows.csv`, `.json`, `.md` and one scatter per scene
//! (`bench_shadows_<scene>.png`) of visibility RMSE against GPU time with the Pareto front.

use std::fmt::Write as _;

use crate::cli::bench::shadows::{BenchShadowsArgs, Row};
use crate::cli::report;
use crate::metrics::pareto_front;
use crate::output::atomic;
use crate::plot::{LineChart, Series};

const CSV_HEADER: &str =
    "scene,technique,config,truth,resolution,cascades,layers,memory_bytes,gpu_shadow_ms,agreement,\
wrongly_lit,wrongly_shadowed,wrongly_lit_edge,wrongly_lit_interior,wrongly_shadowed_edge,wrongly_shadowed_interior,\
rmse,rmse_edge,rmse_interior,flip_mean,shimmer,pareto\n";

/// The plotted error: RMSE of visibility, floored so a log axis can show an exact technique.
fn plotted(r: &Row) -> (f64, f64) {
    (r.gpu_shadow_ms.max(1e-3), r.error.rmse.max(1e-4))
}

fn front_of(rows: &[&Row]) -> Vec<usize> {
    pareto_front(&rows.iter().map(|r| plotted(r)).collect::<Vec<_>>())
}

fn mib(bytes: Option<u64>) -> String {
    bytes.map_or("-".into(), |b| format!("{:.1}", b as f64 / (1024.0 * 1024.0)))
}

pub fn write(args: &BenchShadowsArgs, device: &str, rows: &[Row]) -> Result<(), String> {
    let dir = &args.output;
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut csv = String::from(CSV_HEADER);
    let mut md = format!(
        "# daylit bench shadows\n\n{}x{}, GPU device: {device}. GPU ms: the shadow passes' timestamps (the graph's shadows and visibility effects), median of {} frames after a warm-up. Truth: the CPU ray tracer, point sun for hard techniques, a 16x16-ray disc sun for soft ones. Rates are fractions of the pixels of each split (edge: within 1 pixel of a truth shadow edge). FLIP: mean LDR-FLIP of the final image against the CPU twin's. Shimmer: mean |dE| of the error at fixed ground points along {} one-pixel steps of a camera looking straight down (sub-texel steps).\n",
        args.width, args.height, args.frames, args.path_frames
    );
    let mut scenes: Vec<&str> = rows.iter().map(|r| r.scene.as_str()).collect();
    scenes.dedup();
    for scene in scenes {
        let of: Vec<&Row> = rows.iter().filter(|r| r.scene == scene).collect();
        let front = front_of(&of);
        writeln!(
            md,
            "\n## {scene}\n\n| technique | config | truth | MiB | GPU ms | agree | wrongly lit (edge / interior) | wrongly shadowed (edge / interior) | RMSE (edge / interior) | FLIP | shimmer | front |\n|---|---|---|---:|---:|---:|---|---|---|---:|---:|:---:|"
        )
        .unwrap();
        for (i, r) in of.iter().enumerate() {
            let on_front = front.contains(&i);
            let e = &r.error;
            writeln!(
                csv,
                "{},{},{},{},{},{},{},{},{:.4},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.5},{},{}",
                r.scene,
                r.technique,
                r.label,
                r.truth,
                r.resolution,
                r.cascades,
                r.layers,
                r.memory_bytes.map_or(String::new(), |b| b.to_string()),
                r.gpu_shadow_ms,
                r.agreement,
                e.wrongly_lit,
                e.wrongly_shadowed,
                e.wrongly_lit_edge,
                e.wrongly_lit_interior,
                e.wrongly_shadowed_edge,
                e.wrongly_shadowed_interior,
                e.rmse,
                e.rmse_edge,
                e.rmse_interior,
                r.flip_mean,
                r.shimmer.map_or(String::new(), |v| format!("{v:.6}")),
                on_front
            )
            .unwrap();
            writeln!(
                md,
                "| {} | {} | {} | {} | {:.2} | {:.3}% | {:.4} / {:.4} | {:.4} / {:.4} | {:.4} / {:.4} | {:.4} | {} | {} |",
                r.technique,
                r.label,
                r.truth,
                mib(r.memory_bytes),
                r.gpu_shadow_ms,
                100.0 * r.agreement,
                e.wrongly_lit_edge,
                e.wrongly_lit_interior,
                e.wrongly_shadowed_edge,
                e.wrongly_shadowed_interior,
                e.rmse_edge,
                e.rmse_interior,
                r.flip_mean,
                r.shimmer.map_or("-".into(), |v| format!("{v:.5}")),
                if on_front { "*" } else { "" }
            )
            .unwrap();
        }
        writeln!(md, "\nPareto front (visibility RMSE against GPU ms, fastest first):\n").unwrap();
        for &i in &front {
            let r = of[i];
            writeln!(md, "- {} {}: {:.2} ms, RMSE {:.4}", r.technique, r.label, r.gpu_shadow_ms, r.error.rmse).unwrap();
        }
        // Exact volumes (and, on a flat ground, projection) can leave the family of shadow maps
        // off the front; their own front is what chooses among them.
        let maps: Vec<&Row> = of.iter().filter(|r| r.memory_bytes.is_some()).copied().collect();
        writeln!(md, "\nPareto front of the shadow maps alone:\n").unwrap();
        for i in front_of(&maps) {
            let r = maps[i];
            writeln!(
                md,
                "- {} {}: {:.2} ms, RMSE {:.4}, {} MiB",
                r.technique,
                r.label,
                r.gpu_shadow_ms,
                r.error.rmse,
                mib(r.memory_bytes)
            )
            .unwrap();
        }
        comparisons(&mut md, &of);
        let mut series: Vec<Series> = Vec::new();
        for r in &of {
            let name = r.technique.to_string();
            match series.iter_mut().find(|s| s.name == name) {
                Some(s) => s.points.push(plotted(r)),
                None => series.push(Series { name, points: vec![plotted(r)] }),
            }
        }
        let png = dir.join(format!("bench_shadows_{scene}.png"));
        let title = format!("shadows on {scene}: error against time");
        LineChart {
            title: &title,
            x_label: "GPU ms (shadow passes)",
            y_label: "visibility RMSE",
            log_log: true,
            series,
            points_only: true,
            front: front.iter().map(|&i| plotted(of[i])).collect(),
        }
        .write_png(&png, 1000, 650)?;
        eprintln!("wrote {}", png.display());
    }
    let json = serde_json::json!({
        "device": device, "width": args.width, "height": args.height, "frames": args.frames,
        "path_frames": args.path_frames, "rows": rows,
    });
    atomic::write(&dir.join("bench_shadows.json"), serde_json::to_string_pretty(&json).unwrap_or_default().as_bytes())?;
    report::write_report(dir, "bench_shadows", &csv, &md)
}

/// HSM at its defaults against the other filtered families at theirs, and the two soft
/// projection sample sets: ratios of error and time in the same run.
fn comparisons(md: &mut String, rows: &[&Row]) {
    let find = |t: &str, label: &str| rows.iter().find(|r| r.technique == t && r.label == label).copied();
    if let Some(h) = find("hsm", "defaults") {
        writeln!(md, "\nHSM (defaults: RMSE {:.4}, {:.2} ms) against:\n", h.error.rmse, h.gpu_shadow_ms).unwrap();
        writeln!(md, "| other | RMSE | GPU ms | HSM RMSE / other | HSM ms / other |\n|---|---:|---:|---:|---:|")
            .unwrap();
        for (t, label, name) in [
            ("csm", "defaults", "CSM+PCF"),
            ("csm", "filter=vsm", "CSM+VSM"),
            ("lvsm", "defaults", "LVSM"),
            ("evsm", "defaults", "EVSM"),
            ("msm", "defaults", "MSM"),
        ] {
            if let Some(o) = find(t, label) {
                writeln!(
                    md,
                    "| {name} | {:.4} | {:.2} | {:.2} | {:.2} |",
                    o.error.rmse,
                    o.gpu_shadow_ms,
                    h.error.rmse / o.error.rmse.max(1e-9),
                    h.gpu_shadow_ms / o.gpu_shadow_ms.max(1e-9)
                )
                .unwrap();
            }
        }
    }
    let soft: Vec<&Row> = rows.iter().filter(|r| r.technique == "projection-soft").copied().collect();
    if !soft.is_empty() {
        writeln!(md, "\nSoft projection sample sets (against the disc sun):\n\n| samples | RMSE | RMSE edge | GPU ms | ms per sample |\n|---|---:|---:|---:|---:|").unwrap();
        for r in soft {
            let n = r.sun_samples.unwrap_or(1) as f64;
            let name = format!("{} ({})", r.sun_sample_set.unwrap_or("-"), r.label);
            writeln!(
                md,
                "| {name} | {:.4} | {:.4} | {:.2} | {:.4} |",
                r.error.rmse,
                r.error.rmse_edge,
                r.gpu_shadow_ms,
                r.gpu_shadow_ms / n
            )
            .unwrap();
        }
    }
}
