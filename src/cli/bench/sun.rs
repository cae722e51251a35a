//! `daylit bench sun`: each sun algorithm's worst and RMS angular error against NREL SPA values
//! over the reference rows, beside its cost in nanoseconds per evaluation.

use std::fmt::Write as _;
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::Instant;

use chrono::{DateTime, Datelike, Utc};

use crate::cli::bench::sun_series;
use crate::cli::report;
use crate::profile::summarise;
use crate::scene::time::parse_utc;
use crate::sun::{self, Algorithm, Atmosphere, Site, SunPosition};

#[derive(Debug, clap::Args)]
pub struct BenchSunArgs {
    /// SPA reference rows (columns as in `tests/data/reference/README.md`); default: the
    /// repository's copy of the NREL SPA reference, embedded in the binary.
    #[arg(long)]
    pub reference: Option<PathBuf>,
    /// Timing repeats over all rows; the median is reported.
    #[arg(long, default_value_t = 15)]
    pub repeats: u32,
    #[arg(long, default_value = "out/bench")]
    pub output: PathBuf,
    /// Time-series sizes (instants at one site); empty: no time-series section.
    #[arg(long, value_delimiter = ',', default_value = "10000,100000,1000000")]
    pub series: Vec<usize>,
    /// Rows of the end-to-end `sun --batch` runs (and pvlib's, where Python has it).
    #[arg(long, value_delimiter = ',', default_value = "100000")]
    pub cli_rows: Vec<usize>,
}

struct Row {
    site: Site,
    when: DateTime<Utc>,
    atm: Atmosphere,
    truth: SunPosition,
}

/// The default reference: `tests/data/reference/sun/spa_positions.csv`, so `bench sun` works
/// from any directory and in a clone with nothing beside it.
const EMBEDDED_REFERENCE: &str = include_str!("../../../tests/data/reference/sun/spa_positions.csv");
const EMBEDDED_NAME: &str = "tests/data/reference/sun/spa_positions.csv (embedded)";

fn load_reference(path: Option<&Path>) -> Result<(Vec<Row>, String), String> {
    match path {
        None => Ok((load(EMBEDDED_REFERENCE.as_bytes(), EMBEDDED_NAME)?, EMBEDDED_NAME.to_string())),
        Some(p) => {
            let file = std::fs::File::open(p).map_err(|e| format!("{}: {e}", p.display()))?;
            Ok((load(std::io::BufReader::new(file), &p.display().to_string())?, p.display().to_string()))
        }
    }
}

fn load(input: impl std::io::Read, name: &str) -> Result<Vec<Row>, String> {
    let mut r = csv::Reader::from_reader(input);
    let h = r.headers().map_err(|e| format!("{name}: {e}"))?.clone();
    let col = |n: &str| h.iter().position(|c| c == n).ok_or_else(|| format!("{name}: no column {n}"));
    let (la, lo, el, ts, pr, te, dt, ze, az) = (
        col("latitude")?,
        col("longitude")?,
        col("elevation_m")?,
        col("timestamp_utc")?,
        col("pressure_hPa")?,
        col("temperature_C")?,
        col("delta_t")?,
        col("zenith")?,
        col("azimuth")?,
    );
    let mut rows = Vec::new();
    for (i, rec) in r.records().enumerate() {
        let rec = rec.map_err(|e| format!("{name} line {}: {e}", i + 2))?;
        let field = |k: usize| rec.get(k).unwrap_or("");
        let f = |k: usize| {
            let v = field(k);
            v.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("{name} line {}: '{v}' is not a finite number", i + 2))
        };
        rows.push(Row {
            site: Site::new(f(la)?, f(lo)?, f(el)?).map_err(|e| format!("{name} line {}: {e}", i + 2))?,
            when: parse_utc(field(ts)).map_err(|e| format!("{name} line {}: {e}", i + 2))?,
            atm: Atmosphere { pressure_hpa: f(pr)?, temperature_c: f(te)?, delta_t_s: f(dt)? },
            truth: SunPosition { zenith_deg: f(ze)?, apparent_zenith_deg: f(ze)?, azimuth_deg: f(az)? },
        });
    }
    Ok(rows)
}

