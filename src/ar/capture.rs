//! Webcams, video files and numbered image sequences through GStreamer, behind `FrameSource`:
//! `v4l2src` for a webcam (MJPEG or YUYV, whatever it offers first), `filesrc ! decodebin`
//! for any file GStreamer decodes, `multifilesrc ! decodebin` for `images:frame_%04d.png`.
//! Every pipeline ends in `videoconvert ! appsink` with RGB caps, so a frame arrives as the
//! 8-bit RGB rows the detector and the compositor read; the format the source delivered
//! (`MJPEG`, `YUY2`, `I420`...) travels with the frame.
//!
//! A missing camera, file or plugin gives one line that names the device or file and the
//! Debian package to install; nothing here panics on what a source delivers.

use std::path::PathBuf;

use gstreamer as gst;
use gstreamer::prelude::*;
use gstreamer_app as gst_app;
use gstreamer_video as gst_video;
use gstreamer_video::prelude::*;

use crate::ar::frame::{Frame, FrameSource};
use crate::ar::ArError;

/// Where the frames come from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Capture {
    /// A V4L2 device (`webcam` is /dev/video0).
    Webcam(PathBuf),
    /// A video file, any container and codec GStreamer decodes.
    File(PathBuf),
    /// Numbered images, a printf pattern (`frame_%04d.png`) counted from 0.
    Numbered(String),
}

impl Capture {
    /// `webcam`, `webcam:/dev/videoN`, `file:PATH`; None for other specs.
    pub fn parse(spec: &str) -> Option<Capture> {
        if spec == "webcam" {
            return Some(Capture::Webcam("/dev/video0".into()));
        }
        if let Some(device) = spec.strip_prefix("webcam:") {
            return Some(Capture::Webcam(device.into()));
        }
        spec.strip_prefix("file:").map(|p| Capture::File(p.into()))
    }

    fn name(&self) -> String {
        match self {
            Capture::Webcam(d) => format!("webcam:{}", d.display()),
            Capture::File(p) => format!("file:{}", p.display()),
            Capture::Numbered(p) => format!("images:{p}"),
        }
    }
}

/// The Debian package that holds a GStreamer element daylit uses.
pub fn package_of(element: &str) -> &'static str {
    match element {
        "v4l2src" | "multifilesrc" | "jpegenc" | "jpegdec" | "avimux" | "avidemux" | "pngdec" => {
            "gstreamer1.0-plugins-good"
        }
        "filesrc" | "filesink" | "identity" => "libgstreamer1.0-0",
        _ => "gstreamer1.0-plugins-base",
    }
}

/// Initialises GStreamer once (later calls are free) and checks that `elements` exist.
pub(super) fn require(what: &str, elements: &[&str]) -> Result<(), ArError> {
    gst::init()
        .map_err(|e| ArError::Capture(format!("{what}: GStreamer does not start: {e} (install libgstreamer1.0-0)")))?;
    for e in elements {
        if gst::ElementFactory::find(e).is_none() {
            return Err(ArError::Capture(format!(
                "{what}: GStreamer's {e} element is missing; install the Debian package {}",
                package_of(e)
            )));
        }
    }
    Ok(())
}

/// Builds a pipeline from a description whose elements are named; `location` is set on the
/// element called `src` or `sink` afterwards, so no path needs quoting.
pub(super) fn launch(what: &str, description: &str) -> Result<gst::Pipeline, ArError> {
    gst::parse::launch(description)
        .map_err(|e| ArError::Capture(format!("{what}: GStreamer cannot build `{description}`: {e}")))?
        .downcast::<gst::Pipeline>()
        .map_err(|_| ArError::Capture(format!("{what}: `{description}` is not a pipeline")))
}

/// The first error the pipeline posted, as one line with a hint at what to do.
pub(super) fn bus_error(what: &str, pipeline: &gst::Pipeline) -> Option<String> {
    let message = pipeline.bus()?.pop_filtered(&[gst::MessageType::Error])?;
    let gst::MessageView::Error(err) = message.view() else { return None };
    let e = err.error();
    let hint = if e.matches(gst::StreamError::TypeNotFound)
        || e.matches(gst::StreamError::CodecNotFound)
        || e.matches(gst::CoreError::MissingPlugin)
        || e.matches(gst::StreamError::WrongType)
    {
        "; no GStreamer decoder for it (if it is a video, install gstreamer1.0-plugins-good, gstreamer1.0-plugins-bad or gstreamer1.0-libav)"
    } else if e.matches(gst::ResourceError::Busy) {
        "; the device is busy (another program has it open?)"
    } else if e.matches(gst::ResourceError::NotFound) || e.matches(gst::ResourceError::OpenRead) {
        "; it cannot be opened"
    } else {
        ""
    };
    Some(format!("{what}: {e}{hint}"))
}

