//! Timing tables for the terminal and for bench files.

use std::fmt::Write as _;

use crate::output::atomic;
use crate::profile;
use crate::profile::{human_bytes, summarise, Profiler, Track};

/// One row per (track, span name): min / median / max in ms, in first-seen order.
pub fn timing_rows(profiler: &Profiler) -> Vec<(Track, String, profile::Summary)> {
    let durations = profiler.durations_ms();
    let mut order: Vec<(Track, String)> = Vec::new();
    for s in &profiler.spans {
        let key = (s.track, s.name.clone());
        if !order.contains(&key) {
            order.push(key);
        }
    }
    order.sort_by_key(|k| k.0);
    order
        .into_iter()
        .map(|k| {
            let s = summarise(&durations[&k]);
            (k.0, k.1, s)
        })
        .collect()
}

/// The timing table; GPU rows also give the invocations the device counted (vertex, fragment
/// and compute, the median frame's) and the bytes the pass declares it reads and writes.
pub fn timing_table(profiler: &Profiler) -> String {
    let mut out = String::new();
    writeln!(
        out,
        "{:<6} {:<26} {:>10} {:>10} {:>10} {:>7} {:>12} {:>11}",
        "track", "pass / span", "min ms", "median ms", "max ms", "frames", "invocations", "declared"
    )
    .unwrap();
    let stats = profiler.median_statistics();
    let memory = profiler.last_memory();
    for (track, name, s) in timing_rows(profiler) {
        let t = match track {
            Track::Cpu => "cpu",
            Track::Gpu => "gpu",
        };
        let (mut invocations, mut declared) = (String::new(), String::new());
        if track == Track::Gpu {
            if let Some(st) = stats.get(&name) {
                invocations = (st.vertex_invocations + st.fragment_invocations + st.compute_invocations).to_string();
            }
            if let Some(m) = memory.and_then(|m| m.pass(&name)) {
                declared = human_bytes(m.read + m.written);
            }
        }
        writeln!(
            out,
            "{t:<6} {name:<26} {:>10.3} {:>10.3} {:>10.3} {:>7} {invocations:>12} {declared:>11}",
            s.min, s.median, s.max, s.count
        )
        .unwrap();
    }
    // Passes whose earlier output a frame kept instead of running them: not in the GPU rows.
    for (name, frames) in &profiler.reused {
        writeln!(out, "{:<6} {name:<26} {:>10} {:>10} {:>10} {frames:>7}", "reused", "-", "-", "-").unwrap();
    }
    out
}

/// `--stats`: per GPU pass the pipeline statistics (median over the frames) and the memory its
/// graph declares; the frame's transient, persistent and peak memory below.
pub fn statistics_table(profiler: &Profiler) -> String {
    let mut out = String::new();
    let stats = profiler.median_statistics();
    let memory = profiler.last_memory();
    if stats.is_empty() {
        writeln!(out, "pipeline statistics: the device cannot count them (no pipelineStatisticsQuery)").unwrap();
    }
    writeln!(
        out,
        "{:<26} {:>10} {:>10} {:>10} {:>10} {:>11} {:>11} {:>10} {:>10} {:>10}",
        "pass", "ia verts", "vs inv", "clip in", "clip out", "fs inv", "cs inv", "reads", "writes", "alive"
    )
    .unwrap();
    // The passes in the order the last frame ran them.
    let order: Vec<&str> = match memory {
        Some(m) => m.passes.iter().map(|(n, _)| n.as_str()).collect(),
        None => stats.keys().map(|n| n.as_str()).collect(),
    };
    for name in order {
        let st = stats.get(name).copied().unwrap_or_default();
        let m = memory.and_then(|m| m.pass(name)).copied().unwrap_or_default();
        writeln!(
            out,
            "{name:<26} {:>10} {:>10} {:>10} {:>10} {:>11} {:>11} {:>10} {:>10} {:>10}",
            st.input_vertices,
            st.vertex_invocations,
            st.clipping_invocations,
            st.clipping_primitives,
            st.fragment_invocations,
            st.compute_invocations,
            human_bytes(m.read),
            human_bytes(m.written),
            human_bytes(m.transient_alive)
        )
        .unwrap();
    }
    if let Some(m) = memory {
        writeln!(out, "memory: {}", m.summary()).unwrap();
    }
    out
}

/// Writes `DIR/STEM.csv` and `DIR/STEM.md` and prints the Markdown.
pub fn write_report(dir: &std::path::Path, stem: &str, csv: &str, md: &str) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let (c, m) = (dir.join(format!("{stem}.csv")), dir.join(format!("{stem}.md")));
    atomic::write(&c, csv.as_bytes())?;
    atomic::write(&m, md.as_bytes())?;
    print!("{md}");
    eprintln!("wrote {} and {}", c.display(), m.display());
    Ok(())
}
