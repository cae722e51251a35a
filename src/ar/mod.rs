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
