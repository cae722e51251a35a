//! A scene's frames drawn into a window's image by the renderer (`GpuRenderer::present`, what
//! `daylit view` shows), on lavapipe under full validation, with an image the test makes and
//! semaphores it signals standing in for the swapchain's: the image equals `render`'s 8-bit
//! frame, a frame that changes nothing (or holds) copies the kept image back and renders
//! nothing, a changed one renders again; the graph of such a frame reads nothing back; and an
//! AR frame without a pose shows the camera frame, fitted, rendering nothing.

#[path = "../common/mod.rs"]
mod common;

use std::sync::Arc;

use ash::vk;
use daylit::ar::composite::ExposureMode;
use daylit::gpu::memory::{Image, ImageDesc};
use daylit::gpu::Device;
use daylit::graph::Effect;
use daylit::profile::{Profiler, Track};
use daylit::renderer::ar::frame::CameraFrame;
use daylit::renderer::frame::present_target::{PresentTarget, WindowFrame};
use daylit::renderer::frame::window::{compile_window_frame, WindowRefresh};
use daylit::renderer::GpuRenderer;

/// Stands in for the presentation engine between frames: waits on what the last frame
/// signalled (as a present would) and signals the next acquisition.
fn hand_back(device: &daylit::gpu::Device, wait: Option<vk::Semaphore>, signal: vk::Semaphore) {
    let waits: Vec<vk::Semaphore> = wait.into_iter().collect();
    let stages = vec![vk::PipelineStageFlags::ALL_COMMANDS; waits.len()];
    let signals = [signal];
    let submit =
        vk::SubmitInfo::default().wait_semaphores(&waits).wait_dst_stage_mask(&stages).signal_semaphores(&signals);
    // SAFETY: an empty batch on the device's queue; the semaphores are live.
    unsafe { device.raw.queue_submit(device.queue, &[submit], vk::Fence::null()) }.unwrap();
}

/// BGRA bytes to RGBA texels.
fn rgba(bgra: &[u8]) -> Vec<[u8; 4]> {
    bgra.chunks_exact(4).map(|p| [p[2], p[1], p[0], p[3]]).collect()
}

/// A window's image as the test makes it (BGRA, as a swapchain's), with the semaphores a
/// swapchain would signal and wait on.
struct TestWindow {
    device: Arc<Device>,
    image: Image,
    acquired: [vk::Semaphore; 2],
    rendered: vk::Semaphore,
    last_signal: Option<vk::Semaphore>,
}

impl TestWindow {
    const FORMAT: vk::Format = vk::Format::B8G8R8A8_UNORM;

    fn new(device: &Arc<Device>, (width, height): (u32, u32)) -> TestWindow {
        let usage = vk::ImageUsageFlags::COLOR_ATTACHMENT
            | vk::ImageUsageFlags::TRANSFER_SRC
            | vk::ImageUsageFlags::TRANSFER_DST;
        let image =
            Image::new(device, "test-window", ImageDesc { width, height, format: Self::FORMAT, usage }).unwrap();
        // SAFETY: plain object creation; destroyed in Drop after the device is idle.
        let semaphore = || unsafe { device.raw.create_semaphore(&vk::SemaphoreCreateInfo::default(), None) }.unwrap();
        let (acquired, rendered) = ([semaphore(), semaphore()], semaphore());
        TestWindow { device: device.clone(), image, acquired, rendered, last_signal: None }
    }

    /// The window's image for frame context `slot`, its acquisition signalled.
    fn acquire(&mut self, slot: usize) -> PresentTarget {
        hand_back(&self.device, self.last_signal, self.acquired[slot]);
        self.last_signal = Some(self.rendered);
        let d = self.image.desc;
        PresentTarget {
            image: self.image.raw,
            view: self.image.view,
            width: d.width,
            height: d.height,
            format: d.format,
            usage: d.usage,
            acquired: self.acquired[slot],
            rendered: self.rendered,
        }
    }
}

impl Drop for TestWindow {
    fn drop(&mut self) {
        self.device.wait_idle();
        // SAFETY: the device is idle; nothing uses them any more.
        unsafe {
            for s in self.acquired.into_iter().chain([self.rendered]) {
                self.device.raw.destroy_semaphore(s, None);
            }
        }
    }
}

