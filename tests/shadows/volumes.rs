//! Shadow volumes against the CPU ray-traced truth: the default scene and the hard cases, each
//! under full validation with no NaN or Inf, every disagreement within one pixel of a shadow
//! edge in the truth, and the GPU's silhouette records identical to the CPU twin's (per edge
//! and per triangle).

#[path = "../common/mod.rs"]
mod common;

use common::cases::{cuboid, fin, open_box, sheet, soup_box, Case, Object};
use common::shadows::{agreement, assert_matches_truth, render_with_truth};
use daylit::cpu::CpuRenderer;
use daylit::profile::Profiler;
use daylit::renderer::shadows::truth::SunSampling;
use daylit::renderer::shadows::volumes::twin::silhouette::{extract_per_edge, Silhouette};
use daylit::renderer::shadows::volumes::twin::{classify, cpu_frame, CasterMode};
use daylit::renderer::shadows::volumes::{capacities, frame_params};
use daylit::renderer::GpuRenderer;
use daylit::scene::generate::sphere;
use daylit::scene::{Aov, Scene, ShadowTechnique, SilhouetteMethod};
use glam::Vec3;

/// The CPU twin's silhouettes for the casters its classification keeps this frame.
fn cpu_silhouettes(scene: &Scene) -> Vec<(u32, i32)> {
    let mesh = daylit::renderer::shadows::volumes::twin::volume_mesh(scene);
    let (_, frame) = frame_params(scene, &mesh, capacities(&mesh, u64::MAX));
    let modes: Vec<CasterMode> = mesh.casters.iter().map(|c| classify(c.lo, c.hi, &frame).mode).collect();
    let mut s: Vec<(u32, i32)> =
        extract_per_edge(&mesh, scene.lighting.sun_direction.0, |c| modes[c as usize] != CasterMode::Culled)
            .into_iter()
            .map(|Silhouette { record, multiplicity }| (record, multiplicity))
            .collect();
    s.sort();
    s
}

/// Renders a case on the GPU by both silhouette methods and on the CPU; checks agreement with
/// the truth and the silhouettes; returns (agreement fraction, shadowed pixels in the truth).
fn check(name: &str, scene: &Scene) -> (f64, usize) {
    let aovs = [Aov::Visibility];
    let truth = CpuRenderer::new(scene).render_with(scene, &aovs, SunSampling::Point, &mut Profiler::default());
    assert!(truth.find_non_finite().is_none());
    let want = cpu_silhouettes(scene);
    let mut result = (0.0, 0);
    for method in [SilhouetteMethod::PerEdge, SilhouetteMethod::PerTriangle] {
        let mut scene = scene.clone();
        scene.file.shadows.silhouette = method;
        let (instance, device) = common::gpu();
        let gpu = {
            let mut r = GpuRenderer::new(device, &scene).unwrap();
            r.captures.silhouettes = true;
            r.render(&scene, &[Aov::Visibility, Aov::Depth, Aov::Normal], 1, &mut Profiler::default())
                .unwrap_or_else(|e| panic!("{name}: {e}"))
        };
        common::assert_no_validation_messages(&instance);
        assert!(gpu.find_non_finite().is_none(), "{name}: {:?}", gpu.find_non_finite());
        let a = assert_matches_truth(&format!("{name} ({method:?})"), &gpu, &truth, 0.999);
        let mut got = gpu.silhouettes.clone().expect("silhouettes captured");
        got.sort();
        assert_eq!(got, want, "{name} ({method:?}): GPU and CPU silhouette records differ");
        // Culling, extrusion and caps: the GPU's counts against the CPU twin's geometry.
        let twin = cpu_frame(&scene, &daylit::renderer::shadows::volumes::twin::volume_mesh(&scene));
        let stats = gpu.volume_stats.expect("counters");
        let count = |m: CasterMode| twin.states.iter().filter(|s| s.mode == m).count() as u32;
        assert_eq!(
            (stats.casters_culled, stats.casters_depth_pass, stats.casters_depth_fail),
            (count(CasterMode::Culled), count(CasterMode::DepthPass), count(CasterMode::DepthFail)),
            "{name}: caster modes"
        );
        let g = &twin.geometry;
        assert_eq!(
            (stats.depth_pass_quads, stats.depth_fail_quads, stats.near_cap_triangles, stats.dark_cap_triangles),
            (
                g.depth_pass_quads.len() as u32,
                g.depth_fail_quads.len() as u32,
                g.near_caps.len() as u32,
                g.dark_caps.len() as u32
            ),
            "{name} ({method:?}): GPU and CPU volume geometry differ"
        );
        result = (a.fraction(), a.shadowed);
    }
    result
}

