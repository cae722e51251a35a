use ash::vk;

use crate::graph::*;

fn rgba(g: &mut GraphBuilder<()>, name: &str) -> ResourceId {
    g.image(name, 8, 8, vk::Format::R32G32B32A32_SFLOAT)
}

/// gbuffer -> shade -> tonemap -> readback, plus a shadow pass and an AOV pass.
fn frame() -> (GraphBuilder<()>, ResourceId, ResourceId) {
    let mut g = GraphBuilder::<()>::default();
    let normal = rgba(&mut g, "normal");
    let shadow = rgba(&mut g, "visibility");
    let hdr = rgba(&mut g, "hdr");
    let ldr = rgba(&mut g, "ldr");
    let out = g.import_buffer("ldr-host", 256);
    let aov_out = g.import_buffer("normal-host", 256);
    g.pass("gbuffer", Effect::Surfaces).writes(normal, Access::ColorAttachmentWrite);
    g.pass("shadow-map", Effect::Shadows).reads(normal, Access::ComputeRead).writes(shadow, Access::ComputeWrite);
    g.pass("sun-shading", Effect::SunShading)
        .reads(normal, Access::ComputeRead)
        .reads(shadow, Access::ComputeRead)
        .writes(hdr, Access::ComputeWrite);
    g.pass("tonemap", Effect::Composition).reads(hdr, Access::ComputeRead).writes(ldr, Access::ComputeWrite);
    g.pass("readback-ldr", Effect::Readback).reads(ldr, Access::TransferRead).writes(out, Access::TransferWrite);
    g.pass("readback-normal", Effect::Readback)
        .reads(normal, Access::TransferRead)
        .writes(aov_out, Access::TransferWrite);
    (g, out, aov_out)
}

#[test]
fn pass_whose_output_nobody_requested_is_skipped_with_reason() {
    let (mut g, out, _) = frame();
    g.request(out);
    let c = g.compile(&EffectPolicy::default());
    assert!(c.is_scheduled("tonemap"));
    let reason = c.skip_reason("readback-normal").expect("AOV readback culled");
    assert!(reason.contains("normal-host"), "{reason}");
}

#[test]
fn requesting_an_aov_schedules_its_readback() {
    let (mut g, out, aov) = frame();
    g.request(out);
    g.request(aov);
    let c = g.compile(&EffectPolicy::default());
    assert!(c.is_scheduled("readback-normal"));
}

#[test]
fn disabled_effect_skips_pass_and_everything_that_needs_it() {
    let (mut g, out, _) = frame();
    g.request(out);
    let mut policy = EffectPolicy::default();
    policy.disable(Effect::Shadows, "sun 4.2 deg below the horizon");
    let c = g.compile(&policy);
    assert_eq!(c.skip_reason("shadow-map"), Some("sun 4.2 deg below the horizon"));
    // sun-shading reads the visibility nobody produced now; it cannot run, nor can tonemap.
    assert!(c.skip_reason("sun-shading").unwrap().contains("visibility"));
    assert!(!c.is_scheduled("tonemap"));
    assert!(explain(&c).contains("skipped   shadow-map"));
}

#[test]
fn read_after_write_gets_one_barrier_and_second_reader_none() {
    let mut g = GraphBuilder::<()>::default();
    let a = rgba(&mut g, "a");
    let b = rgba(&mut g, "b");
    let c = rgba(&mut g, "c");
    g.pass("write", Effect::Surfaces).writes(a, Access::ComputeWrite);
    g.pass("read1", Effect::SunShading).reads(a, Access::ComputeRead).writes(b, Access::ComputeWrite);
    g.pass("read2", Effect::SunShading)
        .reads(a, Access::ComputeRead)
        .reads(b, Access::ComputeRead)
        .writes(c, Access::ComputeWrite);
    g.request(c);
    let cg = g.compile(&EffectPolicy::default());
    let first = &cg.scheduled[1].barriers;
    let on_a: Vec<_> = first.iter().filter(|b| b.resource == a).collect();
    assert_eq!(on_a.len(), 1);
    assert_eq!(on_a[0].src_access, vk::AccessFlags2::SHADER_STORAGE_WRITE);
    assert_eq!(on_a[0].dst_access, vk::AccessFlags2::SHADER_STORAGE_READ);
    assert_eq!(on_a[0].old_layout, vk::ImageLayout::GENERAL);
    let second = &cg.scheduled[2].barriers;
    assert!(second.iter().all(|b| b.resource != a), "a is already visible to compute reads: {second:?}");
    let on_b = second.iter().find(|x| x.resource == b).expect("b was written by read1, so read2 waits for it");
    assert_eq!(on_b.src_access, vk::AccessFlags2::SHADER_STORAGE_WRITE);
}