/// A GStreamer pipeline ending in an RGB appsink.
pub struct GstSource {
    capture: Capture,
    pipeline: gst::Pipeline,
    sink: gst_app::AppSink,
    next: usize,
    first_pts: Option<gst::ClockTime>,
    /// Frames a second when the stream says, for frames without a timestamp.
    fps: f64,
    pixel_format: Option<String>,
}

impl GstSource {
    /// `lock_exposure`: a webcam is asked for manual exposure and white balance through V4L2
    /// controls (both the old and the new control names; a camera without them keeps its
    /// automatic ones and GStreamer says so in its log).
    pub fn open(capture: Capture, lock_exposure: bool) -> Result<Self, ArError> {
        let what = capture.name();
        let (source, live) = match &capture {
            Capture::Webcam(device) => {
                if !device.exists() {
                    return Err(ArError::Capture(format!(
                        "{what}: no such device; is a camera connected? (`ls /dev/video*` lists them)"
                    )));
                }
                ("v4l2src", true)
            }
            Capture::File(path) => {
                std::fs::File::open(path).map_err(|e| ArError::Capture(format!("{what}: {e}")))?;
                ("filesrc", false)
            }
            Capture::Numbered(pattern) => {
                check_first_numbered(pattern).map_err(|e| ArError::Capture(format!("{what}: {e}")))?;
                ("multifilesrc", false)
            }
        };
        require(&what, &[source, "decodebin", "videoconvert", "appsink"])?;
        let pipeline =
            launch(&what, &format!("{source} name=src ! decodebin ! videoconvert name=convert ! appsink name=sink"))?;
        let src =
            pipeline.by_name("src").ok_or_else(|| ArError::Capture(format!("{what}: the pipeline lost its source")))?;
        match &capture {
            Capture::Webcam(device) => {
                src.set_property("device", device.to_string_lossy().as_ref());
                if lock_exposure {
                    // V4L2_EXPOSURE_MANUAL is 1; white balance 0 is manual.
                    let controls = gst::Structure::builder("controls")
                        .field("auto_exposure", 1i32)
                        .field("exposure_auto", 1i32)
                        .field("white_balance_automatic", 0i32)
                        .field("white_balance_temperature_auto", 0i32)
                        .build();
                    src.set_property("extra-controls", controls);
                }
            }
            Capture::File(path) => src.set_property("location", path.to_string_lossy().as_ref()),
            Capture::Numbered(pattern) => {
                src.set_property("location", pattern.as_str());
                src.set_property("index", 0i32);
            }
        }
        let sink = pipeline
            .by_name("sink")
            .and_then(|s| s.downcast::<gst_app::AppSink>().ok())
            .ok_or_else(|| ArError::Capture(format!("{what}: the pipeline lost its sink")))?;
        sink.set_caps(Some(&gst_video::VideoCapsBuilder::new().format(gst_video::VideoFormat::Rgb).build()));
        sink.set_sync(false);
        if live {
            // A live camera: the newest frame, never a queue of old ones.
            sink.set_drop(true);
            sink.set_max_buffers(1);
        } else {
            sink.set_max_buffers(4);
        }
        let source = GstSource { capture, pipeline, sink, next: 0, first_pts: None, fps: 30.0, pixel_format: None };
        if source.pipeline.set_state(gst::State::Playing).is_err() {
            return Err(ArError::Capture(
                bus_error(&what, &source.pipeline).unwrap_or_else(|| format!("{what}: GStreamer cannot start it")),
            ));
        }
        Ok(source)
    }

    /// The format the source delivered before conversion: the camera's (MJPEG, YUY2) or the
    /// decoder's (I420...).
    fn source_format(&self) -> Option<String> {
        let pad_format = |element: &str, pad: &str| -> Option<String> {
            let caps = self.pipeline.by_name(element)?.static_pad(pad)?.current_caps()?;
            let s = caps.structure(0)?;
            match s.name().as_str() {
                "video/x-raw" => s.get::<String>("format").ok(),
                "image/jpeg" => Some("MJPEG".into()),
                other => Some(other.to_string()),
            }
        };
        if matches!(self.capture, Capture::Webcam(_)) {
            if let Some(f) = pad_format("src", "src") {
                return Some(f);
            }
        }
        pad_format("convert", "sink")
    }

