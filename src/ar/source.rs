//! Where AR frames come from, behind one trait: an image sequence on disk (`images:PATTERN`)
//! and daylit's own test source (`test`: a tag board on textured ground, rendered at known
//! poses along a known camera path, with the true pose on every frame; the GPU renderer draws
//! it with real objects and their shadows, `renderer::ar::clip`). Webcams, video files and
//! printf-numbered images come through GStreamer (`capture`) behind the same trait.

use std::path::{Path, PathBuf};

use glam::DVec3;

use crate::ar::calibration::Distortion;
use crate::ar::detect;
use crate::ar::pose::{Intrinsics, Pose};
use crate::ar::tags::{render_view, Board};
use crate::ar::ArError;

pub use crate::ar::frame::{Frame, FrameSource};

/// Parses `--source`: `test`, `images:PATTERN` (a `*` in the file name matches any text, files
/// in name order; a printf `%04d` counts frames from 0 through GStreamer), `file:PATH` or
/// `webcam[:/dev/videoN]` (GStreamer).
/// `lock_exposure` asks a webcam for manual exposure and white balance (V4L2 controls).
pub fn open(
    spec: &str,
    lock_exposure: bool,
    test: impl FnOnce() -> Result<TestSource, ArError>,
) -> Result<Box<dyn FrameSource>, ArError> {
    if spec == "test" {
        return Ok(Box::new(test()?));
    }
    if let Some(pattern) = spec.strip_prefix("images:") {
        if !pattern.contains('%') {
            return Ok(Box::new(ImageSequence::new(Path::new(pattern), 30.0)?));
        }
    }
    open_capture(spec, lock_exposure)
}

#[cfg(feature = "capture")]
fn open_capture(spec: &str, lock_exposure: bool) -> Result<Box<dyn FrameSource>, ArError> {
    use crate::ar::capture::{is_numbered, Capture, GstSource};
    let capture = match spec.strip_prefix("images:") {
        Some(p) if is_numbered(p) => Capture::Numbered(p.to_string()),
        Some(p) => {
            return Err(ArError::Capture(format!(
                "--source images:{p}: expected one %d or %0Nd in the file name, or a *"
            )))
        }
        None => Capture::parse(spec).ok_or_else(|| {
            format!("--source {spec}: expected test, images:PATTERN, file:PATH or webcam[:/dev/videoN]")
        })?,
    };
    Ok(Box::new(GstSource::open(capture, lock_exposure)?))
}

#[cfg(not(feature = "capture"))]
fn open_capture(spec: &str, _lock_exposure: bool) -> Result<Box<dyn FrameSource>, ArError> {
    if spec.starts_with("webcam") || spec.starts_with("file:") || spec.starts_with("images:") {
        return Err(ArError::Capture(format!(
            "--source {spec}: this daylit was built without GStreamer (cargo feature `capture`); use images:PATTERN with a * or test"
        )));
    }
    Err(ArError::Capture(format!("--source {spec}: expected test, images:PATTERN, file:PATH or webcam[:/dev/videoN]")))
}

/// Images matching a pattern, in name order, `fps` apart.
pub struct ImageSequence {
    paths: Vec<PathBuf>,
    next: usize,
    fps: f64,
    pattern: String,
}

impl ImageSequence {
    pub fn new(pattern: &Path, fps: f64) -> Result<Self, ArError> {
        let shown = pattern.display().to_string();
        let dir = pattern.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
        let name = pattern
            .file_name()
            .and_then(|n| n.to_str())
            .ok_or_else(|| ArError::Capture(format!("images:{shown}: no file name")))?;
        let (head, tail) = name.split_once('*').unwrap_or((name, ""));
        let exact = !name.contains('*');
        let entries =
            std::fs::read_dir(dir).map_err(|e| ArError::Capture(format!("images:{shown}: {}: {e}", dir.display())))?;
        let mut paths: Vec<PathBuf> = entries
            .flatten()
            .map(|e| e.path())
            .filter(|p| {
                let n = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
                if exact {
                    n == name
                } else {
                    n.len() >= head.len() + tail.len() && n.starts_with(head) && n.ends_with(tail)
                }
            })
            .collect();
        paths.sort();
        if paths.is_empty() {
            return Err(ArError::Capture(format!("images:{shown}: no file matches")));
        }
        Ok(ImageSequence { paths, next: 0, fps, pattern: shown })
    }
}

