//! `daylit bench --compare`.
//!
//! In CI: a real pair of bench runs is compared (files, a row per span), and samples with one
//! pass 1.3× slower name that pass, and only it, with `--fail-above` failing the exit status.
//! The slowed samples are generated (frame times with the skew and scatter of lavapipe's), so
//! the verdict does not hang on how one run's frames happened to fall.
//!
//! Ignored in CI (`cargo test --test profiling_compare -- --ignored`): 21 runs of the same
//! binary, whose 20 consecutive comparisons must say "no change" for every span in at least 19.
//! On lavapipe on 2 cores that holds at the edge (19 or 20 of 20 in six quiet runs of this
//! test, 17 under load): a statistical experiment on a shared machine, not a check CI can hold.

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

fn compare(base: &Path, new: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    daylit().args(["bench", "--compare"]).arg(base).arg(new).arg("--output").arg(out).args(extra).output().unwrap()
}

/// Frame times with lavapipe's shape: mostly within ±10% of the centre, now and then a slow one.
fn frames(centre: f64, seed: u64) -> Vec<f64> {
    let mut state = seed;
    let mut uniform = move || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..40).map(|_| centre * (0.9 + 0.2 * uniform() + if uniform() > 0.95 { 0.4 } else { 0.0 })).collect()
}

/// A samples file of 20 passes (a run of `seed`), with `slowed` scaled by `factor`.
fn generated_run(dir: &Path, seed: u64, slowed: &str, factor: f64) {
    std::fs::create_dir_all(dir).unwrap();
    let mut csv = String::from("backend,track,span,frame,ms\n");
    for p in 0..20u64 {
        let pass = format!("pass-{p:02}");
        let scale = if pass == slowed { factor } else { 1.0 };
        for (frame, ms) in frames(0.2 + p as f64, seed * 100 + p).iter().enumerate() {
            csv.push_str(&format!("gpu,gpu,{pass},{frame},{}\n", ms * scale));
        }
    }
    std::fs::write(dir.join("bench_samples.csv"), csv).unwrap();
}

#[test]
fn runs_are_compared_span_by_span_and_a_slowed_pass_is_named_alone() {
    let root = common::temp_dir("bench-compare-ci");
    // A real pair: every span of both runs gets a row.
    let (a, b) = (root.join("a"), root.join("b"));
    bench(&a);
    bench(&b);
    let samples = std::fs::read_to_string(a.join("bench_samples.csv")).unwrap();
    assert!(samples.starts_with("backend,track,span,frame,ms\n"), "{}", &samples[..80.min(samples.len())]);
    assert!(samples.lines().filter(|l| l.starts_with("gpu,gpu,gbuffer,")).count() == 40, "every frame kept");
    let out = root.join("real");
    let o = compare(&a, &b, &out, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v = verdicts(&out);
    assert!(v.len() > 20 && v.iter().any(|(s, _)| s == "gbuffer"), "a row per span: {v:?}");
    let md = std::fs::read_to_string(out.join("bench_compare.md")).unwrap();
    assert!(md.contains("Common shift of gpu/gpu") && md.contains("| gpu | gpu | gbuffer |"), "{md}");
    assert!(std::fs::metadata(out.join("bench_compare.png")).unwrap().len() > 0);

    // The same samples, one pass scaled by 1.3: that pass is slower, every other unchanged.
    for (k, slowed) in ["pass-03", "pass-11", "pass-19"].iter().enumerate() {
        let (base, new) = (root.join(format!("base{k}")), root.join(format!("slowed{k}")));
        generated_run(&base, k as u64 + 1, "", 1.0);
        generated_run(&new, k as u64 + 1, slowed, 1.3);
        let out = root.join(format!("compare-slowed{k}"));
        let o = compare(&base, &new, &out, &["--fail-above", "10%"]);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "a 30% regression fails --fail-above 10%: {stderr}");
        assert!(stderr.contains(&format!("regression beyond 10%: {slowed} (+30.0%)")), "{stderr}");
        for (span, verdict) in verdicts(&out) {
            let expected = if span == *slowed { "slower" } else { "no change" };
            assert_eq!(verdict, expected, "{span}, with {slowed} slowed");
        }
        // Beyond the threshold only: the same regression passes --fail-above 40%.
        let o = compare(&base, &new, &root.join(format!("lenient{k}")), &["--fail-above", "40%"]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    // A directory without samples is a clear error.
    let o = compare(&root.join("nowhere"), &a, &root.join("x"), &[]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && stderr.contains("nowhere") && stderr.contains("bench_samples.csv"), "{stderr}");
}

#[test]
#[ignore = "21 bench runs; a statistical experiment on a shared machine (see the module comment)"]
fn twenty_comparisons_of_one_binary_say_no_change_for_every_span() {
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
}
