//! `daylit ar [SCENE] --source SOURCE`: frames from the source, the board's tags detected, the
//! pose estimated and tracked, the scene rendered from that pose with and without its virtual
//! objects, and the frame composited (differential rendering in ratio form). `--headless`
//! writes OUTPUT/frame_NNNN.png; the window (`ar_window`) presents them. Both write one JSON
//! line a frame to OUTPUT/frames.jsonl: time, tags, pose, the true pose's error where the
//! source knows it, exposure, the stages' times and every GPU pass's.

mod compose;
#[cfg(feature = "window")]
pub(in crate::cli) mod controls;

use std::collections::BTreeMap;
use std::io::Write as _;
use std::sync::Arc;
use std::time::Instant;

use glam::{DMat3, DVec2};

use crate::ar::calibration::Distortion;
use crate::ar::composite::ExposureMode;
use crate::ar::detect::{detect_grey, DetectOptions, TagDetection};
use crate::ar::pose::{self, Intrinsics, Pose};
use crate::ar::sky_fit::{self, SkyFit};
use crate::ar::source::{self, Frame, FrameSource, TestSource};
use crate::ar::tags::Board;
use crate::ar::tracker::PoseTracker;
use crate::cli;
use crate::cli::ar::{pose_json, ArRunArgs, Composition};
use crate::cli::render::{check_validation, open_device};
use crate::gpu::Device;
use crate::output;
use crate::output::atomic::AtomicFile;
use crate::profile;
use crate::profile::{Profiler, Track};
use crate::renderer::ar;
use crate::renderer::ar::clip::TestClip;
use crate::renderer::ar::view;
use crate::renderer::ar::view::{camera_from_pose, marker_to_scene, pose_from_camera, scale_intrinsics};
use crate::renderer::ar::DifferentialRenderer;
use crate::scene::ar_settings::{ArExposure, ArPoseSource, ArSky, ArTime};
use crate::scene::Scene;
use crate::window::orbit::Orbit;
use compose::CompositionSummary;
pub(in crate::cli) use compose::{Pixels, WindowTarget};

/// `daylit ar --headless`.
pub fn run_headless_command(args: ArRunArgs, scene: Scene) -> Result<(), String> {
    let (instance, device) = open_device(&args.device)?;
    let result = run_headless(&args, &scene, &device);
    // Validation covers the renderers' destruction too: they are gone once run_headless returns.
    drop(device);
    check_validation(&instance)?;
    result
}

/// Checks the frame size and loads the scene `daylit ar` runs.
pub(in crate::cli) fn prepare(args: &ArRunArgs) -> Result<Scene, String> {
    check_frame_size(args.width, args.height)?;
    load(args)
}

pub(in crate::cli) fn check_frame_size(width: usize, height: usize) -> Result<(), String> {
    if !(16..=8192).contains(&width) || !(16..=8192).contains(&height) {
        return Err(format!("--width {width} --height {height}: each must be 16..8192"));
    }
    Ok(())
}

pub(in crate::cli) fn load(args: &ArRunArgs) -> Result<Scene, String> {
    load_scene(args.scene.clone(), args.source.starts_with("webcam"))
}

/// The AR scene (default `assets/scenes/ar.toml`), which must have an `[ar]` table; a live
/// camera films the sun of this moment, a recording the scene's `[time]` (`[ar] time`).
pub(in crate::cli) fn load_scene(path: Option<std::path::PathBuf>, live: bool) -> Result<Scene, String> {
    let path = path.unwrap_or_else(|| cli::DEFAULT_AR_SCENE.into());
    let mut scene = Scene::load(&path).map_err(|e| e.to_string())?;
    let Some(ar) = &scene.file.ar else {
        return Err(format!("{}: no [ar] table (the marker and the camera)", path.display()));
    };
    if ar.time_for(live) == ArTime::Now {
        scene.set_instant(chrono::Utc::now()).map_err(|e| e.to_string())?;
    }
    Ok(scene)
}

/// The scene's `[ar]` board.
pub(in crate::cli) fn board_of(scene: &Scene) -> Result<Board, String> {
    let m = &scene.file.ar.as_ref().ok_or("no [ar] table")?.marker;
    Ok(Board::grid(m.id, m.columns as usize, m.rows as usize, m.size_m, m.pitch())?)
}

