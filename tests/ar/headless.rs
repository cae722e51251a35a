//! `daylit ar --headless` on the test source and on an image sequence: every frame's pose,
//! within 0.5° and 1% of the camera distance of the truth, in finite JSON lines.

use std::path::Path;

use daylit::ar::pose::Intrinsics;
use daylit::ar::source::{FrameSource, TestSource};
use daylit::ar::tags::Board;

fn daylit(args: &[&str]) -> (bool, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_daylit")).args(args).output().unwrap();
    (out.status.success(), String::from_utf8_lossy(&out.stderr).into())
}

fn lines(path: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(path).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect()
}

fn temp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("daylit-ar-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn the_test_source_is_posed_within_half_a_degree_and_one_percent() {
    let dir = temp("test");
    let (ok, err) = daylit(&["ar", "--headless", "--frames", "12", "--output", dir.to_str().unwrap()]);
    assert!(ok, "{err}");
    let frames = lines(&dir.join("frames.jsonl"));
    assert_eq!(frames.len(), 12);
    for f in &frames {
        assert_eq!(f["tags"].as_array().unwrap().len(), 4, "every tag of the board: {f}");
        let r = f["rotation_error_deg"].as_f64().unwrap();
        let t = f["translation_error_fraction"].as_f64().unwrap();
        assert!(r <= 0.5 && t <= 0.01, "frame {}: {r} deg, {t}", f["frame"]);
    }
    // Every frame is composited (the virtual box in view, its exposure estimated from the
    // ground) and written, with its stages' and passes' times.
    for f in &frames {
        let png = dir.join(f["composited"].as_str().unwrap());
        let img = image::open(&png).unwrap_or_else(|e| panic!("{}: {e}", png.display())).into_rgb8();
        assert_eq!(img.dimensions(), (640, 480));
        assert!(f["virtual_pixels"].as_u64().unwrap() > 500 && f["real_pixels"].as_u64().unwrap() > 100_000, "{f}");
        assert_eq!(f["exposure_estimated"], true, "{f}");
        for stage in ["capture", "detection", "pose", "sky_fit", "render", "render_gpu", "composition", "output"] {
            assert!(f["times_ms"][stage].as_f64().is_some_and(|t| t.is_finite() && t >= 0.0), "{stage}: {f}");
        }
        assert!(f["passes_ms"]["with/sun-shading"].as_f64().is_some(), "the GPU passes are timed: {f}");
        // Not a webcam: the scene's [time] (17:00 in Skudai, UTC+8), not the clock.
        assert_eq!(f["instant_utc"], "2011-12-14T09:00:00Z", "{f}");
        assert!(f["sun_elevation_deg"].as_f64().is_some_and(|e| (e - 26.7).abs() < 0.5), "{f}");
    }
    // serde_json writes a NaN or an infinity as null: every number is there.
    for f in &frames {
        assert!(f["reprojection_rms_px"].as_f64().is_some_and(f64::is_finite), "{f}");
        let numbers: Vec<&serde_json::Value> = f["pose"]["rotation_rows"]
            .as_array()
            .unwrap()
            .iter()
            .flat_map(|r| r.as_array().unwrap())
            .chain(f["pose"]["translation_m"].as_array().unwrap())
            .collect();
        assert!(numbers.iter().all(|v| v.as_f64().is_some_and(f64::is_finite)), "{f}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_gpu_and_cpu_compositions_write_the_same_frames() {
    let (gpu, cpu) = (temp("gpu"), temp("cpu"));
    for (dir, composition) in [(&gpu, "gpu"), (&cpu, "cpu")] {
        let args =
            ["ar", "--headless", "--frames", "2", "--composition", composition, "--output", dir.to_str().unwrap()];
        let (ok, err) = daylit(&args);
        assert!(ok, "{err}");
    }
    let (g, c) = (lines(&gpu.join("frames.jsonl")), lines(&cpu.join("frames.jsonl")));
    assert_eq!((g.len(), c.len()), (2, 2));
    for (g, c) in g.iter().zip(&c) {
        assert_eq!((g["composition"].as_str(), c["composition"].as_str()), (Some("gpu"), Some("cpu")));
        // Where the virtual box stands on the ground, its surface lies within 0.1% of the
        // ground's depth: the CPU path, comparing the two renderings' depths, calls those
        // pixels real ground; the GPU path, whose second rendering lights the first's G-buffer,
        // knows them for the box's. Those pixels alone may differ, a thin line along the box's
        // foot (under 2% of its pixels); everywhere else the frames agree within a code.
        let count = |f: &serde_json::Value, k: &str| f[k].as_i64().unwrap();
        let moved = (count(g, "real_pixels") - count(c, "real_pixels")).abs();
        assert_eq!(moved, (count(g, "virtual_pixels") - count(c, "virtual_pixels")).abs(), "real became virtual");
        assert!(moved * 50 <= count(g, "virtual_pixels"), "{moved} pixels classified apart");
        let (eg, ec) = (g["exposure"].as_f64().unwrap(), c["exposure"].as_f64().unwrap());
        assert!((eg - ec).abs() <= 1e-5 * ec, "exposure {eg} against {ec}");
        let read = |dir: &Path, f: &serde_json::Value| {
            image::open(dir.join(f["composited"].as_str().unwrap())).unwrap().into_rgb8()
        };
        let (ig, ic) = (read(&gpu, g), read(&cpu, c));
        let apart = ig.pixels().zip(ic.pixels()).filter(|(a, b)| (0..3).any(|k| a[k].abs_diff(b[k]) > 1)).count();
        assert!(
            apart as i64 <= moved,
            "frame {}: {apart} pixels more than a code apart, {moved} classified apart",
            g["frame"]
        );
        // The GPU path's passes: the second rendering and the composition are named apart.
        assert!(
            g["passes_ms"]["without/sun-shading"].as_f64().is_some()
                && g["passes_ms"]["composition/ar-composite"].as_f64().is_some(),
            "{g}"
        );
    }
    let _ = std::fs::remove_dir_all(&gpu);
    let _ = std::fs::remove_dir_all(&cpu);
}

/// `assets/scenes/ar.toml` with `from` replaced by `to`, written into `dir` as `name`.
fn scene_variant(dir: &Path, name: &str, from: &str, to: &str) -> std::path::PathBuf {
    let scene = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenes/ar.toml")).unwrap();
    assert!(scene.contains(from), "ar.toml has {from}");
    let path = dir.join(name);
    std::fs::write(&path, scene.replace(from, to)).unwrap();
    path
}

/// `daylit ar SCENE --headless` for two 320×240 frames; its JSON lines.
fn two_small_frames(scene: &Path, dir: &Path) -> Vec<serde_json::Value> {
    let args = ["--headless", "--frames", "2", "--width", "320", "--height", "240", "--output"];
    let (ok, err) = daylit(&[&["ar", scene.to_str().unwrap()][..], &args, &[dir.to_str().unwrap()]].concat());
    assert!(ok, "{err}");
    let frames = lines(&dir.join("frames.jsonl"));
    assert_eq!(frames.len(), 2);
    frames
}

#[test]
fn a_sky_fit_without_sky_in_view_says_so_and_keeps_the_model() {
    // The test clip's camera looks down at the board: no sky to fit. Every frame reports why
    // and is still composited with the scene's own sky.
    let dir = temp("skyfit");
    let fit = scene_variant(&dir, "ar-fit.toml", "sky = \"model\"", "sky = \"fit\"");
    let frames = two_small_frames(&fit, &dir);
    for f in &frames {
        let e = f["sky_fit"]["error"].as_str().unwrap_or_else(|| panic!("{f}"));
        assert!(e.contains("sky pixels"), "{e}");
        assert!(f["virtual_pixels"].as_u64().unwrap() > 0, "{f}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

const CALIBRATION: &str = "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\ncamera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 700., 0., 320., 0., 700., 240., 0., 0., 1. ]\ndistortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ -0.3, 0.12, 1.0e-03, -5.0e-04, 0. ]\n";

/// The pose error (degrees, fraction of the distance) of the board in one frame.
fn pose_error(k: &Intrinsics, board: &Board, rgb: &[u8], truth: &daylit::ar::pose::Pose) -> (f64, f64) {
    use daylit::ar::detect::{detect_grey, DetectOptions};
    let grey: Vec<u8> = rgb.chunks_exact(3).map(|p| p[1]).collect();
    let tags = detect_grey(640, 480, 640, &grey, &DetectOptions::default()).unwrap();
    let (mut plane, mut pixels) = (Vec::new(), Vec::new());
    for t in &tags {
        plane.extend(board.corners(t.id).unwrap());
        pixels.extend(t.corners.iter().map(|c| glam::DVec2::new(c[0], c[1])));
    }
    let c = daylit::ar::pose::estimate(k, &plane, &pixels).unwrap();
    let p = daylit::ar::pose::choose(&c, None).unwrap().pose;
    (p.rotation_difference_deg(truth), (p.translation - truth.translation).length() / truth.translation.length())
}

#[test]
fn a_calibration_file_s_lens_is_taken_out_of_the_frames() {
    use daylit::ar::calibration::parse;
    use daylit::ar::source::{filmed_through, BoardClip};
    // Frames filmed through the lens: posed from the raw frame the board's distance is
    // several times further off than from the undistorted one, which is within bounds.
    let lens = parse(CALIBRATION).unwrap().distortion;
    let k = Intrinsics::new(700.0, 700.0, 320.0, 240.0).unwrap();
    let board = Board::grid(0, 2, 2, 0.12, 0.18).unwrap();
    let clip = filmed_through(Box::new(BoardClip { board: board.clone(), ground: 0.45 }), lens);
    let mut source = TestSource::with_renderer(k, clip, 640, 480, 2);
    while let Some(f) = source.next_frame().unwrap() {
        let truth = f.truth.unwrap();
        let raw = pose_error(&k, &board, &f.rgb, &truth);
        let corrected = pose_error(&k, &board, &lens.undistort_image(&f.rgb, 640, 480, &k), &truth);
        eprintln!("frame {}: raw {raw:?}, undistorted {corrected:?}", f.index);
        assert!(raw.1 > 4.0 * corrected.1, "the lens matters: {raw:?} {corrected:?}");
        assert!(corrected.0 <= 0.5 && corrected.1 <= 0.01, "{corrected:?}");
    }

    // The scene names the file; daylit ar films the test clip through that lens and takes it
    // out again.
    let dir = temp("calibration");
    std::fs::write(dir.join("webcam.yml"), CALIBRATION).unwrap();
    let inline = "camera = { fx = 700.0, fy = 700.0, cx = 320.0, cy = 240.0 }";
    let path = scene_variant(&dir, "ar-calibrated.toml", inline, "camera = { calibration = \"webcam.yml\" }");
    let (ok, err) =
        daylit(&["ar", path.to_str().unwrap(), "--headless", "--frames", "3", "--output", dir.to_str().unwrap()]);
    assert!(ok, "{err}");
    for f in &lines(&dir.join("frames.jsonl")) {
        let (r, t) = (f["rotation_error_deg"].as_f64().unwrap(), f["translation_error_fraction"].as_f64().unwrap());
        assert!(r <= 0.5 && t <= 0.01, "frame {}: {r} deg, {t}", f["frame"]);
    }
    std::fs::write(dir.join("webcam.yml"), CALIBRATION.replace("700., 0., 320.", "700., 0., x")).unwrap();
    let (ok, err) =
        daylit(&["ar", path.to_str().unwrap(), "--headless", "--frames", "1", "--output", dir.to_str().unwrap()]);
    assert!(!ok && err.contains("webcam.yml: line 9") && err.contains("`x`"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn markerless_the_scene_camera_is_the_pose() {
    let dir = temp("markerless");
    let markerless = scene_variant(&dir, "ar-markerless.toml", "sky = \"model\"", "sky = \"model\"\npose = \"scene\"");
    let frames = two_small_frames(&markerless, &dir);
    // The scene's camera: at (0, 1.1, 0.9) looking at the marker's origin.
    for f in &frames {
        assert_eq!(f["pose_source"], "scene", "{f}");
        assert!(f["tags"].as_array().unwrap().is_empty(), "no detection: {f}");
        let d = f["pose"]["distance_m"].as_f64().unwrap();
        assert!((d - (1.1f64.hypot(0.9))).abs() < 1e-9, "{d}");
        let up = f["pose"]["camera_in_marker_m"][2].as_f64().unwrap();
        assert!((up - 1.1).abs() < 1e-9, "the camera 1.1 m above the marker: {f}");
        assert!(f["virtual_pixels"].as_u64().unwrap() > 0, "composited: {f}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_image_sequence_is_read_in_name_order() {
    let dir = temp("images");
    let k = Intrinsics::new(700.0, 700.0, 320.0, 240.0).unwrap();
    let board = Board::grid(0, 2, 2, 0.12, 0.18).unwrap();
    let mut source = TestSource::new(k, board, 640, 480, 3);
    while let Some(f) = source.next_frame().unwrap() {
        let img = image::RgbImage::from_raw(f.width as u32, f.height as u32, f.rgb).unwrap();
        img.save(dir.join(format!("frame_{:03}.png", f.index))).unwrap();
    }
    std::fs::write(dir.join("notes.txt"), "not a frame").unwrap();
    let out = dir.join("out");
    let pattern = format!("images:{}", dir.join("frame_*.png").display());
    let (ok, err) = daylit(&["ar", "--headless", "--source", &pattern, "--output", out.to_str().unwrap()]);
    assert!(ok, "{err}");
    let frames = lines(&out.join("frames.jsonl"));
    assert_eq!(frames.len(), 3);
    for (i, f) in frames.iter().enumerate() {
        assert_eq!(f["frame"], i);
        assert!(f["pose"]["translation_m"][2].as_f64().unwrap() > 1.0, "the board is found and in front");
        assert!(out.join(f["composited"].as_str().unwrap()).exists(), "{f}");
    }
    let (ok, err) = daylit(&["ar", "--headless", "--source", &format!("images:{}", dir.join("none_*.png").display())]);
    assert!(!ok && err.contains("no file matches"), "{err}");
    let (ok, err) = daylit(&["ar", "--headless", "--source", "file:clip.mp4"]);
    assert!(!ok && err.contains("clip.mp4"), "{err}");
    let (ok, err) = daylit(&["ar", "--headless", "--source", "camera"]);
    assert!(!ok && err.contains("expected test, images:PATTERN, file:PATH or webcam"), "{err}");
    let (ok, err) = daylit(&["ar"]);
    assert!(!ok && err.contains("--headless"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
