//! `[camera] gltf_camera = "NAME"`: the scene's camera taken from a perspective camera of an
//! object's glTF file, placed by its node and the object.

use crate::camera::Camera;
use crate::scene::description::SceneFile;
use crate::scene::{geometry, InvalidScene};

/// A glTF camera of an object, placed in the scene: the object's name and the camera with its
/// node's transform taken through the object's.
pub type PlacedCamera = (String, geometry::MeshCamera);

/// The scene camera from the glTF camera `name` among the objects' files. Its node's -Z is
/// the view direction and +Y the up direction (glTF 2.0, 3.10.1); scale in the transform is
/// divided out. With an aspect ratio, the output's width follows it at the output's height.
pub fn camera(name: &str, file: &SceneFile, cameras: &[PlacedCamera]) -> Result<Camera, InvalidScene> {
    let d = &file.camera;
    if d.position != [0.0; 3] || d.target != [0.0; 3] || d.intrinsics.is_some() {
        return Err(InvalidScene::Value(
            "gltf_camera places the camera; leave out position, target and intrinsics".into(),
        ));
    }
    let found: Vec<&PlacedCamera> = cameras.iter().filter(|(_, c)| c.names.iter().any(|n| n == name)).collect();
    let (object, c) = match found.as_slice() {
        [one] => *one,
        [] => {
            let mut known: Vec<String> =
                cameras.iter().flat_map(|(o, c)| c.names.iter().map(move |n| format!("'{n}' ({o})"))).collect();
            known.dedup();
            let known = if known.is_empty() {
                "the objects' files have no perspective camera".to_string()
            } else {
                format!("the objects' cameras: {}", known.join(", "))
            };
            return Err(InvalidScene::Value(format!("no glTF camera is named '{name}' ({known})")));
        }
        more => {
            let objects: Vec<&str> = more.iter().map(|(o, _)| o.as_str()).collect();
            return Err(InvalidScene::Value(format!(
                "'{name}' names a camera in more than one object ({})",
                objects.join(", ")
            )));
        }
    };
    let m = c.node_to_mesh.as_dmat4();
    let position = m.transform_point3(glam::DVec3::ZERO);
    let forward = m.transform_vector3(glam::DVec3::NEG_Z).try_normalize();
    let up = m.transform_vector3(glam::DVec3::Y).try_normalize();
    let (Some(forward), Some(up)) = (forward, up) else {
        return Err(InvalidScene::Value(format!("camera '{name}' of object '{object}' has a degenerate transform")));
    };
    let right = forward.cross(up).try_normalize().ok_or_else(|| {
        InvalidScene::Value(format!("camera '{name}' of object '{object}': its view and up directions are parallel"))
    })?;
    if !position.is_finite() || position.abs().max_element() > geometry::MAX_COORDINATE_M as f64 {
        return Err(InvalidScene::Value(format!("camera '{name}' of object '{object}' lies at {position}")));
    }
    let height = file.output.height;
    let width = match c.aspect_ratio {
        Some(a) => ((height as f64 * a as f64).round() as u32).clamp(1, 16384),
        None => file.output.width,
    };
    let fy = 0.5 * height as f64 / (0.5 * c.yfov_rad as f64).tan();
    Ok(Camera {
        position,
        forward,
        right,
        up: right.cross(forward),
        fx: fy,
        fy,
        cx: 0.5 * width as f64,
        cy: 0.5 * height as f64,
        near: d.near_m.unwrap_or(c.znear as f64),
        width,
        height,
    })
}
