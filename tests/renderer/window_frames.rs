//! A scene's frames drawn into a window's image by the renderer (`GpuRenderer::present`, what
//! `daylit view` shows), on lavapipe under full validation, with an image the test makes and
//! semaphores it signals standing in for the swapchain's: the image equals `render`'s 8-bit
//! frame, a frame that changes nothing (or holds) copies the kept image back and renders
//! nothing, a changed one renders again; and the graph of such a frame reads nothing back.

#[path = "../common/mod.rs"]
mod common;

use ash::vk;
use daylit::gpu::memory::{Image, ImageDesc};
use daylit::graph::Effect;
use daylit::profile::{Profiler, Track};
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

#[test]
fn window_frames_show_what_render_renders_and_reuse_the_kept_image() {
    let mut scene = common::default_scene(160, 90);
    let (instance, device) = common::gpu();
    {
        let format = vk::Format::B8G8R8A8_UNORM;
        let usage = vk::ImageUsageFlags::COLOR_ATTACHMENT
            | vk::ImageUsageFlags::TRANSFER_SRC
            | vk::ImageUsageFlags::TRANSFER_DST;
        let image = Image::new(&device, "test-window", ImageDesc { width: 160, height: 90, format, usage }).unwrap();
        // SAFETY: plain object creation; destroyed below after the device is idle.
        let semaphore = || unsafe { device.raw.create_semaphore(&vk::SemaphoreCreateInfo::default(), None) }.unwrap();
        let (acquired, rendered) = ([semaphore(), semaphore()], semaphore());
        let target = |slot: usize| PresentTarget {
            image: image.raw,
            view: image.view,
            width: 160,
            height: 90,
            format,
            usage,
            acquired: acquired[slot],
            rendered,
        };
        let mut headless = GpuRenderer::new(device.clone(), &scene).unwrap();
        let mut r = GpuRenderer::new(device.clone(), &scene).unwrap();
        let mut last_signal = None;
        let mut frame = |r: &mut GpuRenderer, scene: &daylit::scene::Scene, refresh: WindowRefresh| {
            let mut profiler = Profiler::default();
            let mut slot_used = None;
            let mut acquire = |slot: usize| {
                hand_back(&device, last_signal, acquired[slot]);
                slot_used = Some(slot);
                Ok(Some(target(slot)))
            };
            let window = WindowFrame { screenshot: true, ..Default::default() };
            let shown = r.present(scene, window, refresh, &mut acquire, &mut profiler).unwrap().unwrap();
            assert!(slot_used.is_some());
            last_signal = Some(rendered);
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

        drop(r);
        drop(headless);
        device.wait_idle();
        // SAFETY: the device is idle; nothing uses them any more.
        unsafe {
            for s in acquired.into_iter().chain([rendered]) {
                device.raw.destroy_semaphore(s, None);
            }
        }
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
