//! The window of `daylit ar` and `daylit view`: GLFW (Debian's libglfw) for the window and its
//! input (`glfw_window`, only with the `window` feature, so that a headless build links no
//! window system) and a Vulkan swapchain for presenting (`present`); the text overlay is
//! `crate::overlay`.
//!
//! GLFW's events are turned into `Input` (`input`): the commands the keys name (time of day,
//! shadow technique, exposure, pause, screenshot, help, quit), framebuffer resizes, and mouse
//! drags and scrolls for `daylit view`'s orbit camera. `Input` and the orbit camera need no
//! window system.

mod blit;
#[cfg(feature = "window")]
mod glfw_window;
pub mod input;
pub mod orbit;
pub mod present;

use crate::gpu;
#[cfg(feature = "window")]
pub use glfw_window::{open_gpu, Window};
pub use input::{Input, HELP};

/// Why the window or its Vulkan surface could not be had.
#[derive(Debug, thiserror::Error)]
pub enum WindowError {
    /// GLFW could not start or open the window (no display, no library).
    #[error("{0}")]
    Window(String),
    /// The window has no Vulkan surface.
    #[error("{0}")]
    Surface(String),
    #[error(transparent)]
    Font(#[from] crate::overlay::FontError),
    #[error(transparent)]
    Gpu(#[from] gpu::GpuError),
}

crate::message_of!(WindowError);
