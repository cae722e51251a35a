//! `daylit ar detect IMAGE...`: the tag36h11 tags in photographs, with each tag's pose where
//! the camera and the tag size are given.

mod clip;
mod explain;
pub(crate) mod run;
#[cfg(feature = "window")]
pub(crate) mod window;

use std::io::Write as _;
use std::path::PathBuf;

use clap::{Args, Subcommand};
use glam::DVec2;

use crate::ar::detect::{self, DetectOptions};
use crate::ar::pose::{self, Intrinsics};
use crate::cli;
use crate::window::present;

#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct ArArgs {
    #[command(subcommand)]
    pub command: Option<ArCommand>,
    #[command(flatten)]
    pub run: ArRunArgs,
}

/// `daylit ar [SCENE] --source SOURCE --headless`: the marker's pose in every frame.
#[derive(Debug, Args)]
pub struct ArRunArgs {
    /// A scene with an `[ar]` table and a `[ground]` (default: assets/scenes/ar.toml).
    pub scene: Option<PathBuf>,
    /// `test` (daylit's own clip of the board), `images:PATTERN` (a `*` in the file name, or a
    /// printf `%04d` counted from 0), `file:PATH` (any video GStreamer decodes) or
    /// `webcam[:/dev/videoN]`.
    #[arg(long, default_value = "test")]
    pub source: String,
    /// No window: write the composited frames to OUTPUT/frame_NNNN.png (a window writes only
    /// OUTPUT/frames.jsonl, one JSON line a frame, as this does too).
    #[arg(long)]
    pub headless: bool,
    /// The most frames to take.
    #[arg(long, default_value_t = 30)]
    pub frames: usize,
    /// The test source's frame size.
    #[arg(long, default_value_t = 640)]
    pub width: usize,
    #[arg(long, default_value_t = 480)]
    pub height: usize,
    #[arg(long, default_value = "out/ar")]
    pub output: PathBuf,
    /// The window's present mode: `fifo` (vsync, the default) or `mailbox` (FIFO where the
    /// surface lacks it).
    #[arg(long, value_enum, default_value = "fifo")]
    pub present: present::PresentMode,
    /// Window: save OUTPUT/screenshot_NNNN.png when frame N is presented (repeatable).
    #[arg(long)]
    pub screenshot_at: Vec<usize>,
    /// Window: resize it to WIDTHxHEIGHT when frame N is presented, as FRAME:WIDTHxHEIGHT.
    #[arg(long)]
    pub resize_at: Option<String>,
    /// Window: no text overlay.
    #[arg(long)]
    pub no_overlay: bool,
    /// Where the frame is composed: `gpu` (both renderings in one frame graph, composed by its
    /// passes, only the composited image read back) or `cpu` (each rendering read back and
    /// composed by `ar::composite`, the twin, for comparison).
    #[arg(long, value_enum, default_value = "gpu")]
    pub composition: Composition,
    /// Print the AR frame's graph (both renderings and the composition: each pass scheduled
    /// or skipped and why, and which passes the renderings share) and exit: the window's
    /// frame (composed into the swapchain image, the overlay over it, nothing read back), or
    /// with --headless the headless frame (the composited image read back).
    #[arg(long)]
    pub explain: bool,
    #[command(flatten)]
    pub device: cli::DeviceArgs,
}

/// Where `daylit ar` composes its frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Composition {
    Gpu,
    Cpu,
}

#[derive(Debug, Subcommand)]
pub enum ArCommand {
    /// Print each tag36h11 tag's id and four corners in pixels (the AprilTag library's
    /// order), and with `--intrinsics` and `--tag-size` its pose.
    Detect(DetectArgs),
    /// Write daylit's AR test clip (the GPU-rendered board, ground and real test objects along
    /// the test source's camera path) as PNG frames with their true poses, and as a video.
    Clip(clip::ClipArgs),
}

#[derive(Debug, Args)]
pub struct DetectArgs {
    /// Images (PNG or JPEG).
    #[arg(required = true)]
    pub images: Vec<PathBuf>,
    /// One JSON object per image, on its own line.
    #[arg(long)]
    pub json: bool,
    /// Camera intrinsics in pixels: fx,fy,cx,cy.
    #[arg(long, value_delimiter = ',')]
    pub intrinsics: Option<Vec<f64>>,
    /// The tags' side (the black square's edge), metres.
    #[arg(long)]
    pub tag_size: Option<f64>,
    /// Detect on an image this many times smaller (faster, less precise corners).
    #[arg(long, default_value_t = 1.0)]
    pub decimate: f32,
    /// Leave the quads' edges where thresholding put them (the AprilTag test suite's setting).
    #[arg(long)]
    pub no_refine_edges: bool,
}

