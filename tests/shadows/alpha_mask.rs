//! Alpha-masked casters: a quad whose texture's alpha is a checkerboard casts the shadow of
//! the same checkerboard cut as geometry, in the CPU truth and in every shadow-map technique,
//! and the camera sees the ground through its holes. Shadow volumes cannot cut holes: they
//! cast the quad solid, and say so.

#[path = "../common/mod.rs"]
mod common;

use common::cases::{Case, Object};
use common::gltf_assets;
use daylit::cpu::CpuRenderer;
use daylit::profile::Profiler;
use daylit::renderer::frame::images::FrameImages;
use daylit::renderer::shadows::alpha_rule::solid_casters;
use daylit::renderer::shadows::truth::SunSampling;
use daylit::renderer::GpuRenderer;
use daylit::scene::{Aov, Scene, ShadowTechnique};
use glam::Vec3;

/// The quad: 2 m square, its lower edge 0.2 m above the ground, 8 x 8 cells of 8 texels.
const MIN: [f32; 3] = [-1.0, 0.2, 0.0];
const CELLS: u32 = 8;

#[derive(Clone, Copy, PartialEq)]
enum Quad {
    /// The textured quad, alpha-masked.
    Masked,
    /// The checkerboard as geometry.
    Cut,
    /// The textured quad with its mask turned off (alpha ignored).
    Solid,
}

fn scene(quad: Quad, eye: [f64; 3], target: [f64; 3]) -> Scene {
    let mesh = match quad {
        Quad::Cut => gltf_assets::checker_geometry(MIN, 2.0, 2.0, CELLS),
        _ => {
            let mut m =
                gltf_assets::load("alpha-mask", "checker.gltf", &gltf_assets::checker_quad(MIN, 2.0, 2.0, CELLS, 8));
            if quad == Quad::Solid {
                m.materials[0].alpha = daylit::scene::material::AlphaMode::Opaque;
            }
            m
        }
    };
    let mut case = Case::new(eye, target, Vec3::new(0.0, 0.8, 0.6));
    case.size = (128, 96);
    case.objects.push(Object::caster("checker", mesh));
    let mut scene = case.scene();
    // The maps' reach to just past what the camera sees of the ground with shadows on it, so
    // that a single map's texels are a few centimetres, finer than the checkerboard's cells.
    scene.file.shadows.max_distance_m = 12.0;
    scene
}

/// Looking down at the shadow, which falls towards -z, from behind the quad.
fn shadow_view(quad: Quad) -> Scene {
    scene(quad, [0.0, 4.0, -4.5], [0.0, 0.0, -0.9])
}

fn truth(scene: &Scene) -> FrameImages {
    CpuRenderer::new(scene).render_with(
        scene,
        &[Aov::Visibility, Aov::Depth],
        SunSampling::Point,
        &mut Profiler::default(),
    )
}

/// Over the pixels the solid quad shadows: the fraction where `a` and `b` agree (lit at 0.5),
/// and how many disagree farther than `reach` pixels from a change in `b`.
fn agreement_in_shadow(a: &FrameImages, b: &FrameImages, solid: &FrameImages, reach: i64) -> (f64, usize, usize) {
    let (w, h) = (a.width as i64, a.height as i64);
    let (va, vb, vs) = (&a.aovs[&Aov::Visibility], &b.aovs[&Aov::Visibility], &solid.aovs[&Aov::Visibility]);
    let lit = |v: &[f32], x: i64, y: i64| v[(y * w + x) as usize] >= 0.5;
    let (mut region, mut agree, mut far) = (0usize, 0usize, 0usize);
    for y in 0..h {
        for x in 0..w {
            if lit(vs, x, y) {
                continue;
            }
            region += 1;
            if lit(va, x, y) == lit(vb, x, y) {
                agree += 1;
                continue;
            }
            let t = lit(vb, x, y);
            let near = (-reach..=reach).any(|dy| {
                (-reach..=reach).any(|dx| {
                    let (nx, ny) = (x + dx, y + dy);
                    nx >= 0 && ny >= 0 && nx < w && ny < h && lit(vb, nx, ny) != t
                })
            });
            if !near {
                far += 1;
            }
        }
    }
    (agree as f64 / region.max(1) as f64, far, region)
}

