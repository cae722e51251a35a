//! `daylit bench sun`'s time-series section: one site, 10⁴ to 10⁶ instants a minute apart,
//! SPA exact and through `SunSeries`, on one thread and on all cores, in ns per point, with
//! the series' worst error against exact SPA; then the end-to-end `daylit sun --batch` time
//! per row (this binary run on a CSV of the series, interpolated and `--exact`) and, where
//! Python has pvlib, pvlib's vectorised NREL SPA (`spa_python`, how='numpy') on the same
//! series in the same run, with the largest difference between its angles and daylit's.

use std::fmt::Write as _;
use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

use chrono::{DateTime, Duration, Utc};
use rayon::prelude::*;

use crate::profile::summarise;
use crate::sun::series::{julian_date, SiteTerms, SunSeries};
use crate::sun::{self, angular_distance_deg, Atmosphere, Site, SunPosition};

/// The script `bench sun` runs with Python for pvlib's figures.
const PVLIB_SCRIPT: &str = include_str!("../../../scripts/pvlib_series.py");

fn instants(n: usize) -> Vec<DateTime<Utc>> {
    let start = DateTime::parse_from_rfc3339("2024-01-01T00:00:00Z").expect("a valid instant").with_timezone(&Utc);
    (0..n).map(|i| start + Duration::minutes(i as i64)).collect()
}

fn median_s(repeats: u32, mut f: impl FnMut()) -> f64 {
    let samples: Vec<f64> = (0..repeats.max(1))
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .collect();
    summarise(&samples).median
}

fn exact(site: &Site, when: &[DateTime<Utc>], atm: &Atmosphere) -> Vec<SunPosition> {
    when.iter().map(|t| sun::spa::position(site, t, atm).expect("valid inputs")).collect()
}

fn interpolated(site: &Site, when: &[DateTime<Utc>], atm: &Atmosphere) -> Vec<SunPosition> {
    let jd: Vec<f64> = when.iter().map(julian_date).collect();
    let series = SunSeries::new(jd[0], jd[jd.len() - 1], atm.delta_t_s).expect("valid span");
    let terms = SiteTerms::new(site);
    jd.iter().map(|&j| series.position_with(&terms, j, atm)).collect()
}

/// One size's row.
pub struct SeriesRow {
    pub n: usize,
    pub ns_exact_1: f64,
    pub ns_exact_all: f64,
    pub ns_series_1: f64,
    pub ns_series_all: f64,
    pub worst_deg: f64,
}

pub fn measure(n: usize, repeats: u32) -> SeriesRow {
    let site = Site::new(39.742476, -105.1786, 1830.14).expect("a valid site");
    let atm = Atmosphere { pressure_hpa: 820.0, temperature_c: 11.0, delta_t_s: 67.0 };
    let when = instants(n);
    // One thread: the exact path on at most 10⁵ instants (it scales linearly).
    let few = &when[..n.min(100_000)];
    let ns = |s: f64, k: usize| s * 1e9 / k as f64;
    let ns_exact_1 = ns(median_s(repeats.min(3), || drop(black_box(exact(&site, few, &atm)))), few.len());
    let ns_series_1 = ns(median_s(repeats, || drop(black_box(interpolated(&site, &when, &atm)))), n);
    let chunk = n.div_ceil(rayon::current_num_threads().max(1) * 4).max(1);
    let all = |f: fn(&Site, &[DateTime<Utc>], &Atmosphere) -> Vec<SunPosition>| -> Vec<SunPosition> {
        when.par_chunks(chunk).flat_map_iter(|c| f(&site, c, &atm)).collect()
    };
    let ns_exact_all = ns(median_s(repeats.min(3), || drop(black_box(all(exact)))), n);
    let ns_series_all = ns(median_s(repeats, || drop(black_box(all(interpolated)))), n);
    let (e, s) = (all(exact), interpolated(&site, &when, &atm));
    let worst_deg = e
        .iter()
        .zip(&s)
        .map(|(a, b)| angular_distance_deg(a, b).max((a.apparent_zenith_deg - b.apparent_zenith_deg).abs()))
        .fold(0.0, f64::max);
    SeriesRow { n, ns_exact_1, ns_exact_all, ns_series_1, ns_series_all, worst_deg }
}

/// The end-to-end figures for one size: `daylit sun --batch` wall time per row, interpolated
/// and `--exact`, and pvlib's when Python has it.
pub struct EndToEnd {
    pub n: usize,
    pub cli_s: f64,
    pub cli_exact_s: f64,
    pub pvlib: Option<serde_json::Value>,
    pub pvlib_note: String,
}