#[test]
fn attachment_then_compute_read_transitions_layout() {
    let mut g = GraphBuilder::<()>::default();
    let a = rgba(&mut g, "a");
    let b = rgba(&mut g, "b");
    g.pass("raster", Effect::Surfaces).writes(a, Access::ColorAttachmentWrite);
    g.pass("compute", Effect::SunShading).reads(a, Access::ComputeRead).writes(b, Access::ComputeWrite);
    g.request(b);
    let cg = g.compile(&EffectPolicy::default());
    let first = cg.scheduled[0].barriers[0];
    assert_eq!(
        (first.old_layout, first.new_layout),
        (vk::ImageLayout::UNDEFINED, vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
    );
    let t = cg.scheduled[1].barriers.iter().find(|x| x.resource == a).unwrap();
    assert_eq!(t.old_layout, vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL);
    assert_eq!(t.new_layout, vk::ImageLayout::GENERAL);
    assert_eq!(t.src_stage, vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT);
    assert_eq!(t.dst_stage, vk::PipelineStageFlags2::COMPUTE_SHADER);
    assert!(cg.image_usage[&a].contains(vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::STORAGE));
}

#[test]
fn write_after_read_waits_for_the_reader() {
    let mut g = GraphBuilder::<()>::default();
    let a = rgba(&mut g, "a");
    let b = rgba(&mut g, "b");
    g.pass("w1", Effect::Surfaces).writes(a, Access::ComputeWrite);
    g.pass("r", Effect::Sky).reads(a, Access::ComputeRead).writes(b, Access::ComputeWrite);
    g.pass("w2", Effect::SunShading).reads(b, Access::ComputeRead).writes(a, Access::ComputeReadWrite);
    g.request(a);
    let cg = g.compile(&EffectPolicy::default());
    let war = cg.scheduled[2].barriers.iter().find(|x| x.resource == a).unwrap();
    assert!(war.src_stage.contains(vk::PipelineStageFlags2::COMPUTE_SHADER));
    assert!(war.dst_access.contains(vk::AccessFlags2::SHADER_STORAGE_WRITE));
}

#[test]
fn overwritten_result_makes_earlier_writer_dead() {
    let mut g = GraphBuilder::<()>::default();
    let a = rgba(&mut g, "a");
    g.pass("first", Effect::Surfaces).writes(a, Access::ComputeWrite);
    g.pass("second", Effect::Sky).writes(a, Access::ComputeWrite);
    g.request(a);
    let cg = g.compile(&EffectPolicy::default());
    assert!(cg.skip_reason("first").is_some());
    assert!(cg.is_scheduled("second"));
    // A first write needs only the layout transition from UNDEFINED.
    assert_eq!(cg.scheduled[0].barriers[0].src_stage, vk::PipelineStageFlags2::NONE);
}

#[test]
fn read_after_accumulating_write_needs_a_barrier() {
    // An accumulation pass reads the old value and writes a new one; a later reader must wait.
    let mut g = GraphBuilder::<()>::default();
    let hdr = rgba(&mut g, "hdr");
    let ldr = rgba(&mut g, "ldr");
    g.pass("init", Effect::Sky).writes(hdr, Access::ComputeWrite);
    g.pass("accumulate", Effect::SunShading).writes(hdr, Access::ComputeReadWrite);
    g.pass("tonemap", Effect::Composition).reads(hdr, Access::ComputeRead).writes(ldr, Access::ComputeWrite);
    g.request(ldr);
    let cg = g.compile(&EffectPolicy::default());
    let b = cg.scheduled[2].barriers.iter().find(|b| b.resource == hdr).expect("barrier on hdr before tonemap");
    assert!(b.src_access.contains(vk::AccessFlags2::SHADER_STORAGE_WRITE));
}

#[test]
fn reused_pass_is_not_run_and_its_readers_read_the_imported_result() {
    let mut g = GraphBuilder::<()>::default();
    let kept = g.import_buffer("kept", 64);
    let out = g.buffer("out", 64);
    g.pass("precompute", Effect::SkyLight).writes(kept, Access::ComputeWrite).reused("unchanged since frame 0");
    g.pass("use", Effect::SkyLight).reads(kept, Access::ComputeRead).writes(out, Access::ComputeWrite);
    g.request(out);
    let c = g.compile(&EffectPolicy::default());
    assert!(!c.is_scheduled("precompute") && c.is_scheduled("use"));
    assert_eq!(c.reused.len(), 1);
    assert!(c.skipped.is_empty());
    assert!(explain::explain(&c).contains("reused    precompute"));
}

#[test]
fn memory_per_pass_counts_declared_bytes_and_lifetimes() {
    let (mut g, out, _) = frame();
    g.request(out);
    let c = g.compile(&EffectPolicy::default());
    let m = c.memory();
    let image = 8 * 8 * 16;
    // gbuffer writes normal only; normal lives until sun-shading (readback-normal is culled).
    let gbuffer = m.pass("gbuffer").unwrap();
    assert_eq!((gbuffer.read, gbuffer.written), (0, image));
    assert_eq!(gbuffer.transient_alive, image);
    let shading = m.pass("sun-shading").unwrap();
    assert_eq!((shading.read, shading.written), (2 * image, image));
    // normal, visibility and hdr alive; ldr not yet.
    assert_eq!(shading.transient_alive, 3 * image);
    let tonemap = m.pass("tonemap").unwrap();
    assert_eq!(tonemap.transient_alive, 2 * image, "normal and visibility are dead by then");
    assert_eq!(m.transient_total, 4 * image);
    // Only the requested host buffer is used: the culled AOV readback's is not.
    assert_eq!(m.persistent_total, 256);
    assert_eq!(m.peak, 3 * image + 256);
    assert_eq!(m.peak_pass.as_deref(), Some("sun-shading"));
    assert!(m.pass("readback-normal").is_none());
    assert!(explain(&c).contains("memory: reads 2.0 KiB, writes 1.0 KiB, transient alive 3.0 KiB"), "{}", explain(&c));
}

#[test]
fn a_presented_image_waits_for_its_acquisition_and_ends_ready_to_present() {
    let mut g = GraphBuilder::<()>::default();
    let hdr = rgba(&mut g, "hdr");
    let swapchain = g.present_image("swapchain", 8, 8, vk::Format::B8G8R8A8_UNORM);
    g.pass("shade", Effect::SunShading).writes(hdr, Access::ComputeWrite);
    g.pass("compose", Effect::Composition)
        .reads(hdr, Access::FragmentStorageRead)
        .writes(swapchain, Access::ColorAttachmentWrite);
    g.pass("overlay", Effect::Composition).writes(swapchain, Access::ColorAttachmentBlend);
    let c = g.compile(&EffectPolicy::default());
    assert!(c.is_scheduled("overlay") && c.is_scheduled("shade"), "the presented image is requested");
    let output = vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT;
    assert_eq!(c.present_wait_stage, Some(output));
    let first = c.scheduled[1].barriers.iter().find(|b| b.resource == swapchain).expect("a first transition");
    // The transition's first scope is the stage the acquire semaphore is waited at, so it
    // cannot run before the image is acquired.
    assert_eq!((first.src_stage, first.old_layout), (output, vk::ImageLayout::UNDEFINED));
    let blend = c.scheduled[2].barriers.iter().find(|b| b.resource == swapchain).expect("text over the write");
    assert!(blend.src_access.contains(vk::AccessFlags2::COLOR_ATTACHMENT_WRITE));
    assert!(blend.dst_access.contains(vk::AccessFlags2::COLOR_ATTACHMENT_READ));
    assert_eq!(c.final_barriers.len(), 1);
    let last = c.final_barriers[0];
    assert_eq!(
        (last.resource, last.old_layout, last.new_layout),
        (swapchain, vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL, vk::ImageLayout::PRESENT_SRC_KHR)
    );
    assert!(last.src_access.contains(vk::AccessFlags2::COLOR_ATTACHMENT_WRITE));
    assert_eq!(c.memory().transient_total, 8 * 8 * 16, "the window's image is not the frame's to allocate");
}

#[test]
fn a_frame_without_a_presented_image_has_no_final_barriers() {
    let (mut g, out, _) = frame();
    g.request(out);
    let c = g.compile(&EffectPolicy::default());
    assert!(c.final_barriers.is_empty() && c.present_wait_stage.is_none());
}
