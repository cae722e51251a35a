//! glTF 2.0 meshes (`.gltf` with its buffers, or `.glb`): node transforms, triangle primitives
//! (lists, strips and fans), base colour factor times COLOR_0 times the base colour texture
//! (`material`), alpha modes.
//!
//! The document is read with `gltf-json` but *not* through the `gltf` crate's validated
//! document, whose validation indexes arrays with numbers taken from the file and panics on a
//! bad one. Every index, offset, length and count is checked here instead (`accessor`,
//! `container`), node graphs are walked without recursion and with cycle detection, and the
//! size of what is built is bounded before it is allocated. Any file ends in a mesh or in an
//! error that says where in the file the problem is.

pub mod accessor;
pub mod container;
pub mod material;
pub mod meshopt;
mod primitive;

use std::path::Path;

use ::gltf::json::Root;
use glam::{Mat4, Quat, Vec3};

use crate::scene::geometry::{MeshCamera, MeshData};
use container::ExternalFiles;
use material::FileMaterial;

/// Why a glTF file could not be read. Messages name the file (`load_gltf`), the part of the
/// file and what was wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GltfError {
    /// The file or an external buffer could not be read, or is too large to read.
    #[error("{0}")]
    File(String),
    /// The JSON or the GLB container is malformed.
    #[error("{0}")]
    Format(String),
    /// The file asks for something daylit does not read (an extension, a primitive mode).
    #[error("{0}")]
    Unsupported(String),
    /// Accessors, indices, nodes or values the specification does not allow.
    #[error("{0}")]
    Invalid(String),
    /// Any of the above, in the file at `path`.
    #[error("{path}: {error}")]
    In { path: String, error: Box<GltfError> },
}

/// A check whose message is built in place is an `Invalid`.
impl From<String> for GltfError {
    fn from(message: String) -> GltfError {
        GltfError::Invalid(message)
    }
}

crate::message_of!(GltfError);

/// The most triangles daylit builds from one file (all instances of all meshes).
pub const MAX_TRIANGLES: usize = 1 << 26;
/// Deepest node hierarchy daylit walks.
const MAX_NODE_DEPTH: usize = 256;
/// Most node visits: a node reached along many paths (the spec forbids it, files do it) is
/// instanced once per path, so a small file could otherwise ask for exponentially many.
const MAX_NODE_VISITS: usize = 1 << 20;

/// Extensions that change how geometry is stored; a file that requires one cannot be read
/// correctly without it.
const SUPPORTED_REQUIRED: &[&str] = &[
    material::EMISSIVE_STRENGTH,
    material::TEXTURE_TRANSFORM,
    material::WEBP,
    "KHR_mesh_quantization",
    meshopt::EXTENSION,
];

/// Which nodes of a file to load, by name: with `include`, only the subtrees under nodes of
/// those names; never the subtrees under nodes named in `exclude` (a model's sky box, a
/// ground plate the scene has its own of). Every name must occur in the file.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct NodeFilter {
    pub include: Option<Vec<String>>,
    pub exclude: Vec<String>,
}

impl NodeFilter {
    fn names(&self) -> impl Iterator<Item = &String> {
        self.include.iter().flatten().chain(&self.exclude)
    }
}

/// Loads `path` (`.gltf` or `.glb`) with external buffers from its folder.
pub fn load_gltf(path: &Path) -> Result<MeshData, GltfError> {
    load_gltf_nodes(path, &NodeFilter::default())
}

/// As `load_gltf`, with only the nodes `filter` keeps.
pub fn load_gltf_nodes(path: &Path, filter: &NodeFilter) -> Result<MeshData, GltfError> {
    let at = |e: GltfError| GltfError::In { path: path.display().to_string(), error: Box::new(e) };
    let bytes = container::read_limited(path).map_err(|e| GltfError::File(format!("cannot read glTF: {e}")))?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut warn = |w| eprintln!("warning: {}: {w}", path.display());
    load_gltf_bytes_with(&bytes, &container::Beside(dir), filter, &mut warn).map_err(at)
}

/// Loads a glTF from memory. `files` supplies external buffers; `warn` hears what was skipped.
pub fn load_gltf_bytes(
    bytes: &[u8],
    files: &dyn ExternalFiles,
    warn: &mut dyn FnMut(String),
) -> Result<MeshData, GltfError> {
    load_gltf_bytes_with(bytes, files, &NodeFilter::default(), warn)
}

