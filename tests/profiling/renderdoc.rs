//! `render --renderdoc`: a frame captured through RenderDoc's in-application API on lavapipe,
//! validation-clean; the capture opens (renderdoccmd converts it) and holds the passes' labels.
//! Where RenderDoc is not installed the command says which package to install; in CI
//! (ci/install.sh installs it) a missing RenderDoc fails the test.

#[path = "../common/mod.rs"]
mod common;

use std::process::Command;

fn daylit() -> Command {
    common::pin_driver();
    let mut c = Command::new(env!("CARGO_BIN_EXE_daylit"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

fn renderdoc_installed() -> bool {
    ["/usr/lib/librenderdoc.so", "/usr/lib/x86_64-linux-gnu/librenderdoc.so"]
        .iter()
        .any(|p| std::path::Path::new(p).exists())
}

#[test]
fn a_frame_is_captured_validation_clean_and_the_capture_opens_with_the_pass_labels() {
    if !renderdoc_installed() {
        assert!(std::env::var_os("CI").is_none(), "ci/install.sh installs librenderdoc and renderdoccmd");
        eprintln!("RenderDoc is not installed here (apt-get install librenderdoc renderdoccmd): capture not tried");
        return;
    }
    let dir = common::temp_dir("renderdoc");
    let out = daylit()
        .args(["render", "--validate", "--renderdoc", "--capture-frame", "1", "--frames", "2"])
        .args(["--width", "64", "--height", "36", "--output"])
        .arg(&dir)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("validation: 0 message(s)"), "{stderr}");
    let capture = dir.join("default_capture.rdc");
    assert!(stderr.contains(&format!("renderdoc: frame 1 captured in {}", capture.display())), "{stderr}");
    assert!(std::fs::metadata(&capture).unwrap().len() > 0);
    // The capture opens: RenderDoc converts it to its XML form, where the passes' debug labels
    // are the markers a user navigates by.
    let xml = dir.join("capture.xml");
    let convert = Command::new("renderdoccmd")
        .args(["convert", "-f"])
        .arg(&capture)
        .args(["-c", "xml", "-o"])
        .arg(&xml)
        .output()
        .expect("renderdoccmd runs (Debian's renderdoccmd package)");
    assert!(convert.status.success(), "{}", String::from_utf8_lossy(&convert.stderr));
    let text = std::fs::read_to_string(&xml).unwrap();
    for pass in ["gbuffer", "sky-background", "sun-shading", "tonemap"] {
        assert!(text.contains(&format!(">{pass}<")), "the capture has no label for {pass}");
    }
}

#[test]
fn a_missing_renderdoc_names_the_package() {
    let out = daylit()
        .env("DAYLIT_RENDERDOC_LIB", "/nonexistent/librenderdoc.so")
        .args(["render", "--renderdoc", "--width", "32", "--height", "18", "--output"])
        .arg(common::temp_dir("renderdoc-missing"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    let last = stderr.lines().last().unwrap_or_default();
    assert!(last.starts_with("error: RenderDoc is not installed") && last.contains("librenderdoc"), "{stderr}");
    // Asked for a frame past the last: a clear error before anything runs.
    let out = daylit().args(["render", "--renderdoc", "--capture-frame", "3", "--frames", "2"]).output().unwrap();
    assert!(String::from_utf8_lossy(&out.stderr).contains("--capture-frame 3 is past the last frame"));
}
