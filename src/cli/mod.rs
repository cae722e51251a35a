//! The command line: `daylit render`, `daylit info`, `daylit bench`.

mod ar;
pub(crate) mod batch;
mod bench;
pub mod fuzzing;
mod info;
mod progress;
mod render;
pub mod report;
pub(crate) mod sky;
pub(crate) mod sun;
pub mod sun_hours;
mod view;

use std::path::PathBuf;

use clap::{Parser, Subcommand, ValueEnum};

use crate::scene;

pub const DEFAULT_SCENE: &str = "assets/scenes/default.toml";
/// `daylit ar`'s: a board, a virtual box, and the test clip's real box.
pub const DEFAULT_AR_SCENE: &str = "assets/scenes/ar.toml";
/// What a command that needs a window says in a build without one.
pub const NO_WINDOW: &str = "this command opens a window, and this daylit was built without the `window` feature \
     (no GLFW): build with default features, or run `daylit ar` with --headless";

#[derive(Debug, Parser)]
#[command(name = "daylit", version, about = "Sun, sky and shadows for outdoor scenes, on Vulkan")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Backend {
    /// Vulkan (any device; lavapipe without a GPU).
    Gpu,
    /// The CPU twin: ray casting through a BVH.
    Cpu,
}

#[derive(Debug, clap::Args)]
pub struct DeviceArgs {
    /// Vulkan device index (see `daylit info`); default: the best available.
    #[arg(long)]
    pub device: Option<usize>,
    /// Run under the Khronos validation layer (always on in debug builds).
    #[arg(long)]
    pub validate: bool,
    /// A frame with nothing changed since the last still runs its passes (so a render of
    /// several frames times them on every frame). What depends only on unchanged inputs (the
    /// sky's LUT and SH, sky transfers, radiosity links and a converged solve) is still kept.
    #[arg(long)]
    pub recompute: bool,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Render a scene to PNG (tone-mapped sRGB) and EXR (linear HDR plus AOVs).
    Render(render::RenderArgs),
    /// List Vulkan devices, their limits and the features daylit uses.
    Info(DeviceArgs),
    /// Time a scene over many frames on chosen backends; writes CSV, JSON and Markdown.
    /// `bench sun` and `bench sky` time the sun and sky models against their references.
    Bench(bench::BenchArgs),
    /// Sun position, the day's events and shadow geometry for a place and time (or a batch).
    Sun(sun::SunArgs),
    /// Evaluate a sky model over a CSV batch.
    Sky(sky::SkyArgs),
    /// Augmented reality on a ground marker: virtual objects and their shadows composited
    /// into camera frames (`--headless` or in a window); `ar detect` finds tag36h11 tags in
    /// photographs.
    Ar(ar::ArArgs),
    /// Hours of direct sun on every surface over a day, a season or a year: maps, CSVs per
    /// probe and element, and the areas' verdicts (BRE 209's rule).
    SunHours(sun_hours::SunHoursArgs),
    /// The interactive viewer: the scene in a window with an orbit camera, the time of day,
    /// the shadow technique and the exposure on keys.
    View(view::ViewArgs),
}

pub fn run(cli: Cli) -> Result<(), String> {
    match cli.command {
        Command::Render(a) => render::run(a),
        Command::Info(a) => info::run(a),
        Command::Bench(a) => bench::run(a),
        Command::Sun(a) => sun::run(a),
        Command::Sky(a) => sky::run(a),
        Command::Ar(a) => ar::run(a),
        Command::View(a) => view::run(a),
        Command::SunHours(a) => sun_hours::run(a),
    }
}

/// Parses `--aov depth,normal`.
pub fn parse_aovs(list: &[String]) -> Result<Vec<scene::Aov>, String> {
    let mut out = Vec::new();
    for item in list.iter().flat_map(|s| s.split(',')).map(str::trim).filter(|s| !s.is_empty()) {
        let aov = scene::Aov::parse(item).map_err(|e| format!("--aov: {e}"))?;
        if !out.contains(&aov) {
            out.push(aov);
        }
    }
    Ok(out)
}

pub fn scene_path(arg: Option<PathBuf>) -> PathBuf {
    arg.unwrap_or_else(|| PathBuf::from(DEFAULT_SCENE))
}
