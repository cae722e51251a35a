//! The headless build: `--no-default-features` gives a daylit that needs neither GLFW, X11,
//! Wayland nor GStreamer (what a GPU server or a profiling box runs), and it builds.

use std::path::Path;
use std::process::Command;

fn cargo(args: &[&str]) -> (bool, String) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = Command::new(env!("CARGO")).args(args).current_dir(root).output().expect("cargo runs");
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    (out.status.success(), text)
}

#[test]
fn without_default_features_nothing_links_a_window_system_or_gstreamer() {
    let (ok, tree) = cargo(&["tree", "--locked", "--no-default-features", "-e", "normal", "--prefix", "none"]);
    assert!(ok, "{tree}");
    assert!(tree.lines().any(|l| l.starts_with("ash ")), "the tree lists the dependencies:\n{tree}");
    for system in ["glfw", "gstreamer", "x11", "wayland", "xcb"] {
        let found: Vec<&str> = tree.lines().filter(|l| l.to_lowercase().contains(system)).collect();
        assert!(found.is_empty(), "a headless build depends on {system}: {found:?}");
    }
    // With the defaults, the window and capture are there (the test would pass vacuously if the
    // features named nothing).
    let (ok, tree) = cargo(&["tree", "--locked", "-e", "normal", "--prefix", "none"]);
    assert!(ok, "{tree}");
    assert!(tree.lines().any(|l| l.starts_with("glfw ")), "{tree}");
    assert!(tree.lines().any(|l| l.starts_with("gstreamer ")), "{tree}");
}

#[test]
fn the_headless_build_checks_clean() {
    // Its own target folder: the suite's build holds the default one's lock.
    let target = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/headless-check");
    let target = target.to_string_lossy();
    let (ok, text) = cargo(&["check", "--locked", "--no-default-features", "--lib", "--bins", "--target-dir", &target]);
    assert!(ok, "cargo check --no-default-features failed:\n{text}");
    assert!(!text.contains("warning:"), "the headless build warns:\n{text}");
}
