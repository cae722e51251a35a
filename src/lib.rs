//! daylit: a renderer on raw Vulkan for outdoor scenes and outdoor AR.
//!
//! Layers, from the bottom: plain math (`sun`, `scene::camera`, `shading`) that knows nothing
//! of Vulkan; `scene` (the description and its geometry); `graph` (the device-free frame
//! graph); `gpu` (a small explicit Vulkan layer that knows nothing of scenes); `renderer` (the
//! passes, one file each, built into a graph per frame); `cpu` (the CPU twin); and the CLI.

pub mod ar;
pub mod camera;
pub mod cli;
pub mod cpu;
/// The fuzz targets' entry points (`fuzz/`): they drive the command line's parsers.
pub use cli::fuzzing;
pub mod gpu;
pub mod graph;
pub mod interrupt;
pub mod metrics;
pub mod output;
pub mod plot;
pub mod profile;
pub mod raycast;
pub mod renderer;
pub mod scene;
pub mod shading;
pub mod sky;
pub mod sun;
pub mod window;