pub fn end_to_end(n: usize, repeats: u32, dir: &Path) -> Result<EndToEnd, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let input = dir.join(format!("sun_series_{n}.csv"));
    let mut text = String::from("latitude,longitude,elevation_m,timestamp_utc,pressure_hPa,temperature_C,delta_t\n");
    for t in instants(n) {
        writeln!(text, "39.742476,-105.1786,1830.14,{},820,11,67", t.format("%Y-%m-%dT%H:%M:%SZ")).unwrap();
    }
    std::fs::write(&input, text).map_err(|e| format!("{}: {e}", input.display()))?;
    let exe = std::env::current_exe().map_err(|e| format!("this executable: {e}"))?;
    let run = |output: &Path, exact: bool| -> Result<f64, String> {
        let mut samples = Vec::new();
        for _ in 0..repeats.max(1) {
            let mut cmd = std::process::Command::new(&exe);
            cmd.args(["sun", "--batch"]).arg(&input).arg("--output").arg(output);
            if exact {
                cmd.arg("--exact");
            }
            let t = Instant::now();
            let out = cmd.output().map_err(|e| format!("{}: {e}", exe.display()))?;
            samples.push(t.elapsed().as_secs_f64());
            if !out.status.success() {
                return Err(format!("daylit sun --batch: {}", String::from_utf8_lossy(&out.stderr)));
            }
        }
        Ok(summarise(&samples).median)
    };
    let output = dir.join(format!("sun_series_{n}_daylit.csv"));
    let cli_exact_s = run(&dir.join(format!("sun_series_{n}_exact.csv")), true)?;
    let cli_s = run(&output, false)?;
    let script = dir.join("pvlib_series.py");
    std::fs::write(&script, PVLIB_SCRIPT).map_err(|e| format!("{}: {e}", script.display()))?;
    let py = std::process::Command::new("python3")
        .arg(&script)
        .arg(&input)
        .arg(&output)
        .arg(repeats.max(1).to_string())
        .output();
    let (pvlib, pvlib_note) = match py {
        Ok(o) if o.status.success() => match serde_json::from_slice(&o.stdout) {
            Ok(v) => (Some(v), String::new()),
            Err(e) => (None, format!("pvlib's output was not JSON: {e}")),
        },
        Ok(o) => (None, format!("pvlib not run: {}", String::from_utf8_lossy(&o.stderr).lines().last().unwrap_or(""))),
        Err(e) => (None, format!("pvlib not run: python3: {e}")),
    };
    Ok(EndToEnd { n, cli_s, cli_exact_s, pvlib, pvlib_note })
}

/// The section's Markdown and CSV lines.
pub fn report(rows: &[SeriesRow], e2e: &[EndToEnd], md: &mut String, csv: &mut String) {
    let threads = rayon::current_num_threads();
    writeln!(md, "\n## Time series (one site, instants a minute apart)\n\nns per point, median; all cores = {threads} threads. Series: SPA's time part on nodes 6 h apart, interpolated (`sun::series`); worst: the largest angle or apparent-zenith difference from exact SPA over every instant.\n\n| instants | exact, 1 thread | exact, all cores | series, 1 thread | series, all cores | series speed-up (all cores) | worst error deg |\n|---:|---:|---:|---:|---:|---:|---:|").unwrap();
    csv.push_str("\nseries_instants,ns_exact_1,ns_exact_all,ns_series_1,ns_series_all,worst_deg\n");
    for r in rows {
        writeln!(
            md,
            "| {} | {:.0} | {:.0} | {:.0} | {:.0} | {:.1}x | {:.2e} |",
            r.n,
            r.ns_exact_1,
            r.ns_exact_all,
            r.ns_series_1,
            r.ns_series_all,
            r.ns_exact_all / r.ns_series_all.max(1e-9),
            r.worst_deg
        )
        .unwrap();
        writeln!(
            csv,
            "{},{},{},{},{},{}",
            r.n, r.ns_exact_1, r.ns_exact_all, r.ns_series_1, r.ns_series_all, r.worst_deg
        )
        .unwrap();
    }
    writeln!(md, "\nEnd to end: `daylit sun --batch` on a CSV of the series (this binary; read, parse, solve, write), wall time per row, median; pvlib: `spa_python(how='numpy')` on the same instants in the same run, its computation alone.\n\n| rows | daylit s | daylit ns/row | `--exact` s | pvlib s | pvlib us/point | daylit faster than pvlib | largest difference daylit-pvlib (zenith, azimuth) deg |\n|---:|---:|---:|---:|---:|---:|---:|---|").unwrap();
    csv.push_str("\ncli_rows,cli_s,cli_exact_s,pvlib_s\n");
    for e in e2e {
        let f = |k: &str| e.pvlib.as_ref().and_then(|v| v[k].as_f64());
        let (pv_s, pv_us) = (f("seconds"), f("us_per_point"));
        writeln!(
            md,
            "| {} | {:.4} | {:.0} | {:.4} | {} | {} | {} | {} |",
            e.n,
            e.cli_s,
            e.cli_s * 1e9 / e.n as f64,
            e.cli_exact_s,
            pv_s.map_or("-".into(), |s| format!("{s:.4}")),
            pv_us.map_or("-".into(), |s| format!("{s:.2}")),
            pv_s.map_or("-".into(), |s| format!("{:.1}x", s / e.cli_s.max(1e-9))),
            match (f("worst_zenith_deg"), f("worst_azimuth_deg")) {
                (Some(z), Some(a)) => format!("{z:.1e}, {a:.1e}"),
                _ => e.pvlib_note.clone(),
            }
        )
        .unwrap();
        writeln!(csv, "{},{},{},{}", e.n, e.cli_s, e.cli_exact_s, pv_s.map_or(String::new(), |s| s.to_string()))
            .unwrap();
    }
}
