//! `daylit ar clip [SCENE]`: daylit's own AR test clip written out: the GPU renderer's view of
//! the scene's ground, tag board and real test objects along the test source's camera path, as
//! OUTPUT/frame_NNNN.png, OUTPUT/truth.jsonl (the true pose and the intrinsics of every frame)
//! and, with `--video`, a video file GStreamer encodes (Motion JPEG in AVI). Played back by
//! `daylit ar --source file:...` or `--source images:...`, it tests capture and pose against
//! the truth.

use std::io::Write as _;
use std::path::PathBuf;

use clap::Args;

use crate::ar::source::{FrameSource, TestSource};
use crate::cli;
use crate::cli::ar::pose_json;
use crate::cli::progress;
use crate::cli::render::{check_validation, open_device};
use crate::output;
use crate::output::atomic::AtomicFile;

#[derive(Debug, Args)]
pub struct ClipArgs {
    /// A scene with an `[ar]` table (default: assets/scenes/ar.toml).
    pub scene: Option<PathBuf>,
    #[arg(long, default_value_t = 30)]
    pub frames: usize,
    #[arg(long, default_value_t = 640)]
    pub width: usize,
    #[arg(long, default_value_t = 480)]
    pub height: usize,
    #[arg(long, default_value = "out/ar-clip")]
    pub output: PathBuf,
    /// Also write the clip as a video (Motion JPEG in AVI, through GStreamer).
    #[arg(long)]
    pub video: Option<PathBuf>,
    /// The video's JPEG quality, 1..100.
    #[arg(long, default_value_t = 95)]
    pub quality: u32,
    #[command(flatten)]
    pub device: cli::DeviceArgs,
}

pub fn run(args: ClipArgs) -> Result<(), String> {
    crate::cli::ar::run::check_frame_size(args.width, args.height)?;
    if args.frames == 0 {
        return Err("--frames 0: a clip needs at least one frame".into());
    }
    let scene = crate::cli::ar::run::load_scene(args.scene.clone(), false)?;
    let (instance, device) = open_device(&args.device)?;
    let result = crate::cli::ar::run::test_clip(&device, &scene, args.width, args.height, args.frames)
        .and_then(|mut source| write_clip(&args, &mut source));
    drop(device);
    check_validation(&instance)?;
    result
}

fn write_clip(args: &ClipArgs, source: &mut TestSource) -> Result<(), String> {
    std::fs::create_dir_all(&args.output).map_err(|e| format!("{}: {e}", args.output.display()))?;
    let truth_path = args.output.join("truth.jsonl");
    let (mut truth, guard) = AtomicFile::create(&truth_path)?;
    let mut video = match &args.video {
        Some(p) => Some(video_writer(p, args)?),
        None => None,
    };
    let k = source.k;
    let bar = progress::progress(args.frames as u64, "clip frames");
    while let Some(f) = source.next_frame()? {
        let png = args.output.join(format!("frame_{:04}.png", f.index));
        output::write_rgb_png(f.width as u32, f.height as u32, &f.rgb, &png)?;
        if let Some(v) = video.as_mut() {
            push_frame(v, &f.rgb)?;
        }
        let line = serde_json::json!({
            "frame": f.index,
            "timestamp_s": f.timestamp_s,
            "image": png.file_name().and_then(|n| n.to_str()).unwrap_or(""),
            "intrinsics": [k.fx, k.fy, k.cx, k.cy],
            "pose": f.truth.as_ref().map(pose_json),
        });
        writeln!(truth, "{line}").map_err(|e| format!("{}: {e}", truth_path.display()))?;
        bar.inc(1);
    }
    bar.finish_and_clear();
    guard.commit(truth)?;
    let frames = match video {
        Some(v) => format!(
            ", {} ({} frames)",
            args.video.as_ref().map(|p| p.display().to_string()).unwrap_or_default(),
            finish(v)?
        ),
        None => String::new(),
    };
    eprintln!("daylit ar clip: {}: {} frames, truth.jsonl{frames}", args.output.display(), args.frames);
    Ok(())
}

#[cfg(feature = "capture")]
type Video = crate::ar::record::VideoWriter;
#[cfg(not(feature = "capture"))]
type Video = std::convert::Infallible;

#[cfg(feature = "capture")]
fn video_writer(path: &std::path::Path, args: &ClipArgs) -> Result<Video, String> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    Ok(Video::create(path, args.width as u32, args.height as u32, 30, args.quality)?)
}
#[cfg(feature = "capture")]
fn push_frame(v: &mut Video, rgb: &[u8]) -> Result<(), String> {
    Ok(v.push(rgb)?)
}
#[cfg(feature = "capture")]
fn finish(v: Video) -> Result<u64, String> {
    Ok(v.finish()?)
}

#[cfg(not(feature = "capture"))]
fn video_writer(path: &std::path::Path, _: &ClipArgs) -> Result<Video, String> {
    Err(format!("--video {}: this daylit was built without GStreamer (cargo feature `capture`)", path.display()))
}
#[cfg(not(feature = "capture"))]
fn push_frame(v: &mut Video, _: &[u8]) -> Result<(), String> {
    match *v {}
}
#[cfg(not(feature = "capture"))]
fn finish(v: Video) -> Result<u64, String> {
    match v {}
}
