//! `daylit ar [SCENE] --source SOURCE --headless`: frames from the source, the board's tags
//! detected, the pose estimated and tracked, one JSON line a frame (time, tags, pose, the
//! true pose's error where the source knows it, the stages' times). Composition and the
//! window are not built yet.

use std::io::Write as _;
use std::time::Instant;

use glam::DVec2;

use super::ar::{pose_json, ArRunArgs};
use crate::ar::detect::{detect_grey, DetectOptions};
use crate::ar::pose::{self, Pose};
use crate::ar::source::{self, TestSource};
use crate::ar::tags::Board;
use crate::ar::tracker::PoseTracker;
use crate::output::atomic::AtomicFile;
use crate::scene::Scene;

pub fn run(args: ArRunArgs) -> Result<(), String> {
    if !args.headless {
        return Err("daylit ar: the window is not built yet; run with --headless".into());
    }
    if !(16..=8192).contains(&args.width) || !(16..=8192).contains(&args.height) {
        return Err(format!("--width {} --height {}: each must be 16..8192", args.width, args.height));
    }
    let path = super::scene_path(args.scene);
    let scene = Scene::load(&path).map_err(|e| e.to_string())?;
    let ar = scene
        .file
        .ar
        .clone()
        .ok_or_else(|| format!("{}: no [ar] table (the marker and the camera)", path.display()))?;
    let k = ar.camera.intrinsics()?;
    let m = &ar.marker;
    let board = Board::grid(m.id, m.columns as usize, m.rows as usize, m.size_m, m.pitch())?;
    let (width, height, frames) = (args.width, args.height, args.frames);
    let test_board = board.clone();
    let mut frames_in = source::open(&args.source, || Ok(TestSource::new(k, test_board, width, height, frames)))?;
    std::fs::create_dir_all(&args.output).map_err(|e| format!("{}: {e}", args.output.display()))?;
    let out_path = args.output.join("frames.jsonl");
    let (mut out, guard) = AtomicFile::create(&out_path)?;
    let mut tracker = PoseTracker::new(1.0, 5)?;
    let options = DetectOptions::default();
    let (mut seen, mut total) = (0, 0);
    let mut stage_ms: [Vec<f64>; 3] = Default::default();
    eprintln!("daylit ar: {} from {}", frames_in.describe(), path.display());
    while total < args.frames {
        let t = Instant::now();
        let Some(frame) = frames_in.next_frame()? else { break };
        let capture = t.elapsed().as_secs_f64() * 1e3;
        let t = Instant::now();
        let tags = detect_grey(frame.width, frame.height, frame.width, &frame.grey(), &options)?;
        let detect = t.elapsed().as_secs_f64() * 1e3;
        let t = Instant::now();
        let (mut plane, mut pixels) = (Vec::new(), Vec::new());
        for tag in &tags {
            if let Some(corners) = board.corners(tag.id) {
                plane.extend(corners);
                pixels.extend(tag.corners.iter().map(|c| DVec2::new(c[0], c[1])));
            }
        }
        let candidates = if plane.is_empty() { None } else { pose::estimate(&k, &plane, &pixels).ok() };
        let tracked = tracker.update(candidates.as_ref());
        let pose_ms = t.elapsed().as_secs_f64() * 1e3;
        total += 1;
        seen += usize::from(candidates.is_some());
        for (v, s) in stage_ms.iter_mut().zip([capture, detect, pose_ms]) {
            v.push(s);
        }
        let line = frame_json(
            frame.index,
            frame.timestamp_s,
            &tags,
            tracked.as_ref(),
            candidates.as_ref(),
            frame.truth.as_ref(),
            [capture, detect, pose_ms],
        );
        writeln!(out, "{line}").map_err(|e| format!("{}: {e}", out_path.display()))?;
    }
    guard.commit(out)?;
    let median = |v: &[f64]| crate::profile::summarise(v).median;
    eprintln!(
        "daylit ar: the board in {seen} of {total} frames; median capture {:.2} ms, detection {:.2} ms, pose {:.2} ms; wrote {}",
        median(&stage_ms[0]),
        median(&stage_ms[1]),
        median(&stage_ms[2]),
        out_path.display()
    );
    Ok(())
}

fn frame_json(
    index: usize,
    timestamp_s: f64,
    tags: &[crate::ar::detect::TagDetection],
    tracked: Option<&Pose>,
    candidates: Option<&pose::Candidates>,
    truth: Option<&Pose>,
    stages_ms: [f64; 3],
) -> serde_json::Value {
    let mut v = serde_json::json!({
        "frame": index,
        "timestamp_s": timestamp_s,
        "tags": tags.iter().map(|t| t.id).collect::<Vec<_>>(),
        "pose": tracked.map(pose_json),
        "candidates": candidates.map_or(0, |c| c.fits.len()),
        "reprojection_rms_px": candidates.and_then(|c| c.fits.first()).map(|f| f.rms_px),
        "times_ms": { "capture": stages_ms[0], "detection": stages_ms[1], "pose": stages_ms[2] },
    });
    if let (Some(truth), Some(p)) = (truth, tracked) {
        v["truth"] = pose_json(truth);
        v["rotation_error_deg"] = p.rotation_difference_deg(truth).into();
        v["translation_error_fraction"] =
            (p.translation.distance(truth.translation) / truth.translation.length()).into();
    }
    v
}
