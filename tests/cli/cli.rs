//! The `daylit` binary as a user runs it.

#[path = "../common/mod.rs"]
mod common;

use std::process::Command;

fn daylit() -> Command {
    common::pin_driver();
    let mut c = Command::new(env!("CARGO_BIN_EXE_daylit"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

fn run(cmd: &mut Command) -> (bool, String, String) {
    let out = cmd.output().expect("daylit runs");
    (out.status.success(), String::from_utf8_lossy(&out.stdout).into(), String::from_utf8_lossy(&out.stderr).into())
}

#[test]
fn render_writes_png_and_exr_explains_the_graph_and_traces_both_tracks() {
    let dir = common::temp_dir("render");
    let trace = dir.join("trace.json");
    let (ok, stdout, stderr) = run(daylit()
        .args(["render", "--validate", "--explain", "--frames", "2", "--width", "128", "--height", "72", "--output"])
        .arg(&dir)
        .arg("--trace")
        .arg(&trace));
    assert!(ok, "{stderr}");
    assert!(stderr.contains("validation: 0 message(s)"), "{stderr}");
    assert!(stdout.contains("scheduled gbuffer"), "{stdout}");
    assert!(stdout.contains("gpu    sun-shading"), "{stdout}");
    let png = image::open(dir.join("default.png")).unwrap();
    assert_eq!((png.width(), png.height()), (128, 72));
    assert!(std::fs::metadata(dir.join("default.exr")).unwrap().len() > 0);
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&trace).unwrap()).unwrap();
    let events = json["traceEvents"].as_array().unwrap();
    let has = |cat: &str| events.iter().any(|e| e["cat"] == cat && e["ph"] == "X" && e["dur"].as_f64().unwrap() > 0.0);
    assert!(has("gpu") && has("cpu"));
}

#[test]
fn exr_holds_colour_and_every_requested_aov_without_nan() {
    let dir = common::temp_dir("exr");
    let (ok, _, stderr) = run(daylit()
        .args(["render", "--backend", "cpu", "--aov", "depth,normal", "--width", "64", "--height", "36", "--output"])
        .arg(&dir));
    assert!(ok, "{stderr}");
    let image = exr::prelude::read_all_flat_layers_from_file(dir.join("default.exr")).unwrap();
    let names: Vec<String> = image.layer_data[0].channel_data.list.iter().map(|c| c.name.to_string()).collect();
    for want in ["R", "G", "B", "A", "depth.Z", "normal.X", "normal.Y", "normal.Z", "albedo.R", "visibility.Y"] {
        assert!(names.iter().any(|n| n == want), "missing channel {want} in {names:?}");
    }
    for c in &image.layer_data[0].channel_data.list {
        assert!(c.sample_data.values_as_f32().all(f32::is_finite), "channel {} has NaN/Inf", c.name);
    }
}

#[test]
fn path_traced_truth_renders_reports_its_noise_and_is_cpu_only() {
    let dir = common::temp_dir("path");
    let (ok, _, stderr) = run(daylit()
        .args(["render", "--backend", "cpu", "--gi", "path", "--spp", "4", "--bounces", "3", "--seed", "9"])
        .args(["--width", "48", "--height", "27", "--output"])
        .arg(&dir));
    assert!(ok, "{stderr}");
    assert!(stderr.contains("path tracing: 4 samples per pixel, bounces at most 3"), "{stderr}");
    assert!(stderr.contains("standard error of luminance"), "{stderr}");
    let image = exr::prelude::read_all_flat_layers_from_file(dir.join("default.exr")).unwrap();
    for c in &image.layer_data[0].channel_data.list {
        assert!(c.sample_data.values_as_f32().all(f32::is_finite), "channel {} has NaN/Inf", c.name);
    }
    let (ok, _, stderr) = run(daylit().args(["render", "--gi", "path"]));
    assert!(!ok && stderr.contains("--backend cpu"), "{stderr}");
    let (ok, _, stderr) = run(daylit().args(["render", "--backend", "cpu", "--gi", "path", "--spp", "0"]));
    assert!(!ok && stderr.contains("--spp"), "{stderr}");
}

#[test]
fn bench_writes_csv_json_and_markdown_for_both_backends() {
    let dir = common::temp_dir("bench");
    let (ok, stdout, stderr) = run(daylit()
        .args(["bench", "--frames", "2", "--backends", "gpu,cpu", "--width", "64", "--height", "36", "--output"])
        .arg(&dir));
    assert!(ok, "{stderr}");
    let csv = std::fs::read_to_string(dir.join("bench.csv")).unwrap();
    assert!(csv.lines().any(|l| l.starts_with("gpu,gpu,gbuffer,")), "{csv}");
    assert!(csv.lines().any(|l| l.starts_with("cpu,cpu,cpu frame,")), "{csv}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("bench.json")).unwrap()).unwrap();
    assert_eq!(json["frames"], 2);
    let median = json["gpu_vs_cpu_twin"]["median"].as_f64().expect("accuracy beside the times");
    assert!(median < 1e-3, "GPU vs CPU twin median relative error {median}");
    assert!(std::fs::read_to_string(dir.join("bench.md")).unwrap().contains("| gpu | gpu | gbuffer |"));
    assert!(stdout.contains("# daylit bench"));
}

#[test]
fn info_lists_a_usable_device() {
    let (ok, stdout, stderr) = run(daylit().args(["info"]));
    assert!(ok, "{stderr}");
    assert!(stdout.contains("usable by daylit: yes"), "{stdout}");
    assert!(stdout.contains("timestamps: period"), "{stdout}");
}

#[test]
fn missing_driver_is_reported_plainly_with_the_package_and_the_cpu_backend() {
    let (ok, _, stderr) = run(daylit()
        .env("VK_DRIVER_FILES", "/nonexistent/icd.json")
        .env("VK_ICD_FILENAMES", "/nonexistent/icd.json")
        .args(["render", "--width", "32", "--height", "18", "--output"])
        .arg(common::temp_dir("nodriver")));
    assert!(!ok);
    assert!(stderr.contains("mesa-vulkan-drivers") && stderr.contains("--backend cpu"), "{stderr}");
}

#[test]
fn bad_arguments_get_one_clear_error() {
    let (ok, _, stderr) = run(daylit().args(["render", "--aov", "motion"]));
    assert!(!ok);
    assert!(stderr.contains("unknown AOV 'motion'"), "{stderr}");
    let (ok, _, stderr) = run(daylit().args(["render", "no/such/scene.toml"]));
    assert!(!ok);
    assert!(stderr.contains("no/such/scene.toml") && stderr.contains("cannot read scene"), "{stderr}");
}

#[test]
fn bench_sun_reports_error_and_cost_for_every_algorithm() {
    let dir = common::temp_dir("benchsun");
    let reference = common::reference("sun/spa_positions.csv");
    let (ok, stdout, stderr) = run(daylit()
        .args(["bench", "sun", "--repeats", "1", "--series", "3000", "--cli-rows", "3000", "--reference"])
        .arg(&reference)
        .arg("--output")
        .arg(&dir));
    assert!(ok, "{stderr}");
    let csv = std::fs::read_to_string(dir.join("bench_sun.csv")).unwrap();
    // Sections are separated by a blank line: the algorithms, the time series, end to end.
    let sections: Vec<&str> = csv.split("\n\n").collect();
    assert_eq!(sections.len(), 3, "{csv}");
    let rows: Vec<Vec<f64>> =
        sections[0].lines().skip(1).map(|l| l.split(',').skip(1).map(|v| v.parse().unwrap()).collect()).collect();
    let series: Vec<f64> = sections[1].lines().nth(1).unwrap().split(',').map(|v| v.parse().unwrap()).collect();
    // 3000 instants: the interpolated series within 1e-6 deg of exact SPA, and cheaper.
    assert!(series[0] == 3000.0 && series[5] < 1e-6 && series[3] < series[1], "{csv}");
    assert!(sections[2].lines().nth(1).unwrap().starts_with("3000,"), "{csv}");
    assert_eq!(rows.len(), 3, "{csv}");
    // SPA against SPA values: at the f64 Julian-day floor. PSA is ~0.01 deg, Preetham ~1 deg.
    assert!(rows[0][0] < 1e-5 && rows[1][0] < 0.05 && rows[2][0] < 2.0 && rows[2][0] > rows[1][0], "{csv}");
    assert!(rows.iter().all(|r| r[4] > 0.0 && r[5] > 0.0), "timings: {csv}");
    assert!(stdout.contains("| spa |"));
}

#[test]
fn bench_sky_reports_gpu_cpu_and_cie_deviation_for_every_model() {
    let dir = common::temp_dir("benchsky");
    let (ok, _, stderr) =
        run(daylit().args(["bench", "sky", "--frames", "1", "--width", "64", "--height", "36", "--output"]).arg(&dir));
    assert!(ok, "{stderr}");
    let csv = std::fs::read_to_string(dir.join("bench_sky.csv")).unwrap();
    let (models, lut) = csv.split_once("\n\n").expect("a LUT section");
    let rows: Vec<&str> = models.lines().skip(1).collect();
    assert_eq!(rows.len(), 3, "{csv}");
    // Per model: direct evaluation, then each LUT size; the default within 0.5% RMS and 2% worst.
    let default = lut.lines().filter(|l| l.contains(",256x128,")).collect::<Vec<_>>();
    assert_eq!(default.len(), 2, "{lut}");
    for r in default {
        let v: Vec<&str> = r.split(',').collect();
        let (rms, worst): (f64, f64) = (v[5].parse().unwrap(), v[6].parse().unwrap());
        assert!(rms < 0.005 && worst < 0.02, "{r}");
    }
    for r in rows {
        let v: Vec<f64> = r.split(',').skip(1).map(|x| x.parse().unwrap()).collect();
        assert!(v[0] > 0.0 && v[1] > 0.0, "times {r}");
        assert!(v[2..].iter().all(|&e| e > 0.0 && e < 1.0), "CIE deviations {r}");
    }
}

#[test]
fn loader_notices_are_shown_but_not_counted_as_validation_messages() {
    // Common in CI: the loader forces the layer on and says so through the messenger.
    let dir = common::temp_dir("loaderenv");
    let (ok, _, stderr) = run(daylit()
        .env("VK_LOADER_LAYERS_ENABLE", "*validation")
        .args(["render", "--validate", "--width", "32", "--height", "18", "--output"])
        .arg(&dir));
    assert!(ok, "{stderr}");
    assert!(stderr.contains("vulkan loader:") && stderr.contains("forced enabled"), "{stderr}");
    assert!(stderr.contains("validation: 0 message(s)"), "{stderr}");
}

#[test]
fn bad_command_line_values_name_the_option() {
    let cases: [(&[&str], &str); 6] = [
        (&["render", "--width", "0"], "--width"),
        (&["render", "--frames", "0"], "--frames"),
        (&["render", "--backend", "quantum"], "--backend"),
        (&["sun", "--lat", "nan", "--lon", "0", "--time", "2011-05-14T10:00"], "latitude NaN"),
        (&["sun", "--lat", "10", "--lon", "0", "--time", "yesterday"], "yesterday"),
        (&["sun", "--lat", "10", "--lon", "0", "--time", "2011-05-14T10:00", "--pressure", "-3"], "pressure -3"),
    ];
    for (args, want) in cases {
        let (ok, _, stderr) = run(daylit().args(args));
        assert!(!ok, "{args:?} should fail");
        assert!(stderr.contains(want), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    }
}

#[test]
fn bench_shadow_volumes_writes_its_tables_and_plot() {
    let dir = common::temp_dir("benchsv");
    let (ok, stdout, stderr) = run(daylit()
        .args([
            "bench",
            "shadow-volumes",
            "--triangles",
            "200,2000",
            "--frames",
            "1",
            "--width",
            "64",
            "--height",
            "48",
        ])
        .arg("--output")
        .arg(&dir));
    assert!(ok, "{stderr}");
    let csv = std::fs::read_to_string(dir.join("bench_shadow_volumes.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert_eq!(rows.len(), 4, "two counts x two methods: {csv}");
    for r in &rows {
        let f: Vec<&str> = r.split(',').collect();
        let (tested, silhouettes): (u64, u64) = (f[3].parse().unwrap(), f[4].parse().unwrap());
        assert!(tested > 0 && silhouettes > 0 && silhouettes <= tested, "{r}");
        let agreement: f64 = f[f.len() - 4].parse().unwrap();
        assert!(agreement > 0.99, "{r}");
        let (clamped, infinite): (f64, f64) = (f[f.len() - 2].parse().unwrap(), f[f.len() - 1].parse().unwrap());
        assert!(clamped > 0.0 && clamped < infinite, "clamping saves fill: {r}");
    }
    assert!(stdout.contains("| per-edge |") && stdout.contains("| per-triangle |"), "{stdout}");
    let png = image::open(dir.join("bench_shadow_volumes.png")).unwrap();
    assert!(png.width() > 100);
}

#[test]
fn bench_shadows_writes_its_tables_front_and_plot() {
    let dir = common::temp_dir("benchsh");
    let (ok, stdout, stderr) = run(daylit()
        .args([
            "bench",
            "shadows",
            "--quick",
            "--scenes",
            "long-view",
            "--techniques",
            "volumes,ssm,csm,projection-soft",
        ])
        .args(["--frames", "1", "--path-frames", "2", "--width", "64", "--height", "48"])
        .arg("--output")
        .arg(&dir));
    assert!(ok, "{stderr}");
    let csv = std::fs::read_to_string(dir.join("bench_shadows.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap_or_else(|| panic!("no column {name}"));
    let rows: Vec<Vec<&str>> = csv.lines().skip(1).map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 4, "{csv}");
    for r in &rows {
        let ms: f64 = r[col("gpu_shadow_ms")].parse().unwrap();
        let rmse: f64 = r[col("rmse")].parse().unwrap();
        let flip: f64 = r[col("flip_mean")].parse().unwrap();
        assert!(ms > 0.0 && (0.0..=1.0).contains(&rmse) && (0.0..=1.0).contains(&flip), "{r:?}");
        let truth = if r[col("technique")] == "projection-soft" { "disc" } else { "point" };
        assert_eq!(r[col("truth")], truth);
    }
    // Exact volumes are on the front; the cascades beat one map over 5 km.
    let of = |t: &str| rows.iter().find(|r| r[col("technique")] == t).unwrap();
    assert_eq!(of("volumes")[col("pareto")], "true");
    let rmse = |t: &str| of(t)[col("rmse")].parse::<f64>().unwrap();
    assert!(rmse("csm") < rmse("ssm"), "{csv}");
    assert!(of("ssm")[col("memory_bytes")].parse::<u64>().unwrap() > 0);
    assert!(stdout.contains("Pareto front"), "{stdout}");
    let png = image::open(dir.join("bench_shadows_long-view.png")).unwrap();
    assert!(png.width() > 100);
}

#[test]
fn bench_sky_light_writes_its_tables_front_and_plots() {
    let dir = common::temp_dir("benchsl");
    let (ok, stdout, stderr) = run(daylit()
        .args(["bench", "sky-light", "--quick", "--scenes", "default", "--spp", "4", "--frames", "1"])
        .args(["--width", "32", "--height", "18", "--validate", "--output"])
        .arg(&dir));
    assert!(ok, "{stderr}");
    let csv = std::fs::read_to_string(dir.join("bench_sky_light.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv.lines().skip(1).map(|l| l.split(',').collect()).collect();
    let modes = ["unoccluded", "occluded", "radiosity", "radiosity-culled"];
    assert_eq!(rows.iter().map(|r| r[2]).collect::<Vec<_>>(), modes, "{csv}");
    for r in &rows {
        let error: f64 = r[14].parse().unwrap();
        assert!(error.is_finite() && error > 0.0, "{r:?}");
    }
    // The culled solve reports what it culled.
    let culled: f64 = rows[3][13].parse().unwrap();
    assert!(culled > 0.0 && culled < 1.0, "{csv}");
    assert!(rows.iter().any(|r| r[18] == "true"), "a Pareto front: {csv}");
    assert!(stdout.contains("Radiosity residual by iteration"), "{stdout}");
    assert!(stdout.contains("Radiosity caster culling against"), "{stdout}");
    for png in [
        "bench_sky_light_default.png",
        "bench_sky_light_default_convergence_iterations.png",
        "bench_sky_light_default_convergence_time.png",
    ] {
        assert!(image::open(dir.join(png)).unwrap().width() > 100, "{png}");
    }
}
