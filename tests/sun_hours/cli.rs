//! `daylit sun-hours` as a user runs it: a scene with a `[sun_hours]` table of probes, areas
//! and a ground map; the files it writes, the areas' verdicts, and clear errors for bad
//! intervals, steps and tables.

#[path = "../common/mod.rs"]
mod common;

use std::path::{Path, PathBuf};

use common::{daylit, run};

/// The building and the pole of the default scene with a study table (`study` appended).
fn scene(dir: &Path, study: &str) -> PathBuf {
    let models = common::repo_path("assets/models");
    let text = format!(
        r#"[site]
latitude = 1.56
longitude = 103.64
[time]
local = "2011-03-21T10:00:00"
tz = "Asia/Kuala_Lumpur"
[ground]
size_m = 100.0
[[object]]
name = "building"
gltf = "{b}"
[[object]]
name = "pole"
gltf = "{p}"
translation = [9.0, 0.0, 6.0]
[camera]
position = [17.0, 6.0, 19.0]
target = [0.0, 3.0, 0.0]
[output]
width = 64
height = 36
{study}"#,
        b = models.join("building.gltf").display(),
        p = models.join("pole.gltf").display(),
    );
    let path = dir.join("study.toml");
    std::fs::write(&path, text).unwrap();
    path
}

const STUDY: &str = r#"
[sun_hours]
step = "15min"
refine = 2.0
ground = { cells = 40 }
probes = [
    { name = "open", position = [30.0, 0.0, 30.0] },
    { name = "underside", position = [30.0, 1.0, 30.0], normal = [0.0, -1.0, 0.0] },
    { name = "east wall", position = [6.0, 2.0, 1.0], normal = [1.0, 0.0, 0.0] },
]
areas = [
    { name = "lawn", polygon = [[20.0, 20.0], [35.0, 20.0], [35.0, 35.0], [20.0, 35.0]] },
    { name = "footprint", polygon = [[-5.0, -3.0], [5.0, -3.0], [5.0, 5.0], [-5.0, 5.0]], min_hours = 1.0 },
]
"#;

