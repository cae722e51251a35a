//! AR composition on the test clip (`assets/scenes/ar.toml`), all on lavapipe under full
//! validation: the board posed from the GPU-rendered clip, the scene rendered from that pose
//! with and without the virtual box, the frame composited. The virtual box's shadow in the
//! composited frame must match the shadow the renderer puts there when the same scene is
//! rendered directly with the box in it (IoU ≥ 0.9), and point the way the clip's real box's
//! shadow points (within 2°). A proxy of the real box takes the virtual shadows and hides
//! the virtual objects behind it.

#[path = "../common/mod.rs"]
mod common;

use daylit::ar::composite::{composite_frame, ExposureMode, PixelKind};
use daylit::ar::detect::{detect_grey, DetectOptions};
use daylit::ar::pose;
use daylit::ar::source::{FrameSource, TestSource};
use daylit::ar::tags::Board;
use daylit::profile::Profiler;
use daylit::renderer::ar::clip::TestClip;
use daylit::renderer::ar::view::{camera_from_pose, ground_point, marker_to_scene, to_marker_plane};
use daylit::renderer::ar::{with_objects, DifferentialRenderer, RenderedScene};
use daylit::scene::{Aov, Camera, Scene};
use daylit::shading::srgb_decode;
use glam::{DVec2, DVec3};

fn luminance(rgb: &[u8]) -> f32 {
    let l = |v: u8| srgb_decode(f32::from(v) / 255.0);
    0.2126 * l(rgb[0]) + 0.7152 * l(rgb[1]) + 0.0722 * l(rgb[2])
}

/// The shadow's direction on the ground (degrees in the marker frame): from the caster's
/// footprint centre to the centroid of the shadow's tip, the part within `tip` of its
/// farthest point. The tip is the shadow of the box's top, which the box cannot hide from
/// the camera, so two boxes seen from different sides compare alike; each pixel is weighted by
/// the ground area it sees (pixels near the camera see less of it).
fn shadow_direction_deg(
    camera: &Camera,
    to_scene: glam::DMat3,
    mask: &[bool],
    width: usize,
    centre: DVec2,
    tip: f64,
) -> f64 {
    let on_ground = |u: f64, v: f64| ground_point(camera, u, v).map(|g| to_marker_plane(to_scene, g));
    let mut points = Vec::new();
    for (i, _) in mask.iter().enumerate().filter(|(_, &m)| m) {
        let (x, y) = ((i % width) as f64, (i / width) as f64);
        let corners = [(x, y), (x + 1.0, y), (x + 1.0, y + 1.0), (x, y + 1.0)].map(|(u, v)| on_ground(u, v));
        if let (Some(p), [Some(a), Some(b), Some(c), Some(d)]) = (on_ground(x + 0.5, y + 0.5), corners) {
            points.push((p, 0.5 * ((c - a).perp_dot(d - b)).abs()));
        }
    }
    assert!(points.len() > 50, "a shadow of {} pixels", points.len());
    let farthest = points.iter().map(|(p, _)| p.distance(centre)).fold(0.0, f64::max);
    let (mut sum, mut total) = (DVec2::ZERO, 0.0);
    for (p, area) in points.iter().filter(|(p, _)| p.distance(centre) >= farthest - tip) {
        sum += *p * *area;
        total += area;
    }
    let d = sum / total - centre;
    d.y.atan2(d.x).to_degrees()
}

fn angle_between_deg(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(360.0);
    d.min(360.0 - d)
}

