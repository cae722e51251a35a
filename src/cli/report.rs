//! Timing tables for the terminal and for bench files.

use std::fmt::Write as _;

use crate::output::atomic;
use crate::profile;
use crate::profile::{summarise, Profiler, Track};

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

pub fn timing_table(profiler: &Profiler) -> String {
    let mut out = String::new();
    writeln!(
        out,
        "{:<6} {:<26} {:>10} {:>10} {:>10} {:>7}",
        "track", "pass / span", "min ms", "median ms", "max ms", "frames"
    )
    .unwrap();
    for (track, name, s) in timing_rows(profiler) {
        let t = match track {
            Track::Cpu => "cpu",
            Track::Gpu => "gpu",
        };
        writeln!(out, "{t:<6} {name:<26} {:>10.3} {:>10.3} {:>10.3} {:>7}", s.min, s.median, s.max, s.count).unwrap();
    }
    // Passes whose earlier output a frame kept instead of running them: not in the GPU rows.
    for (name, frames) in &profiler.reused {
        writeln!(out, "{:<6} {name:<26} {:>10} {:>10} {:>10} {frames:>7}", "reused", "-", "-", "-").unwrap();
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
