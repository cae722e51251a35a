//! Radiosity beyond one still frame: caster culling's masks against their CPU twins, the
//! solve spread over frames and reused once converged, a warm restart after the sun moves,
//! and dispatches spread over y. Every GPU run is under validation with zero messages.

#[path = "../common/mod.rs"]
mod common;

use daylit::cpu::CpuRenderer;
use daylit::profile::Profiler;
use daylit::renderer::frame::compute_pass;
use daylit::renderer::sky_light::radiosity::culling::twin::{CullingCounts, RECEIVER, SENDER};
use daylit::renderer::GpuRenderer;
use daylit::scene::description::{CullingMask, SkyLightMode};
use daylit::scene::Aov;

use common::sky_light_scene as default_scene;

/// Mean relative difference of HDR luminance over the pixels that see a surface.
use common::images::relative_error as relative_difference;

fn count(flags: &[u32], bit: u32) -> usize {
    flags.iter().filter(|&&f| f & bit != 0).count()
}

#[test]
fn culling_masks_agree_with_their_twins_nest_and_cull() {
    let (instance, device) = common::gpu();
    let aovs = [Aov::Depth, Aov::Indirect];
    let mut cpu_flags = Vec::new();
    for mask in CullingMask::ALL {
        let mut scene = default_scene(96, 54, SkyLightMode::RadiosityCulled);
        scene.file.sky_light.mask = mask;
        let gpu = {
            let mut r = GpuRenderer::new(device.clone(), &scene).unwrap();
            r.captures.culling_flags = true;
            r.render(&scene, &aovs, 1, &mut Profiler::default()).unwrap()
        };
        let cpu = CpuRenderer::new(&scene).render(&scene, &aovs, &mut Profiler::default());
        assert!(gpu.find_non_finite().is_none() && cpu.find_non_finite().is_none());
        let (g, c) = (gpu.culling_flags.clone().unwrap(), cpu.culling_flags.clone().unwrap());
        let differ = g.iter().zip(&c).filter(|(a, b)| a != b).count();
        let counts = gpu.radiosity.as_ref().unwrap().culling.unwrap();
        assert_eq!(counts, CullingCounts::of(&g), "the compaction counts what the flags say");
        eprintln!(
            "{}: GPU receivers {} senders {} gathered {} of {} sides ({:.1}% culled); CPU gathered {}; {differ} sides differ",
            mask.name(),
            counts.receivers,
            counts.senders,
            counts.gathered,
            counts.sides,
            100.0 * counts.culled_fraction(),
            CullingCounts::of(&c).gathered
        );
        // The bounds masks test the same f32 planes and boxes on both (a side may flip where
        // the GPU fuses a multiply-add at a plane); the fragment masks see the G-buffer's
        // rasterised pixels on the GPU and the ray-cast ones on the CPU, which differ along
        // silhouettes: a few cells there.
        let allowed = match mask {
            CullingMask::Bv | CullingMask::Geometry => g.len() / 10_000,
            CullingMask::Fragment | CullingMask::Cafrag => g.len() / 100,
        };
        assert!(differ <= allowed.max(4), "{}: {differ} of {} sides differ", mask.name(), g.len());
        // Every object of the default scene is in view, so the bounding-volume mask keeps
        // everything; the others cull the sides the camera cannot see and what cannot light
        // them.
        if mask != CullingMask::Bv {
            assert!(counts.culled_fraction() > 0.1, "{}: culls {:.3}", mask.name(), counts.culled_fraction());
        }
        // The culled solve stays close to the full one (it only leaves out bounce through the
        // culled sides' own bounce), and the GPU to its twin.
        let d = relative_difference(&gpu, &cpu);
        assert!(d < 3e-3, "{}: GPU against CPU {d}", mask.name());
        cpu_flags.push(c);
    }
    common::assert_no_validation_messages(&instance);
    // Tighter masks keep fewer receivers and gather fewer sides; every fragment receiver is a
    // geometry receiver, every geometry receiver a bv one.
    for w in cpu_flags.windows(2).take(2) {
        assert!(w[1].iter().zip(&w[0]).all(|(t, l)| t & RECEIVER == 0 || l & RECEIVER != 0));
    }
    let gathered: Vec<usize> = cpu_flags.iter().map(|f| f.iter().filter(|&&x| x != 0).count()).collect();
    assert!(gathered.windows(2).all(|w| w[1] <= w[0]), "gathered by mask {gathered:?}");
    assert!(count(&cpu_flags[3], SENDER) < count(&cpu_flags[2], SENDER), "cafrag refines the fragment mask's senders");
}

