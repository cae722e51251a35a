//! `daylit ar [SCENE] --source SOURCE --headless`: frames from the source, the board's tags
//! detected, the pose estimated and tracked, the scene rendered from that pose with and
//! without its virtual objects, and the frame composited (differential rendering in ratio
//! form). Writes OUTPUT/frame_NNNN.png and one JSON line a frame to OUTPUT/frames.jsonl (time,
//! tags, pose, the true pose's error where the source knows it, exposure, the stages' times
//! and every GPU pass's). The window is not built yet.

use std::collections::BTreeMap;
use std::io::Write as _;
use std::sync::Arc;
use std::time::Instant;

use glam::DVec2;

use super::ar::{pose_json, ArRunArgs};
use super::render::{check_validation, open_device};
use crate::ar::composite::{composite_frame, Composited, ExposureMode, PixelKind};
use crate::ar::detect::{detect_grey, DetectOptions, TagDetection};
use crate::ar::pose::{self, Intrinsics, Pose};
use crate::ar::source::{self, Frame, TestSource};
use crate::ar::tags::Board;
use crate::ar::tracker::PoseTracker;
use crate::ar::view::{camera_from_pose, marker_to_scene, scale_intrinsics};
use crate::gpu::Device;
use crate::output::atomic::AtomicFile;
use crate::profile::{Profiler, Track};
use crate::renderer::ar::clip::TestClip;
use crate::renderer::ar::DifferentialRenderer;
use crate::scene::ar_settings::{ArDesc, ArExposure};
use crate::scene::Scene;

pub fn run(args: ArRunArgs) -> Result<(), String> {
    if !args.headless {
        return Err("daylit ar: the window is not built yet; run with --headless".into());
    }
    if !(16..=8192).contains(&args.width) || !(16..=8192).contains(&args.height) {
        return Err(format!("--width {} --height {}: each must be 16..8192", args.width, args.height));
    }
    let path = args.scene.clone().unwrap_or_else(|| super::DEFAULT_AR_SCENE.into());
    let scene = Scene::load(&path).map_err(|e| e.to_string())?;
    let ar = scene
        .file
        .ar
        .clone()
        .ok_or_else(|| format!("{}: no [ar] table (the marker and the camera)", path.display()))?;
    let (instance, device) = open_device(&args.device)?;
    let result = run_frames(&args, &scene, &ar, &device);
    // Validation covers the renderers' destruction too: they are gone once run_frames returns.
    drop(device);
    check_validation(&instance)?;
    result
}

/// The frame's stages, in ms.
#[derive(Debug, Default, Clone, Copy)]
struct StageTimes {
    capture: f64,
    detection: f64,
    pose: f64,
    /// Wall time of the two renderings (record, submit, wait, read back).
    render: f64,
    /// Their GPU passes' time, summed.
    render_gpu: f64,
    composition: f64,
    write: f64,
}

