//! Augmented reality on a ground marker: tag detection in camera images (`detect`, AprilTag
//! through its C library), the plane-to-image homography (`homography`) and the camera's pose
//! relative to the marker (`pose`: the two solutions a flat marker allows, refined by
//! Levenberg–Marquardt over every corner, and the choice between them), and boards of tags
//! on the ground with a CPU-rendered view of them at a known pose (`tags`, the patterns drawn
//! by the library itself), and differential composition in ratio form (`composite`: the real
//! ground times L_with / L_without, objects drawn over, a per-frame exposure from lit
//! ground), the sky model fitted to the sky in view (`sky_fit`). The math knows nothing of
//! Vulkan or of where frames come from; frames come from `source` (the test clip, image files)
//! and `capture` (GStreamer: webcams, video files), and `record` writes video.

pub mod calibration;
#[cfg(feature = "capture")]
pub mod capture;
pub mod composite;
pub mod composited;
pub mod detect;
pub mod frame;
pub mod homography;
pub mod pose;
#[cfg(feature = "capture")]
pub mod record;
pub mod sky_fit;
pub mod source;
pub mod tags;
pub mod tracker;

/// What the AR layer refuses, by stage; each message names the file, device or value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ArError {
    /// A calibration file or lens that cannot be used.
    #[error("{0}")]
    Calibration(String),
    /// A camera, video file or GStreamer pipeline that cannot deliver or take frames.
    #[error("{0}")]
    Capture(String),
    /// An image file that cannot be read or a frame of the wrong size.
    #[error("{0}")]
    Image(String),
    /// Marker geometry or intrinsics no pose can come from.
    #[error("{0}")]
    Pose(String),
    /// A value outside what the step accepts.
    #[error("{0}")]
    Invalid(String),
}

/// A check whose message is built in place is `Invalid`.
impl From<String> for ArError {
    fn from(message: String) -> ArError {
        ArError::Invalid(message)
    }
}

crate::message_of!(ArError);