/// daylit's test clip of `scene`: the GPU renderer's frames, `width` × `height`, filmed by the
/// calibration's camera scaled to that size and through its lens.
pub(in crate::cli) fn test_clip(
    device: &Arc<Device>,
    scene: &Scene,
    width: usize,
    height: usize,
    frames: usize,
) -> Result<TestSource, String> {
    let ar = scene.file.ar.as_ref().ok_or("no [ar] table")?;
    let k = ar.camera.intrinsics()?;
    let k = scale_intrinsics(&k, (2.0 * k.cx, 2.0 * k.cy), width as u32, height as u32);
    let clip = TestClip::new(device, scene, board_of(scene)?)?;
    let renderer = source::filmed_through(Box::new(clip), ar.camera.lens()?);
    Ok(TestSource::with_renderer(k, renderer, width, height, frames))
}

/// A frame's stages, in ms.
#[derive(Debug, Default, Clone, Copy)]
pub(in crate::cli) struct StageTimes {
    pub capture: f64,
    pub detection: f64,
    pub pose: f64,
    /// Fitting the sky model to the frame's sky (`[ar] sky = "fit"`).
    pub sky_fit: f64,
    /// Wall time of the two renderings (record, submit, wait, read back).
    pub render: f64,
    /// Their GPU passes' time, summed.
    pub render_gpu: f64,
    /// Host time of the composition: the CPU twin's composition, or (GPU) taking the
    /// composited image out of its readback.
    pub composition: f64,
    /// Writing the PNG (headless) or presenting (window).
    pub output: f64,
}