#[test]
fn the_solve_spreads_over_frames_is_reused_once_converged_and_restarts_warm() {
    let (instance, device) = common::gpu();
    let aovs = [Aov::Depth, Aov::Indirect];
    let mut scene = default_scene(64, 36, SkyLightMode::Radiosity);
    scene.file.sky_light.iterations_per_frame = 2;
    let still =
        GpuRenderer::new(device.clone(), &scene).unwrap().render(&scene, &aovs, 1, &mut Profiler::default()).unwrap();
    let still_iterations = still.radiosity.as_ref().unwrap().residuals.len();
    let mut r = GpuRenderer::new(device.clone(), &scene).unwrap();
    // Three frames of two gathers, then the last frame of the run finishes the solve.
    let spread = r.render(&scene, &aovs, 4, &mut Profiler::default()).unwrap();
    let last = spread.radiosity.clone().unwrap();
    assert!(last.converged, "{last:?}");
    assert_eq!(last.residuals.len() + 6, still_iterations, "the last frame ran what the first three left");
    let d = relative_difference(&spread, &still);
    eprintln!("spread over 4 frames against one still: {d:.2e}; still ran {still_iterations} iterations");
    assert!(d < 1e-5, "{d}");
    // Nothing changed: the next frames gather nothing and show the same image.
    let mut profiler = Profiler::default();
    let again = r.render(&scene, &aovs, 2, &mut profiler).unwrap();
    assert!(!profiler.spans.iter().any(|s| s.name.starts_with("radiosity-gather")), "a converged solve is reused");
    assert_eq!(profiler.reused.get("radiosity-gather"), Some(&2));
    assert_eq!(again.hdr, spread.hdr);
    let text = daylit::graph::explain(&r.compile(&scene, &[]));
    assert!(text.contains("reused    radiosity-gather") && text.contains("converged in frame"), "{text}");
    // The sun moves as it does in a few minutes: the solve restarts from the last solution and
    // needs fewer iterations than from zero, to the same answer. (The solve stops on the
    // largest change of any element side, so after a large move, which changes some side as
    // much as a cold start does, a warm restart takes as long as a cold one.)
    let mut moved = scene.clone();
    let sun = &scene.lighting.sun;
    moved.set_sun(daylit::sun::SunPosition::from_elevation_azimuth(
        sun.apparent_elevation_deg() + 0.5,
        sun.azimuth_deg + 1.0,
    ));
    let warm = r.render(&moved, &aovs, 1, &mut Profiler::default()).unwrap();
    let cold = GpuRenderer::new(device, &moved).unwrap().render(&moved, &aovs, 1, &mut Profiler::default()).unwrap();
    let (w, c) = (warm.radiosity.clone().unwrap(), cold.radiosity.clone().unwrap());
    eprintln!("after the sun moved: warm restart {} iterations, from zero {}", w.residuals.len(), c.residuals.len());
    assert!(w.converged && w.residuals.len() < c.residuals.len());
    let d = relative_difference(&warm, &cold);
    assert!(d < 1e-3, "warm against cold: {d}");
    common::assert_no_validation_messages(&instance);
}

#[test]
fn dispatches_spread_over_y_give_the_same_solve() {
    // Seven work groups in x at most: every pass over the elements spreads over y, as one
    // past 65535 groups (4.2 M element sides) would on any device.
    let (instance, device) = common::gpu();
    let aovs = [Aov::Depth, Aov::Indirect];
    for mode in [SkyLightMode::Radiosity, SkyLightMode::RadiosityCulled] {
        let scene = default_scene(48, 27, mode);
        let one = GpuRenderer::new(device.clone(), &scene)
            .unwrap()
            .render(&scene, &aovs, 1, &mut Profiler::default())
            .unwrap();
        let spread = compute_pass::with_max_groups_x(7, || {
            GpuRenderer::new(device.clone(), &scene)
                .unwrap()
                .render(&scene, &aovs, 1, &mut Profiler::default())
                .unwrap()
        });
        let sides = 2 * daylit::renderer::sky_light::twin::sky_geometry(&scene).elements.count();
        assert!(sides > 7 * 64 * 4, "the scene needs several rows of groups: {sides} sides");
        let d = relative_difference(&spread, &one);
        let (a, b) = (one.radiosity.unwrap(), spread.radiosity.unwrap());
        eprintln!("{}: {sides} sides; spread over y against one row: {d:.2e}", mode.name());
        assert_eq!(a.residuals.len(), b.residuals.len());
        // The same sums in another grouping (and, culled, another list order): f32 rounding.
        assert!(d < 1e-5, "{d}");
    }
    common::assert_no_validation_messages(&instance);
}
