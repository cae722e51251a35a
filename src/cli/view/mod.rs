//! `daylit view [SCENE]`: the interactive viewer. The scene rendered by the GPU renderer in a
//! window at the window's size, its own sky behind it, with an orbit camera (drag to turn,
//! scroll to move in and out) and the keys of `window::HELP`: the time of day, the shadow
//! technique, the exposure (E steps it by 1 EV, -2 to +2 round the automatic one), pause,
//! screenshot, help. A frame where nothing changed shows the last one's image, kept on the
//! device. The viewer
//! itself (`viewer.rs`) needs the `window` feature.

#[cfg(feature = "window")]
mod viewer;

use std::path::PathBuf;

use clap::Args;

use crate::cli::DeviceArgs;
use crate::window::present::PresentMode;

#[derive(Debug, Args)]
pub struct ViewArgs {
    /// The scene (default: the bundled default scene).
    pub scene: Option<PathBuf>,
    /// The window's first size.
    #[arg(long, default_value_t = 960)]
    pub width: u32,
    #[arg(long, default_value_t = 540)]
    pub height: u32,
    /// `fifo` (vsync, the default) or `mailbox`.
    #[arg(long, value_enum, default_value = "fifo")]
    pub present: PresentMode,
    /// Stop after this many frames (0: when the window is closed).
    #[arg(long, default_value_t = 0)]
    pub frames: usize,
    /// Save OUTPUT/screenshot_NNNN.png when frame N is presented (repeatable).
    #[arg(long)]
    pub screenshot_at: Vec<usize>,
    /// Resize the window to WIDTHxHEIGHT when frame N is presented, as FRAME:WIDTHxHEIGHT.
    #[arg(long)]
    pub resize_at: Option<String>,
    #[arg(long)]
    pub no_overlay: bool,
    /// Where screenshots go.
    #[arg(long, default_value = "out/view")]
    pub output: PathBuf,
    #[command(flatten)]
    pub device: DeviceArgs,
}

#[cfg(feature = "window")]
pub fn run(args: ViewArgs) -> Result<(), String> {
    viewer::run(args)
}

#[cfg(not(feature = "window"))]
pub fn run(_: ViewArgs) -> Result<(), String> {
    Err(crate::cli::NO_WINDOW.into())
}
