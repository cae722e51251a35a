//! Capture through GStreamer: daylit's test clip written as a video (`daylit ar clip --video`,
//! Motion JPEG in AVI) and as numbered PNGs, played back by `daylit ar --headless --source
//! file:...` and `--source images:frame_%04d.png`; every frame's pose within 0.5° and 1% of
//! the camera distance of the truth the clip wrote, timestamps 1/30 s apart, validation-clean.
//! A missing file, a missing camera and a file that is no video each give one line naming it.

#![cfg(feature = "capture")]

use std::path::Path;

use glam::DMat3;

fn daylit(args: &[&str]) -> (bool, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_daylit")).args(args).output().unwrap();
    (out.status.success(), String::from_utf8_lossy(&out.stderr).into())
}

fn lines(path: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(path).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect()
}

fn rotation(pose: &serde_json::Value) -> DMat3 {
    let rows: Vec<f64> = pose["rotation_rows"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|r| r.as_array().unwrap())
        .map(|v| v.as_f64().unwrap())
        .collect();
    DMat3::from_cols_slice(&rows).transpose()
}

fn translation(pose: &serde_json::Value) -> glam::DVec3 {
    let t: Vec<f64> = pose["translation_m"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    glam::DVec3::new(t[0], t[1], t[2])
}

/// Each played-back frame's pose against the clip's truth: (rotation deg, translation fraction).
fn errors(played: &[serde_json::Value], truth: &[serde_json::Value]) -> Vec<(f64, f64)> {
    played
        .iter()
        .map(|f| {
            let i = f["frame"].as_u64().unwrap() as usize;
            let (p, t) = (&f["pose"], &truth[i]["pose"]);
            let r = rotation(p).transpose() * rotation(t);
            let angle = ((r.x_axis.x + r.y_axis.y + r.z_axis.z - 1.0) / 2.0).clamp(-1.0, 1.0).acos().to_degrees();
            let tt = translation(t);
            (angle, (translation(p) - tt).length() / tt.length())
        })
        .collect()
}

#[test]
fn the_test_clip_plays_back_from_a_video_file_and_numbered_images() {
    let dir = std::env::temp_dir().join(format!("daylit-ar-capture-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let clip = dir.join("clip");
    let video = clip.join("clip.avi");
    let frames = 8;
    let (ok, err) = daylit(&[
        "ar",
        "clip",
        "--frames",
        &frames.to_string(),
        "--output",
        clip.to_str().unwrap(),
        "--video",
        video.to_str().unwrap(),
        "--validate",
    ]);
    assert!(ok, "{err}");
    assert!(err.contains("validation: 0 message(s)"), "{err}");
    let truth = lines(&clip.join("truth.jsonl"));
    assert_eq!(truth.len(), frames);
    assert!(std::fs::metadata(&video).unwrap().len() > 10_000, "a video was written");

    let sources = [
        ("file", format!("file:{}", video.display())),
        ("images", format!("images:{}", clip.join("frame_%04d.png").display())),
    ];
    for (name, source) in &sources {
        let out = dir.join(name);
        let (ok, err) =
            daylit(&["ar", "--headless", "--validate", "--source", source, "--output", out.to_str().unwrap()]);
        assert!(ok, "{source}: {err}");
        assert!(err.contains("validation: 0 message(s)"), "{err}");
        let played = lines(&out.join("frames.jsonl"));
        assert_eq!(played.len(), frames, "{source}: every frame, and the end of the stream");
        for (i, f) in played.iter().enumerate() {
            assert_eq!(f["frame"], i);
            assert_eq!(f["tags"].as_array().unwrap().len(), 4, "{source}: {f}");
            let ts = f["timestamp_s"].as_f64().unwrap();
            assert!((ts - i as f64 / 30.0).abs() < 2e-3, "{source}: frame {i} at {ts} s");
            assert!(f["pixel_format"].as_str().is_some_and(|p| !p.is_empty()), "{f}");
            assert!(f["virtual_pixels"].as_u64().unwrap() > 500, "composited: {f}");
            assert!(out.join(f["composited"].as_str().unwrap()).exists());
        }
        let e = errors(&played, &truth);
        let worst = e.iter().fold((0.0f64, 0.0f64), |a, b| (a.0.max(b.0), a.1.max(b.1)));
        eprintln!("{source}: worst rotation {:.3} deg, translation {:.4} of the distance", worst.0, worst.1);
        assert!(worst.0 <= 0.5 && worst.1 <= 0.01, "{source}: {e:?}");
    }

    // What cannot be opened says what it was, in one line, with no panic.
    let text = dir.join("notes.txt");
    std::fs::write(&text, "not a video").unwrap();
    let cases = [
        (format!("file:{}", dir.join("none.avi").display()), "none.avi"),
        ("webcam:/dev/video97".to_string(), "/dev/video97: no such device"),
        (format!("file:{}", text.display()), "no GStreamer decoder"),
        (format!("images:{}", dir.join("none_%03d.png").display()), "none_000.png"),
    ];
    for (source, expected) in &cases {
        let (ok, err) = daylit(&["ar", "--headless", "--source", source, "--output", dir.join("x").to_str().unwrap()]);
        assert!(!ok && err.contains(expected) && !err.contains("panicked"), "{source}: {err}");
        assert_eq!(err.lines().filter(|l| l.starts_with("error:")).count(), 1, "{err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