pub fn run(args: ArArgs) -> Result<(), String> {
    match args.command {
        Some(ArCommand::Detect(a)) => detect_images(a),
        Some(ArCommand::Clip(a)) => clip::run(a),
        None => {
            let scene = run::prepare(&args.run)?;
            if args.run.explain {
                return explain::explain(&args.run, &scene);
            }
            match args.run.headless {
                true => run::run_headless_command(args.run, scene),
                false => run_windowed(&args.run, scene),
            }
        }
    }
}

#[cfg(feature = "window")]
fn run_windowed(args: &ArRunArgs, scene: crate::scene::Scene) -> Result<(), String> {
    window::run(args, scene)
}

#[cfg(not(feature = "window"))]
fn run_windowed(_: &ArRunArgs, _: crate::scene::Scene) -> Result<(), String> {
    Err(cli::NO_WINDOW.into())
}

fn detect_images(args: DetectArgs) -> Result<(), String> {
    let camera = match (&args.intrinsics, args.tag_size) {
        (Some(k), Some(size)) => {
            if k.len() != 4 {
                return Err(format!("--intrinsics: four numbers fx,fy,cx,cy (got {})", k.len()));
            }
            if !(size > 0.0 && size.is_finite()) {
                return Err(format!("--tag-size {size}: must be a positive number of metres"));
            }
            Some((Intrinsics::new(k[0], k[1], k[2], k[3]).map_err(|e| format!("--intrinsics: {e}"))?, size))
        }
        (None, None) => None,
        _ => return Err("--intrinsics and --tag-size go together (a pose needs both)".into()),
    };
    let options = DetectOptions { decimate: args.decimate, refine_edges: !args.no_refine_edges, ..Default::default() };
    let mut failed = 0;
    let mut out = std::io::stdout().lock();
    // A closed pipe (`| head`) ends the listing quietly.
    let mut say = |line: String| writeln!(out, "{line}").is_ok();
    for path in &args.images {
        let tags = match detect::detect_file(path, &options) {
            Ok(t) => t,
            Err(e) => {
                eprintln!("error: {e}");
                failed += 1;
                continue;
            }
        };
        let poses: Vec<Option<pose::Fit>> = tags
            .iter()
            .map(|t| {
                let (k, size) = camera?;
                let image: Vec<DVec2> = t.corners.iter().map(|c| DVec2::new(c[0], c[1])).collect();
                let c = pose::estimate(&k, &pose::tag_corners(size, DVec2::ZERO), &image).ok()?;
                pose::choose(&c, None).copied()
            })
            .collect();
        if args.json {
            let tags: Vec<serde_json::Value> = tags
                .iter()
                .zip(&poses)
                .map(|(t, p)| {
                    let mut v = serde_json::to_value(t).unwrap_or_default();
                    if let Some(p) = p {
                        v["pose"] = pose_json(&p.pose);
                        v["pose"]["reprojection_rms_px"] = p.rms_px.into();
                    }
                    v
                })
                .collect();
            if !say(serde_json::json!({ "image": path.display().to_string(), "tags": tags }).to_string()) {
                return Ok(());
            }
        } else {
            let mut lines = vec![format!("{}: {} tag(s)", path.display(), tags.len())];
            for (t, p) in tags.iter().zip(&poses) {
                let c = t.corners.map(|c| format!("({:.2} {:.2})", c[0], c[1]));
                let mut line = format!("  {} {}, {}", t.family, t.id, c.join(", "));
                if let Some(p) = p {
                    let t = p.pose.translation;
                    line += &format!("  at ({:.3}, {:.3}, {:.3}) m, {:.2} px RMS", t.x, t.y, t.z, p.rms_px);
                }
                lines.push(line);
            }
            if !lines.into_iter().all(&mut say) {
                return Ok(());
            }
        }
    }
    if failed > 0 {
        return Err(format!("{failed} of {} image(s) could not be read", args.images.len()));
    }
    Ok(())
}

/// A pose as the AR commands print it: marker to camera (rotation rows, translation), the
/// distance, and the camera's place in the marker frame.
pub(super) fn pose_json(p: &pose::Pose) -> serde_json::Value {
    serde_json::json!({
        "rotation_rows": p.rotation.transpose().to_cols_array_2d(),
        "translation_m": p.translation.to_array(),
        "distance_m": p.translation.length(),
        "camera_in_marker_m": p.camera_in_marker().to_array(),
    })
}
