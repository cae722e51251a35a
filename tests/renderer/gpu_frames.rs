//! The GPU renderer on lavapipe under full validation: several frames in flight, per-pass
//! timestamps, the sun below the horizon, and staging transfers.

#[path = "../common/mod.rs"]
mod common;

use ash::vk;
use daylit::gpu::memory::{Buffer, BufferDesc};
use daylit::profile::{Profiler, Track};
use daylit::renderer::GpuRenderer;
use daylit::scene::Aov;
use daylit::sun::SunPosition;
use gpu_allocator::MemoryLocation;

#[test]
fn frames_in_flight_time_every_scheduled_pass_without_validation_messages() {
    let scene = common::default_scene(160, 90);
    let (instance, device) = common::gpu();
    let mut profiler = Profiler::default();
    {
        let mut r = GpuRenderer::new(device, &scene).unwrap();
        // Four frames that all run (none served whole from the one before).
        r.reuse_unchanged_frames = false;
        let compiled = r.compile(&scene, &[Aov::Depth]);
        let scheduled: Vec<String> = compiled.scheduled.iter().map(|p| p.name.clone()).collect();
        let frame = r.render(&scene, &[Aov::Depth], 4, &mut profiler).unwrap();
        assert!(frame.find_non_finite().is_none());
        // What the first frame computed and later frames keep (the sky's LUT and SH, the sky
        // unchanged) runs once; everything else once per frame.
        let later = r.compile(&scene, &[Aov::Depth]);
        let kept: Vec<String> = later.reused.iter().map(|p| p.name.clone()).collect();
        assert!(kept.contains(&"sky-sh".to_string()) && kept.contains(&"sky-lut".to_string()), "{kept:?}");
        for name in &scheduled {
            let spans: Vec<_> = profiler.spans.iter().filter(|s| s.track == Track::Gpu && &s.name == name).collect();
            let runs = if kept.contains(name) { 1 } else { 4 };
            assert_eq!(spans.len(), runs, "pass {name} timed once per frame it ran");
            assert!(spans.iter().all(|s| s.duration_ns > 0), "pass {name} has a non-zero GPU time");
        }
        // Unrequested AOV readbacks are culled, so never timed.
        assert!(!profiler.spans.iter().any(|s| s.name == "readback-normal"));
    }
    common::assert_no_validation_messages(&instance);
}

#[test]
fn pipelines_are_made_once_per_shader_and_variant_when_a_pass_first_asks() {
    let mut scene = common::default_scene(64, 36);
    scene.file.shadows.technique = daylit::scene::ShadowTechnique::Vsm;
    let (instance, device) = common::gpu();
    {
        let mut r = GpuRenderer::new(device, &scene).unwrap();
        assert!(r.pipelines().is_empty(), "nothing is made before a pass asks");
        r.reuse_unchanged_frames = false;
        r.render(&scene, &[], 1, &mut Profiler::default()).unwrap();
        let first = r.pipelines().len();
        // The same passes again: every pipeline comes from the cache.
        r.render(&scene, &[], 2, &mut Profiler::default()).unwrap();
        assert_eq!(r.pipelines().len(), first);
        // Moments in half floats: the fp16 variants of the moment, blur and lookup shaders
        // are other pipelines; nothing else is new.
        let mut half = scene.clone();
        half.file.shadows.moment_format = daylit::scene::shadow_settings::MomentFormat::Fp16;
        r.render(&half, &[], 1, &mut Profiler::default()).unwrap();
        assert_eq!(r.pipelines().len(), first + 3);
        // Back to fp32: nothing is made again.
        r.render(&scene, &[], 1, &mut Profiler::default()).unwrap();
        assert_eq!(r.pipelines().len(), first + 3);
    }
    common::assert_no_validation_messages(&instance);
}

#[test]
fn sun_below_horizon_skips_sun_shading_and_says_why() {
    let mut scene = common::default_scene(96, 54);
    scene.set_sun(SunPosition::from_elevation_azimuth(-4.2, 80.0));
    let explained = daylit::graph::explain(&daylit::renderer::compile_for_explain(&scene, &[]));
    assert!(explained.contains("skipped   sun-shading"), "{explained}");
    assert!(explained.contains("sun 4.2 deg below the horizon"), "{explained}");

    // The frame still renders: ambient only, so darker than with the sun up.
    let (instance, device) = common::gpu();
    let (night, day) = {
        let mut r = GpuRenderer::new(device, &scene).unwrap();
        let night = r.render(&scene, &[], 1, &mut Profiler::default()).unwrap();
        let mut day_scene = scene.clone();
        day_scene.set_sun(SunPosition::from_elevation_azimuth(45.0, 80.0));
        let day = r.render(&day_scene, &[], 1, &mut Profiler::default()).unwrap();
        (night, day)
    };
    common::assert_no_validation_messages(&instance);
    let sum = |f: &daylit::renderer::frame::images::FrameImages| f.hdr.iter().map(|p| p[0] + p[1] + p[2]).sum::<f32>();
    assert!(sum(&night) < 0.8 * sum(&day), "night {} day {}", sum(&night), sum(&day));
    assert!(night.find_non_finite().is_none());
}

