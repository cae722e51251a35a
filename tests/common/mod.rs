//! Shared test set-up: lavapipe pinned as the driver, full validation (synchronization
//! included), and a check that no validation message was seen.

#![allow(dead_code)]

pub mod ar;
pub mod cases;
pub mod gltf_assets;
pub mod images;
pub mod shadows;

use std::path::PathBuf;
use std::sync::{Arc, Once};

use daylit::gpu::{Device, Instance, ValidationSettings};
use daylit::scene::Scene;

const LAVAPIPE_ICD: &str = "/usr/share/vulkan/icd.d/lvp_icd.x86_64.json";

/// Pins lavapipe unless the caller chose a driver (set DAYLIT_TEST_DRIVER=any to keep yours).
pub fn pin_driver() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        if std::env::var_os("DAYLIT_TEST_DRIVER").is_none()
            && std::env::var_os("VK_DRIVER_FILES").is_none()
            && std::path::Path::new(LAVAPIPE_ICD).exists()
        {
            // SAFETY (edition 2021 set_var): called once, before any Vulkan thread exists.
            std::env::set_var("VK_DRIVER_FILES", LAVAPIPE_ICD);
            std::env::set_var("VK_ICD_FILENAMES", LAVAPIPE_ICD);
        }
    });
}

/// A device under full validation. A machine without Vulkan fails here: in CI a missing driver
/// is a failure, not a skip.
pub fn gpu() -> (Arc<Instance>, Arc<Device>) {
    pin_driver();
    let instance =
        Arc::new(Instance::new(ValidationSettings::full()).unwrap_or_else(|e| panic!("Vulkan instance: {e}")));
    let device = Device::new(instance.clone(), None).unwrap_or_else(|e| panic!("Vulkan device: {e}"));
    (instance, device)
}

/// Fails the test if the validation layer said anything. Call after dropping all GPU objects.
pub fn assert_no_validation_messages(instance: &Instance) {
    let messages = instance.validation.messages();
    assert!(messages.is_empty(), "{} validation message(s):\n{}", messages.len(), messages.join("\n"));
}

pub fn repo_path(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// `tests/data/reference/<rel>`: independent reference data, copied unaltered with its
/// provenance (see `tests/data/reference/PROVENANCE.md`).
pub fn reference(rel: &str) -> PathBuf {
    repo_path("tests/data/reference").join(rel)
}

/// The bundled default scene at a test-sized resolution (the intrinsics scale with it).
pub fn default_scene(width: u32, height: u32) -> Scene {
    let mut scene = Scene::load(&repo_path("assets/scenes/default.toml")).expect("default scene loads");
    scene.set_output_size(width, height);
    scene
}

/// The default scene with its sky light in `mode`.
pub fn sky_light_scene(width: u32, height: u32, mode: daylit::scene::description::SkyLightMode) -> Scene {
    let mut scene = default_scene(width, height);
    scene.file.sky_light.mode = mode;
    scene
}

pub fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("daylit-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The `daylit` binary, run from the repository root with lavapipe pinned.
pub fn daylit() -> std::process::Command {
    pin_driver();
    let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_daylit"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

/// Runs a command: whether it succeeded, its stdout and its stderr.
pub fn run(cmd: &mut std::process::Command) -> (bool, String, String) {
    let out = cmd.output().expect("daylit runs");
    (out.status.success(), String::from_utf8_lossy(&out.stdout).into(), String::from_utf8_lossy(&out.stderr).into())
}