fn ns_per_eval(repeats: u32, n: usize, mut f: impl FnMut()) -> f64 {
    let mut samples = Vec::new();
    for _ in 0..repeats.max(1) {
        let t = Instant::now();
        f();
        samples.push(t.elapsed().as_nanos() as f64 / n as f64);
    }
    summarise(&samples).median
}

pub fn run(args: BenchSunArgs) -> Result<(), String> {
    let (rows, reference) = load_reference(args.reference.as_deref())?;
    if rows.is_empty() {
        return Err(format!("{reference}: no reference rows"));
    }
    let modern: Vec<&Row> = rows.iter().filter(|r| (1950..=2050).contains(&r.when.year())).collect();
    let mut md = format!(
        "# daylit bench sun\n\n{} reference rows ({} in 1950-2050) from `{}`. Angular error: the angle between the algorithm's and SPA's (unrefracted) sun directions. Time: median over {} runs, ns per evaluation; batched = all rows' sites at one instant.\n\n| algorithm | worst error deg | RMS error deg | worst 1950-2050 | RMS 1950-2050 | ns single | ns batched |\n|---|---:|---:|---:|---:|---:|---:|\n",
        rows.len(), modern.len(), reference, args.repeats
    );
    let mut csv =
        String::from("algorithm,worst_deg,rms_deg,worst_1950_2050_deg,rms_1950_2050_deg,ns_single,ns_batched\n");
    let sites: Vec<Site> = rows.iter().map(|r| r.site).collect();
    let instant = rows[0].when;
    let atm0 = rows[0].atm;
    for alg in Algorithm::ALL {
        let err = |set: &[&Row]| -> Result<(f64, f64), String> {
            let mut worst = 0f64;
            let mut sq = 0.0;
            for r in set {
                let p = sun::position(alg, &r.site, &r.when, &r.atm)?;
                let e = sun::angular_distance_deg(&p, &r.truth);
                worst = worst.max(e);
                sq += e * e;
            }
            Ok((worst, (sq / set.len().max(1) as f64).sqrt()))
        };
        let all: Vec<&Row> = rows.iter().collect();
        let (worst, rms) = err(&all)?;
        let (worst_m, rms_m) = err(&modern)?;
        let single = ns_per_eval(args.repeats, rows.len(), || {
            for r in &rows {
                black_box(sun::position(alg, black_box(&r.site), &r.when, &r.atm).ok());
            }
        });
        let batched = ns_per_eval(args.repeats, sites.len(), || match alg {
            Algorithm::Spa => {
                black_box(sun::spa::batch_at_instant(black_box(&sites), &instant, &atm0).ok());
            }
            _ => {
                for s in &sites {
                    black_box(sun::position(alg, black_box(s), &instant, &atm0).ok());
                }
            }
        });
        writeln!(
            md,
            "| {} | {worst:.2e} | {rms:.2e} | {worst_m:.2e} | {rms_m:.2e} | {single:.0} | {batched:.0} |",
            alg.name()
        )
        .unwrap();
        writeln!(csv, "{},{worst},{rms},{worst_m},{rms_m},{single},{batched}", alg.name()).unwrap();
    }
    md.push_str("\nPSA and the Preetham formula have no shared time terms, so their batched figure is the same loop at one instant.\n");
    let series: Vec<_> = args
        .series
        .iter()
        .filter(|&&n| n >= 4)
        .map(|&n| {
            eprintln!("time series: {n} instants");
            sun_series::measure(n, args.repeats.min(5))
        })
        .collect();
    let mut e2e = Vec::new();
    for &n in args.cli_rows.iter().filter(|&&n| n >= 4) {
        eprintln!("end to end: daylit sun --batch on {n} rows, and pvlib");
        e2e.push(sun_series::end_to_end(n, args.repeats.min(5), &args.output.join("sun_series"))?);
    }
    if !series.is_empty() || !e2e.is_empty() {
        sun_series::report(&series, &e2e, &mut md, &mut csv);
    }
    report::write_report(&args.output, "bench_sun", &csv, &md)
}