#[test]
fn the_virtual_shadow_matches_the_direct_render_and_points_with_the_real_one() {
    let (instance, device) = common::gpu();
    {
        let (scene, ar, board, to_scene, k) = common::ar::default_scene();
        let (w, h) = (640usize, 480usize);
        let frames = 3;
        let clip = TestClip::new(&device, &scene, board.clone()).unwrap();
        let mut source = TestSource::with_renderer(k, Box::new(clip), w, h, frames);
        let mut differential = DifferentialRenderer::new(&device, &scene).unwrap();
        // The scene rendered directly: its real and virtual boxes both in it.
        let mut objects = ar.test_objects.clone();
        objects.extend(scene.file.objects.clone());
        let mut direct = RenderedScene::new(&device, with_objects(&scene, objects).unwrap()).unwrap();
        let mut real_clip =
            RenderedScene::new(&device, with_objects(&scene, ar.test_objects.clone()).unwrap()).unwrap();
        let footprint = |o: &daylit::scene::description::ObjectDesc| {
            to_marker_plane(to_scene, DVec3::new(o.translation[0], 0.0, o.translation[2]))
        };
        let (virtual_centre, real_centre) = (footprint(&scene.file.objects[0]), footprint(&ar.test_objects[0]));
        let mut profiler = Profiler::default();
        let mut worst = (1.0f64, 0.0f64);
        for _ in 0..frames {
            let frame = source.next_frame().unwrap().unwrap();
            let truth = frame.truth.unwrap();
            let tags = detect_grey(w, h, w, &frame.grey(), &DetectOptions::default()).unwrap();
            let (mut plane, mut pixels) = (Vec::new(), Vec::new());
            for t in &tags {
                plane.extend(board.corners(t.id).unwrap());
                pixels.extend(t.corners.iter().map(|c| DVec2::new(c[0], c[1])));
            }
            let candidates = pose::estimate(&k, &plane, &pixels).unwrap();
            let estimated = pose::choose(&candidates, None).unwrap().pose;
            assert!(estimated.rotation_difference_deg(&truth) < 0.5, "the pose is good enough to composite with");

            let camera = camera_from_pose(&estimated, &k, to_scene, w as u32, h as u32);
            let r = differential.render(camera, &mut profiler).unwrap();
            for f in [&r.with, &r.without] {
                assert_eq!(f.find_non_finite(), None, "the renderings are finite");
            }
            let (with, without) = r.views().unwrap();
            let fallback = scene.lighting.exposure_scale;
            let out = composite_frame(&frame.rgb, with, without, ExposureMode::Estimate { fallback }).unwrap();
            assert!(out.exposure_estimated && out.exposure.is_finite() && out.exposure > 0.0);

            // The truth: the scene rendered from the true pose with the virtual box in it.
            let true_camera = camera_from_pose(&truth, &k, to_scene, w as u32, h as u32);
            let aovs = [Aov::Depth, Aov::Visibility];
            let d = direct.render(true_camera, &aovs, &mut profiler).unwrap();
            let c = real_clip.render(true_camera, &aovs, &mut profiler).unwrap();
            assert_eq!(d.find_non_finite(), None);
            let (dv, dd) = (&d.aovs[&Aov::Visibility], &d.aovs[&Aov::Depth]);
            let (cv, cd) = (&c.aovs[&Aov::Visibility], &c.aovs[&Aov::Depth]);
            let n = w * h;
            // Pixels the virtual box covers in either frame say nothing of its shadow.
            let covered: Vec<bool> =
                (0..n).map(|i| out.kinds[i] == PixelKind::Object || dd[i] < cd[i] * (1.0 - 1e-3)).collect();
            let expected: Vec<bool> = (0..n).map(|i| !covered[i] && dv[i] < 0.5 && cv[i] >= 0.5).collect();
            let darkened: Vec<bool> = (0..n)
                .map(|i| {
                    let (before, after) = (luminance(&frame.rgb[3 * i..]), luminance(&out.rgb[3 * i..]));
                    !covered[i] && out.kinds[i] == PixelKind::Real && before > 1e-3 && after < 0.6 * before
                })
                .collect();
            let both = (0..n).filter(|&i| expected[i] && darkened[i]).count();
            let either = (0..n).filter(|&i| expected[i] || darkened[i]).count();
            let iou = both as f64 / either.max(1) as f64;
            assert!(either > 500, "the virtual shadow is in view ({either} pixels)");

            // The clip's real shadow, and the direction of both on the ground.
            let real: Vec<bool> = (0..n).map(|i| cv[i] < 0.5 && (cd[i] - dd[i]).abs() <= 1e-3 * cd[i]).collect();
            let tip = 0.8 * scene.file.objects[0].scale[1];
            let real_deg = shadow_direction_deg(&true_camera, to_scene, &real, w, real_centre, tip);
            let virtual_deg = shadow_direction_deg(&true_camera, to_scene, &darkened, w, virtual_centre, tip);
            let between = angle_between_deg(real_deg, virtual_deg);
            eprintln!(
                "frame {}: shadow IoU {iou:.3} ({both} of {either} px); real {real_deg:.2} deg, virtual {virtual_deg:.2} deg, {between:.2} apart",
                frame.index
            );
            worst = (worst.0.min(iou), worst.1.max(between));
        }
        eprintln!("worst IoU {:.3}, worst direction difference {:.2} deg", worst.0, worst.1);
        assert!(worst.0 >= 0.9, "IoU {}", worst.0);
        assert!(worst.1 <= 2.0, "directions {} deg apart", worst.1);
    }
    common::assert_no_validation_messages(&instance);
}

