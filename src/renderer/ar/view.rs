//! Where the marker frame sits in the scene, and the renderer's camera for a marker pose.
//!
//! The marker's origin is the scene's origin and its ground plane the scene's ground (y = 0).
//! Its axes turn into the scene's through east-north-up: the marker's +y points `heading_deg`
//! east of true north (`MarkerDesc::marker_to_enu`), and the scene's heading of north
//! (`[site] north_heading_deg`) places east, north and up in scene space. The pose is the
//! OpenCV camera's (x right, y down, z forward); the renderer's camera looks along `forward`
//! with `up` against the image's rows.

use glam::{DMat3, DVec2, DVec3};

use crate::ar::pose::{Intrinsics, Pose};
use crate::camera::Camera;
use crate::scene::ar_settings::MarkerDesc;

/// Marker frame to scene space (a rotation; the origins coincide).
pub fn marker_to_scene(marker: &MarkerDesc, north_heading_deg: f64) -> DMat3 {
    enu_to_scene(north_heading_deg) * marker.marker_to_enu()
}

/// East-north-up to scene space (Y up), for the scene's heading of north.
pub fn enu_to_scene(north_heading_deg: f64) -> DMat3 {
    let (s, c) = north_heading_deg.to_radians().sin_cos();
    let east = DVec3::new(c, 0.0, s);
    let north = DVec3::new(s, 0.0, -c);
    DMat3::from_cols(east, north, DVec3::Y)
}

/// The renderer's camera seeing what the pose's camera sees: the same centre, axes and
/// intrinsics, `width` × `height` pixels.
pub fn camera_from_pose(pose: &Pose, k: &Intrinsics, to_scene: DMat3, width: u32, height: u32) -> Camera {
    // The camera's axes in the marker frame are the rows of R.
    let rt = pose.rotation.transpose();
    let axis = |v: DVec3| (to_scene * (rt * v)).normalize();
    Camera {
        position: to_scene * pose.camera_in_marker(),
        forward: axis(DVec3::Z),
        right: axis(DVec3::X),
        up: -axis(DVec3::Y),
        fx: k.fx,
        fy: k.fy,
        cx: k.cx,
        cy: k.cy,
        near: 0.01,
        width,
        height,
    }
}

/// The marker pose of a camera at `position` looking at `target` (scene space), for
/// markerless AR: `camera_from_pose` of it gives that camera back.
pub fn pose_from_camera(position: DVec3, target: DVec3, to_scene: DMat3) -> Pose {
    let to_marker = to_scene.transpose();
    Pose::looking_at(to_marker * position, to_marker * target)
}

/// Where the ray through image point (u, v) meets the ground (scene y = 0), in scene space,
/// if it does in front of the camera. Image points are continuous: pixel (x, y)'s centre is
/// (x + 0.5, y + 0.5), as in `Camera::primary_ray`.
pub fn ground_point(camera: &Camera, u: f64, v: f64) -> Option<DVec3> {
    let ray = camera.forward + (u - camera.cx) / camera.fx * camera.right - (v - camera.cy) / camera.fy * camera.up;
    if ray.y > -1e-12 {
        return None;
    }
    let t = -camera.position.y / ray.y;
    (t > 0.0 && t.is_finite()).then(|| camera.position + t * ray)
}

/// A scene point's marker-frame ground coordinates.
pub fn to_marker_plane(to_scene: DMat3, p: DVec3) -> DVec2 {
    (to_scene.transpose() * p).truncate()
}

/// The intrinsics of a calibration made at `calibrated` (width, height) used at another
/// size: one scale for both focal lengths (from the heights), the principal point kept at
/// the same place relative to the centre. The test source renders at any size this way.
pub fn scale_intrinsics(k: &Intrinsics, calibrated: (f64, f64), width: u32, height: u32) -> Intrinsics {
    let s = height as f64 / calibrated.1;
    Intrinsics {
        fx: k.fx * s,
        fy: k.fy * s,
        cx: width as f64 / 2.0 + (k.cx - calibrated.0 / 2.0) * s,
        cy: height as f64 / 2.0 + (k.cy - calibrated.1 / 2.0) * s,
    }
}

#[cfg(test)]
mod tests {
    use crate::renderer::ar::view::*;

    #[test]
    fn a_scene_camera_becomes_a_pose_and_back() {
        let marker: MarkerDesc = toml::from_str("size_m = 0.1\nheading_deg = 30.0").unwrap();
        let to_scene = marker_to_scene(&marker, 20.0);
        let k = Intrinsics::new(700.0, 700.0, 320.0, 240.0).unwrap();
        let (position, target) = (DVec3::new(0.4, 1.1, 0.9), DVec3::new(-0.1, 0.0, 0.05));
        let c = camera_from_pose(&pose_from_camera(position, target, to_scene), &k, to_scene, 640, 480);
        assert!((c.position - position).length() < 1e-9, "{:?}", c.position);
        assert!((c.forward - (target - position).normalize()).length() < 1e-9);
        assert!(c.up.y > 0.0 && c.right.y.abs() < 1e-9, "level and upright: {:?} {:?}", c.up, c.right);
    }

    fn marker(heading_deg: f64) -> MarkerDesc {
        toml::from_str(&format!("size_m = 0.1\nheading_deg = {heading_deg}")).unwrap()
    }

    #[test]
    fn the_renderers_camera_projects_marker_points_where_the_pose_does() {
        let k = Intrinsics::new(700.0, 690.0, 330.0, 235.0).unwrap();
        for (heading, north) in [(0.0, 0.0), (30.0, 0.0), (-75.0, 20.0), (160.0, -40.0)] {
            let to_scene = marker_to_scene(&marker(heading), north);
            let pose = Pose::orbiting(DVec3::new(0.1, -0.05, 0.0), 1.3, 35.0, 70.0 + heading);
            let camera = camera_from_pose(&pose, &k, to_scene, 660, 470);
            let vp = camera.view_projection().as_dmat4();
            for m in [DVec3::ZERO, DVec3::new(0.2, 0.1, 0.0), DVec3::new(-0.3, 0.25, 0.15)] {
                let expected = k.project(pose.to_camera(m));
                let clip = vp * (to_scene * m).extend(1.0);
                let ndc = clip.truncate() / clip.w;
                let px = DVec2::new((ndc.x + 1.0) * 330.0, (ndc.y + 1.0) * 235.0);
                assert!(px.distance(expected) < 1e-3, "{px} against {expected}");
                // And back: the ground point under that pixel is the marker point.
                if m.z == 0.0 {
                    let g = ground_point(&camera, expected.x, expected.y).unwrap();
                    assert!(to_marker_plane(to_scene, g).distance(m.truncate()) < 1e-9);
                }
            }
        }
    }

    #[test]
    fn the_marker_heading_turns_its_y_axis_from_north_towards_east() {
        let to_scene = marker_to_scene(&marker(90.0), 0.0);
        // Marker +y points east: scene +X; marker +x then points south: scene +Z.
        assert!((to_scene * DVec3::Y - DVec3::X).length() < 1e-12);
        assert!((to_scene * DVec3::X - DVec3::Z).length() < 1e-12);
        assert!((to_scene * DVec3::Z - DVec3::Y).length() < 1e-12);
    }
}
