//! What every AR frame source gives: a frame and the trait the sources (`source`'s image
//! sequences and test clip, `capture`'s GStreamer pipelines) implement. Apart from both so that
//! neither imports the other.

use crate::ar::pose::Pose;
use crate::ar::ArError;

/// One frame: 8-bit RGB rows, its time from the start of the source, the pixel format the
/// source delivered it in (before conversion to RGB), and (test source) the true pose of the
/// marker in the camera.
#[derive(Debug, Clone)]
pub struct Frame {
    pub index: usize,
    pub timestamp_s: f64,
    pub width: usize,
    pub height: usize,
    pub rgb: Vec<u8>,
    pub pixel_format: String,
    pub truth: Option<Pose>,
}

impl Frame {
    /// Luma (Rec. 709 weights on the encoded values, as detectors use).
    pub fn grey(&self) -> Vec<u8> {
        self.rgb
            .chunks_exact(3)
            .map(|p| (0.2126 * f32::from(p[0]) + 0.7152 * f32::from(p[1]) + 0.0722 * f32::from(p[2])).round() as u8)
            .collect()
    }
}

pub trait FrameSource {
    /// The next frame, None at the end.
    fn next_frame(&mut self) -> Result<Option<Frame>, ArError>;
    /// What the source is, for messages and the JSON lines.
    fn describe(&self) -> String;
}