#[test]
fn a_proxy_takes_virtual_shadows_and_hides_what_stands_behind_it() {
    let (instance, device) = common::gpu();
    {
        let mut scene = Scene::load(&common::repo_path("assets/scenes/ar.toml")).unwrap();
        let ar = scene.file.ar.clone().unwrap();
        assert_eq!(ar.proxies.len(), 1, "the clip's real box has its proxy");
        let m = &ar.marker;
        let board = Board::grid(m.id, m.columns as usize, m.rows as usize, m.size_m, m.pitch()).unwrap();
        let to_scene = marker_to_scene(m, scene.file.site.north_heading_deg);
        let k = ar.camera.intrinsics().unwrap();
        let (w, h, n) = (640usize, 480usize, 640 * 480);
        let clip = TestClip::new(&device, &scene, board).unwrap();
        let mut source = TestSource::with_renderer(k, Box::new(clip), w, h, 1);
        let frame = source.next_frame().unwrap().unwrap();
        let camera = camera_from_pose(frame.truth.as_ref().unwrap(), &k, to_scene, w as u32, h as u32);

        // Two virtual boxes by the real one: a tall one behind it as the camera sees it, and
        // one between it and the sun, whose shadow falls on it.
        let real = DVec3::from_array(ar.proxies[0].translation);
        let away = DVec3::new(real.x - camera.position.x, 0.0, real.z - camera.position.z).normalize();
        let sun = scene.lighting.sun_direction.0.as_dvec3();
        let towards_sun = DVec3::new(sun.x, 0.0, sun.z).normalize();
        let mut behind = ar.proxies[0].clone();
        (behind.name, behind.scale) = (Some("behind".into()), [0.16; 3]);
        behind.translation = (real + 0.22 * away).to_array();
        let mut caster = ar.proxies[0].clone();
        caster.name = Some("caster".into());
        caster.translation = (real + 0.15 * towards_sun).to_array();
        scene.file.objects = vec![behind, caster];
        let mut no_proxy = scene.clone();
        no_proxy.file.ar.as_mut().unwrap().proxies.clear();

        let mut profiler = Profiler::default();
        let with_proxy = DifferentialRenderer::new(&device, &scene).unwrap().render(camera, &mut profiler).unwrap();
        let plain = DifferentialRenderer::new(&device, &no_proxy).unwrap().render(camera, &mut profiler).unwrap();
        let mode = ExposureMode::Estimate { fallback: scene.lighting.exposure_scale };
        let (a, b) = with_proxy.views().unwrap();
        let out = composite_frame(&frame.rgb, a, b, mode).unwrap();
        let (a, b) = plain.views().unwrap();
        let naive = composite_frame(&frame.rgb, a, b, mode).unwrap();

        // Where the real box is: the proxy nearer than the ground.
        let ground_depth = &plain.without.aovs[&Aov::Depth];
        let proxy_depth = &with_proxy.without.aovs[&Aov::Depth];
        let virtual_depth = &plain.with.aovs[&Aov::Depth];
        let on_box: Vec<bool> =
            (0..n).map(|i| proxy_depth[i] > 0.0 && proxy_depth[i] < ground_depth[i] * (1.0 - 1e-3)).collect();
        let hidden: Vec<bool> = (0..n)
            .map(|i| on_box[i] && virtual_depth[i] > 0.0 && virtual_depth[i] > proxy_depth[i] * (1.0 + 1e-3))
            .collect();
        let count = |f: &dyn Fn(usize) -> bool| (0..n).filter(|&i| f(i)).count();
        let box_px = count(&|i| on_box[i]);
        let drawn_over = count(&|i| hidden[i] && naive.kinds[i] == PixelKind::Object);
        let still_drawn = count(&|i| hidden[i] && out.kinds[i] == PixelKind::Object);
        eprintln!("box {box_px} px; a virtual box behind it drawn over {drawn_over} px without the proxy, {still_drawn} with it");
        assert!(box_px > 1000 && drawn_over > 200, "the case is in view");
        assert_eq!(still_drawn, 0, "the proxy hides what is behind it");

        // The caster's shadow on the box: darkened box pixels against the renderer's own
        // visibility with the real box and the virtual ones all in the scene.
        let mut all = ar.test_objects.clone();
        all.extend(scene.file.objects.clone());
        let mut direct = RenderedScene::new(&device, with_objects(&scene, all).unwrap()).unwrap();
        let mut real_only =
            RenderedScene::new(&device, with_objects(&scene, ar.test_objects.clone()).unwrap()).unwrap();
        let aovs = [Aov::Depth, Aov::Visibility];
        let d = direct.render(camera, &aovs, &mut profiler).unwrap();
        let r = real_only.render(camera, &aovs, &mut profiler).unwrap();
        let (dv, rv) = (&d.aovs[&Aov::Visibility], &r.aovs[&Aov::Visibility]);
        let visible_box: Vec<bool> = (0..n).map(|i| on_box[i] && out.kinds[i] == PixelKind::Real).collect();
        let expected: Vec<bool> = (0..n).map(|i| visible_box[i] && dv[i] < 0.5 && rv[i] >= 0.5).collect();
        let darkened: Vec<bool> = (0..n)
            .map(|i| {
                let (before, after) = (luminance(&frame.rgb[3 * i..]), luminance(&out.rgb[3 * i..]));
                visible_box[i] && before > 1e-3 && after < 0.6 * before
            })
            .collect();
        let both = count(&|i| expected[i] && darkened[i]);
        let either = count(&|i| expected[i] || darkened[i]);
        let iou = both as f64 / either.max(1) as f64;
        eprintln!("the virtual shadow on the real box: IoU {iou:.3} ({both} of {either} px)");
        assert!(either > 100, "the caster's shadow falls on the box ({either} px)");
        assert!(iou >= 0.8, "IoU {iou}");
    }
    common::assert_no_validation_messages(&instance);
}
