//! Vulkan objects and memory: nothing outlives its device on any path (success, a limit error,
//! Ctrl-C during a bench), memory stays flat over many frames, sizes beyond the device's limits
//! are refused before anything is submitted, and an interrupted write never leaves a torn file.

#[path = "../common/mod.rs"]
mod common;

use std::io::Read;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use ash::vk;
use daylit::gpu::memory::{Buffer, BufferDesc, Image, ImageDesc};
use daylit::gpu::GpuError;
use daylit::profile::Profiler;
use daylit::renderer::GpuRenderer;
use gpu_allocator::MemoryLocation;

fn daylit() -> Command {
    common::pin_driver();
    let mut c = Command::new(env!("CARGO_BIN_EXE_daylit"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

/// The validation layer's words for an object still alive when its device or instance goes.
fn leak_reported(stderr: &str) -> bool {
    stderr.contains("has not been destroyed") || stderr.contains("VUID-vkDestroyDevice-device-05137")
}

fn run(cmd: &mut Command) -> (Option<i32>, String) {
    let out = cmd.output().expect("daylit runs");
    (out.status.code(), String::from_utf8_lossy(&out.stderr).into())
}

#[test]
fn render_bench_and_a_limit_error_destroy_every_object() {
    let dir = common::temp_dir("leaks");
    let (code, stderr) =
        run(daylit().args(["render", "--validate", "--width", "48", "--height", "27", "--output"]).arg(&dir));
    assert_eq!(code, Some(0), "{stderr}");
    assert!(stderr.contains("validation: 0 message(s)") && !leak_reported(&stderr), "{stderr}");

    let (code, stderr) = run(daylit()
        .args(["bench", "--validate", "--frames", "2", "--backends", "gpu", "--width", "48", "--height", "27"])
        .arg("--output")
        .arg(&dir));
    assert_eq!(code, Some(0), "{stderr}");
    assert!(stderr.contains("validation: 0 message(s)") && !leak_reported(&stderr), "{stderr}");

    // 16384 x 16384 RGBA32F is 4 GiB for one image: refused by the limit check after the device,
    // pipelines and vertex buffers exist, which must all still be destroyed.
    let (code, stderr) =
        run(daylit().args(["render", "--validate", "--width", "16384", "--height", "16384", "--output"]).arg(&dir));
    assert_eq!(code, Some(1), "{stderr}");
    assert!(stderr.contains("maxMemoryAllocationSize") || stderr.contains("heap"), "{stderr}");
    assert!(stderr.contains("validation: 0 message(s)") && !leak_reported(&stderr), "{stderr}");
}

#[test]
fn ctrl_c_during_a_long_bench_stops_cleanly() {
    let dir = common::temp_dir("ctrlc");
    let mut child = daylit()
        .args(["bench", "--validate", "--frames", "100000", "--backends", "gpu", "--width", "32", "--height", "18"])
        .arg("--output")
        .arg(&dir)
        .stderr(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    // Let it get into its frames: the device line is printed once the GPU is open.
    let mut stderr = child.stderr.take().unwrap();
    let mut seen = String::new();
    let start = Instant::now();
    let mut buf = [0u8; 256];
    while !seen.contains("device:") && start.elapsed() < Duration::from_secs(60) {
        let n = stderr.read(&mut buf).unwrap();
        if n == 0 {
            break;
        }
        seen.push_str(&String::from_utf8_lossy(&buf[..n]));
    }
    std::thread::sleep(Duration::from_millis(1500));
    // SAFETY: sending SIGINT to our own child process.
    unsafe { libc::kill(child.id() as i32, libc::SIGINT) };
    let mut rest = String::new();
    stderr.read_to_string(&mut rest).unwrap();
    let status = child.wait().unwrap();
    seen.push_str(&rest);
    assert_eq!(status.code(), Some(130), "exit status after Ctrl-C: {status:?}\n{seen}");
    assert!(seen.contains("interrupted"), "{seen}");
    assert!(seen.contains("validation: 0 message(s)") && !leak_reported(&seen), "{seen}");
}

/// Resident set size of this process, bytes (Linux).
fn rss_bytes() -> u64 {
    let statm = std::fs::read_to_string("/proc/self/statm").unwrap_or_default();
    let pages: u64 = statm.split_whitespace().nth(1).and_then(|v| v.parse().ok()).unwrap_or(0);
    pages * 4096
}

#[test]
fn three_hundred_frames_keep_device_and_host_memory_flat() {
    let scene = common::default_scene(64, 36);
    let aovs = daylit::scene::Aov::ALL.to_vec();
    let (instance, device) = common::gpu();
    {
        let mut r = GpuRenderer::new(device.clone(), &scene).unwrap();
        // Every frame runs its passes (none is served from the last one).
        r.reuse_unchanged_frames = false;
        let mut samples = Vec::new();
        for frame in 0..300 {
            r.render(&scene, &aovs, 1, &mut Profiler::default()).unwrap();
            if frame == 9 || frame == 299 {
                samples.push((device.memory_in_use(), rss_bytes()));
            }
        }
        let ((dev_a, _, allocs_a), rss_a) = samples[0];
        let ((dev_b, _, allocs_b), rss_b) = samples[1];
        eprintln!(
            "after 10 frames: {dev_a} B in {allocs_a} device allocations, RSS {} MiB; after 300: {dev_b} B in {allocs_b}, RSS {} MiB",
            rss_a >> 20,
            rss_b >> 20
        );
        // Device memory: the same images, buffers and uploads every frame, so exactly flat.
        assert_eq!((dev_a, allocs_a), (dev_b, allocs_b), "device memory grew");
        // Host memory: allowed the allocator's and the validation layer's noise, not a leak of
        // a frame's images (one frame's readbacks are ~100 KiB; 290 leaked frames would be 30 MiB).
        assert!(rss_b < rss_a + (8 << 20), "host memory grew from {} to {} MiB", rss_a >> 20, rss_b >> 20);
    }
    common::assert_no_validation_messages(&instance);
}

#[test]
fn sizes_beyond_the_device_limits_are_named_before_anything_is_submitted() {
    let (instance, device) = common::gpu();
    {
        let max = device.info.max_image_dimension_2d;
        let too_wide = ImageDesc {
            width: max + 1,
            height: 4,
            format: vk::Format::R32_SFLOAT,
            usage: vk::ImageUsageFlags::STORAGE,
        };
        let e = Image::new(&device, "too-wide", too_wide).err().expect("refused");
        assert!(matches!(e, GpuError::Limit { .. }), "{e}");
        let msg = e.to_string();
        assert!(
            msg.contains("too-wide") && msg.contains(&format!("{}", max + 1)) && msg.contains("maxImageDimension2D"),
            "{msg}"
        );

        let range = device.info.max_storage_buffer_range as u64;
        let desc = BufferDesc {
            size: range + 16,
            usage: vk::BufferUsageFlags::STORAGE_BUFFER,
            location: MemoryLocation::GpuOnly,
        };
        let msg = Buffer::new(&device, "edges", desc).err().expect("refused").to_string();
        assert!(msg.contains("edges") && msg.contains("maxStorageBufferRange"), "{msg}");

        let groups = device.info.max_compute_work_group_count[0];
        let msg =
            daylit::gpu::limits::check_dispatch(&device, "silhouettes", [groups + 1, 1, 1]).unwrap_err().to_string();
        assert!(msg.contains("silhouettes") && msg.contains("maxComputeWorkGroupCount"), "{msg}");

        // A whole frame too big for the device: the renderer's error names the limit.
        let mut scene = common::default_scene(64, 36);
        scene.set_output_size(max + 8, 8);
        let mut r = GpuRenderer::new(device.clone(), &scene).unwrap();
        let msg = r.render(&scene, &[], 1, &mut Profiler::default()).expect_err("refused").to_string();
        assert!(msg.contains("maxImageDimension2D"), "{msg}");
    }
    common::assert_no_validation_messages(&instance);
}

#[test]
fn device_errors_read_as_what_happened() {
    let lost = GpuError::from(vk::Result::ERROR_DEVICE_LOST).to_string();
    assert!(lost.contains("GPU was lost") && lost.contains("ERROR_DEVICE_LOST"), "{lost}");
    let oom = GpuError::from(vk::Result::ERROR_OUT_OF_DEVICE_MEMORY).to_string();
    assert!(oom.contains("ran out of memory"), "{oom}");
    let hung = GpuError::Timeout("frame 3".into(), 600).to_string();
    assert!(hung.contains("frame 3") && hung.contains("600 s"), "{hung}");
}

#[test]
fn a_killed_render_leaves_the_old_file_or_the_new_one() {
    let dir = common::temp_dir("torn");
    let target = dir.join("default.exr");
    std::fs::write(&target, b"the previous render").unwrap();
    let partial = |d: &std::path::Path| {
        std::fs::read_dir(d)
            .unwrap()
            .flatten()
            .any(|e| e.file_name().to_string_lossy().starts_with(".default.exr.partial-"))
    };
    // A large EXR with every AOV takes a while to encode: kill the process while it writes.
    let mut child = daylit()
        .args(["render", "--width", "2048", "--height", "2048", "--aov", "depth,normal,albedo,visibility", "--output"])
        .arg(&dir)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    let mut caught_writing = false;
    while start.elapsed() < Duration::from_secs(300) {
        if partial(&dir) {
            child.kill().unwrap();
            caught_writing = true;
            break;
        }
        if child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    let _ = child.wait();
    assert!(caught_writing, "the render finished before the test saw it writing");
    let bytes = std::fs::read(&target).unwrap();
    let old = bytes == b"the previous render";
    let new_and_whole = exr::prelude::read_all_flat_layers_from_file(&target).is_ok();
    assert!(old || new_and_whole, "default.exr is neither the old file nor a complete new one");
    assert!(old, "killed while writing, the target must still be the old file");
}
