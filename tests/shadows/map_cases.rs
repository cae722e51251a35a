//! The shadow-map family on the hard cases, each under validation with no NaN or Inf in any
//! AOV, with the agreement each case states against the CPU truth.

#[path = "../common/mod.rs"]
mod common;

use common::cases::{cuboid, open_box, sheet, Case, Object};
use daylit::cpu::CpuRenderer;
use daylit::metrics::{agreement, shadow_error, shimmer, ShadowError, ShimmerFrame};
use daylit::profile::Profiler;
use daylit::renderer::frame::images::FrameImages;
use daylit::renderer::shadows::maps::twin::moments::MomentFormat;
use daylit::renderer::shadows::maps::{frame::fitted, Plan};
use daylit::renderer::shadows::truth::{SunSampling, DISC_STRATA};
use daylit::renderer::GpuRenderer;
use daylit::scene::{Aov, Scene, ShadowTechnique};
use glam::Vec3;

const HARD: [ShadowTechnique; 8] = [
    ShadowTechnique::Ssm,
    ShadowTechnique::Pcf,
    ShadowTechnique::Vsm,
    ShadowTechnique::Lvsm,
    ShadowTechnique::Csm,
    ShadowTechnique::Hsm,
    ShadowTechnique::Evsm,
    ShadowTechnique::Msm,
];

struct Outcome {
    technique: ShadowTechnique,
    agreement: f64,
    error: ShadowError,
}

fn truth(scene: &Scene, soft: bool) -> FrameImages {
    let sun = if soft { SunSampling::Disc { strata: DISC_STRATA, seed: 1 } } else { SunSampling::Point };
    let mut s = scene.clone();
    s.file.shadows.technique = ShadowTechnique::Volumes;
    let f = CpuRenderer::new(&s).render_with(&s, &Aov::ALL, sun, &mut Profiler::default());
    assert!(f.find_non_finite().is_none());
    f
}

/// Renders `techniques` on the scene under validation; every AOV finite; returns each one's
/// agreement and error against the truth (the disc sun's for soft techniques).
fn run(name: &str, scene: &Scene, techniques: &[ShadowTechnique]) -> Vec<Outcome> {
    let (point, disc) = (truth(scene, false), techniques.iter().any(|t| t.soft()).then(|| truth(scene, true)));
    let (instance, device) = common::gpu();
    let mut out = Vec::new();
    {
        let mut r = GpuRenderer::new(device, scene).unwrap();
        for &t in techniques {
            let mut s = scene.clone();
            s.file.shadows.technique = t;
            let f = r
                .render(&s, &Aov::ALL, 1, &mut Profiler::default())
                .unwrap_or_else(|e| panic!("{name} {}: {e}", t.name()));
            assert!(f.find_non_finite().is_none(), "{name} {}: {:?}", t.name(), f.find_non_finite());
            let tr = if t.soft() { disc.as_ref().unwrap() } else { &point };
            let (v, tv) = (&f.aovs[&Aov::Visibility], &tr.aovs[&Aov::Visibility]);
            let a = agreement(v, tv, f.width, f.height);
            let error = shadow_error(v, tv, f.width, f.height, 1);
            common::shadows::dump(&format!("{name} {}", t.name()), &f, tr);
            eprintln!(
                "{name:<28} {:<16} {:>8.3}% agree, wrongly lit {:.4} (interior {:.4}), wrongly shadowed {:.4} (interior {:.4})",
                t.name(),
                100.0 * a.fraction(),
                error.wrongly_lit,
                error.wrongly_lit_interior,
                error.wrongly_shadowed,
                error.wrongly_shadowed_interior
            );
            out.push(Outcome { technique: t, agreement: a.fraction(), error });
        }
    }
    common::assert_no_validation_messages(&instance);
    out
}

fn get(o: &[Outcome], t: ShadowTechnique) -> &Outcome {
    o.iter().find(|x| x.technique == t).unwrap()
}

const OBLIQUE: Vec3 = Vec3::new(-0.6, 1.0, 0.35);