/// As `load_gltf_bytes`, with only the nodes `filter` keeps.
pub fn load_gltf_bytes_with(
    bytes: &[u8],
    files: &dyn ExternalFiles,
    filter: &NodeFilter,
    warn: &mut dyn FnMut(String),
) -> Result<MeshData, GltfError> {
    let c = container::split(bytes)?;
    let mut root = Root::from_slice(c.json).map_err(|e| GltfError::Format(format!("invalid glTF JSON: {e}")))?;
    if let Some(ext) = root.extensions_required.iter().find(|e| !SUPPORTED_REQUIRED.contains(&e.as_str())) {
        return Err(GltfError::Unsupported(format!("extensionsRequired names '{ext}', which daylit does not support")));
    }
    // The extensions' own fields, which the typed model does not keep (it parsed, so this does).
    let json: serde_json::Value = serde_json::from_slice(c.json).unwrap_or_default();
    let mut buffers = Vec::with_capacity(root.buffers.len());
    for (i, b) in root.buffers.iter().enumerate() {
        if meshopt::is_fallback(&json, i) {
            // Stands in for compressed views that are decoded below: nothing to load.
            buffers.push(Vec::new());
            continue;
        }
        buffers.push(container::buffer_bytes(i, b.uri.as_deref(), b.byte_length.0, c.bin, files)?);
    }
    meshopt::decode_views(&json, &mut root, &mut buffers)?;
    let scene_index = root.scene.map(|s| s.value()).unwrap_or(0);
    let scene = root.scenes.get(scene_index).ok_or_else(|| match root.scene {
        Some(_) => format!("scene {scene_index} does not exist (the file has {} scenes)", root.scenes.len()),
        None => "the file has no scene".to_string(),
    })?;
    let names: Vec<&str> = root.nodes.iter().filter_map(|n| n.name.as_deref()).collect();
    if let Some(missing) = filter.names().find(|f| !names.contains(&f.as_str())) {
        let mut known: Vec<&str> = names.clone();
        known.sort_unstable();
        known.dedup();
        let shown = known.iter().take(12).map(|n| format!("'{n}'")).collect::<Vec<_>>().join(", ");
        let more = if known.len() > 12 { format!(" and {} more", known.len() - 12) } else { String::new() };
        return Err(GltfError::Invalid(format!(
            "no node is named '{missing}' (the file's node names: {}{more})",
            if shown.is_empty() { "none".to_string() } else { shown }
        )));
    }
    let named = |node: &::gltf::json::Node, list: &[String]| node.name.as_ref().is_some_and(|n| list.contains(n));
    let materials = material::parse(&json, &root, warn)?;
    let mut out = MeshData::default();
    let mut visits = 0usize;
    for (k, &node) in scene.nodes.iter().enumerate() {
        // (node, parent transform, ancestors, whether an ancestor is one `include` names)
        let mut stack = vec![(node.value(), Mat4::IDENTITY, vec![], filter.include.is_none())];
        while let Some((n, parent, path, included)) = stack.pop() {
            visits += 1;
            if visits > MAX_NODE_VISITS {
                return Err(GltfError::Invalid(format!(
                    "the node hierarchy instances more than {MAX_NODE_VISITS} nodes"
                )));
            }
            let at = format!("scenes[{scene_index}].nodes[{k}] -> nodes[{n}]");
            let node = root.nodes.get(n).ok_or_else(|| {
                GltfError::Invalid(format!("{at}: node {n} does not exist (the file has {} nodes)", root.nodes.len()))
            })?;
            if path.contains(&n) {
                return Err(GltfError::Invalid(format!(
                    "nodes[{n}] is its own ancestor (the node hierarchy has a cycle)"
                )));
            }
            if path.len() >= MAX_NODE_DEPTH {
                return Err(GltfError::Invalid(format!("{at}: the node hierarchy is deeper than {MAX_NODE_DEPTH}")));
            }
            if named(node, &filter.exclude) {
                continue;
            }
            let included = included || filter.include.as_deref().is_some_and(|list| named(node, list));
            let world = parent * node_transform(node).map_err(|e| GltfError::Invalid(format!("nodes[{n}]: {e}")))?;
            if let (Some(c), true) = (node.camera, included) {
                if let Some(camera) = camera_of(&root, c.value(), node, world, warn)? {
                    out.cameras.push(camera);
                }
            }
            if let (Some(mesh), true) = (node.mesh, included) {
                primitive::add_mesh(&root, &buffers, &materials, mesh.value(), world, &mut out, warn)
                    .map_err(|e| GltfError::Invalid(format!("nodes[{n}] -> {e}")))?;
            }
            let mut child_path = path.clone();
            child_path.push(n);
            for child in node.children.iter().flatten() {
                stack.push((child.value(), world, child_path.clone(), included));
            }
        }
    }
    if out.indices.is_empty() {
        let why = if *filter == NodeFilter::default() { "" } else { " (after the node selection)" };
        return Err(GltfError::Invalid(format!("the scene has no triangles{why}")));
    }
    attach_materials(&root, &buffers, files, materials, &mut out, warn)?;
    Ok(out)
}

