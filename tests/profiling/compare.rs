//! `daylit bench --compare`: two runs of the same binary are "no change" for every span in at
//! least 95% of 20 comparisons; the same samples with one pass 1.3× slower name that pass, and
//! only it, and `--fail-above` turns it into a failing exit status.
//!
//! Which passes a 30% change can be told in depends on how much their frames scatter: on
//! lavapipe the G-buffer's frames spread by 15-25% (interquartile range over the median) from
//! run to run, and at 40 frames a 30% change in such a pass is at the edge of what a 95%
//! interval for the whole table resolves. The test therefore slows, one at a time, every GPU
//! pass of at least 0.5 ms whose frames spread by at most 15%, and requires each to be named.
//!
//! One test in this binary, so no other test shares the machine while the benches run.

#[path = "../common/mod.rs"]
mod common;

use std::path::Path;
use std::process::Command;

fn daylit() -> Command {
    common::pin_driver();
    let mut c = Command::new(env!("CARGO_BIN_EXE_daylit"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

fn ok(cmd: &mut Command) -> String {
    let out = cmd.output().expect("daylit runs");
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{stderr}");
    stderr
}

fn bench(dir: &Path) {
    ok(daylit()
        .args(["bench", "--backends", "gpu", "--frames", "40", "--width", "96", "--height", "54", "--output"])
        .arg(dir));
}

/// (span, verdict) per row of a comparison's CSV.
fn verdicts(dir: &Path) -> Vec<(String, String)> {
    let csv = std::fs::read_to_string(dir.join("bench_compare.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (span, verdict) = (col("span"), col("verdict"));
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[span].to_string(), f[verdict].to_string())
        })
        .collect()
}

/// GPU passes (not the frame's total) of at least 0.5 ms whose frames spread by at most 15%
/// (interquartile range over the median), slowest first.
fn steady_passes(samples: &str) -> Vec<String> {
    let mut times: std::collections::BTreeMap<String, Vec<f64>> = Default::default();
    for l in samples.lines().skip(1) {
        let f: Vec<&str> = l.split(',').collect();
        if f[0] == "gpu" && f[1] == "gpu" && f[2] != daylit::comparison::FRAME_TOTAL {
            times.entry(f[2].to_string()).or_default().push(f[4].parse().unwrap());
        }
    }
    let mut steady: Vec<(f64, String)> = times
        .into_iter()
        .filter_map(|(pass, mut v)| {
            v.sort_by(f64::total_cmp);
            let n = v.len();
            let median = v[n / 2];
            let spread = (v[3 * n / 4] - v[n / 4]) / median;
            (median >= 0.5 && spread <= 0.15).then_some((median, pass))
        })
        .collect();
    steady.sort_by(|a, b| b.0.total_cmp(&a.0));
    steady.into_iter().map(|(_, p)| p).collect()
}

/// The samples with `pass`'s times scaled by 1.3, as a bench directory.
fn write_scaled(samples: &str, pass: &str, dir: &Path) {
    std::fs::create_dir_all(dir).unwrap();
    let prefix = format!("gpu,gpu,{pass},");
    let scaled: String = samples
        .lines()
        .map(|l| match l.strip_prefix(&prefix) {
            Some(rest) => {
                let (frame, ms) = rest.split_once(',').unwrap();
                format!("{prefix}{frame},{}\n", ms.parse::<f64>().unwrap() * 1.3)
            }
            None => format!("{l}\n"),
        })
        .collect();
    std::fs::write(dir.join("bench_samples.csv"), scaled).unwrap();
}

fn compare(base: &Path, new: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    daylit().args(["bench", "--compare"]).arg(base).arg(new).arg("--output").arg(out).args(extra).output().unwrap()
}

#[test]
fn comparisons_of_one_binary_say_no_change_and_a_slowed_pass_is_named() {
    let root = common::temp_dir("bench-compare");
    let runs: Vec<_> = (0..21).map(|k| root.join(format!("run{k}"))).collect();
    // A first run warms the machine (page cache, the driver's shader cache); it is not compared.
    bench(&root.join("warm-up"));
    for run in &runs {
        bench(run);
    }
    let samples = std::fs::read_to_string(runs[0].join("bench_samples.csv")).unwrap();
    assert!(samples.starts_with("backend,track,span,frame,ms\n"), "{}", &samples[..80.min(samples.len())]);
    assert!(samples.lines().filter(|l| l.starts_with("gpu,gpu,gbuffer,")).count() == 40, "every frame kept");

    let mut all_unchanged = 0;
    let mut changed = Vec::new();
    for k in 0..20 {
        let out = root.join(format!("compare{k}"));
        let o = compare(&runs[k], &runs[k + 1], &out, &[]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v = verdicts(&out);
        assert!(v.len() > 20, "a row per span: {v:?}");
        let moved: Vec<_> = v.iter().filter(|(_, verdict)| verdict == "slower" || verdict == "faster").collect();
        if moved.is_empty() {
            all_unchanged += 1;
        } else {
            changed.push(format!("run {k} -> {}: {moved:?}", k + 1));
        }
    }
    assert!(all_unchanged >= 19, "{all_unchanged} of 20 comparisons said no change for every span: {changed:#?}");

    // The same samples with one pass's times scaled by 1.3, for every pass steady enough.
    let steady = steady_passes(&samples);
    assert!(steady.len() >= 2, "at least two GPU passes of 0.5 ms or more spread by at most 15%: {steady:?}");
    for pass in &steady {
        let scaled_dir = root.join(format!("scaled-{pass}"));
        write_scaled(&samples, pass, &scaled_dir);
        let out = root.join(format!("compare-scaled-{pass}"));
        let o = compare(&runs[0], &scaled_dir, &out, &["--fail-above", "10%"]);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "a 30% regression of {pass} fails --fail-above 10%: {stderr}");
        assert!(stderr.contains(&format!("regression beyond 10%: {pass} (+30.0%)")), "{stderr}");
        for (span, verdict) in verdicts(&out) {
            if span == *pass {
                assert_eq!(verdict, "slower", "{pass}");
            } else {
                assert_eq!(verdict, "no change", "{span}, with {pass} slowed");
            }
        }
        assert!(std::fs::metadata(out.join("bench_compare.png")).unwrap().len() > 0);
        let md = std::fs::read_to_string(out.join("bench_compare.md")).unwrap();
        assert!(md.contains(&format!("| gpu | gpu | {pass} |")));
    }
    let (pass, scaled_dir) = (&steady[0], root.join(format!("scaled-{}", steady[0])));
    // Beyond the threshold only: the same regression passes --fail-above 40%.
    let o = compare(&runs[0], &scaled_dir, &root.join("compare-lenient"), &["--fail-above", "40%"]);
    assert!(o.status.success(), "{pass} slowed by 30% passes --fail-above 40%: {}", String::from_utf8_lossy(&o.stderr));
    // A directory without samples is a clear error.
    let o = compare(&root.join("nowhere"), &runs[0], &root.join("x"), &[]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && stderr.contains("nowhere") && stderr.contains("bench_samples.csv"), "{stderr}");
}