#[test]
fn sun_one_degree_above_a_long_receiver() {
    let e = 1f32.to_radians();
    let mut case = Case::new([-6.0, 6.0, 8.0], [8.0, 0.0, 0.0], Vec3::new(-e.cos(), e.sin(), 0.0));
    case.ground = Some(200.0);
    case.objects.push(Object::caster("post", cuboid(Vec3::new(-0.3, 0.0, -0.3), Vec3::new(0.6, 1.0, 0.6))));
    let o = run("grazing sun", &case.scene(), &HARD);
    // A 57 m shadow a few pixels wide: the cascaded techniques keep it; none shows acne on the
    // lit ground at 1 degree (texel-unit slope bias).
    for t in [ShadowTechnique::Csm, ShadowTechnique::Hsm, ShadowTechnique::Pcf] {
        assert!(get(&o, t).agreement >= 0.99, "{}", t.name());
    }
    for x in &o {
        assert!(x.error.wrongly_shadowed_interior < 0.002, "{}: acne on the grazing-lit ground", x.technique.name());
    }
}

#[test]
fn depth_range_from_a_tenth_of_a_metre_to_five_kilometres() {
    // Eye 1.7 m above a 12 km plain, near plane 0.1 m, looking along it; a crate 1 m away, a
    // car-sized box at 15 m, a 60 m tower at 400 m and a 300 m block 3 km out, all casting.
    let mut case = Case::new([0.0, 1.7, 0.0], [0.0, 0.0, -6.0], Vec3::new(-0.7, 0.5, 0.4));
    case.near = 0.1;
    case.vfov_deg = 60.0;
    case.ground = Some(12000.0);
    case.objects.push(Object::caster("crate", cuboid(Vec3::new(-0.6, 0.0, -2.2), Vec3::new(0.4, 0.4, 0.4))));
    case.objects.push(Object::caster("car", cuboid(Vec3::new(1.0, 0.0, -17.0), Vec3::new(2.0, 1.5, 4.5))));
    case.objects.push(Object::caster("tower", cuboid(Vec3::new(-40.0, 0.0, -420.0), Vec3::new(15.0, 60.0, 15.0))));
    case.objects.push(Object::caster("block", cuboid(Vec3::new(200.0, 0.0, -3100.0), Vec3::new(150.0, 300.0, 150.0))));
    let mut scene = case.scene();
    scene.file.shadows.max_distance_m = 5000.0;
    let o = run("depth range 0.1 m to 5 km", &scene, &HARD);
    // One map over 5 km has metre-wide texels: the crate's shadow is lost. Cascades split the
    // range and keep it.
    for t in [ShadowTechnique::Csm, ShadowTechnique::Hsm] {
        assert!(get(&o, t).agreement >= 0.985, "{}", t.name());
        assert!(get(&o, t).error.wrongly_lit < get(&o, ShadowTechnique::Ssm).error.wrongly_lit, "{}", t.name());
    }
    for x in &o {
        assert!(x.agreement >= 0.9, "{}", x.technique.name());
    }
}