    fn frame_from(&mut self, sample: &gst::Sample) -> Result<Frame, ArError> {
        let what = self.capture.name();
        let caps = sample.caps().ok_or_else(|| ArError::Capture(format!("{what}: a frame without caps")))?;
        let info = gst_video::VideoInfo::from_caps(caps).map_err(|e| ArError::Capture(format!("{what}: {e}")))?;
        let buffer = sample.buffer().ok_or_else(|| ArError::Capture(format!("{what}: a frame without data")))?;
        if info.fps().numer() > 0 && info.fps().denom() > 0 {
            self.fps = f64::from(info.fps().numer()) / f64::from(info.fps().denom());
        }
        let mapped = gst_video::VideoFrameRef::from_buffer_ref_readable(buffer, &info)
            .map_err(|e| ArError::Capture(format!("{what}: {e}")))?;
        let (width, height) = (info.width() as usize, info.height() as usize);
        let stride = mapped.plane_stride()[0] as usize;
        let data = mapped.plane_data(0).map_err(|e| ArError::Capture(format!("{what}: {e}")))?;
        if stride < width * 3 || data.len() < stride * (height.max(1) - 1) + width * 3 {
            return Err(ArError::Capture(format!(
                "{what}: a {width}x{height} frame with {} bytes, stride {stride}",
                data.len()
            )));
        }
        let mut rgb = Vec::with_capacity(width * height * 3);
        for row in 0..height {
            rgb.extend_from_slice(&data[row * stride..row * stride + width * 3]);
        }
        let timestamp_s = match buffer.pts() {
            Some(pts) => {
                let first = *self.first_pts.get_or_insert(pts);
                pts.saturating_sub(first).nseconds() as f64 * 1e-9
            }
            None => self.next as f64 / self.fps,
        };
        if self.pixel_format.is_none() {
            self.pixel_format = self.source_format();
        }
        let frame = Frame {
            index: self.next,
            timestamp_s,
            width,
            height,
            rgb,
            pixel_format: self.pixel_format.clone().unwrap_or_else(|| "RGB".into()),
            truth: None,
        };
        self.next += 1;
        Ok(frame)
    }
}

impl FrameSource for GstSource {
    fn next_frame(&mut self) -> Result<Option<Frame>, ArError> {
        let what = self.capture.name();
        // A camera may take a few seconds to start; a file's next frame is quick.
        let wait = gst::ClockTime::from_seconds(10);
        match self.sink.try_pull_sample(wait) {
            Some(sample) => self.frame_from(&sample).map(Some),
            None if self.sink.is_eos() => match bus_error(&what, &self.pipeline) {
                Some(e) if self.next == 0 => Err(ArError::Capture(e)),
                _ => Ok(None),
            },
            None => Err(ArError::Capture(
                bus_error(&what, &self.pipeline).unwrap_or_else(|| format!("{what}: no frame in {} s", wait.seconds())),
            )),
        }
    }

    fn describe(&self) -> String {
        match &self.pixel_format {
            Some(f) => format!("{} ({f} through GStreamer)", self.capture.name()),
            None => format!("{} (through GStreamer)", self.capture.name()),
        }
    }
}

impl Drop for GstSource {
    fn drop(&mut self) {
        let _ = self.pipeline.set_state(gst::State::Null);
    }
}

/// `frame_%04d.png` must name at least its frame 0; a clear message beats an empty stream.
fn check_first_numbered(pattern: &str) -> Result<(), ArError> {
    let first =
        format_index(pattern, 0).ok_or(ArError::Capture("expected one %d (or %0Nd) in the file name".into()))?;
    std::fs::metadata(&first).map(|_| ()).map_err(|e| ArError::Capture(format!("{first}: {e}")))
}

/// The printf pattern's file for `index`: `%d` or `%0Nd`, once.
fn format_index(pattern: &str, index: usize) -> Option<String> {
    let start = pattern.find('%')?;
    let rest = &pattern[start + 1..];
    let end = rest.find('d')?;
    let spec = &rest[..end];
    let width: usize = if spec.is_empty() { 0 } else { spec.strip_prefix('0').unwrap_or(spec).parse().ok()? };
    let tail = &rest[end + 1..];
    if tail.contains('%') {
        return None;
    }
    Some(format!("{}{index:0width$}{tail}", &pattern[..start]))
}

/// Whether an `images:` pattern is printf-numbered (`%04d`), for GStreamer's multifilesrc.
pub fn is_numbered(pattern: &str) -> bool {
    format_index(pattern, 0).is_some()
}

#[cfg(test)]
mod tests {
    use crate::ar::capture::*;

    #[test]
    fn sources_and_patterns_parse() {
        assert_eq!(Capture::parse("webcam"), Some(Capture::Webcam("/dev/video0".into())));
        assert_eq!(Capture::parse("webcam:/dev/video2"), Some(Capture::Webcam("/dev/video2".into())));
        assert_eq!(Capture::parse("file:a b.avi"), Some(Capture::File("a b.avi".into())));
        assert_eq!(Capture::parse("test"), None);
        assert_eq!(format_index("d/frame_%04d.png", 7).as_deref(), Some("d/frame_0007.png"));
        assert_eq!(format_index("f%d.jpg", 12).as_deref(), Some("f12.jpg"));
        assert_eq!(format_index("f%d_%d.jpg", 1), None);
        assert_eq!(format_index("frame_*.png", 1), None);
    }
}
