//! The GPU's sun-hours visibility against its CPU twin on the default scene: every element
//! side, ground cell, pixel and probe, over 21 March and over a week in June, under full
//! validation. Both traverse the same BVH with the same rule, so their answers agree ray for
//! ray save where a ray grazes an edge; a receiver's hours may then differ by the refinement
//! at each of its crossings.

#[path = "../common/mod.rs"]
mod common;

use daylit::renderer::sky_light::twin::sky_geometry;
use daylit::renderer::sun_hours::twin::plan::{PlanOverrides, StudyPlan};
use daylit::renderer::sun_hours::twin::receivers::{ground_map, StudyReceivers, Wanted};
use daylit::renderer::sun_hours::twin::study::{self, Exposure};
use daylit::renderer::sun_hours::twin::CpuSunVisibility;
use daylit::renderer::sun_hours::GpuSunVisibility;
use daylit::renderer::GpuRenderer;
use daylit::scene::sun_hours_settings::{GroundMapDesc, ProbeDesc};

fn compare(from: &str, to: &str, step: &str) {
    let scene = common::default_scene(48, 27);
    let o = PlanOverrides {
        from: Some(from.into()),
        to: Some(to.into()),
        step: Some(step.into()),
        refine: Some(1.0),
        shadows: None,
    };
    let plan = StudyPlan::new(&scene, &o).unwrap();
    let probes: Vec<ProbeDesc> = [[-9.0, 0.0, 1.0], [8.0, 0.0, 1.0], [-7.5, 0.0, 8.0], [7.0, 0.0, 6.0]]
        .iter()
        .enumerate()
        .map(|(k, p)| ProbeDesc { name: format!("p{k}"), position: *p, normal: None })
        .collect();
    let ground = GroundMapDesc { cells: Some(48), ..Default::default() };
    let receivers = StudyReceivers::build(&scene, &probes, ground_map(&scene, &ground, &[]), Wanted::default());
    let clock = plan.clock().unwrap();
    let sky = sky_geometry(&scene);
    let mut cpu = CpuSunVisibility { bvh: &sky.bvh, receivers: &receivers.receivers };
    let (twin, twin_stats) = match study::run(&plan.interval, &clock, &mut cpu, &mut |_, _| {}) {
        Ok(out) => out,
        Err(never) => match never {},
    };
    let (instance, device) = common::gpu();
    let (gpu, gpu_stats, passes) = {
        let mut renderer = GpuRenderer::new(device, &scene).unwrap();
        let mut vis = GpuSunVisibility::new(&mut renderer, &scene, &receivers.receivers).unwrap();
        let (gpu, stats) = study::run(&plan.interval, &clock, &mut vis, &mut |_, _| {}).unwrap();
        let passes: Vec<String> = vis.profiler.spans.iter().map(|s| s.name.clone()).collect();
        (gpu, stats, passes)
    };
    common::assert_no_validation_messages(&instance);
    assert!(passes.iter().any(|p| p == "sun-visibility") && passes.iter().any(|p| p == "sun-visibility-queries"));
    assert_eq!(gpu.len(), twin.len());
    let (mut worst, mut differing, mut crossings) = (0.0f64, 0usize, 0u64);
    let check = |k: usize, g: &Exposure, c: &Exposure| {
        assert!(g.seconds.is_finite() && g.seconds >= 0.0);
        let d = (g.seconds - c.seconds).abs();
        // Each crossing is found to the refinement by both; they agree to it.
        let allowance = 1.0 * g.crossings.max(c.crossings).max(1) as f64 + 1e-6;
        assert!(d <= allowance, "receiver {k}: GPU {g:?} against twin {c:?}");
        d
    };
    for (k, (g, c)) in gpu.iter().zip(&twin).enumerate() {
        let d = check(k, g, c);
        worst = worst.max(d);
        differing += (d > 1e-6) as usize;
        crossings += c.crossings as u64;
    }
    for k in receivers.probes.clone() {
        assert_eq!(gpu[k].crossings, twin[k].crossings, "probe {k}");
    }
    eprintln!(
        "{from}..{to} at {step}: {} receivers ({} element sides, {} ground cells, {} pixels), {crossings} crossings; \
         {differing} differ, by {worst:.3} s at most; GPU {:.2} s + {:.2} s, twin {:.2} s + {:.2} s",
        gpu.len(),
        receivers.elements.len(),
        receivers.ground.len(),
        receivers.pixels.receiver.iter().flatten().count(),
        gpu_stats.grid_seconds,
        gpu_stats.refine_seconds,
        twin_stats.grid_seconds,
        twin_stats.refine_seconds
    );
    assert!(crossings > 1000, "the study must have shadows to find: {crossings}");
    assert!((differing as f64) < 1e-3 * gpu.len() as f64, "{differing} of {} receivers differ", gpu.len());
}

#[test]
fn gpu_and_twin_agree_on_every_receiver_over_the_march_equinox() {
    compare("2011-03-21", "2011-03-21", "10min");
}

#[test]
fn gpu_and_twin_agree_on_every_receiver_over_a_week_in_june() {
    compare("2011-06-18", "2011-06-24", "1h");
}