#[test]
fn overlapping_casters_at_very_different_depths_bleed_light_into_plain_variance_maps() {
    // A roof 8 m up ends above a thin slab floating 0.8 m over the ground. Where the roof's edge
    // meets the slab in the light's view, a filter window holds two depths 7 m apart, and the
    // ground under both (shadowed twice in the truth, no edge there) is where plain VSM's bound
    // lets light through: light bleeding, measured as the RMSE of visibility inside the
    // truth's shadows.
    let to_sun = Vec3::new(-0.15, 1.0, 0.1);
    let mut case = Case::new([4.5, 2.2, 4.0], [0.5, 0.0, 0.0], to_sun);
    case.ground = Some(30.0);
    case.objects.push(Object::caster("roof", cuboid(Vec3::new(-8.0, 8.0, -6.0), Vec3::new(8.0, 0.2, 12.0))));
    case.objects.push(Object::caster("slab", cuboid(Vec3::new(-2.0, 0.8, -1.5), Vec3::new(5.0, 0.2, 3.0))));
    let mut scene = case.scene();
    // No light-bleeding reduction, so what each representation leaks shows; 256 texels so the
    // leak is wider than a pixel (the map covers the casters' footprint, about 17 m).
    scene.file.shadows.light_bleeding = 0.0;
    scene.file.shadows.resolution = 128;
    let o = run("overlapping casters", &scene, &HARD);
    for x in &o {
        eprintln!("{:<6} interior RMSE {:.4}", x.technique.name(), x.error.rmse_interior);
    }
    // Measured at 128 texels with maps focused on the casters' footprint: vsm 0.110, lvsm
    // 0.107, evsm 0.074, msm 0.055, csm and hsm 0.020. Layers do not help LVSM here: the
    // bleeding is worst on the slab's own top, a receiver at its own depth, where a Chebyshev
    // bound gives the slab's share of the window whatever the warp. EVSM's warp and MSM's four
    // moments sharpen the bound. HSM's moments leave the slab's top unsettled (it lies among
    // the depths its filter saw), so the depth test decides there and HSM bleeds no more than
    // the CSM it is built on (its moments alone bled 0.053).
    let csm = get(&o, ShadowTechnique::Csm).error.rmse_interior;
    let vsm = get(&o, ShadowTechnique::Vsm).error.rmse_interior;
    assert!(vsm > 0.06, "vsm should bleed light here (interior RMSE {vsm})");
    let hsm = get(&o, ShadowTechnique::Hsm).error.rmse_interior;
    assert!(hsm <= csm + 1e-3, "hsm bleeds {hsm}, csm {csm}");
    assert!(hsm < 0.3 * vsm, "hsm bleeds {hsm}, vsm {vsm}");
    for (t, fraction) in [(ShadowTechnique::Evsm, 0.8), (ShadowTechnique::Msm, 0.6)] {
        let e = get(&o, t).error.rmse_interior;
        assert!(e < fraction * vsm, "{} bleeds {e}, vsm {vsm}", t.name());
    }
    for t in [ShadowTechnique::Ssm, ShadowTechnique::Pcf, ShadowTechnique::Csm] {
        assert!(get(&o, t).agreement >= 0.98, "{}", t.name());
    }
}

#[test]
fn receivers_parallel_and_nearly_parallel_to_the_sun() {
    // Sun 35 degrees up in the x-y plane. One wall's plane holds the sun direction (N.L = 0
    // exactly); another turns 0.5 degrees towards the sun, lit at grazing incidence: acne's
    // worst case. A post shadows both.
    let e = 35f32.to_radians();
    let to_sun = Vec3::new(-e.cos(), e.sin(), 0.0);
    let mut case = Case::new([-3.0, 4.0, 12.0], [3.0, 1.5, 0.0], to_sun);
    case.ground = Some(60.0);
    case.objects.push(Object::caster("parallel wall", cuboid(Vec3::new(0.0, 0.0, -3.0), Vec3::new(8.0, 3.0, 0.3))));
    let mut grazing = Object::caster("grazing wall", sheet(Vec3::new(4.0, 0.0, 0.0), 8.0, 3.0));
    grazing.transform =
        glam::Mat4::from_translation(Vec3::new(0.0, 0.0, 2.0)) * glam::Mat4::from_rotation_y(0.5f32.to_radians());
    case.objects.push(grazing);
    case.objects.push(Object::caster("post", cuboid(Vec3::new(-1.5, 0.0, 0.8), Vec3::new(0.3, 4.0, 0.3))));
    let o = run("receiver parallel to the sun", &case.scene(), &HARD);
    for x in &o {
        assert!(x.error.wrongly_shadowed_interior < 0.003, "{}: acne", x.technique.name());
        assert!(x.agreement >= 0.97, "{}", x.technique.name());
    }
}

