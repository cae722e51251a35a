//! The shadow-map family and projection shadows on the default scene against the CPU truth:
//! every technique renders under validation with no NaN or Inf, and with its defaults agrees
//! with the point-sun truth (hard techniques, >= 97% of pixels) or the disc-sun truth (soft
//! ones, >= 95%).

#[path = "../common/mod.rs"]
mod common;

use common::shadows::{agreement, dump};
use daylit::cpu::CpuRenderer;
use daylit::profile::Profiler;
use daylit::renderer::shadows::truth::{SunSampling, DISC_STRATA};
use daylit::renderer::GpuRenderer;
use daylit::scene::{Aov, ShadowTechnique};

#[test]
fn every_technique_agrees_with_the_truth_on_the_default_scene() {
    let mut scene = common::default_scene(320, 180);
    let aovs = [Aov::Visibility];
    scene.file.shadows.technique = ShadowTechnique::Volumes;
    let point = CpuRenderer::new(&scene).render_with(&scene, &aovs, SunSampling::Point, &mut Profiler::default());
    let disc = CpuRenderer::new(&scene).render_with(
        &scene,
        &aovs,
        SunSampling::Disc { strata: DISC_STRATA, seed: 1 },
        &mut Profiler::default(),
    );
    let (instance, device) = common::gpu();
    let mut failures = Vec::new();
    {
        let mut r = GpuRenderer::new(device, &scene).unwrap();
        for t in ShadowTechnique::ALL {
            if matches!(t, ShadowTechnique::None | ShadowTechnique::Volumes) {
                continue;
            }
            let mut s = scene.clone();
            s.file.shadows.technique = t;
            let frame =
                r.render(&s, &aovs, 1, &mut Profiler::default()).unwrap_or_else(|e| panic!("{}: {e}", t.name()));
            assert!(frame.find_non_finite().is_none(), "{}: {:?}", t.name(), frame.find_non_finite());
            let truth = if t.soft() { &disc } else { &point };
            let a = agreement(&frame.aovs[&Aov::Visibility], &truth.aovs[&Aov::Visibility], frame.width, frame.height);
            dump(&format!("maps {}", t.name()), &frame, truth);
            let need = if t.soft() { 0.95 } else { 0.97 };
            eprintln!(
                "{:<16} {:.3}% agree ({} off-edge), need {:.0}%",
                t.name(),
                100.0 * a.fraction(),
                a.away_from_edges,
                100.0 * need
            );
            if a.fraction() < need {
                failures.push(format!("{}: {:.3}%", t.name(), 100.0 * a.fraction()));
            }
        }
    }
    common::assert_no_validation_messages(&instance);
    assert!(failures.is_empty(), "below the bar: {failures:?}");
}

/// The compute filters against their CPU twins on the GPU's own depth atlas: moments and the
/// two blur passes to f32 rounding (fp32) or one half-float step (fp16, rounded where the GPU
/// stores).
#[test]
fn moments_and_blur_agree_with_their_cpu_twins() {
    use daylit::renderer::shadows::maps::twin::filter::{blur, moments, MomentKind};
    use daylit::renderer::shadows::maps::twin::moments::{f16_round, max_exponent, MomentFormat};
    let (instance, device) = common::gpu();
    {
        let mut base = common::default_scene(96, 54);
        base.file.shadows.resolution = 256;
        let mut r = GpuRenderer::new(device, &base).unwrap();
        r.captures.shadow_maps = true;
        let cases = [
            (ShadowTechnique::Vsm, MomentKind::Vsm, MomentFormat::Fp32),
            (ShadowTechnique::Evsm, MomentKind::Evsm, MomentFormat::Fp32),
            (ShadowTechnique::Msm, MomentKind::Msm, MomentFormat::Fp16),
            (ShadowTechnique::Lvsm, MomentKind::Layered, MomentFormat::Fp32),
            (ShadowTechnique::Lvsm, MomentKind::Layered, MomentFormat::Fp16),
            (ShadowTechnique::Evsm, MomentKind::Evsm, MomentFormat::Fp16),
        ];
        for (technique, kind, format) in cases {
            let mut s = base.clone();
            s.file.shadows.technique = technique;
            s.file.shadows.moment_format = format;
            let frame = r.render(&s, &[], 1, &mut Profiler::default()).unwrap();
            let cap = frame.shadow_maps.expect("captured");
            let sh = &s.file.shadows;
            let (w, tile) = (cap.depth_size.0 as usize, cap.depth_size.1 as usize);
            let plan = daylit::renderer::shadows::maps::Plan::for_scene(&s).unwrap();
            let round = |v: [f32; 4]| if format == MomentFormat::Fp16 { v.map(f16_round) } else { v };
            let c = max_exponent(format);
            let m = moments(&cap.depth, w, tile, kind, plan.layers, &cap.layer_bounds, c, c, sh.layer_overlap as f32);
            let m: Vec<[f32; 4]> = m.into_iter().map(round).collect();
            let rows = m.len() / w;
            let sigma = (plan.blur_radius as f32 * 0.5).max(0.5);
            let x: Vec<[f32; 4]> =
                blur(&m, w, rows, tile, plan.blur_radius, sigma, true).into_iter().map(round).collect();
            let want: Vec<[f32; 4]> =
                blur(&x, w, rows, tile, plan.blur_radius, sigma, false).into_iter().map(round).collect();
            assert_eq!(cap.moments.len(), want.len(), "{technique:?} moments size");
            let mut worst = 0f32;
            for (g, c) in cap.moments.iter().zip(&want) {
                for k in 0..4 {
                    let scale = c[k].abs().max(1e-3);
                    worst = worst.max((g[k] - c[k]).abs() / scale);
                }
            }
            // fp32: sums of 5 x 5 taps and exp() in two languages, ~1e-6; fp16: one half ulp
            // (2^-11 relative) at each of the three stores may land either side.
            let tolerance = if format == MomentFormat::Fp16 { 4e-3 } else { 1e-5 };
            eprintln!("{technique:?} {format:?}: worst relative difference {worst:.2e}");
            assert!(worst <= tolerance, "{technique:?} {format:?}: moments differ by {worst:.2e}");
        }
    }
    common::assert_no_validation_messages(&instance);
}