impl FrameSource for ImageSequence {
    fn next_frame(&mut self) -> Result<Option<Frame>, ArError> {
        let Some(path) = self.paths.get(self.next) else { return Ok(None) };
        let image = detect::read_image(path)?.into_rgb8();
        let frame = Frame {
            index: self.next,
            timestamp_s: self.next as f64 / self.fps,
            width: image.width() as usize,
            height: image.height() as usize,
            rgb: image.into_raw(),
            pixel_format: "RGB".into(),
            truth: None,
        };
        self.next += 1;
        Ok(Some(frame))
    }

    fn describe(&self) -> String {
        format!("images:{} ({} files)", self.pattern, self.paths.len())
    }
}

/// What draws the test clip's frames: the camera's 8-bit RGB view at a known pose.
pub trait ClipRenderer {
    fn render(&mut self, k: &Intrinsics, truth: &Pose, width: usize, height: usize) -> Result<Vec<u8>, ArError>;
    fn describe(&self) -> String;
}

/// A clip filmed through a lens: another renderer's pinhole frames, distorted as the
/// calibration says the camera distorts (so the test clip exercises undistortion).
pub struct ThroughLens {
    pub inner: Box<dyn ClipRenderer>,
    pub lens: Distortion,
}

impl ClipRenderer for ThroughLens {
    fn render(&mut self, k: &Intrinsics, truth: &Pose, width: usize, height: usize) -> Result<Vec<u8>, ArError> {
        let pinhole = self.inner.render(k, truth, width, height)?;
        Ok(self.lens.distort_image(&pinhole, width, height, k))
    }

    fn describe(&self) -> String {
        format!("{}, through the calibration's lens", self.inner.describe())
    }
}

/// A test clip's renderer, through `lens` unless it is an ideal pinhole.
pub fn filmed_through(inner: Box<dyn ClipRenderer>, lens: Distortion) -> Box<dyn ClipRenderer> {
    if lens.is_none() {
        inner
    } else {
        Box::new(ThroughLens { inner, lens })
    }
}

/// The board alone on grey ground, drawn on the CPU (2×2 samples a pixel): for the tests of
/// detection and pose, which need no GPU.
pub struct BoardClip {
    pub board: Board,
    pub ground: f64,
}

impl ClipRenderer for BoardClip {
    fn render(&mut self, k: &Intrinsics, truth: &Pose, width: usize, height: usize) -> Result<Vec<u8>, ArError> {
        let grey = render_view(k, truth, width, height, &self.board, self.ground, 2);
        Ok(grey.iter().flat_map(|&g| [g, g, g]).collect())
    }

    fn describe(&self) -> String {
        format!("a {}-tag board, drawn on the CPU", self.board.tags.len())
    }
}

/// daylit's own clip: the board seen by a camera circling it at `distance_m`, tilted
/// `tilt_deg` from straight down, 30 frames a second.
pub struct TestSource {
    pub k: Intrinsics,
    pub width: usize,
    pub height: usize,
    pub frames: usize,
    pub distance_m: f64,
    pub tilt_deg: f64,
    renderer: Box<dyn ClipRenderer>,
    next: usize,
}

impl TestSource {
    /// The board alone, drawn on the CPU.
    pub fn new(k: Intrinsics, board: Board, width: usize, height: usize, frames: usize) -> Self {
        Self::with_renderer(k, Box::new(BoardClip { board, ground: 0.45 }), width, height, frames)
    }

    pub fn with_renderer(
        k: Intrinsics,
        renderer: Box<dyn ClipRenderer>,
        width: usize,
        height: usize,
        frames: usize,
    ) -> Self {
        TestSource { k, width, height, frames, distance_m: 1.4, tilt_deg: 40.0, renderer, next: 0 }
    }

    /// The camera's true pose in frame `i`: 0.75° further round each frame (a quarter turn in
    /// 120 frames), the same whatever the clip's length, so a short run shows the first frames
    /// of a long one.
    pub fn pose(&self, i: usize) -> Pose {
        let yaw_deg = 20.0 + 0.75 * i as f64;
        Pose::orbiting(DVec3::ZERO, self.distance_m, self.tilt_deg, yaw_deg)
    }
}

impl FrameSource for TestSource {
    fn next_frame(&mut self) -> Result<Option<Frame>, ArError> {
        if self.next >= self.frames {
            return Ok(None);
        }
        let i = self.next;
        let truth = self.pose(i);
        let rgb = self.renderer.render(&self.k, &truth, self.width, self.height)?;
        self.next += 1;
        Ok(Some(Frame {
            index: i,
            timestamp_s: i as f64 / 30.0,
            width: self.width,
            height: self.height,
            rgb,
            pixel_format: "RGB".into(),
            truth: Some(truth),
        }))
    }

    fn describe(&self) -> String {
        format!("test ({} frames of {}, {}x{})", self.frames, self.renderer.describe(), self.width, self.height)
    }
}