impl StageTimes {
    const NAMES: [&'static str; 7] = ["capture", "detection", "pose", "render", "render_gpu", "composition", "write"];

    fn values(&self) -> [f64; 7] {
        [self.capture, self.detection, self.pose, self.render, self.render_gpu, self.composition, self.write]
    }
}

fn ms_since(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

fn run_frames(args: &ArRunArgs, scene: &Scene, ar: &ArDesc, device: &Arc<Device>) -> Result<(), String> {
    let k = ar.camera.intrinsics()?;
    let m = &ar.marker;
    let board = Board::grid(m.id, m.columns as usize, m.rows as usize, m.size_m, m.pitch())?;
    let to_scene = marker_to_scene(m, scene.file.site.north_heading_deg);
    let (width, height) = (args.width as u32, args.height as u32);
    // The test clip is filmed at any size by the calibration's camera, scaled; other sources
    // come at the size the intrinsics were calibrated for.
    let test_k = scale_intrinsics(&k, (2.0 * k.cx, 2.0 * k.cy), width, height);
    let frame_k = if args.source == "test" { test_k } else { k };
    let clip_board = board.clone();
    let mut frames_in = source::open(&args.source, || {
        let clip = TestClip::new(device, scene, clip_board)?;
        Ok(TestSource::with_renderer(test_k, Box::new(clip), args.width, args.height, args.frames))
    })?;
    let mut renderer = DifferentialRenderer::new(device, scene)?;
    std::fs::create_dir_all(&args.output).map_err(|e| format!("{}: {e}", args.output.display()))?;
    let out_path = args.output.join("frames.jsonl");
    let (mut out, guard) = AtomicFile::create(&out_path)?;
    let mut tracker = PoseTracker::new(1.0, 5)?;
    let options = DetectOptions::default();
    let exposure_mode = match ar.exposure {
        ArExposure::Estimate => ExposureMode::Estimate { fallback: scene.lighting.exposure_scale },
        ArExposure::Locked => ExposureMode::Locked(scene.lighting.exposure_scale),
    };
    let (mut seen, mut total) = (0, 0);
    let mut stage_ms: Vec<StageTimes> = Vec::new();
    eprintln!("daylit ar: {} from {}", frames_in.describe(), scene.path.display());
    while total < args.frames {
        let mut times = StageTimes::default();
        let t = Instant::now();
        let Some(frame) = frames_in.next_frame()? else { break };
        times.capture = ms_since(t);
        let t = Instant::now();
        let tags = detect_grey(frame.width, frame.height, frame.width, &frame.grey(), &options)?;
        times.detection = ms_since(t);
        let t = Instant::now();
        let candidates = estimate_pose(&board, &frame_k, &tags);
        let tracked = tracker.update(candidates.as_ref());
        times.pose = ms_since(t);
        let mut passes = BTreeMap::new();
        let composited = match &tracked {
            Some(p) => {
                Some(composite(&mut renderer, &frame, p, &frame_k, to_scene, exposure_mode, &mut times, &mut passes)?)
            }
            None => None,
        };
        let t = Instant::now();
        let png = args.output.join(format!("frame_{:04}.png", frame.index));
        let rgb = composited.as_ref().map_or(&frame.rgb, |c| &c.rgb);
        crate::output::write_rgb_png(frame.width as u32, frame.height as u32, rgb, &png)?;
        times.write = ms_since(t);
        total += 1;
        seen += usize::from(candidates.is_some());
        let mut line = frame_json(&frame, &tags, tracked.as_ref(), candidates.as_ref(), &times);
        line["composited"] = png.file_name().and_then(|n| n.to_str()).unwrap_or("").into();
        line["passes_ms"] = serde_json::to_value(&passes).unwrap_or_default();
        if let Some(c) = &composited {
            let count = |k: PixelKind| c.kinds.iter().filter(|&&x| x == k).count();
            line["exposure"] = c.exposure.into();
            line["exposure_estimated"] = c.exposure_estimated.into();
            line["ground_pixels"] = count(PixelKind::Ground).into();
            line["virtual_pixels"] = count(PixelKind::Object).into();
        }
        writeln!(out, "{line}").map_err(|e| format!("{}: {e}", out_path.display()))?;
        stage_ms.push(times);
    }
    guard.commit(out)?;
    let median =
        |i: usize| crate::profile::summarise(&stage_ms.iter().map(|s| s.values()[i]).collect::<Vec<_>>()).median;
    let summary: Vec<String> =
        StageTimes::NAMES.iter().enumerate().map(|(i, n)| format!("{n} {:.2}", median(i))).collect();
    eprintln!(
        "daylit ar: the board in {seen} of {total} frames; median ms: {}; wrote {} and the frames",
        summary.join(", "),
        out_path.display()
    );
    Ok(())
}

/// The pose candidates from the tags of the board that were found, if any.
fn estimate_pose(board: &Board, k: &Intrinsics, tags: &[TagDetection]) -> Option<pose::Candidates> {
    let (mut plane, mut pixels) = (Vec::new(), Vec::new());
    for tag in tags {
        if let Some(corners) = board.corners(tag.id) {
            plane.extend(corners);
            pixels.extend(tag.corners.iter().map(|c| DVec2::new(c[0], c[1])));
        }
    }
    if plane.is_empty() {
        None
    } else {
        pose::estimate(k, &plane, &pixels).ok()
    }
}

/// Renders the scene with and without its virtual objects from `pose` and composites the
/// frame; the renderings' GPU passes go into `passes` as `with/NAME` and `without/NAME`.
#[allow(clippy::too_many_arguments)]
fn composite(
    renderer: &mut DifferentialRenderer,
    frame: &Frame,
    pose: &Pose,
    k: &Intrinsics,
    to_scene: glam::DMat3,
    mode: ExposureMode,
    times: &mut StageTimes,
    passes: &mut BTreeMap<String, f64>,
) -> Result<Composited, String> {
    let camera = camera_from_pose(pose, k, to_scene, frame.width as u32, frame.height as u32);
    let t = Instant::now();
    let (mut with_profile, mut without_profile) = (Profiler::default(), Profiler::default());
    let with = renderer.with.render(camera, &[crate::scene::Aov::Depth], &mut with_profile)?;
    let without = renderer.without.render(camera, &[crate::scene::Aov::Depth], &mut without_profile)?;
    times.render = ms_since(t);
    for (prefix, profile) in [("with", &with_profile), ("without", &without_profile)] {
        for s in profile.spans.iter().filter(|s| s.track == Track::Gpu) {
            let ms = s.duration_ns as f64 * 1e-6;
            *passes.entry(format!("{prefix}/{}", s.name)).or_default() += ms;
            times.render_gpu += ms;
        }
    }
    let t = Instant::now();
    let renderings = crate::renderer::ar::Renderings { with, without };
    let (with, without) = renderings.views()?;
    let out = composite_frame(&frame.rgb, with, without, mode)?;
    times.composition = ms_since(t);
    Ok(out)
}

fn frame_json(
    frame: &Frame,
    tags: &[TagDetection],
    tracked: Option<&Pose>,
    candidates: Option<&pose::Candidates>,
    times: &StageTimes,
) -> serde_json::Value {
    let times_ms: serde_json::Map<String, serde_json::Value> =
        StageTimes::NAMES.iter().zip(times.values()).map(|(n, v)| (n.to_string(), v.into())).collect();
    let mut v = serde_json::json!({
        "frame": frame.index,
        "timestamp_s": frame.timestamp_s,
        "tags": tags.iter().map(|t| t.id).collect::<Vec<_>>(),
        "pose": tracked.map(pose_json),
        "candidates": candidates.map_or(0, |c| c.fits.len()),
        "reprojection_rms_px": candidates.and_then(|c| c.fits.first()).map(|f| f.rms_px),
        "times_ms": times_ms,
    });
    if let (Some(truth), Some(p)) = (&frame.truth, tracked) {
        v["truth"] = pose_json(truth);
        v["rotation_error_deg"] = p.rotation_difference_deg(truth).into();
        v["translation_error_fraction"] =
            (p.translation.distance(truth.translation) / truth.translation.length()).into();
    }
    v
}
