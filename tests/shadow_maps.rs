//! The shadow-map family and projection shadows on the default scene against the CPU truth:
//! every technique renders under validation with no NaN or Inf, and with its defaults agrees
//! with the point-sun truth (hard techniques, >= 97% of pixels) or the disc-sun truth (soft
//! ones, >= 95%).

mod common;

use common::shadows::{agreement, dump};
use daylit::cpu::shadow::{SunSampling, DISC_STRATA};
use daylit::cpu::CpuRenderer;
use daylit::profile::Profiler;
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
            let frame = r.render(&s, &aovs, 1, &mut Profiler::default()).unwrap_or_else(|e| panic!("{}: {e}", t.name()));
            assert!(frame.find_non_finite().is_none(), "{}: {:?}", t.name(), frame.find_non_finite());
            let truth = if t.soft() { &disc } else { &point };
            let a = agreement(&frame.aovs[&Aov::Visibility], &truth.aovs[&Aov::Visibility], frame.width, frame.height);
            dump(&format!("maps {}", t.name()), &frame, truth);
            let need = if t.soft() { 0.95 } else { 0.97 };
            eprintln!("{:<16} {:.3}% agree ({} off-edge), need {:.0}%", t.name(), 100.0 * a.fraction(), a.away_from_edges, 100.0 * need);
            if a.fraction() < need {
                failures.push(format!("{}: {:.3}%", t.name(), 100.0 * a.fraction()));
            }
        }
    }
    common::assert_no_validation_messages(&instance);
    assert!(failures.is_empty(), "below the bar: {failures:?}");
}
