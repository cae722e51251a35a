//! The sky fit on a clip the GPU renderer drew at a known turbidity, seen through a camera with
//! a white balance of its own: the fit recovers the turbidity, the exposure and the white
//! balance (lavapipe, full validation).

#[path = "../common/mod.rs"]
mod common;

use daylit::ar::pose::Pose;
use daylit::ar::sky_fit::{fit, sky_samples};
use daylit::ar::source::ClipRenderer;
use daylit::ar::tags::Board;
use daylit::renderer::ar::clip::TestClip;
use daylit::renderer::ar::view::{camera_from_pose, enu_to_scene, marker_to_scene};
use daylit::scene::Scene;
use daylit::shading::{srgb_decode, srgb_encode};
use glam::DVec3;

#[test]
fn a_clip_rendered_at_a_known_turbidity_gives_it_back() {
    let (instance, device) = common::gpu();
    {
        let base = Scene::load(&common::repo_path("assets/scenes/ar.toml")).unwrap();
        let ar = base.file.ar.clone().unwrap();
        let k = ar.camera.intrinsics().unwrap();
        let to_scene = marker_to_scene(&ar.marker, base.file.site.north_heading_deg);
        let scene_to_enu = enu_to_scene(base.file.site.north_heading_deg).transpose();
        let board = Board::grid(0, 2, 2, 0.12, 0.18).unwrap();
        // A camera 1.5 m up looking 12° above the horizon, 30° left of the sun's azimuth.
        let az = (base.lighting.sun.azimuth_deg - 30.0).to_radians();
        let look = DVec3::new(
            az.sin() * 12f64.to_radians().cos(),
            az.cos() * 12f64.to_radians().cos(),
            12f64.to_radians().sin(),
        );
        let eye = DVec3::new(0.0, 0.0, 1.5);
        let pose = Pose::looking_at(eye, eye + look);
        let gains = [1.12, 1.0, 0.86];
        let mut worst = 0.0f64;
        for turbidity in [2.5, 4.5, 7.0] {
            let mut scene = base.clone();
            scene.file.sky.turbidity = turbidity;
            scene.relight();
            let mut clip = TestClip::new(&device, &scene, board.clone()).unwrap();
            let rgb = clip.render(&k, &pose, 640, 480).unwrap();
            // The camera's own white balance, applied in linear light.
            let balanced: Vec<u8> = rgb
                .chunks_exact(3)
                .flat_map(|p| {
                    [0, 1, 2].map(|c| {
                        let v = srgb_decode(f32::from(p[c]) / 255.0) * gains[c] as f32;
                        (srgb_encode(v.clamp(0.0, 1.0)) * 255.0 + 0.5).floor() as u8
                    })
                })
                .collect();
            let camera = camera_from_pose(&pose, &k, to_scene, 640, 480);
            let samples = sky_samples(&balanced, &camera, scene_to_enu, scene.lighting.sun.enu(), 6000);
            let f = fit(&samples, scene.file.sky.model, scene.file.sky.ground_albedo, &scene.lighting.sun).unwrap();
            eprintln!("turbidity {turbidity}: fitted {f:?}");
            let expected_exposure = clip.exposure as f64;
            assert!((f.turbidity - turbidity).abs() < 0.25, "turbidity {turbidity}: {f:?}");
            assert!((f.exposure / expected_exposure - 1.0).abs() < 0.05, "exposure {expected_exposure}: {f:?}");
            assert!(
                (f.white_balance[0] - gains[0]).abs() < 0.03 && (f.white_balance[2] - gains[2]).abs() < 0.03,
                "{f:?}"
            );
            assert!(f.residual < 0.05 && f.pixels > 1000, "{f:?}");
            worst = worst.max((f.turbidity - turbidity).abs());
        }
        eprintln!("worst turbidity error {worst:.3}");
    }
    common::assert_no_validation_messages(&instance);
}
