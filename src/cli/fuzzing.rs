//! Entry points for the fuzz targets in `fuzz/` and for the test that replays their corpus on
//! stable Rust (`tests/cli/fuzz_corpus.rs`). Each takes arbitrary bytes and must return, never
//! panic: an `Err` is a correct answer to a bad input. Nothing here touches the disk.

use std::path::Path;

use glam::{Mat4, Vec3};

use crate::cli::batch::{Batch, Columns, Get};
use crate::cli::sky::BatchModel;
use crate::scene::geometry::{MeshData, SceneGeometry};
use crate::scene::gltf;
use crate::scene::gltf::container::NoFiles;
use crate::scene::Scene;
use crate::sun::Algorithm;

/// A scene file. Every `[[object]]` gets the same small in-memory mesh, so placement and the
/// geometry checks run without reading files.
pub fn scene_toml(bytes: &[u8]) -> Result<(), String> {
    let text = std::str::from_utf8(bytes).map_err(|e| e.to_string())?;
    let mesh = |_: &Path, _: &gltf::NodeFilter| -> Result<MeshData, gltf::GltfError> {
        Ok(MeshData {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y],
            normals: vec![Vec3::Z; 3],
            albedo: vec![Vec3::splat(0.5); 3],
            indices: vec![0, 1, 2],
            ..MeshData::default()
        })
    };
    let scene = Scene::from_toml_with(Path::new("fuzz.toml"), text, &mesh).map_err(|e| e.to_string())?;
    check_scene(&scene)
}

/// What a loaded scene promises the renderer: finite light, camera and geometry.
fn check_scene(scene: &Scene) -> Result<(), String> {
    let l = &scene.lighting;
    let finite = l.sun_colour.is_finite()
        && l.sun_direction.0.is_finite()
        && l.exposure_scale.is_finite()
        && l.sky_sh.iter().all(|c| c.is_finite())
        && scene.camera.view_projection().is_finite();
    assert!(finite, "a scene that loads must have finite lighting and camera");
    assert!(scene.geometry.vertices.iter().all(|v| v.position.iter().chain(&v.normal).all(|c| c.is_finite())));
    Ok(())
}

/// A glTF or GLB file, loaded and flattened into scene geometry.
pub fn gltf(bytes: &[u8]) -> Result<(), String> {
    let mesh = gltf::load_gltf_bytes(bytes, &NoFiles, &mut |_| {})?;
    let mut g = SceneGeometry::default();
    g.push_object("fuzz", &mesh, Mat4::IDENTITY, true, true);
    g.check_extent()?;
    assert!(g.vertices.iter().all(|v| v.normal.iter().all(|c| c.is_finite())), "normals must be finite");
    Ok(())
}

/// A batch CSV. The first byte picks the batch (sun positions by each algorithm, sun events,
/// each sky model); the rest is the file.
pub fn batch_csv(bytes: &[u8]) -> Result<(), String> {
    let Some((&which, csv)) = bytes.split_first() else { return Err("empty".into()) };
    let keep_going = which & 0x80 != 0;
    let run = |columns: &Columns, row: &dyn Fn(&Get) -> Result<Vec<String>, String>| -> Result<(), String> {
        let batch = Batch::new(csv, "fuzz.csv", std::io::sink(), columns, keep_going)?;
        batch.run(row).map(|_| ())
    };
    use crate::cli::{sky, sun};
    match which & 0x7f {
        0 => run(&sun::POSITION_COLUMNS, &|g| sun::position_row(Algorithm::Spa, g)),
        1 => run(&sun::POSITION_COLUMNS, &|g| sun::position_row(Algorithm::Psa, g)),
        2 => run(&sun::POSITION_COLUMNS, &|g| sun::position_row(Algorithm::Preetham, g)),
        3 => run(&sun::EVENT_COLUMNS, &sun::events_row),
        4 => run(&sky::COLUMNS, &|g| sky::row(BatchModel::Preetham, g)),
        5 => run(&sky::COLUMNS, &|g| sky::row(BatchModel::PreethamReferenceCode, g)),
        _ => run(&sky::COLUMNS, &|g| sky::row(BatchModel::Hosek, g)),
    }
}