#[test]
fn window_frames_show_what_render_renders_and_reuse_the_kept_image() {
    let mut scene = common::default_scene(160, 90);
    let (instance, device) = common::gpu();
    {
        let mut window = TestWindow::new(&device, (160, 90));
        let mut headless = GpuRenderer::new(device.clone(), &scene).unwrap();
        let mut r = GpuRenderer::new(device.clone(), &scene).unwrap();
        let mut frame = |r: &mut GpuRenderer, scene: &daylit::scene::Scene, refresh: WindowRefresh| {
            let mut profiler = Profiler::default();
            let mut acquire = |slot: usize| Ok(Some(window.acquire(slot)));
            let frame = WindowFrame { screenshot: true, ..Default::default() };
            let shown = r.present(scene, frame, refresh, &mut acquire, &mut profiler).unwrap().unwrap();
            let passes: Vec<String> =
                profiler.spans.iter().filter(|s| s.track == Track::Gpu).map(|s| s.name.clone()).collect();
            (shown, passes)
        };

        let expected = headless.render(&scene, &[], 1, &mut Profiler::default()).unwrap().ldr;
        let (first, passes) = frame(&mut r, &scene, WindowRefresh::IfChanged);
        assert!(!first.reused);
        let shown = rgba(first.presented.as_ref().expect("the screenshot"));
        assert_eq!(shown, expected, "the window's image is render's frame");
        assert!(passes.iter().any(|p| p == "gbuffer") && passes.iter().any(|p| p == "keep-frame"), "{passes:?}");
        assert!(!passes.iter().any(|p| p.starts_with("readback-") && p != "readback-window"), "{passes:?}");

        let (second, passes) = frame(&mut r, &scene, WindowRefresh::IfChanged);
        assert!(second.reused, "nothing changed");
        assert_eq!(second.presented, first.presented, "the kept image, copied back");
        assert!(passes.iter().any(|p| p == "reuse-frame") && !passes.iter().any(|p| p == "gbuffer"), "{passes:?}");

        scene.lighting.exposure_scale *= 4.0;
        let (held, _) = frame(&mut r, &scene, WindowRefresh::Hold);
        assert!(held.reused, "a held frame shows the last image whatever changed");
        assert_eq!(held.presented, first.presented);

        let (changed, passes) = frame(&mut r, &scene, WindowRefresh::IfChanged);
        assert!(!changed.reused, "the exposure changed the frame");
        let expected = headless.render(&scene, &[], 1, &mut Profiler::default()).unwrap().ldr;
        assert_eq!(rgba(changed.presented.as_ref().unwrap()), expected);
        assert_ne!(changed.presented, first.presented);
        assert!(passes.iter().any(|p| p == "tonemap"), "{passes:?}");
    }
    drop(device);
    common::assert_no_validation_messages(&instance);
}

#[test]
fn a_frame_without_a_pose_draws_the_camera_frame_fitted_into_the_window() {
    let scene = common::default_scene(64, 48);
    let (instance, device) = common::gpu();
    {
        // A 64 x 48 camera frame in a 96 x 48 window: 16-pixel bars either side.
        let mut window = TestWindow::new(&device, (96, 48));
        let rgb: Vec<u8> = (0..64 * 48 * 3).map(|i| (i * 7 % 251) as u8).collect();
        let camera = CameraFrame { rgb: &rgb, exposure: ExposureMode::Locked(1.0), lens: None };
        let mut r = GpuRenderer::new(device.clone(), &scene).unwrap();
        let mut acquire = |slot: usize| Ok(Some(window.acquire(slot)));
        let frame = WindowFrame { screenshot: true, ..Default::default() };
        let mut profiler = Profiler::default();
        let images = r.present_camera_only(&scene, (64, 48), camera, frame, &mut acquire, &mut profiler).unwrap();
        let shown = rgba(&images.unwrap().presented.expect("the screenshot"));
        for y in 0..48 {
            for x in 0..96 {
                let got = shown[y * 96 + x];
                let want = match x.checked_sub(16).filter(|&fx| fx < 64) {
                    Some(fx) => {
                        let i = 3 * (y * 64 + fx);
                        [rgb[i], rgb[i + 1], rgb[i + 2], 255]
                    }
                    None => [0, 0, 0, 255],
                };
                assert_eq!(got, want, "pixel ({x}, {y})");
            }
        }
        let passes: Vec<&str> =
            profiler.spans.iter().filter(|s| s.track == Track::Gpu).map(|s| s.name.as_str()).collect();
        assert!(!passes.iter().any(|p| p.contains("gbuffer") || p.contains("composite")), "{passes:?}");
    }
    drop(device);
    common::assert_no_validation_messages(&instance);
}

#[test]
fn a_window_frame_of_a_scene_reads_nothing_back_and_tone_maps_into_the_window() {
    let scene = common::default_scene(320, 180);
    let atlas = daylit::overlay::GlyphAtlas::new(14.0).unwrap();
    let overlay = atlas.layout(&["frame 12.0 ms".to_string()], (0, 0), (320, 180));
    let graph = compile_window_frame(&scene, (320, 180, vk::Format::B8G8R8A8_UNORM), &overlay);
    let scheduled: Vec<&str> = graph.scheduled.iter().map(|p| p.name.as_str()).collect();
    assert!(!graph.scheduled.iter().any(|p| p.effect == Effect::Readback), "{scheduled:?}");
    assert!(!graph.resources.iter().any(|r| r.name == "ldr"), "no intermediate 8-bit image");
    let window = graph.resources.iter().position(|r| r.name == "window").expect("the window's image");
    let touching: Vec<&str> = graph
        .scheduled
        .iter()
        .filter(|p| p.accesses.iter().any(|(r, _)| r.0 as usize == window))
        .map(|p| p.name.as_str())
        .collect();
    assert_eq!(touching, ["tonemap", "keep-frame", "overlay-text"], "drawn, kept, then the text over it");
    assert_eq!(scheduled.last(), Some(&"overlay-text"));
    assert!(graph.final_barriers.iter().any(|b| b.resource.0 as usize == window), "left ready to present");
}
