//! `daylit bench --compare BASE NEW`: two bench runs compared span by span from every frame's
//! time (`comparison`), written as CSV, JSON, Markdown and a plot of the ratios with their
//! intervals; the exit status says whether a span regressed beyond `--fail-above`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::comparison;
use crate::comparison::{CompareSettings, Comparison, Samples, Verdict};
use crate::output::atomic;
use crate::plot::{IntervalChart, IntervalRow};

#[derive(Debug, Clone, clap::Args)]
pub struct CompareArgs {
    /// With --compare: fail (a non-zero exit status) when a span is judged slower and its ratio of
    /// medians exceeds this, in percent ("10%" or "10").
    #[arg(long, value_parser = parse_percent)]
    pub fail_above: Option<f64>,
    /// With --compare: the confidence for the whole table (each span's interval is widened by
    /// Bonferroni over the spans compared).
    #[arg(long, default_value_t = 0.95, value_parser = parse_confidence)]
    pub confidence: f64,
    /// With --compare: the smallest change reported, in percent, of a span relative to its
    /// track's common shift. Once that shift is out, single passes of two runs of one binary
    /// still differ by up to about 15% on lavapipe on 2 cores.
    #[arg(long, default_value = "15%", value_parser = parse_percent)]
    pub min_effect: f64,
    /// With --compare: judge raw ratios, without taking out the shift common to all spans of
    /// a track (for a quiet machine, where runs do not move as a whole).
    #[arg(long)]
    pub absolute: bool,
}

fn parse_percent(s: &str) -> Result<f64, String> {
    let v: f64 = s.trim().trim_end_matches('%').parse().map_err(|_| format!("`{s}` is not a percentage"))?;
    if !(0.0..=1000.0).contains(&v) {
        return Err(format!("{v}% is outside 0% to 1000%"));
    }
    Ok(v / 100.0)
}

fn parse_confidence(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|_| format!("`{s}` is not a number"))?;
    if !(0.5..1.0).contains(&v) {
        return Err(format!("confidence {v} must be at least 0.5 and below 1 (0.95 is 95%)"));
    }
    Ok(v)
}

/// A bench directory's samples, or a samples CSV itself.
fn load(path: &Path) -> Result<Samples, String> {
    if !path.exists() {
        return Err(format!(
            "{}: no such directory or file (give a `daylit bench` output directory, which holds bench_samples.csv, or a samples CSV)",
            path.display()
        ));
    }
    let file: PathBuf = if path.is_dir() { path.join("bench_samples.csv") } else { path.to_path_buf() };
    let text = std::fs::read_to_string(&file).map_err(|e| {
        let hint = if path.is_dir() { " (written by `daylit bench` since it keeps every frame's time)" } else { "" };
        format!("{}: {e}{hint}", file.display())
    })?;
    Ok(comparison::parse_samples(&text, &file.display().to_string())?)
}

pub fn run(base: &Path, new: &Path, args: &CompareArgs, dir: &Path) -> Result<(), String> {
    let (b, n) = (load(base)?, load(new)?);
    let settings = CompareSettings {
        confidence: args.confidence,
        min_effect: args.min_effect,
        absolute: args.absolute,
        ..Default::default()
    };
    let result = comparison::compare(&b, &n, &settings);
    if result.rows.is_empty() {
        return Err(format!("{} and {} share no span to compare", base.display(), new.display()));
    }
    write(&result, base, new, dir)?;
    if let Some(threshold) = args.fail_above {
        let regressed = result.regressions_above(threshold);
        if !regressed.is_empty() {
            let names: Vec<String> =
                regressed.iter().map(|r| format!("{} ({:+.1}%)", r.span, 100.0 * (r.relative - 1.0))).collect();
            return Err(format!("regression beyond {:.0}%: {}", 100.0 * threshold, names.join(", ")));
        }
    }
    Ok(())
}

