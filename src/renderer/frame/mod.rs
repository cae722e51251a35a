//! The frame machinery every technique records through: the executor (frames built, reused
//! and submitted) and the frames in flight it runs on (`frame_context`: transient resources,
//! barriers, timestamps, readbacks), the recording context passes get, the compute-pass
//! helper, readbacks, the swapchain image a window lends a frame, a scene's frame drawn into
//! it (`window`), and the images a frame produces.

pub mod compute_pass;
pub mod context;
pub mod copy;
pub mod executor;
pub mod formats;
pub(crate) mod frame_context;
pub mod images;
pub mod persistent;
pub mod pipeline_cache;
pub mod present_target;
pub mod readback;
pub mod window;
