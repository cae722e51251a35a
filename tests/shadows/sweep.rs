//! Every shadow technique on a fixed set of generated scenes (`daylit bench shadows --sweep`:
//! random casters, suns and cameras nobody tuned for) against the CPU ray-traced truth, under
//! validation: each technique's worst IoU over the set, off the truth's shadow edges (a
//! one-pixel shift of an edge is not an error), meets its floor (issue 23), and every technique
//! with a floor is measured on enough scenes for the worst to mean something; HSM is never
//! less accurate than the CSM it is built on.

#[path = "../common/mod.rs"]
mod common;

use std::process::Command;

/// The floors, written out here rather than read from the bench, so that a change to
/// the bench's floors cannot pass this test by itself.
const FLOORS: [(&str, f64); 11] = [
    ("volumes", 0.99),
    ("csm", 0.85),
    ("hsm", 0.85),
    ("pcf", 0.85),
    ("ssm", 0.7),
    ("vsm", 0.7),
    ("lvsm", 0.7),
    ("evsm", 0.7),
    ("msm", 0.7),
    ("pcss", 0.7),
    ("projection", 0.95),
];

/// Scenes generated; a scene counts for a technique where there is enough shadow in view
/// (some have none: a box under a sun at the zenith hides its own), and each technique with a
/// floor must be measured on at least `COUNTED` of them.
const SCENES: u32 = 45;
const COUNTED: u32 = 30;

#[test]
fn every_technique_meets_its_floor_on_generated_scenes() {
    common::pin_driver();
    let dir = std::env::temp_dir().join(format!("daylit-sweep-{}", std::process::id()));
    let out = Command::new(env!("CARGO_BIN_EXE_daylit"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["bench", "shadows", "--validate", "--sweep", &SCENES.to_string(), "--seed", "1"])
        .args(["--width", "320", "--height", "180", "--output"])
        .arg(&dir)
        .output()
        .expect("daylit runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("validation: 0 message(s)"), "{stderr}");
    let summary = std::fs::read_to_string(dir.join("bench_shadows_sweep_summary.csv")).unwrap();
    let table = std::fs::read_to_string(dir.join("bench_shadows_sweep.md")).unwrap();
    eprintln!("{table}");
    let mut failures = Vec::new();
    for (technique, floor) in FLOORS {
        let row = summary
            .lines()
            .find(|l| l.split(',').next() == Some(technique))
            .unwrap_or_else(|| panic!("{technique} missing from the sweep:\n{summary}"));
        let f: Vec<&str> = row.split(',').collect();
        let scenes: u32 = f[1].parse().unwrap();
        assert!(scenes >= COUNTED, "{technique}: only {scenes} of {SCENES} scenes had a shadow to count");
        let worst: f64 = f[2].parse().unwrap_or_else(|_| panic!("{technique}: no IoU in {row}"));
        if worst < floor {
            failures.push(format!("{technique}: worst IoU {worst} < {floor} (seed {})", f[3]));
        }
    }
    // HSM is CSM's cascades with layered moments, and PCF where the moments do not settle a
    // pixel: on no scene may it be less accurate than CSM. Measured, the two are equal on
    // every scene. The 1e-3 allowed is one pixel in a thousand of a scene's shadow: under one
    // pixel where the shadow is smallest (a scene counts from 0.5% of the image).
    let scenes = std::fs::read_to_string(dir.join("bench_shadows_sweep.csv")).unwrap();
    let iou = |technique: &str| -> std::collections::BTreeMap<String, f64> {
        scenes
            .lines()
            .skip(1)
            .filter_map(|l| {
                let f: Vec<&str> = l.splitn(6, ',').collect();
                (f[1] == technique).then(|| f[2].parse().ok().map(|v| (f[0].to_string(), v))).flatten()
            })
            .collect()
    };
    let (csm, hsm) = (iou("csm"), iou("hsm"));
    assert!(csm.len() as u32 >= COUNTED && csm.len() == hsm.len(), "csm on {}, hsm on {} scenes", csm.len(), hsm.len());
    for (seed, c) in &csm {
        let Some(h) = hsm.get(seed) else {
            failures.push(format!("hsm not counted on seed {seed}, where csm is"));
            continue;
        };
        if *h < c - 1e-3 {
            failures.push(format!("hsm less accurate than csm on seed {seed}: IoU {h} against {c}"));
        }
    }
    assert!(failures.is_empty(), "{}\n{table}", failures.join("\n"));
    let _ = std::fs::remove_dir_all(&dir);
}
