//! The bundled AR scene as the AR tests start from it.

use daylit::ar::pose::Intrinsics;
use daylit::ar::tags::Board;
use daylit::renderer::ar::view::marker_to_scene;
use daylit::scene::ar_settings::ArDesc;
use daylit::scene::Scene;

/// `assets/scenes/ar.toml`, its `[ar]` table, its board, the marker-to-scene rotation and the
/// calibration's intrinsics.
pub fn default_scene() -> (Scene, ArDesc, Board, glam::DMat3, Intrinsics) {
    let scene = Scene::load(&super::repo_path("assets/scenes/ar.toml")).unwrap();
    let ar = scene.file.ar.clone().unwrap();
    let m = &ar.marker;
    let board = Board::grid(m.id, m.columns as usize, m.rows as usize, m.size_m, m.pitch()).unwrap();
    let to_scene = marker_to_scene(m, scene.file.site.north_heading_deg);
    let k = ar.camera.intrinsics().unwrap();
    (scene, ar, board, to_scene, k)
}