fn write(c: &Comparison, base: &Path, new: &Path, dir: &Path) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut csv = String::from(
        "backend,track,span,base_median_ms,new_median_ms,ratio,relative,low,high,verdict,base_frames,new_frames\n",
    );
    let mut md = format!(
        "# daylit bench --compare\n\nBase `{}`, new `{}`. Ratio: new median over base median. Relative: the ratio over the shift common to its track (below), with a percentile-bootstrap interval over both runs' frames ({:.2}% per span, so {:.0}% for the table as a whole); a span is slower or faster only when its whole interval lies beyond ±{:.0}%.\n\n",
        base.display(),
        new.display(),
        100.0 * c.per_span_confidence,
        100.0 * c.confidence,
        100.0 * c.min_effect
    );
    for f in &c.common {
        writeln!(
            md,
            "- Common shift of {}/{} (median ratio over its {} spans): {:.3} ({:.3} to {:.3}). A change common to every span cannot be told from the machine's run-to-run noise with one run per side; repeat the runs, or compare on a quiet machine with `--absolute`.",
            f.backend, f.track, f.spans, f.factor, f.low, f.high
        )
        .unwrap();
    }
    md.push_str(
        "\n| backend | track | span | base ms | new ms | ratio | relative | interval | verdict |\n|---|---|---|---:|---:|---:|---:|---|---|\n",
    );
    for r in &c.rows {
        writeln!(
            csv,
            "{},{},{},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{},{},{}",
            r.backend,
            r.track,
            r.span,
            r.base_median_ms,
            r.new_median_ms,
            r.ratio,
            r.relative,
            r.low,
            r.high,
            r.verdict.name(),
            r.base_frames,
            r.new_frames
        )
        .unwrap();
        writeln!(
            md,
            "| {} | {} | {} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} to {:.3} | {} |",
            r.backend,
            r.track,
            r.span,
            r.base_median_ms,
            r.new_median_ms,
            r.ratio,
            r.relative,
            r.low,
            r.high,
            r.verdict.name()
        )
        .unwrap();
    }
    for (label, keys) in [("only in the base run", &c.only_in_base), ("only in the new run", &c.only_in_new)] {
        if !keys.is_empty() {
            let names: Vec<String> = keys.iter().map(|k| format!("{}/{}", k.0, k.2)).collect();
            writeln!(md, "\nSpans {label}: {}.", names.join(", ")).unwrap();
        }
    }
    let count = |v: Verdict| c.rows.iter().filter(|r| r.verdict == v).count();
    writeln!(
        md,
        "\n{} slower, {} faster, {} no change, {} with too few frames to judge.",
        count(Verdict::Slower),
        count(Verdict::Faster),
        count(Verdict::NoChange),
        count(Verdict::TooFewSamples)
    )
    .unwrap();
    let json = serde_json::to_string_pretty(c).map_err(|e| e.to_string())?;
    atomic::write(&dir.join("bench_compare.json"), json.as_bytes())?;
    let rows: Vec<IntervalRow> = c
        .rows
        .iter()
        .filter(|r| r.verdict != Verdict::TooFewSamples && r.low.is_finite() && r.high.is_finite())
        .map(|r| IntervalRow {
            label: format!("{}/{} {}", r.backend, r.track, r.span),
            low: r.low,
            value: r.relative,
            high: r.high,
            highlight: match r.verdict {
                Verdict::Slower => Some(true),
                Verdict::Faster => Some(false),
                _ => None,
            },
        })
        .collect();
    let png = dir.join("bench_compare.png");
    let chart = IntervalChart {
        title: "new / base, median time per span, over its track's common shift",
        x_label: "relative ratio of medians (interval: bootstrap over both runs' frames)",
        rows,
        band: (1.0 / (1.0 + c.min_effect), 1.0 + c.min_effect),
    };
    chart.write_png(&png)?;
    crate::cli::report::write_report(dir, "bench_compare", &csv, &md)?;
    eprintln!("wrote {}", png.display());
    Ok(())
}