#[test]
fn open_mesh_and_a_single_sided_sheet_lit_from_behind() {
    // The sheet faces +z and the sun shines on its back; the box has no top. Shadow maps
    // rasterise casters double-sided, so both cast what the truth says.
    let to_sun = Vec3::new(0.4, 1.0, -0.8);
    let mut case = Case::new([6.0, 6.0, 10.0], [0.0, 0.5, 0.0], to_sun);
    case.objects.push(Object::caster("sheet", sheet(Vec3::new(-2.0, 0.3, 0.0), 2.5, 2.0)));
    case.objects.push(Object::caster("open box", open_box(Vec3::new(1.0, 0.0, -1.0), Vec3::new(1.5, 1.2, 1.5))));
    let mut all = HARD.to_vec();
    all.push(ShadowTechnique::Pcss);
    let o = run("open mesh and sheet from behind", &case.scene(), &all);
    for x in &o {
        let min = if x.technique.soft() { 0.95 } else { 0.97 };
        assert!(x.agreement >= min, "{}: {:.4}", x.technique.name(), x.agreement);
    }
}

fn street(offset: [f64; 3]) -> Case {
    let o = Vec3::new(offset[0] as f32, offset[1] as f32, offset[2] as f32);
    let eye = [offset[0] + 9.0, offset[1] + 6.0, offset[2] + 11.0];
    let mut case = Case::new(eye, [offset[0], offset[1] + 0.5, offset[2]], OBLIQUE);
    case.objects.push(Object::caster("house", cuboid(o + Vec3::new(-2.0, 0.0, -2.0), Vec3::new(3.0, 2.5, 3.0))));
    case.objects.push(Object::caster("pole", cuboid(o + Vec3::new(2.0, 0.0, 1.0), Vec3::new(0.15, 3.5, 0.15))));
    case
}

#[test]
fn a_scene_ten_kilometres_from_the_origin_shadows_as_at_the_origin() {
    let mut all = HARD.to_vec();
    all.push(ShadowTechnique::Pcss);
    let near = run("street at the origin", &street([0.0; 3]).scene(), &all);
    let far = run("street 10 km out", &street([10_000.0, 0.0, -10_000.0]).scene(), &all);
    for (a, b) in near.iter().zip(&far) {
        let min = if a.technique.soft() { 0.95 } else { 0.97 };
        assert!(b.agreement >= min, "{} 10 km out: {:.4}", b.technique.name(), b.agreement);
        // f32 positions 10 km out are 1 mm apart: the same shadows within a few edge pixels.
        assert!(
            (a.agreement - b.agreement).abs() < 0.003,
            "{}: {:.4} at the origin, {:.4} 10 km out",
            a.technique.name(),
            a.agreement,
            b.agreement
        );
    }
}

#[test]
fn moments_in_half_and_single_floats() {
    let moment_based = [
        ShadowTechnique::Vsm,
        ShadowTechnique::Lvsm,
        ShadowTechnique::Hsm,
        ShadowTechnique::Evsm,
        ShadowTechnique::Msm,
    ];
    let case = street([0.0; 3]);
    let mut results = Vec::new();
    for format in [MomentFormat::Fp32, MomentFormat::Fp16] {
        let mut scene = case.scene();
        scene.file.shadows.moment_format = format;
        results.push(run(&format!("moments {format:?}"), &scene, &moment_based));
    }
    for (a, b) in results[0].iter().zip(&results[1]) {
        assert!(b.agreement >= 0.97, "{} fp16: {:.4}", b.technique.name(), b.agreement);
        // EVSM drops to c = 5.54 in fp16 and MSM raises its bias: both stay within a percent.
        assert!(
            a.agreement - b.agreement < 0.01,
            "{}: fp32 {:.4}, fp16 {:.4}",
            a.technique.name(),
            a.agreement,
            b.agreement
        );
    }
}

