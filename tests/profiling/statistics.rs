//! Pipeline statistics and memory per pass: right where they can be counted, nothing for a pass
//! that did not run, and GPU spans placed on the host's time line by calibrated timestamps.

#[path = "../common/mod.rs"]
mod common;

use std::collections::BTreeSet;

use daylit::profile::{GpuClock, Profiler, Track};
use daylit::renderer::GpuRenderer;

/// Invocations of a full-screen 8×8 compute pass: the image rounded up to whole workgroups.
fn full_screen(width: u32, height: u32) -> u64 {
    (width.div_ceil(8) * 8) as u64 * (height.div_ceil(8) * 8) as u64
}

#[test]
fn statistics_count_what_each_pass_did_and_skipped_passes_report_nothing() {
    let (instance, device) = common::gpu();
    assert!(device.info.profiling.pipeline_statistics, "lavapipe counts pipeline statistics");
    // 54 rows is not a multiple of the workgroup's 8: the count shows the rounding.
    let (w, h) = (96, 54);
    let scene = common::default_scene(w, h);
    let mut renderer = GpuRenderer::new(device.clone(), &scene).unwrap();
    let mut profiler = Profiler::default();
    renderer.reuse_unchanged_frames = false;
    renderer.render(&scene, &[], 2, &mut profiler).unwrap();
    let stats = profiler.median_statistics();

    for pass in ["ambient-light", "sun-shading"] {
        let s = stats.get(pass).unwrap_or_else(|| panic!("{pass} has statistics"));
        assert_eq!(s.compute_invocations, full_screen(w, h), "{pass}: {s:?}");
        assert_eq!((s.vertex_invocations, s.fragment_invocations), (0, 0), "{pass}: a compute pass draws nothing");
    }
    // The tone map is a full-screen triangle: three vertices, every pixel shaded (the driver
    // may add helper invocations along the clipped triangle's edges), no compute.
    let t = stats.get("tonemap").expect("tonemap has statistics");
    assert_eq!((t.vertex_invocations, t.compute_invocations), (3, 0), "{t:?}");
    let pixels = (w * h) as u64;
    assert!((pixels..=2 * pixels).contains(&t.fragment_invocations), "{t:?}");
    // The G-buffer draws every triangle of the scene once, indexed.
    let g = stats["gbuffer"];
    let indices = &scene.geometry.indices;
    assert_eq!(g.input_vertices, indices.len() as u64, "{g:?}");
    assert_eq!(g.input_primitives, (indices.len() / 3) as u64, "{g:?}");
    assert_eq!(g.clipping_invocations, (indices.len() / 3) as u64, "{g:?}");
    // The post-transform cache shades a vertex once per batch that uses it: at least every
    // distinct vertex once, at most once per index.
    let distinct = indices.iter().collect::<BTreeSet<_>>().len() as u64;
    assert!(
        (distinct..=indices.len() as u64).contains(&g.vertex_invocations),
        "vertex invocations {} outside [{distinct}, {}]",
        g.vertex_invocations,
        indices.len()
    );
    assert!(g.fragment_invocations > 0 && g.compute_invocations == 0, "{g:?}");

    // A pass the graph did not schedule has no statistics (and no GPU time).
    let graph = renderer.compile(&scene, &[]);
    assert!(!graph.skipped.is_empty(), "the default scene skips something");
    for p in &graph.skipped {
        assert!(!stats.contains_key(&p.name), "skipped {} reported statistics", p.name);
    }
    // A frame with nothing changed runs no pass, so it counts nothing.
    renderer.reuse_unchanged_frames = true;
    let before = profiler.statistics.len();
    renderer.render(&scene, &[], 1, &mut profiler).unwrap();
    assert_eq!(profiler.statistics.len(), before, "a reused frame counted something");
    assert!(profiler.reused.contains_key("gbuffer"), "the third frame reused the G-buffer");

    // Memory from the declarations: the tonemap reads the HDR image and writes the LDR one.
    let memory = profiler.last_memory().expect("memory of the frame");
    let tonemap = memory.pass("tonemap").unwrap();
    let pixels = (w * h) as u64;
    assert!(tonemap.read >= 16 * pixels && tonemap.written >= 4 * pixels, "{tonemap:?}");
    assert!(memory.peak >= memory.persistent_total && memory.peak_pass.is_some());

    // Calibrated timestamps: each frame's GPU passes start after its submission and end before
    // the host read its results.
    assert_eq!(profiler.gpu_clock, Some(GpuClock::Calibrated));
    for frame in 0..2 {
        let of_frame: Vec<_> = profiler.spans.iter().filter(|s| s.frame == frame).collect();
        let submit = of_frame.iter().find(|s| s.track == Track::Cpu && s.name == "submit");
        let submitted = submit.expect("a submission").start_ns;
        let gpu: Vec<_> = of_frame.iter().filter(|s| s.track == Track::Gpu).collect();
        let first = gpu.iter().map(|s| s.start_ns).min().expect("GPU spans");
        let last = gpu.iter().map(|s| s.start_ns + s.duration_ns).max().unwrap();
        assert!(first + 1_000_000 >= submitted, "frame {frame}: GPU starts {first} ns, submitted at {submitted}");
        assert!(last <= profiler.now_ns(), "frame {frame}: GPU ends in the future");
    }
    drop(renderer);
    drop(device);
    common::assert_no_validation_messages(&instance);
}