/// From the cases' cameras (on the +x, +z side) this sun throws shadows to the camera's right
/// and towards it, where they can be seen.
const OBLIQUE: Vec3 = Vec3::new(-0.6, 1.0, 0.35);

#[test]
fn default_scene_matches_the_point_sun_truth() {
    let mut scene = common::default_scene(320, 180);
    scene.file.shadows.technique = ShadowTechnique::Volumes;
    let (gpu, cpu) = render_with_truth(&scene, SunSampling::Point);
    let a = assert_matches_truth("default scene", &gpu, &cpu, 0.999);
    assert!(a.shadowed > 1000, "the default scene has shadows: {}", a.shadowed);
    let stats = gpu.volume_stats.expect("counters read back");
    assert!(stats.silhouettes > 0 && stats.edges_tested > 0, "{stats:?}");
}

#[test]
fn open_box_seen_from_above() {
    let mut case = Case::new([1.0, 9.0, 2.5], [0.5, 0.0, 0.5], OBLIQUE);
    case.objects.push(Object::caster("open box", open_box(Vec3::new(-1.0, 0.0, -1.0), Vec3::new(3.0, 1.5, 3.0))));
    let scene = case.scene();
    assert!(!daylit::renderer::shadows::volumes::twin::volume_mesh(&scene).casters[0].closed());
    let (_, shadowed) = check("open box", &scene);
    assert!(shadowed > 500);
}

#[test]
fn camera_inside_an_open_box_lit_through_its_top() {
    // The sun shines in through the open top onto the floor the camera, standing inside,
    // looks at: the camera is inside the volumes of the walls' top edges.
    let mut case = Case::new([0.3, 1.0, 0.2], [1.5, 0.3, 1.2], Vec3::new(0.3, 1.0, 0.2));
    case.size = (48, 36);
    case.vfov_deg = 80.0;
    case.ground = None;
    case.objects.push(Object::caster("room", open_box(Vec3::new(-2.0, 0.0, -2.0), Vec3::new(4.0, 2.5, 4.0))));
    let scene = case.scene();
    // "auto" counts depth-fail here (the near plane lies inside the box's volume). The floor
    // is a back-facing triangle of an open caster: its near cap, wound the other way, once
    // rasterised a hair off the floor and left streaks of false shadow (87% agreement).
    let (agree, shadowed) = check("camera inside an open box", &scene);
    assert!(shadowed > 100 && agree > 0.9999, "{agree}");
}

#[test]
fn non_manifold_fin_with_inconsistent_winding_and_a_vertex_touch() {
    let mut case = Case::new([6.0, 5.0, 7.0], [0.0, 1.0, 0.0], OBLIQUE);
    case.objects.push(Object::caster("fin", fin(Vec3::new(0.0, 0.0, 0.0))));
    let scene = case.scene();
    let stats = daylit::renderer::shadows::volumes::twin::volume_mesh(&scene).casters[0].stats;
    assert!(stats.non_manifold_edges >= 1 && stats.open_edges > 0, "{stats:?}");
    let (_, shadowed) = check("fin", &scene);
    assert!(shadowed > 300);
}