impl StageTimes {
    pub const NAMES: [&'static str; 8] =
        ["capture", "detection", "pose", "sky_fit", "render", "render_gpu", "composition", "output"];

    pub fn values(&self) -> [f64; 8] {
        [
            self.capture,
            self.detection,
            self.pose,
            self.sky_fit,
            self.render,
            self.render_gpu,
            self.composition,
            self.output,
        ]
    }
}

pub(in crate::cli) fn ms_since(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// One frame through the pipeline.
pub(in crate::cli) struct ArFrame {
    pub frame: Frame,
    /// The composited frame, or the camera's where no pose was found.
    pub pixels: Pixels,
    pub composited: Option<CompositionSummary>,
    pub tags: Vec<TagDetection>,
    pub tracked: Option<Pose>,
    pub candidates: Option<pose::Candidates>,
    pub times: StageTimes,
    pub passes: BTreeMap<String, f64>,
    /// The sky fitted to this frame (`[ar] sky = "fit"`), or why none was.
    pub sky_fit: Option<Result<SkyFit, String>>,
    /// The pose came from the scene's camera, not from the tags.
    pub markerless: bool,
    /// The instant the virtual scene is lit at (RFC 3339, UTC) and its sun's elevation.
    pub instant: String,
    pub sun_elevation_deg: f64,
}

impl ArFrame {
    /// The frame's JSON line (`output` names what the frame was written as, if anything).
    pub fn json(&self, exposure_mode: ExposureMode) -> serde_json::Value {
        let times_ms: serde_json::Map<String, serde_json::Value> =
            StageTimes::NAMES.iter().zip(self.times.values()).map(|(n, v)| (n.to_string(), v.into())).collect();
        let mut v = serde_json::json!({
            "frame": self.frame.index,
            "timestamp_s": self.frame.timestamp_s,
            "pixel_format": self.frame.pixel_format,
            "tags": self.tags.iter().map(|t| t.id).collect::<Vec<_>>(),
            "pose": self.tracked.as_ref().map(pose_json),
            "pose_source": if self.markerless { "scene" } else { "marker" },
            "instant_utc": self.instant,
            "sun_elevation_deg": self.sun_elevation_deg,
            "candidates": self.candidates.as_ref().map_or(0, |c| c.fits.len()),
            "reprojection_rms_px": self.candidates.as_ref().and_then(|c| c.fits.first()).map(|f| f.rms_px),
            "times_ms": times_ms,
            "passes_ms": serde_json::to_value(&self.passes).unwrap_or_default(),
            "exposure_mode": if matches!(exposure_mode, ExposureMode::Locked(_)) { "locked" } else { "estimate" },
        });
        if let (Some(truth), Some(p)) = (&self.frame.truth, &self.tracked) {
            v["truth"] = pose_json(truth);
            v["rotation_error_deg"] = p.rotation_difference_deg(truth).into();
            v["translation_error_fraction"] =
                (p.translation.distance(truth.translation) / truth.translation.length()).into();
        }
        match &self.sky_fit {
            Some(Ok(f)) => {
                v["sky_fit"] = serde_json::json!({
                    "turbidity": f.turbidity,
                    "exposure": f.exposure,
                    "white_balance": f.white_balance,
                    "residual": f.residual,
                    "pixels": f.pixels,
                });
            }
            Some(Err(e)) => v["sky_fit"] = serde_json::json!({ "error": e }),
            None => {}
        }
        if let Some(c) = &self.composited {
            v["composition"] = if c.composition == Composition::Gpu { "gpu" } else { "cpu" }.into();
            // A window frame reads nothing back: what its composition measured stays on the GPU.
            if let Some(m) = &c.measured {
                v["exposure"] = m.exposure.into();
                v["exposure_estimated"] = m.exposure_estimated.into();
                v["real_pixels"] = m.real_pixels.into();
                v["virtual_pixels"] = m.virtual_pixels.into();
            }
        }
        v
    }
}

/// The source, the tracker and the renderers of one `daylit ar` run.
pub(in crate::cli) struct ArSession {
    source: Box<dyn FrameSource>,
    renderer: DifferentialRenderer,
    tracker: PoseTracker,
    board: Board,
    k: Intrinsics,
    to_scene: DMat3,
    options: DetectOptions,
    pub exposure_mode: ExposureMode,
    fit_sky: bool,
    composition: Composition,
    /// Markerless (`[ar] pose = "scene"`): the camera the scene places, moved by the mouse.
    markerless: Option<Orbit>,
    /// The lens's distortion, taken out of every frame as it arrives.
    lens: Distortion,
    /// `[ar] time = "now"`: the scene follows the clock (plus the keys' shift), re-lit every
    /// `CLOCK_STEP`.
    clock: Option<LiveClock>,
}

struct LiveClock {
    updated: Instant,
    shift: chrono::Duration,
}

/// How often a live clock moves the sun: it moves 0.25° a minute at most.
const CLOCK_STEP: std::time::Duration = std::time::Duration::from_secs(10);

impl ArSession {
    pub fn new(args: &ArRunArgs, scene: &Scene, device: &Arc<Device>) -> Result<Self, String> {
        let ar = scene.file.ar.as_ref().ok_or("no [ar] table")?;
        let k = ar.camera.intrinsics()?;
        let lens = ar.camera.lens()?;
        let board = board_of(scene)?;
        let to_scene = marker_to_scene(&ar.marker, scene.file.site.north_heading_deg);
        // The test clip is filmed at any size by the calibration's camera, scaled; other
        // sources come at the size the intrinsics were calibrated for.
        let mut test_k = None;
        let source = source::open(&args.source, ar.exposure == ArExposure::Locked, || {
            let clip = test_clip(device, scene, args.width, args.height, args.frames)?;
            test_k = Some(clip.k);
            Ok(clip)
        })?;
        let exposure_mode = match ar.exposure {
            ArExposure::Estimate => ExposureMode::Estimate { fallback: scene.lighting.exposure_scale },
            ArExposure::Locked => ExposureMode::Locked(scene.lighting.exposure_scale),
        };
        let composition = match (args.composition, ar::frame::unsupported(scene)) {
            (Composition::Gpu, Some(why)) => {
                eprintln!("daylit ar: {why}; composing on the CPU");
                Composition::Cpu
            }
            (c, _) => c,
        };
        Ok(ArSession {
            composition,
            source,
            renderer: DifferentialRenderer::new(device, scene)?,
            tracker: PoseTracker::new(1.0, 5)?,
            board,
            k: test_k.unwrap_or(k),
            to_scene,
            options: DetectOptions::default(),
            exposure_mode,
            fit_sky: ar.sky == ArSky::Fit,
            markerless: (ar.pose == ArPoseSource::Scene).then(|| Orbit::of(scene)),
            lens,
            clock: (ar.time_for(args.source.starts_with("webcam")) == ArTime::Now)
                .then(|| LiveClock { updated: Instant::now(), shift: chrono::Duration::zero() }),
        })
    }

    pub fn describe(&self) -> String {
        match self.markerless {
            Some(_) => format!("{}, markerless (the scene's camera)", self.source.describe()),
            None => self.source.describe(),
        }
    }

    /// The next frame, detected, posed and composited (into the window's image where
    /// `window` is given and the composition runs on the GPU); None at the source's end.
    pub fn step(&mut self, window: Option<WindowTarget>) -> Result<Option<ArFrame>, String> {
        let mut times = StageTimes::default();
        let t = Instant::now();
        let Some(mut frame) = self.source.next_frame()? else { return Ok(None) };
        if let Some(c) = self.clock.as_mut().filter(|c| c.updated.elapsed() >= CLOCK_STEP) {
            c.updated = Instant::now();
            let instant = chrono::Utc::now() + c.shift;
            self.set_instant(instant)?;
        }
        // The GPU composition takes the lens out itself (`camera-undistort`); the CPU path, and
        // its twin, take it out here.
        let distorted = !self.lens.is_none();
        if distorted && !self.undistorts_on_gpu() {
            frame.rgb = self.lens.undistort_image(&frame.rgb, frame.width, frame.height, &self.k);
        }
        let still_distorted = distorted && self.undistorts_on_gpu();
        times.capture = ms_since(t);
        let (tags, candidates, tracked) = match &self.markerless {
            Some(orbit) => {
                let t = Instant::now();
                let pose = pose_from_camera(orbit.position(), orbit.target, self.to_scene);
                times.pose = ms_since(t);
                (Vec::new(), None, Some(pose))
            }
            None => {
                let t = Instant::now();
                let mut tags = detect_grey(frame.width, frame.height, frame.width, &frame.grey(), &self.options)?;
                if still_distorted {
                    // Found in the distorted frame: the corners where a pinhole camera sees them.
                    for t in &mut tags {
                        for c in t.corners.iter_mut().chain(std::iter::once(&mut t.center)) {
                            *c = self.undistort_pixel(*c);
                        }
                    }
                }
                times.detection = ms_since(t);
                let t = Instant::now();
                let candidates = estimate_pose(&self.board, &self.k, &tags);
                let tracked = self.tracker.update(candidates.as_ref());
                times.pose = ms_since(t);
                (tags, candidates, tracked)
            }
        };
        let t = Instant::now();
        let sky_fit = match (&tracked, self.fit_sky) {
            (Some(p), true) => Some(self.fit_sky(&frame, p, still_distorted)),
            _ => None,
        };
        times.sky_fit = ms_since(t);
        let mut passes = BTreeMap::new();
        let (pixels, composited) = match &tracked {
            Some(p) => {
                let (pixels, summary) = self.composite(&frame, p, &mut times, &mut passes, window)?;
                (pixels, Some(summary))
            }
            // No pose, no composition: the camera's frame as it is.
            None => (self.camera_only(&frame, still_distorted, window)?, None),
        };
        let markerless = self.markerless.is_some();
        let scene = &self.renderer.with.scene;
        let instant = scene.instant.to_rfc3339_opts(chrono::SecondsFormat::Secs, true);
        let sun_elevation_deg = scene.lighting.sun.apparent_elevation_deg();
        Ok(Some(ArFrame {
            frame,
            pixels,
            composited,
            tags,
            tracked,
            candidates,
            times,
            passes,
            sky_fit,
            markerless,
            instant,
            sun_elevation_deg,
        }))
    }

    /// Fits the sky model to the frame's sky and, when it fits, lights the virtual scene with
    /// the fitted turbidity.
    fn fit_sky(&mut self, frame: &Frame, pose: &Pose, distorted: bool) -> Result<SkyFit, String> {
        let scene = &self.renderer.with.scene;
        let camera = camera_from_pose(pose, &self.k, self.to_scene, frame.width as u32, frame.height as u32);
        let to_enu = view::enu_to_scene(scene.file.site.north_heading_deg).transpose();
        let sun = scene.lighting.sun.enu();
        let samples = match distorted {
            true => sky_fit::sky_samples_through(&frame.rgb, (&self.lens, &self.k), &camera, to_enu, sun, 6000),
            false => sky_fit::sky_samples(&frame.rgb, &camera, to_enu, sun, 6000),
        };
        let sky = &scene.file.sky;
        let f = sky_fit::fit(&samples, sky.model, sky.ground_albedo, &scene.lighting.sun)?;
        if (f.turbidity - sky.turbidity).abs() > 0.02 {
            for s in [&mut self.renderer.with.scene, &mut self.renderer.without.scene] {
                s.file.sky.turbidity = f.turbidity;
                s.relight();
            }
        }
        Ok(f)
    }

    /// Whether the lens is taken out of the frame by the GPU composition.
    fn undistorts_on_gpu(&self) -> bool {
        self.composition == Composition::Gpu
    }

    /// A pixel of the distorted frame where the pinhole camera sees it.
    fn undistort_pixel(&self, [u, v]: [f64; 2]) -> [f64; 2] {
        let k = &self.k;
        let (x, y) = self.lens.undistort((u - k.cx) / k.fx, (v - k.cy) / k.fy);
        [x * k.fx + k.cx, y * k.fy + k.cy]
    }

    fn set_instant(&mut self, instant: chrono::DateTime<chrono::Utc>) -> Result<String, String> {
        for s in [&mut self.renderer.with.scene, &mut self.renderer.without.scene] {
            s.set_instant(instant).map_err(|e| e.to_string())?;
        }
        let sun = &self.renderer.with.scene.lighting.sun;
        Ok(format!("{} UTC, sun {:.1} deg up", instant.format("%Y-%m-%d %H:%M"), sun.apparent_elevation_deg()))
    }
}

/// A profile's GPU passes into `passes`, each under `prefix/` unless the graph scoped it
/// already (`without/`, `composition/`), and their sum into `times.render_gpu`.
pub(super) fn note_passes(
    profile: &Profiler,
    prefix: &str,
    times: &mut StageTimes,
    passes: &mut BTreeMap<String, f64>,
) {
    for s in profile.spans.iter().filter(|s| s.track == Track::Gpu) {
        let ms = s.duration_ns as f64 * 1e-6;
        let name = if s.name.contains('/') { s.name.clone() } else { format!("{prefix}/{}", s.name) };
        *passes.entry(name).or_default() += ms;
        times.render_gpu += ms;
    }
}

fn run_headless(args: &ArRunArgs, scene: &Scene, device: &Arc<Device>) -> Result<(), String> {
    let mut session = ArSession::new(args, scene, device)?;
    std::fs::create_dir_all(&args.output).map_err(|e| format!("{}: {e}", args.output.display()))?;
    let out_path = args.output.join("frames.jsonl");
    let (mut out, guard) = AtomicFile::create(&out_path)?;
    let (mut seen, mut stage_ms) = (0, Vec::new());
    eprintln!("daylit ar: {} from {}", session.describe(), scene.path.display());
    while stage_ms.len() < args.frames {
        let Some(mut f) = session.step(None)? else { break };
        let t = Instant::now();
        let png = args.output.join(format!("frame_{:04}.png", f.frame.index));
        output::write_rgb_png(f.frame.width as u32, f.frame.height as u32, &f.pixels.rgb(), &png)?;
        f.times.output = ms_since(t);
        seen += usize::from(f.candidates.is_some());
        let mut line = f.json(session.exposure_mode);
        line["composited"] = png.file_name().and_then(|n| n.to_str()).unwrap_or("").into();
        writeln!(out, "{line}").map_err(|e| format!("{}: {e}", out_path.display()))?;
        stage_ms.push(f.times);
    }
    guard.commit(out)?;
    eprintln!(
        "daylit ar: the board in {seen} of {} frames; median ms: {}; wrote {} and the frames",
        stage_ms.len(),
        summary(&stage_ms),
        out_path.display()
    );
    Ok(())
}

/// "capture 1.00, detection 2.00, ...": each stage's median.
pub(in crate::cli) fn summary(stages: &[StageTimes]) -> String {
    let median = |i: usize| profile::summarise(&stages.iter().map(|s| s.values()[i]).collect::<Vec<_>>()).median;
    StageTimes::NAMES.iter().enumerate().map(|(i, n)| format!("{n} {:.2}", median(i))).collect::<Vec<_>>().join(", ")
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