#[test]
fn staging_upload_and_readback_round_trip_through_device_local_memory() {
    let (instance, device) = common::gpu();
    {
        let data: Vec<u32> = (0..1024u32).map(|i| i.wrapping_mul(2654435761)).collect();
        let gpu_only =
            Buffer::with_data(&device, "test data", vk::BufferUsageFlags::TRANSFER_SRC, bytemuck::cast_slice(&data))
                .unwrap();
        let host = Buffer::new(
            &device,
            "test readback",
            BufferDesc { size: 4096, usage: vk::BufferUsageFlags::TRANSFER_DST, location: MemoryLocation::GpuToCpu },
        )
        .unwrap();
        daylit::gpu::commands::one_time_submit(&device, |cmd| unsafe {
            device.raw.cmd_copy_buffer(cmd, gpu_only.raw, host.raw, &[vk::BufferCopy::default().size(4096)]);
            let to_host = vk::MemoryBarrier2::default()
                .src_stage_mask(vk::PipelineStageFlags2::COPY)
                .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
                .dst_stage_mask(vk::PipelineStageFlags2::HOST)
                .dst_access_mask(vk::AccessFlags2::HOST_READ);
            daylit::gpu::commands::pipeline_barrier(&device, cmd, &[], &[], &[to_host]);
        })
        .unwrap();
        let back: Vec<u32> = bytemuck::pod_collect_to_vec(host.mapped().unwrap());
        assert_eq!(back, data);
    }
    common::assert_no_validation_messages(&instance);
}

#[test]
fn timestamp_limits_are_checked_and_usable() {
    let (_instance, device) = common::gpu();
    let info = &device.info;
    assert!(info.timestamp_period_ns > 0.0);
    assert!(info.timestamp_valid_bits >= 36, "valid bits {}", info.timestamp_valid_bits);
    assert!(info.usable(), "missing {:?}", info.missing());
}

#[test]
fn transient_images_no_longer_asked_for_are_released() {
    let scene = common::default_scene(64, 36);
    let mut night = scene.clone();
    night.set_sun(SunPosition::from_elevation_azimuth(-10.0, 80.0));
    let (instance, device) = common::gpu();
    {
        let mut r = GpuRenderer::new(device, &scene).unwrap();
        r.reuse_unchanged_frames = false;
        // Four frames: both contexts hold the images of a daytime frame.
        r.render(&scene, &[], 4, &mut Profiler::default()).unwrap();
        let by_day = r.transient_images();
        r.render(&night, &[], 4, &mut Profiler::default()).unwrap();
        let at_night = r.transient_images();
        // At night no sun shading runs, so nothing asks for the visibility image.
        assert!(at_night < by_day, "{at_night} vs {by_day}");
    }
    common::assert_no_validation_messages(&instance);
}

#[test]
fn upload_buffers_make_a_ring_kept_from_frame_to_frame() {
    let scene = common::default_scene(64, 36);
    let (instance, device) = common::gpu();
    {
        let mut r = GpuRenderer::new(device, &scene).unwrap();
        r.reuse_unchanged_frames = false;
        r.render(&scene, &[], 2, &mut Profiler::default()).unwrap();
        let mut first = r.upload_buffers();
        assert!(!first.is_empty(), "a frame uploads its parameters");
        // Four more frames, each context's buffers rewritten twice: the same buffers.
        r.render(&scene, &[], 4, &mut Profiler::default()).unwrap();
        let mut later = r.upload_buffers();
        first.sort();
        later.sort();
        assert_eq!(first, later, "the upload buffers are kept, not made per frame");
    }
    common::assert_no_validation_messages(&instance);
}