#[test]
fn stable_cascades_do_not_shimmer_under_sub_texel_camera_steps() {
    // The camera looks straight down on the ground from 8 m and steps sideways by exactly one
    // pixel's footprint on the ground, a third of a shadow texel: the ground's image moves by
    // one pixel, so `metrics::shimmer` compares the error at fixed points of the ground. Stable
    // cascades keep their texel grid (and the PCF kernel's rotation) fixed in the world;
    // unstable ones drag the grid with the camera and the shadow's jagged edges crawl.
    let height = 8.0;
    let mut by_stability = Vec::new();
    for stable in [true, false] {
        let (instance, device) = common::gpu();
        let mut frames = Vec::new();
        let mut ratio = 0.0;
        {
            let mut r: Option<GpuRenderer> = None;
            for step in 0..8 {
                let mut case = Case::new([0.0, height, 0.0], [0.0, 0.0, 0.0], OBLIQUE);
                case.objects.push(Object::caster("post", cuboid(Vec3::new(-0.1, 0.0, -0.1), Vec3::new(0.2, 1.0, 0.2))));
                // The kerb runs past the view on both sides, so the casters' footprint is wider
                // than the cascade and the map is not narrowed to it: texels stay three pixels.
                case.objects
                    .push(Object::caster("kerb", cuboid(Vec3::new(-12.0, 0.0, 1.0), Vec3::new(24.0, 0.3, 0.25))));
                let probe = case.scene();
                let (right, footprint) = (probe.camera.right, height / probe.camera.fx);
                case.eye += right * footprint * step as f64;
                case.target += right * footprint * step as f64;
                let mut s = case.scene();
                s.file.shadows.technique = ShadowTechnique::Csm;
                s.file.shadows.resolution = 64;
                s.file.shadows.stable = stable;
                if step == 0 {
                    let plan = Plan::for_scene(&s).unwrap();
                    let f = fitted(&s, &plan);
                    let c = f.splits.windows(2).position(|w| height < w[1]).unwrap_or(0);
                    ratio = f.cascades[c].texel_m(64) / footprint;
                }
                let r = r.get_or_insert_with(|| GpuRenderer::new(device.clone(), &s).unwrap());
                let f = r.render(&s, &[Aov::Visibility, Aov::Depth], 1, &mut Profiler::default()).unwrap();
                assert!(f.find_non_finite().is_none());
                let t = truth(&s, false);
                frames.push((f, t));
            }
        }
        common::assert_no_validation_messages(&instance);
        // A step must be a fraction of a texel for the test to mean anything.
        assert!(ratio > 2.0, "texel only {ratio} pixels");
        let tracked: Vec<Vec<bool>> = frames
            .iter()
            .map(|(_, t)| t.aovs[&Aov::Depth].iter().map(|d| (d - height as f32).abs() < 1e-3).collect())
            .collect();
        let path: Vec<ShimmerFrame> = frames
            .iter()
            .zip(&tracked)
            .map(|((f, t), tracked)| ShimmerFrame {
                visibility: &f.aovs[&Aov::Visibility],
                truth: &t.aovs[&Aov::Visibility],
                tracked,
            })
            .collect();
        let m = shimmer(&path, frames[0].0.width, frames[0].0.height).expect("the ground is in view");
        eprintln!("stable {stable}: texel {ratio:.2} pixels, shimmer {m:.6} (mean |dE| at fixed ground points)");
        by_stability.push(m);
    }
    // Measured: stable 0 (to 1e-6), unstable 2.4e-3.
    assert!(by_stability[0] < 1e-4, "stable cascades shimmer: {:.6}", by_stability[0]);
    assert!(
        by_stability[1] > 10.0 * by_stability[0].max(1e-5),
        "stable {:.6}, unstable {:.6}",
        by_stability[0],
        by_stability[1]
    );
}

