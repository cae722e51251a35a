//! Writes frames as a video file through GStreamer: `appsrc ! videoconvert ! jpegenc !
//! avimux ! filesink`, Motion JPEG in AVI, which GStreamer's good plugins both write and read
//! (`daylit ar clip --video`, played back by `--source file:`).

use std::path::{Path, PathBuf};

use gstreamer as gst;
use gstreamer::prelude::*;
use gstreamer_app as gst_app;
use gstreamer_video as gst_video;

use crate::ar::capture::{bus_error, launch, require};
use crate::ar::ArError;

pub struct VideoWriter {
    path: PathBuf,
    pipeline: gst::Pipeline,
    src: gst_app::AppSrc,
    info: gst_video::VideoInfo,
    fps: u32,
    frames: u64,
}

impl VideoWriter {
    /// A writer of `width`×`height` RGB frames, `fps` a second; `quality` is JPEG's 1..100.
    pub fn create(path: &Path, width: u32, height: u32, fps: u32, quality: u32) -> Result<Self, ArError> {
        let what = path.display().to_string();
        require(&what, &["appsrc", "videoconvert", "jpegenc", "avimux", "filesink"])?;
        let pipeline = launch(
            &what,
            &format!(
                "appsrc name=src format=time ! videoconvert ! jpegenc quality={} ! avimux ! filesink name=sink",
                quality.clamp(1, 100)
            ),
        )?;
        let sink =
            pipeline.by_name("sink").ok_or_else(|| ArError::Capture(format!("{what}: the pipeline lost its sink")))?;
        sink.set_property("location", path.to_string_lossy().as_ref());
        let src = pipeline
            .by_name("src")
            .and_then(|s| s.downcast::<gst_app::AppSrc>().ok())
            .ok_or_else(|| ArError::Capture(format!("{what}: the pipeline lost its source")))?;
        let info = gst_video::VideoInfo::builder(gst_video::VideoFormat::Rgb, width, height)
            .fps(gst::Fraction::new(fps as i32, 1))
            .build()
            .map_err(|e| ArError::Capture(format!("{what}: {e}")))?;
        src.set_caps(Some(&info.to_caps().map_err(|e| ArError::Capture(format!("{what}: {e}")))?));
        if pipeline.set_state(gst::State::Playing).is_err() {
            return Err(ArError::Capture(
                bus_error(&what, &pipeline).unwrap_or_else(|| format!("{what}: GStreamer cannot start the encoder")),
            ));
        }
        Ok(VideoWriter { path: path.to_path_buf(), pipeline, src, info, fps, frames: 0 })
    }

    /// Appends one frame of tightly packed RGB rows.
    pub fn push(&mut self, rgb: &[u8]) -> Result<(), ArError> {
        let what = self.path.display().to_string();
        let (w, h) = (self.info.width() as usize, self.info.height() as usize);
        if rgb.len() != w * h * 3 {
            return Err(ArError::Capture(format!("{what}: a frame of {} bytes, expected {w}x{h} RGB", rgb.len())));
        }
        // GStreamer's RGB rows are padded to 4 bytes.
        let stride = self.info.stride()[0] as usize;
        let mut data = vec![0u8; self.info.size()];
        for row in 0..h {
            data[row * stride..row * stride + w * 3].copy_from_slice(&rgb[row * w * 3..(row + 1) * w * 3]);
        }
        let mut buffer = gst::Buffer::from_mut_slice(data);
        {
            let b = buffer.get_mut().ok_or_else(|| ArError::Capture(format!("{what}: a shared buffer")))?;
            let frame_ns = 1_000_000_000 / u64::from(self.fps.max(1));
            b.set_pts(gst::ClockTime::from_nseconds(self.frames * frame_ns));
            b.set_duration(gst::ClockTime::from_nseconds(frame_ns));
        }
        self.src.push_buffer(buffer).map_err(|e| {
            bus_error(&what, &self.pipeline).unwrap_or_else(|| format!("{what}: the encoder refused a frame: {e:?}"))
        })?;
        self.frames += 1;
        Ok(())
    }

    /// Ends the stream and waits until the file is complete.
    pub fn finish(self) -> Result<u64, ArError> {
        let what = self.path.display().to_string();
        self.src.end_of_stream().map_err(|e| ArError::Capture(format!("{what}: {e:?}")))?;
        let bus = self.pipeline.bus().ok_or_else(|| ArError::Capture(format!("{what}: the pipeline has no bus")))?;
        let done =
            bus.timed_pop_filtered(gst::ClockTime::from_seconds(60), &[gst::MessageType::Eos, gst::MessageType::Error]);
        let result = match done.as_ref().map(|m| m.view()) {
            Some(gst::MessageView::Eos(_)) => Ok(self.frames),
            Some(gst::MessageView::Error(e)) => Err(ArError::Capture(format!("{what}: {}", e.error()))),
            _ => Err(ArError::Capture(format!("{what}: the encoder did not finish in 60 s"))),
        };
        let _ = self.pipeline.set_state(gst::State::Null);
        result
    }
}

impl Drop for VideoWriter {
    fn drop(&mut self) {
        let _ = self.pipeline.set_state(gst::State::Null);
    }
}
