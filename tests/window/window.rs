//! The window under Xvfb on lavapipe, under full validation. `daylit ar`: 120 frames of the
//! test source composed into the swapchain image by the frame graph (nothing read back),
//! the window resized once, and a screenshot of the presented image that matches the headless
//! frame. `daylit view`: the scene presented,
//! resized, and a screenshot that matches `daylit render` at the new size.

use std::path::Path;

fn lines(path: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(path).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect()
}

fn temp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("daylit-ar-window-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn rgb(path: &Path) -> image::RgbImage {
    image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).into_rgb8()
}

#[test]
fn the_window_presents_120_frames_resizes_and_shows_the_headless_frame() {
    let dir = temp("run");
    let out = dir.join("window");
    let daylit = env!("CARGO_BIN_EXE_daylit");
    // xvfb-run is installed by ci/install.sh: without it the test fails, it does not skip.
    let run = std::process::Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1024x768x24", daylit, "ar", "--validate", "--frames", "120"])
        .args(["--width", "320", "--height", "240", "--no-overlay", "--screenshot-at", "30"])
        .args(["--resize-at", "60:400x300", "--screenshot-at", "119", "--output", out.to_str().unwrap()])
        .output()
        .expect("xvfb-run (apt-get install xvfb xauth; ci/install.sh does)");
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{err}");
    assert!(err.contains("validation: 0 message(s)"), "{err}");
    let frames = lines(&out.join("frames.jsonl"));
    assert_eq!(frames.len(), 120, "every frame presented once");
    assert_eq!(frames[0]["window"], serde_json::json!([320, 240]));
    assert_eq!(frames[119]["window"], serde_json::json!([400, 300]), "the swapchain followed the resize");
    for f in &frames {
        assert!(f["times_ms"]["output"].as_f64().is_some_and(|t| t.is_finite() && t >= 0.0), "present time: {f}");
        assert!(f["present_cpu_ms"].as_f64().is_some_and(|t| t.is_finite() && t >= 0.0), "present CPU time: {f}");
        assert_eq!(f["tags"].as_array().unwrap().len(), 4, "{f}");
        // Composed into the swapchain image by the frame graph: nothing the composition
        // measured (its exposure, its pixel counts) was read back to the host.
        assert_eq!(f["composition"], "gpu", "{f}");
        assert!(f.get("exposure").is_none() && f.get("real_pixels").is_none(), "{f}");
    }
    assert_eq!(rgb(&out.join("screenshot_0119.png")).dimensions(), (400, 300));

    // The same frame headless: the window showed exactly it.
    let headless = dir.join("headless");
    let run = std::process::Command::new(daylit)
        .args(["ar", "--headless", "--frames", "31", "--width", "320", "--height", "240"])
        .args(["--output", headless.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let (shot, frame) = (rgb(&out.join("screenshot_0030.png")), rgb(&headless.join("frame_0030.png")));
    assert_eq!(shot.dimensions(), frame.dimensions());
    let differing = shot.pixels().zip(frame.pixels()).filter(|(a, b)| a != b).count();
    assert_eq!(differing, 0, "{differing} pixels differ between the screenshot and the headless frame");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_viewer_shows_what_render_renders_after_a_resize() {
    let dir = temp("view");
    let daylit = env!("CARGO_BIN_EXE_daylit");
    let run = std::process::Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1024x768x24", daylit, "view", "--validate", "--frames", "8"])
        .args(["--width", "320", "--height", "180", "--no-overlay", "--resize-at", "2:400x300"])
        .args(["--screenshot-at", "6", "--output", dir.to_str().unwrap()])
        .output()
        .expect("xvfb-run");
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success() && err.contains("validation: 0 message(s)"), "{err}");
    let render = dir.join("render");
    let run = std::process::Command::new(daylit)
        .args(["render", "--width", "400", "--height", "300", "--output", render.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let (shot, frame) = (rgb(&dir.join("screenshot_0006.png")), rgb(&render.join("default.png")));
    assert_eq!(shot.dimensions(), (400, 300));
    assert_eq!(shot.dimensions(), frame.dimensions());
    let differing = shot.pixels().zip(frame.pixels()).filter(|(a, b)| a != b).count();
    assert_eq!(differing, 0, "{differing} pixels differ between the viewer and render");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn without_a_display_the_window_says_so() {
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_daylit"))
        .args(["ar", "--frames", "1"])
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success() && err.contains("cannot open a window") && err.contains("--headless"), "{err}");
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_daylit"))
        .args(["view", "--frames", "1"])
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    assert!(!run.status.success() && String::from_utf8_lossy(&run.stderr).contains("cannot open a window"));
}
