//! Every shadow technique on a fixed set of generated scenes (`daylit bench shadows --sweep`:
//! random casters, suns and cameras nobody tuned for) against the CPU ray-traced truth, under
//! validation: each technique's worst IoU over the set, off the truth's shadow edges (a
//! one-pixel shift of an edge is not an error), meets its floor (issue 23), and every technique
//! with a floor is measured on enough scenes for the worst to mean something; HSM is never
//! less accurate than the CSM it is built on. Two families: casters of every kind near a
//! camera on the ground, and thin casters near a camera on a deck over a city (issue 35).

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

/// The deck family (issue 35): thin casters (bars, posts, wires 1-10 cm) near a camera 10-50 m
/// up, over a city of blocks out to 5 km. No single map resolves centimetres over 5 km (the
/// renderer warns), so only volumes and the cascades are held there: the cascades to the
/// general family's floor. Volumes are held to 0.97: measured worst 0.976 (seed 8), a line of
/// pixels one high along the parapet's top seen edge-on from 1.6 m above the deck, which the
/// rasteriser and the ray caster split between the parapet's top and its face at depths too
/// close for the same-surface test to tell apart; every other deck scene is 0.995 or more.
const DECK_FLOORS: [(&str, f64); 3] = [("volumes", 0.97), ("csm", 0.85), ("hsm", 0.85)];
const DECK_SCENES: u32 = 12;
const DECK_COUNTED: u32 = 10;

#[test]
fn every_technique_meets_its_floor_on_generated_scenes() {
    sweep("general", SCENES, COUNTED, &FLOORS);
}

#[test]
fn volumes_and_cascades_meet_their_floors_on_decks_over_a_city() {
    sweep("deck", DECK_SCENES, DECK_COUNTED, &DECK_FLOORS);
}

fn sweep(family: &str, count: u32, counted: u32, floors: &[(&str, f64)]) {
    common::pin_driver();
    let dir = std::env::temp_dir().join(format!("daylit-sweep-{family}-{}", std::process::id()));
    let out = Command::new(env!("CARGO_BIN_EXE_daylit"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["bench", "shadows", "--validate", "--sweep", &count.to_string(), "--seed", "1", "--family", family])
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
    for &(technique, floor) in floors {
        let row = summary
            .lines()
            .find(|l| l.split(',').next() == Some(technique))
            .unwrap_or_else(|| panic!("{technique} missing from the sweep:\n{summary}"));
        let f: Vec<&str> = row.split(',').collect();
        let scenes: u32 = f[1].parse().unwrap();
        assert!(scenes >= counted, "{family}, {technique}: only {scenes} of {count} scenes had a shadow to count");
        let worst: f64 = f[2].parse().unwrap_or_else(|_| panic!("{technique}: no IoU in {row}"));
        if worst < floor {
            failures.push(format!("{family}, {technique}: worst IoU {worst} < {floor} (seed {})", f[3]));
        }
    }
    // HSM's moments decide only where they prove what CSM's PCF gives, and PCF decides
    // everywhere else: on no scene may it be less accurate than CSM (the GPU tests hold the two
    // equal bit for bit). The 1e-3 allowed is one pixel in a thousand of a scene's shadow.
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
    assert!(csm.len() as u32 >= counted && csm.len() == hsm.len(), "csm on {}, hsm on {} scenes", csm.len(), hsm.len());
    for (seed, c) in &csm {
        let Some(h) = hsm.get(seed) else {
            failures.push(format!("{family}: hsm not counted on seed {seed}, where csm is"));
            continue;
        };
        if *h < c - 1e-3 {
            failures.push(format!("{family}: hsm less accurate than csm on seed {seed}: IoU {h} against {c}"));
        }
    }
    assert!(failures.is_empty(), "{}\n{table}", failures.join("\n"));
    let _ = std::fs::remove_dir_all(&dir);
}