#[test]
fn unwelded_soup_with_degenerate_sliver_t_junction_and_duplicate_face() {
    let mut case = Case::new([4.0, 4.0, 5.0], [0.7, 0.5, 0.7], OBLIQUE);
    case.objects.push(Object::caster("soup", soup_box(Vec3::new(0.0, 0.5, 0.0))));
    let scene = case.scene();
    let stats = daylit::renderer::shadows::volumes::twin::volume_mesh(&scene).casters[0].stats;
    assert!(stats.degenerate_triangles >= 2 && stats.welded_vertices < stats.input_vertices, "{stats:?}");
    let (_, shadowed) = check("soup", &scene);
    assert!(shadowed > 300);
}

#[test]
fn two_boxes_touching_face_to_face() {
    let mut case = Case::new([5.0, 4.0, 6.0], [0.5, 0.5, 0.0], OBLIQUE);
    case.objects.push(Object::caster("left", cuboid(Vec3::new(-1.0, 0.0, -0.5), Vec3::new(1.5, 1.0, 1.0))));
    case.objects.push(Object::caster("right", cuboid(Vec3::new(0.5, 0.0, -0.5), Vec3::new(1.0, 1.8, 1.0))));
    let (_, shadowed) = check("touching boxes", &case.scene());
    assert!(shadowed > 300);
}

#[test]
fn ten_kilometres_from_the_origin() {
    let far = [10_000.0, 0.0, 10_000.0];
    let mut case = Case::new([10_005.0, 4.0, 10_006.0], [10_000.0, 0.5, 10_000.0], OBLIQUE);
    case.objects.push(Object::caster("far box", cuboid(Vec3::new(-0.5, 0.0, -0.5), Vec3::new(1.0, 2.0, 1.0))).at(far));
    let scene = case.scene();
    assert!(scene.geometry.bounds().1.x > 9_999.0);
    let (_, shadowed) = check("10 km", &scene);
    assert!(shadowed > 300);
}

#[test]
fn sphere_of_a_million_triangles() {
    let mut case = Case::new([3.0, 2.5, 3.5], [0.0, 0.6, 0.0], OBLIQUE);
    case.size = (128, 96);
    case.objects.push(Object::caster("sphere", sphere(1_000_000, Vec3::splat(0.7))));
    let scene = case.scene();
    assert!(
        scene.geometry.triangle_count() > 950_000
            && daylit::renderer::shadows::volumes::twin::volume_mesh(&scene).casters[0].closed()
    );
    let (_, shadowed) = check("1M sphere", &scene);
    assert!(shadowed > 1000);
}

#[test]
fn single_sided_sheet_lit_from_behind() {
    // The camera sees the sheet's front (+Z); the sun is behind it (-Z side, up).
    let mut case = Case::new([0.5, 2.0, 6.0], [0.0, 0.8, 0.0], Vec3::new(0.2, 0.8, -0.6));
    case.objects.push(Object::caster("sheet", sheet(Vec3::ZERO, 2.0, 2.0)));
    let scene = case.scene();
    let (_, shadowed) = check("sheet from behind", &scene);
    // The sheet itself faces away from the sun (visibility 0) and shadows the ground in front.
    assert!(shadowed > 1500);
}

#[test]
fn sun_one_degree_above_the_horizon_casts_a_long_shadow() {
    let e = 1f32.to_radians();
    let mut case = Case::new([-6.0, 6.0, 8.0], [8.0, 0.0, 0.0], Vec3::new(-e.cos(), e.sin(), 0.0));
    case.ground = Some(200.0);
    case.objects.push(Object::caster("post", cuboid(Vec3::new(-0.3, 0.0, -0.3), Vec3::new(0.6, 1.0, 0.6))));
    let scene = case.scene();
    // A 1 m post at 1 degree: a 57 m shadow.
    let (_, shadowed) = check("sun at 1 degree", &scene);
    assert!(shadowed > 200);
}

#[test]
fn sun_exactly_in_the_plane_of_a_face() {
    // To the sun: (1, 1, 0) exactly, in the plane of the box's +Z and -Z faces.
    let mut case = Case::new([3.0, 3.0, 5.0], [0.5, 0.5, 0.5], Vec3::new(1.0, 1.0, 0.0));
    case.objects.push(Object::caster("box", cuboid(Vec3::ZERO, Vec3::new(1.0, 1.5, 1.0))));
    let scene = case.scene();
    assert_eq!(scene.lighting.sun_direction.0.z, 0.0);
    let (_, shadowed) = check("sun in a face plane", &scene);
    assert!(shadowed > 300);
}

