//! `[camera] gltf_camera = "NAME"`: a perspective camera of an object's glTF file becomes the
//! scene's camera, placed by its node and the object (roll included), with its field of view
//! and its aspect ratio; a name that is not there is refused with the names that are.

#[path = "../common/mod.rs"]
mod common;

use base64::Engine as _;
use daylit::scene::Scene;
use glam::{DQuat, DVec3};
use serde_json::json;

/// A file with a triangle and two cameras: "Overview" under a node rotated and rolled, and an
/// orthographic one daylit cannot use.
fn file(dir: &std::path::Path) {
    let b: Vec<u8> =
        [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]].iter().flatten().flat_map(|c| c.to_le_bytes()).collect();
    // Turned 30 degrees about y, then rolled 10 degrees about its own view axis.
    let q = DQuat::from_rotation_y(30f64.to_radians()) * DQuat::from_rotation_z(10f64.to_radians());
    let doc = json!({
        "asset": { "version": "2.0" },
        "scene": 0,
        "scenes": [{ "nodes": [0, 1, 2] }],
        "nodes": [
            { "mesh": 0 },
            { "name": "camera node", "camera": 0, "translation": [1.0, 2.0, 3.0], "rotation": [q.x, q.y, q.z, q.w] },
            { "camera": 1 }
        ],
        "cameras": [
            { "name": "Overview", "type": "perspective", "perspective": { "yfov": 0.8, "aspectRatio": 2.0, "znear": 0.1 } },
            { "name": "Plan", "type": "orthographic", "orthographic": { "xmag": 1.0, "ymag": 1.0, "znear": 0.1, "zfar": 10.0 } }
        ],
        "meshes": [{ "primitives": [{ "attributes": { "POSITION": 0 } }] }],
        "accessors": [{ "bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 0.0] }],
        "bufferViews": [{ "buffer": 0, "byteLength": 36 }],
        "buffers": [{ "byteLength": 36, "uri": format!("data:application/octet-stream;base64,{}", base64::engine::general_purpose::STANDARD.encode(&b)) }]
    });
    std::fs::write(dir.join("cameras.gltf"), doc.to_string()).unwrap();
}

fn scene(dir: &std::path::Path, camera: &str) -> Result<Scene, String> {
    let text = format!(
        r#"
[site]
latitude = 48.0
longitude = 11.0
[time]
utc = "2024-06-21T10:00:00Z"
[output]
width = 200
height = 100
[camera]
{camera}
[[object]]
name = "model"
gltf = "cameras.gltf"
translation = [10.0, 0.0, 0.0]
"#
    );
    let path = dir.join("scene.toml");
    std::fs::write(&path, &text).unwrap();
    Scene::load(&path).map_err(|e| e.to_string())
}

#[test]
fn a_gltf_camera_places_the_scene_camera_with_its_roll_field_of_view_and_aspect() {
    let dir = common::temp_dir("gltf-camera");
    file(&dir);
    let s = scene(&dir, "gltf_camera = \"Overview\"").unwrap_or_else(|e| panic!("{e}"));
    let c = &s.camera;
    let q = DQuat::from_rotation_y(30f64.to_radians()) * DQuat::from_rotation_z(10f64.to_radians());
    assert!(
        (c.position - DVec3::new(11.0, 2.0, 3.0)).length() < 1e-5,
        "the object's translation applies: {}",
        c.position
    );
    assert!((c.forward - q * DVec3::NEG_Z).length() < 1e-5, "looks down the node's -Z: {}", c.forward);
    assert!((c.up - q * DVec3::Y).length() < 1e-5, "keeps the roll: up {}", c.up);
    assert_eq!((c.width, c.height), (200, 100), "aspect 2 at the output's height");
    let fy = 50.0 / (0.4f64).tan();
    assert!(
        (c.fy - fy).abs() < 1e-5 * fy && (c.near - 0.1).abs() < 1e-6,
        "yfov 0.8 rad, znear 0.1: fy {} near {}",
        c.fy,
        c.near
    );
    // The node's name selects it too.
    assert!(scene(&dir, "gltf_camera = \"camera node\"").is_ok());
    // An unknown name is refused with the names there are; an orthographic one is not among them.
    let e = scene(&dir, "gltf_camera = \"Front\"").unwrap_err();
    assert!(e.contains("'Front'") && e.contains("'Overview' (model)") && !e.contains("Plan"), "{e}");
    // It places the camera alone.
    let e = scene(&dir, "gltf_camera = \"Overview\"\nposition = [1.0, 1.0, 1.0]").unwrap_err();
    assert!(e.contains("leave out position"), "{e}");
    // Without either, the message says what to give.
    let e = scene(&dir, "vfov_deg = 40.0").unwrap_err();
    assert!(e.contains("position and target") && e.contains("gltf_camera"), "{e}");
}
