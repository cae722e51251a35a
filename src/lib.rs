//! daylit: a renderer on raw Vulkan for outdoor scenes and outdoor AR.
//!
//! Layers, from the bottom (ARCHITECTURE.md draws them; `tests/architecture/layering.rs` holds
//! them): device-free math (`sun`, `sky`, `shading`, `camera`); `scene` (the description and its
//! geometry); `raycast` (rays through the scene); `ar`; `graph` (the device-free frame graph);
//! `gpu` (a small explicit Vulkan layer that knows nothing of scenes); `renderer` (one folder per
//! technique: passes, shaders, CPU twin); `cpu` (the CPU twin of the frame); and the CLI.

/// Lets the command line, which reports errors as one line of text, take a typed error with `?`.
macro_rules! message_of {
    ($error:ty) => {
        impl From<$error> for String {
            fn from(e: $error) -> String {
                e.to_string()
            }
        }
    };
}
pub(crate) use message_of;

pub mod ar;
pub mod camera;
pub mod cli;
pub mod comparison;
pub mod cpu;
/// The fuzz targets' entry points (`fuzz/`): they drive the command line's parsers.
pub use cli::fuzzing;
pub mod gpu;
pub mod graph;
pub mod interrupt;
pub mod metrics;
pub mod output;
pub mod overlay;
pub mod plot;
pub mod profile;
pub mod raycast;
pub mod renderer;
pub mod rng;
pub mod scene;
pub mod shading;
pub mod sky;
pub mod sun;
pub mod window;