#[test]
fn camera_inside_a_shadow_volume_looking_at_the_ground() {
    // A roof over the camera's head: the camera sits in its shadow volume.
    for clamp in [true, false] {
        let mut case = Case::new([0.0, 1.6, 0.0], [0.5, 0.0, 3.0], Vec3::new(0.1, 1.0, 0.1));
        case.objects.push(Object::caster("roof", cuboid(Vec3::new(-3.0, 3.0, -3.0), Vec3::new(6.0, 0.2, 5.0))));
        let mut scene = case.scene();
        scene.file.shadows.volume_clamp = clamp;
        let mesh = daylit::renderer::shadows::volumes::twin::volume_mesh(&scene);
        let (_, frame) = frame_params(&scene, &mesh, capacities(&mesh, u64::MAX));
        assert_eq!(classify(mesh.casters[0].lo, mesh.casters[0].hi, &frame).mode, CasterMode::DepthFail);
        let (_, shadowed) = check(&format!("camera in shadow (clamp {clamp})"), &scene);
        assert!(shadowed > 3000);
    }
}

#[test]
fn near_plane_cutting_a_volume() {
    // A 1.5 m near plane: the near-plane rectangle slices through the box's volume.
    for clamp in [true, false] {
        let mut case = Case::new([0.0, 1.0, 3.0], [0.0, 0.5, 0.0], Vec3::new(0.0, 1.0, 0.25));
        case.near = 1.5;
        case.objects.push(Object::caster("box", cuboid(Vec3::new(-0.6, 1.2, 1.2), Vec3::new(1.2, 0.3, 0.6))));
        case.objects.push(Object::caster("block", cuboid(Vec3::new(-0.5, 0.0, -0.5), Vec3::new(1.0, 1.0, 1.0))));
        let mut scene = case.scene();
        scene.file.shadows.volume_clamp = clamp;
        let mesh = daylit::renderer::shadows::volumes::twin::volume_mesh(&scene);
        let (_, frame) = frame_params(&scene, &mesh, capacities(&mesh, u64::MAX));
        assert_eq!(classify(mesh.casters[0].lo, mesh.casters[0].hi, &frame).mode, CasterMode::DepthFail);
        let (_, shadowed) = check(&format!("near plane cuts (clamp {clamp})"), &scene);
        assert!(shadowed > 300);
    }
}

#[test]
fn forced_depth_pass_is_wrong_with_the_camera_in_shadow_and_depth_fail_is_right() {
    // Why each caster chooses: with the camera inside the roof's volume, depth-pass counts the
    // ground under the roof as lit. The agreement rule must catch that, or the tests above could
    // pass for the wrong reason; forcing depth-fail everywhere stays exact.
    use daylit::scene::description::VolumeCounting;
    let mut case = Case::new([0.0, 1.6, 0.0], [0.5, 0.0, 3.0], Vec3::new(0.1, 1.0, 0.1));
    case.objects.push(Object::caster("roof", cuboid(Vec3::new(-3.0, 3.0, -3.0), Vec3::new(6.0, 0.2, 5.0))));
    let mut scene = case.scene();
    scene.file.shadows.volume_counting = VolumeCounting::DepthPass;
    let (gpu, cpu) = render_with_truth(&scene, SunSampling::Point);
    let a = agreement(&gpu.aovs[&Aov::Visibility], &cpu.aovs[&Aov::Visibility], gpu.width, gpu.height);
    assert!(a.away_from_edges > 1000, "forced depth-pass should be wrong here: {a:?}");
    scene.file.shadows.volume_counting = VolumeCounting::DepthFail;
    let (gpu, cpu) = render_with_truth(&scene, SunSampling::Point);
    assert_matches_truth("forced depth-fail", &gpu, &cpu, 0.999);
}