/// HSM's moments decide only where they prove PCF's answer: its visibility is CSM's bit for bit
/// (the default scene and two deck scenes, thin casters near a camera over a city to 5 km), its
/// cells hold what their CPU twin makes of the GPU's own depth atlas, and the moments decide
/// most of the lookups, so that PCF runs where it must.
#[test]
fn hsm_is_csm_pixel_for_pixel_and_its_cells_agree_with_their_twin() {
    use daylit::renderer::shadows::maps::hsm::twin::{cell_depths, cell_moments, CellLayout};
    use daylit::scene::random_scene::{random_scene_in, Family};
    let mut scenes = vec![("default".to_string(), common::default_scene(160, 90))];
    for seed in [1, 2] {
        scenes.push((format!("deck {seed}"), random_scene_in(Family::Deck, seed, 160, 90).unwrap().scene));
    }
    let aovs = [Aov::Visibility];
    let (instance, device) = common::gpu();
    let mut shadowed = 0;
    {
        for (name, base) in &scenes {
            let mut r = GpuRenderer::new(device.clone(), base).unwrap();
            r.reuse_unchanged_frames = false;
            let mut csm = base.clone();
            csm.file.shadows.technique = ShadowTechnique::Csm;
            let want = r.render(&csm, &aovs, 1, &mut Profiler::default()).unwrap();
            let mut hsm = base.clone();
            hsm.file.shadows.technique = ShadowTechnique::Hsm;
            r.captures.shadow_maps = true;
            r.captures.shadow_statistics = true;
            let got = r.render(&hsm, &aovs, 1, &mut Profiler::default()).unwrap();
            r.captures.shadow_maps = false;
            r.captures.shadow_statistics = false;
            assert!(got.find_non_finite().is_none(), "{name}");
            let (a, b) = (&want.aovs[&Aov::Visibility], &got.aovs[&Aov::Visibility]);
            let differ: Vec<usize> = (0..a.len()).filter(|&i| a[i].to_bits() != b[i].to_bits()).collect();
            assert!(
                differ.is_empty(),
                "{name}: {} pixels differ from CSM, first at {} (csm {}, hsm {})",
                differ.len(),
                differ[0],
                a[differ[0]],
                b[differ[0]]
            );
            let stats = got.hsm_statistics.expect("counted");
            let cap = got.shadow_maps.expect("captured");
            let layout = CellLayout::new(hsm.file.shadows.resolution, hsm.file.shadows.cascades);
            assert_eq!(cap.cells.len() as u64, stats.cells, "{name}");
            assert_eq!(cap.moments_size, (layout.width, layout.side), "{name}");
            let (mut worst, mut worst_at) = (0f32, String::new());
            for &index in &cap.cells {
                let (c, cell) = layout.locate(index);
                let twin = cell_moments(&cell_depths(&cap.depth, cap.depth_size.0 as usize, &layout, c, cell));
                let gpu = cap.moments[(cell.1 * layout.width + c * layout.side + cell.0) as usize];
                // The same sums in the same order; a fused multiply-add may round once less. The
                // sums about the mean carry the rounding of (depth - mean), a few ulps of the
                // depth times the spread: so relative to the spread's scale, not to each sum.
                let spread = twin[1].sqrt();
                let scale = [1e-6, 1e-5 * twin[1] + 1e-6 * spread * twin[0], 1e-6 * spread, 1e-6 * spread];
                for k in 0..4 {
                    let off = (gpu[k] - twin[k]).abs() / (scale[k] + 1e-20);
                    if off > worst {
                        worst = off;
                        worst_at = format!("cell {index} moment {k}: gpu {} twin {}", gpu[k], twin[k]);
                    }
                }
            }
            eprintln!("{name}: identical to CSM; {}; worst cell {worst:.2} of the tolerance", stats.describe());
            assert!(worst <= 1.0, "{name}: cells differ from their twin by {worst} tolerances ({worst_at})");
            assert!(stats.cells > 0 && stats.settled_lit > 0, "{name}: {stats:?}");
            shadowed += stats.settled_shadowed;
            // Measured at 160x90: 83% on the default scene; 46% and 36% on the decks, whose far
            // receivers see kilometres of city edges through each cell.
            let need = if name == "default" { 0.7 } else { 0.3 };
            assert!(stats.settled_share() > need, "{name}: moments settled only {:.3}", stats.settled_share());
        }
    }
    // Shadowed lookups settle too (inside the default scene's shadows; a deck's thin shadows
    // are all edge at this size).
    assert!(shadowed > 0, "no shadowed lookup settled");
    common::assert_no_validation_messages(&instance);
}