#[test]
fn a_masked_quad_casts_the_shadow_of_its_checkerboard_in_the_truth_and_every_shadow_map() {
    let (masked, cut, solid) = (shadow_view(Quad::Masked), shadow_view(Quad::Cut), shadow_view(Quad::Solid));
    let (tm, tc, ts) = (truth(&masked), truth(&cut), truth(&solid));
    let (fraction, far, region) = agreement_in_shadow(&tm, &tc, &ts, 1);
    eprintln!(
        "CPU truth: {:.2}% of the {region} pixels under the quad agree with the cut checkerboard",
        100.0 * fraction
    );
    assert!(region > 1500, "the quad's shadow covers {region} pixels");
    assert!(fraction >= 0.99 && far == 0, "CPU truth: {:.2}% agree, {far} away from edges", 100.0 * fraction);
    // The holes are real: about half the solid quad's shadow is lit.
    let lit = ts.aovs[&Aov::Visibility].iter().zip(&tm.aovs[&Aov::Visibility]).filter(|(s, m)| **s < 0.5 && **m >= 0.5);
    let holes = lit.count() as f64 / region as f64;
    assert!((0.35..0.65).contains(&holes), "{:.1}% of the solid shadow is lit through the holes", 100.0 * holes);

    let (instance, device) = common::gpu();
    {
        let mut r = GpuRenderer::new(device.clone(), &masked).unwrap();
        let mut r_cut = GpuRenderer::new(device.clone(), &cut).unwrap();
        // Every technique with a map (each depth pass tests alpha).
        for t in ShadowTechnique::ALL.into_iter().filter(|t| t.uses_map()) {
            // The technique on the masked quad against the same technique on the cut
            // checkerboard: what the alpha test changes, apart from the technique's own error.
            let (mut s, mut sc) = (masked.clone(), cut.clone());
            s.file.shadows.technique = t;
            sc.file.shadows.technique = t;
            let f = r.render(&s, &[Aov::Visibility], 1, &mut Profiler::default()).unwrap();
            let fc = r_cut.render(&sc, &[Aov::Visibility], 1, &mut Profiler::default()).unwrap();
            assert!(f.find_non_finite().is_none(), "{}: {:?}", t.name(), f.find_non_finite());
            common::shadows::dump(&format!("alpha mask {}", t.name()), &f, &fc);
            let (fraction, far, _) = agreement_in_shadow(&f, &fc, &ts, 1);
            let (to_truth, _, _) = agreement_in_shadow(&f, &tc, &ts, 1);
            eprintln!(
                "{:<8} {:.2}% agree with its shadow of the cut checkerboard ({far} away from its edges); {:.2}% with the truth",
                t.name(),
                100.0 * fraction,
                100.0 * to_truth
            );
            assert!(fraction >= 0.98, "{}: only {:.2}% agree", t.name(), 100.0 * fraction);
            assert_eq!(far, 0, "{}: {far} disagreeing pixels lie away from the checkerboard's edges", t.name());
        }
        // Volumes cannot cut holes: the quad casts solid, and a warning names it.
        let mut s = masked.clone();
        s.file.shadows.technique = ShadowTechnique::Volumes;
        let warnings = solid_casters(&s);
        assert!(warnings.len() == 1 && warnings[0].contains("'checker'"), "{warnings:?}");
        let f = r.render(&s, &[Aov::Visibility], 1, &mut Profiler::default()).unwrap();
        let (fraction, _, _) = agreement_in_shadow(&f, &ts, &ts, 1);
        assert!(fraction >= 0.99, "volumes cast the masked quad as solid ({:.2}%)", 100.0 * fraction);
        let plain = shadow_view(Quad::Cut);
        assert!(solid_casters(&plain).is_empty(), "an untextured caster needs no warning");
    }
    drop(device);
    common::assert_no_validation_messages(&instance);
}

/// The fraction of pixels whose view depth lies beyond the quad (the ground behind it, seen
/// through a hole), over the pixels inside the quad's outline on screen.
fn seen_through(f: &FrameImages, solid: &FrameImages) -> f64 {
    let (d, ds, albedo) = (&f.aovs[&Aov::Depth], &solid.aovs[&Aov::Depth], &solid.aovs[&Aov::Albedo]);
    let quad = gltf_assets::srgb(180);
    let (mut inside, mut through) = (0usize, 0usize);
    for (i, (z, zs)) in d.iter().zip(ds).enumerate() {
        // Inside the outline: the solid quad's texture colour is seen there (the ground's 0.3 is not).
        if (albedo[3 * i] - quad).abs() < 0.01 {
            inside += 1;
            if *z > zs + 0.5 {
                through += 1;
            }
        }
    }
    through as f64 / inside.max(1) as f64
}

#[test]
fn the_camera_sees_the_ground_through_the_holes_on_gpu_and_cpu() {
    let view = |q| scene(q, [0.0, 2.4, 4.0], [0.0, 0.8, -2.0]);
    let (masked, cut, solid) = (view(Quad::Masked), view(Quad::Cut), view(Quad::Solid));
    let aovs = [Aov::Depth, Aov::Albedo];
    let cpu = |s: &Scene| CpuRenderer::new(s).render(s, &aovs, &mut Profiler::default());
    let (cm, cc, cs) = (cpu(&masked), cpu(&cut), cpu(&solid));
    let (through, through_cut) = (seen_through(&cm, &cs), seen_through(&cc, &cs));
    assert!(
        (through - through_cut).abs() < 0.02,
        "CPU: {through:.3} seen through the mask, {through_cut:.3} through the cut"
    );
    assert!((0.4..0.6).contains(&through), "about half the quad is holes: {through:.3}");
    let (instance, device) = common::gpu();
    {
        let mut r = GpuRenderer::new(device.clone(), &masked).unwrap();
        let gm = r.render(&masked, &aovs, 1, &mut Profiler::default()).unwrap();
        let g = seen_through(&gm, &cs);
        assert!((g - through_cut).abs() < 0.02, "GPU: {g:.3} seen through the mask, {through_cut:.3} through the cut");
        // Pixel by pixel, GPU and CPU see the same surface.
        let (a, b) = (&gm.aovs[&Aov::Depth], &cm.aovs[&Aov::Depth]);
        let same = a.iter().zip(b).filter(|(x, y)| (*x - *y).abs() <= 0.01 * y.abs().max(1.0)).count();
        let fraction = same as f64 / a.len() as f64;
        assert!(fraction >= 0.98, "GPU and CPU depth agree on {:.2}% of pixels", 100.0 * fraction);
    }
    drop(device);
    common::assert_no_validation_messages(&instance);
}