#[test]
fn sun_disc_has_the_solar_model_angular_size_on_both_backends() {
    use daylit::camera::Camera;
    use daylit::scene::description::CameraDesc;
    let mut scene = common::default_scene(200, 200);
    scene.set_sun(SunPosition::from_elevation_azimuth(40.0, 135.0));
    // A 2-degree field of view centred on the sun, far from every object.
    let d = daylit::sun::enu_to_scene(scene.lighting.sun.enu(), 0.0);
    let pos = glam::DVec3::new(0.0, 1.7, 90.0);
    let target = pos + d * 100.0;
    let desc = CameraDesc {
        position: pos.to_array(),
        target: target.to_array(),
        vfov_deg: 2.0,
        intrinsics: None,
        near_m: Some(0.05),
        gltf_camera: None,
    };
    scene.camera = Camera::from_desc(&desc, 200, 200).unwrap();
    let (instance, device) = common::gpu();
    let gpu = {
        let mut r = GpuRenderer::new(device, &scene).unwrap();
        r.render(&scene, &[], 1, &mut Profiler::default()).unwrap()
    };
    common::assert_no_validation_messages(&instance);
    let cpu = daylit::cpu::CpuRenderer::new(&scene).render(&scene, &[], &mut Profiler::default());
    // Disc pixels are orders of magnitude brighter than the sky around them.
    let sky = gpu.hdr[0][1];
    let disc = |f: &daylit::renderer::frame::images::FrameImages| f.hdr.iter().filter(|p| p[1] > 100.0 * sky).count();
    let pixel_deg = 2.0 / 200.0;
    let expect = std::f64::consts::PI * (daylit::sky::hosek::SUN_ANGULAR_RADIUS_DEG / pixel_deg).powi(2);
    for (name, n) in [("gpu", disc(&gpu)), ("cpu", disc(&cpu))] {
        // Pixel-centre sampling of a ~1700-pixel disc: within 3%.
        assert!((n as f64 - expect).abs() < 0.03 * expect, "{name}: {n} disc pixels, expected {expect:.0}");
    }
}

fn spans(profiler: &Profiler, name: &str) -> usize {
    profiler.spans.iter().filter(|s| s.track == Track::Gpu && s.name == name).count()
}

#[test]
fn frames_with_nothing_changed_run_no_pass_and_show_the_same_image() {
    let scene = common::default_scene(96, 54);
    let aovs = [Aov::Depth];
    let (instance, device) = common::gpu();
    {
        let mut r = GpuRenderer::new(device.clone(), &scene).unwrap();
        let mut profiler = Profiler::default();
        let frame = r.render(&scene, &aovs, 10, &mut profiler).unwrap();
        // Frame 0 runs; frames 1..9 run no pass at all, sky and lighting included.
        assert!(profiler.spans.iter().filter(|s| s.track == Track::Gpu).all(|s| s.frame == 0));
        for pass in ["sky-background", "sky-sh", "ambient-light", "sun-shading", "gbuffer", "tonemap"] {
            assert_eq!(spans(&profiler, pass), 1, "{pass}");
            assert_eq!(profiler.reused.get(pass), Some(&9), "{pass} reused by frames 1..9");
        }
        let next = r.compile(&scene, &aovs);
        assert!(next.scheduled.is_empty(), "{:?}", next.scheduled.iter().map(|p| &p.name).collect::<Vec<_>>());
        let text = daylit::graph::explain(&next);
        assert!(text.contains("reused    sky-sh") && text.contains("nothing changed since frame 0"), "{text}");
        // The same image as a renderer that recomputes every frame.
        let mut fresh = GpuRenderer::new(device, &scene).unwrap();
        fresh.reuse_unchanged_frames = false;
        let recomputed = fresh.render(&scene, &aovs, 10, &mut Profiler::default()).unwrap();
        assert!(frame.hdr == recomputed.hdr && frame.ldr == recomputed.ldr && frame.aovs == recomputed.aovs);
    }
    common::assert_no_validation_messages(&instance);
}

#[test]
fn a_moving_camera_under_a_fixed_sky_projects_the_sky_once() {
    let base = common::default_scene(96, 54);
    let aovs = [Aov::Depth];
    let (instance, device) = common::gpu();
    {
        let mut r = GpuRenderer::new(device.clone(), &base).unwrap();
        let mut profiler = Profiler::default();
        for k in 0..10 {
            let mut scene = base.clone();
            let mut desc = scene.file.camera.clone();
            desc.position[0] += 0.7 * k as f64;
            desc.position[2] -= 0.3 * k as f64;
            scene.camera = daylit::camera::Camera::from_desc(&desc, 96, 54).unwrap();
            profiler.frame = k;
            let frame = r.render(&scene, &aovs, 1, &mut profiler).unwrap();
            if k == 9 {
                let text = daylit::graph::explain(&r.compile(&scene, &aovs));
                // The camera did not move since the last frame, so all is reused now; the sky's
                // own passes say since when the sky has not changed.
                assert!(text.contains("sky unchanged since frame 0"), "{text}");
            }
            // Each frame matches a renderer that computes everything afresh.
            let fresh =
                GpuRenderer::new(device.clone(), &scene).unwrap().render(&scene, &aovs, 1, &mut Profiler::default());
            let fresh = fresh.unwrap();
            assert!(frame.hdr == fresh.hdr && frame.ldr == fresh.ldr, "frame {k} differs from a fresh render");
        }
        assert_eq!(spans(&profiler, "sky-sh"), 1, "the sky's SH is projected once");
        assert_eq!(spans(&profiler, "sky-lut"), 1, "the sky's LUT is built once");
        assert_eq!(spans(&profiler, "sky-background"), 10, "the background follows the camera");
        assert_eq!(profiler.reused.get("sky-sh"), Some(&9));
    }
    common::assert_no_validation_messages(&instance);
}
