//! glTF 2.0 meshes: node transforms, triangle primitives, base colour factor times COLOR_0.
//! Textures are not sampled yet; a textured material is used with its factor and a warning.

use std::path::Path;

use glam::{Mat4, Vec3};

use super::geometry::{smooth_normals, MeshData};

/// Every triangle primitive of the file's default scene (or its first), flattened into one
/// mesh in the file's root space.
pub fn load_gltf(path: &Path) -> Result<MeshData, String> {
    let (doc, buffers, _images) =
        gltf::import(path).map_err(|e| format!("{}: cannot read glTF: {e}", path.display()))?;
    let scene = doc
        .default_scene()
        .or_else(|| doc.scenes().next())
        .ok_or_else(|| format!("{}: the file has no scene", path.display()))?;
    let mut out = MeshData::default();
    let mut warned_texture = false;
    for node in scene.nodes() {
        visit(path, &node, Mat4::IDENTITY, &buffers, &mut out, &mut warned_texture)?;
    }
    if out.indices.is_empty() {
        return Err(format!("{}: the scene has no triangles", path.display()));
    }
    Ok(out)
}

fn visit(
    path: &Path,
    node: &gltf::Node,
    parent: Mat4,
    buffers: &[gltf::buffer::Data],
    out: &mut MeshData,
    warned_texture: &mut bool,
) -> Result<(), String> {
    let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
    if let Some(mesh) = node.mesh() {
        let mesh_name = mesh.name().unwrap_or("<unnamed>").to_string();
        for (pi, prim) in mesh.primitives().enumerate() {
            let what = || format!("{}: mesh '{mesh_name}' primitive {pi}", path.display());
            if prim.mode() != gltf::mesh::Mode::Triangles {
                eprintln!("warning: {}: mode {:?} is not triangles, skipped", what(), prim.mode());
                continue;
            }
            let reader = prim.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
            let positions: Vec<Vec3> = reader
                .read_positions()
                .ok_or_else(|| format!("{}: has no POSITION attribute", what()))?
                .map(Vec3::from)
                .collect();
            if let Some(bad) = positions.iter().position(|p| !p.is_finite()) {
                return Err(format!("{}: vertex {bad} has a non-finite position", what()));
            }
            let indices: Vec<u32> = match reader.read_indices() {
                Some(ix) => ix.into_u32().collect(),
                None => (0..positions.len() as u32).collect(),
            };
            if !indices.len().is_multiple_of(3) {
                return Err(format!("{}: {} indices is not a whole number of triangles", what(), indices.len()));
            }
            if let Some(bad) = indices.iter().find(|&&i| i as usize >= positions.len()) {
                return Err(format!("{}: index {bad} is past the {} vertices", what(), positions.len()));
            }
            let normals: Vec<Vec3> = match reader.read_normals() {
                Some(n) => n.map(Vec3::from).collect(),
                None => smooth_normals(&positions, &indices),
            };
            let material = prim.material();
            let pbr = material.pbr_metallic_roughness();
            if pbr.base_color_texture().is_some() && !*warned_texture {
                eprintln!("warning: {}: base colour textures are not sampled yet; using the factor", what());
                *warned_texture = true;
            }
            let factor = Vec3::from_slice(&pbr.base_color_factor()[..3]);
            let colours: Option<Vec<Vec3>> = reader.read_colors(0).map(|c| c.into_rgb_f32().map(Vec3::from).collect());
            let base = out.positions.len() as u32;
            for i in 0..positions.len() {
                out.positions.push(world.transform_point3(positions[i]));
                let n = world.inverse().transpose().transform_vector3(normals[i]);
                out.normals.push(n.normalize_or_zero());
                let c = colours.as_ref().map_or(Vec3::ONE, |c| c[i]);
                out.albedo.push((factor * c).clamp(Vec3::ZERO, Vec3::ONE));
            }
            out.indices.extend(indices.iter().map(|i| i + base));
        }
    }
    for child in node.children() {
        visit(path, &child, world, buffers, out, warned_texture)?;
    }
    Ok(())
}