#[test]
fn a_study_writes_its_maps_csvs_and_verdicts() {
    let dir = common::temp_dir("sun-hours-cli");
    let scene = scene(&dir, STUDY);
    let out = dir.join("out");
    let (ok, stdout, stderr) =
        run(daylit().arg("sun-hours").arg(&scene).args(["--backend", "cpu", "--output"]).arg(&out));
    assert!(ok, "{stderr}");
    // The scene's day in its zone (no --from, no [sun_hours] from).
    assert!(stderr.contains("2011-03-20 16:00:00 UTC to 2011-03-21 16:00:00 UTC"), "{stderr}");
    assert!(stdout.contains("area lawn: PASS"), "{stdout}");
    assert!(stdout.contains("area footprint: FAIL"), "{stdout}");
    let probes = std::fs::read_to_string(out.join("probes.csv")).unwrap();
    let mut lines = probes.lines();
    assert_eq!(lines.next(), Some("name,x,y,z,hours,first_sun_utc,last_sun_utc"));
    let rows: Vec<Vec<String>> = lines.map(|l| l.split(',').map(String::from).collect()).collect();
    assert_eq!(rows.len(), 3);
    let hours = |name: &str| rows.iter().find(|r| r[0] == name).unwrap()[4].parse::<f64>().unwrap();
    assert!((11.9..12.3).contains(&hours("open")), "{probes}");
    assert_eq!(hours("underside"), 0.0);
    assert!(rows.iter().find(|r| r[0] == "underside").unwrap()[5].is_empty(), "never sunlit: no first sun");
    assert!((5.5..6.5).contains(&hours("east wall")), "{probes}");
    assert!(rows.iter().find(|r| r[0] == "open").unwrap()[5].starts_with("2011-03-20T23:"), "{probes}");
    let elements = std::fs::read_to_string(out.join("elements.csv")).unwrap();
    assert!(elements.starts_with("element,side,x,y,z,nx,ny,nz,hours,first_sun_utc,last_sun_utc\n"));
    assert!(elements.lines().count() > 100);
    for (file, w, h) in [("sun_hours.exr", 64, 36), ("ground.exr", 40, 40)] {
        let image = exr::prelude::read_all_flat_layers_from_file(out.join(file)).unwrap();
        let layer = &image.layer_data[0];
        assert_eq!((layer.size.0, layer.size.1), (w, h), "{file}");
        let channel = layer.channel_data.list.iter().find(|c| c.name.to_string() == "sun_hours").expect(file);
        let values: Vec<f32> = channel.sample_data.values_as_f32().collect();
        assert!(values.iter().all(|v| v.is_finite() && (0.0..=24.0).contains(v)), "{file}");
        assert!(values.iter().any(|&v| v > 11.0) && values.iter().any(|&v| v < 6.0), "{file}: sun and shade");
    }
    for png in ["sun_hours.png", "ground.png"] {
        let img = image::open(out.join(png)).unwrap();
        assert!(img.width() > 100 && img.height() > 100, "{png}");
    }
    let areas = std::fs::read_to_string(out.join("areas.csv")).unwrap();
    assert!(areas.contains("lawn,") && areas.contains(",true") && areas.contains(",false"), "{areas}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["step_s"], 900.0);
    assert!(summary["flips"].as_u64().unwrap() > 0);
}

#[test]
fn the_gpu_writes_what_the_twin_writes() {
    let dir = common::temp_dir("sun-hours-gpu");
    let scene = scene(&dir, STUDY);
    let mut probes = Vec::new();
    for backend in ["cpu", "gpu"] {
        let out = dir.join(backend);
        let (ok, _, stderr) =
            run(daylit().arg("sun-hours").arg(&scene).args(["--validate", "--backend", backend, "--output"]).arg(&out));
        assert!(ok, "{stderr}");
        if backend == "gpu" {
            assert!(stderr.contains("validation: 0 message(s)"), "{stderr}");
        }
        probes.push(std::fs::read_to_string(out.join("probes.csv")).unwrap());
    }
    let hours = |csv: &str| -> Vec<f64> {
        csv.lines().skip(1).map(|l| l.split(',').nth(4).unwrap().parse().unwrap()).collect()
    };
    for (g, c) in hours(&probes[1]).iter().zip(hours(&probes[0])) {
        assert!((g - c).abs() * 3600.0 <= 4.0, "GPU {g} h, twin {c} h");
    }
}

#[test]
fn bad_intervals_steps_and_tables_are_refused_clearly() {
    let dir = common::temp_dir("sun-hours-errors");
    let scene = scene(&dir, "");
    let cases: [(&[&str], &str); 4] = [
        (&["--step", "0min"], "step"),
        (&["--step", "10 parsecs"], "unknown unit"),
        (&["--from", "2011-03-22", "--to", "2011-03-21"], "is not after"),
        (&["--from", "21/03/2011"], "sun_hours.from"),
    ];
    for (args, want) in cases {
        let (ok, _, stderr) = run(daylit().arg("sun-hours").arg(&scene).args(["--backend", "cpu"]).args(args));
        assert!(!ok && stderr.contains(want), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
    let bad = scene_with(&dir, "[sun_hours]\nprobes = [{ name = \"a\", position = [0.0, 0.0] }]\n");
    let (ok, _, stderr) = run(daylit().arg("sun-hours").arg(&bad).args(["--backend", "cpu"]));
    assert!(!ok && stderr.contains("line") && stderr.contains("study.toml"), "{stderr}");
    let bad = scene_with(&dir, "[sun_hours]\nareas = [{ name = \"a\", polygon = [[0.0, 0.0], [1.0, 0.0]] }]\n");
    let (ok, _, stderr) = run(daylit().arg("sun-hours").arg(&bad).args(["--backend", "cpu"]));
    assert!(!ok && stderr.contains("at least 3 corners"), "{stderr}");
}

fn scene_with(dir: &Path, study: &str) -> PathBuf {
    scene(dir, study)
}