/// Gives `out` the file's materials, and decodes the images of those its vertices use.
fn attach_materials(
    root: &Root,
    buffers: &[Vec<u8>],
    files: &dyn ExternalFiles,
    materials: Vec<FileMaterial>,
    out: &mut MeshData,
    warn: &mut dyn FnMut(String),
) -> Result<(), GltfError> {
    let mut used = vec![false; materials.len()];
    for &m in &out.material {
        if let Some(u) = used.get_mut(m as usize) {
            *u = true;
        }
    }
    let mut images: Vec<usize> = materials
        .iter()
        .zip(&used)
        .filter(|(_, &u)| u)
        .flat_map(|(m, _)| m.image.into_iter().chain(m.emissive_image))
        .collect();
    images.sort_unstable();
    images.dedup();
    let loaded = material::load_images(root, buffers, files, &images, warn)?;
    // Where each image's texture lands among those that loaded.
    let mut slot = Vec::with_capacity(loaded.len());
    for texture in loaded {
        slot.push(texture.as_ref().map(|_| out.textures.len()));
        out.textures.extend(texture);
    }
    out.materials = materials
        .into_iter()
        .map(|m| {
            let mut material = m.material;
            let texture =
                |image: Option<usize>| image.and_then(|i| images.binary_search(&i).ok()).and_then(|k| slot[k]);
            material.texture = texture(m.image);
            material.emissive_texture = texture(m.emissive_image);
            material
        })
        .collect();
    Ok(())
}

/// A node's camera, if it is a perspective one (an orthographic camera is skipped, named).
fn camera_of(
    root: &Root,
    index: usize,
    node: &::gltf::json::Node,
    world: Mat4,
    warn: &mut dyn FnMut(String),
) -> Result<Option<MeshCamera>, GltfError> {
    let camera = root.cameras.get(index).ok_or_else(|| {
        GltfError::Invalid(format!("camera {index} does not exist (the file has {} cameras)", root.cameras.len()))
    })?;
    let names: Vec<String> = camera.name.iter().chain(node.name.iter()).cloned().collect();
    let Some(p) = &camera.perspective else {
        warn(format!("cameras[{index}] is not a perspective camera; daylit cannot use it"));
        return Ok(None);
    };
    if !(p.yfov > 0.0 && p.yfov < std::f32::consts::PI) {
        return Err(GltfError::Invalid(format!("cameras[{index}].perspective.yfov {} is not in (0, pi)", p.yfov)));
    }
    if let Some(a) = p.aspect_ratio.filter(|a| !(*a > 0.0 && a.is_finite())) {
        return Err(GltfError::Invalid(format!("cameras[{index}].perspective.aspectRatio {a} is not positive")));
    }
    let znear = if p.znear > 0.0 && p.znear.is_finite() { p.znear } else { 0.05 };
    Ok(Some(MeshCamera { names, node_to_mesh: world, yfov_rad: p.yfov, aspect_ratio: p.aspect_ratio, znear }))
}

fn node_transform(node: &::gltf::json::Node) -> Result<Mat4, GltfError> {
    let m = if let Some(m) = node.matrix {
        Mat4::from_cols_array(&m)
    } else {
        let t = Vec3::from(node.translation.unwrap_or([0.0; 3]));
        let r = node.rotation.map(|q| Quat::from_array(q.0)).unwrap_or(Quat::IDENTITY);
        let s = Vec3::from(node.scale.unwrap_or([1.0; 3]));
        if !r.is_finite() || r.length_squared() < 1e-12 {
            return Err(GltfError::Invalid(format!("rotation {:?} is not a unit quaternion", r.to_array())));
        }
        Mat4::from_scale_rotation_translation(s, r.normalize(), t)
    };
    if !m.is_finite() {
        return Err(GltfError::Invalid("the transform has a non-finite entry".into()));
    }
    Ok(m)
}
