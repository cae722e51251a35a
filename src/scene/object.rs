//! `[[object]]`: a glTF file or a generated mesh placed in the scene, and whether it casts and
//! receives shadows. Its own module because the scene file and the AR settings (test objects,
//! proxies) both hold objects.

use serde::Deserialize;

use crate::scene::fields::{albedo, coordinate3, opt_finite, opt_finite3, scale3, yes};
use crate::scene::generate;

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectDesc {
    pub name: Option<String>,
    /// Path to a glTF 2.0 file (`.gltf` or `.glb`), relative to the scene file.
    pub gltf: Option<String>,
    /// Only the subtrees under the file's nodes of these names.
    pub nodes: Option<Vec<String>>,
    /// Leave out the subtrees under the file's nodes of these names (a model's sky box).
    #[serde(default)]
    pub exclude_nodes: Vec<String>,
    /// A mesh made in code instead of a file: `{ shape = "sphere", triangles = 1000000 }`.
    pub generate: Option<generate::GenerateDesc>,
    /// Base colour of a generated mesh.
    #[serde(default = "default_generated_albedo", deserialize_with = "albedo")]
    pub albedo: [f32; 3],
    #[serde(default, deserialize_with = "coordinate3")]
    pub translation: [f64; 3],
    /// Rotation about the vertical axis, degrees, counter-clockwise seen from above: the same
    /// as `rotation_deg = [0, yaw, 0]` (give one or the other).
    #[serde(default, deserialize_with = "opt_finite")]
    pub yaw_deg: Option<f64>,
    /// Rotations about the fixed world X, Y and Z axes, degrees, right-handed, X applied first:
    /// R = Rz Ry Rx on column vectors.
    #[serde(default, deserialize_with = "opt_finite3")]
    pub rotation_deg: Option<[f64; 3]>,
    /// One factor, or `[sx, sy, sz]`; a negative factor mirrors the object along that axis (its
    /// triangles' winding is flipped so that they still face out).
    #[serde(default = "one", deserialize_with = "scale3")]
    pub scale: [f64; 3],
    /// `"gltf"`: the file's materials (textures, alpha modes); `"plain"`: only their base colour
    /// factors and vertex colours, opaque (what the materials cost shows against this).
    #[serde(default)]
    pub materials: MaterialUse,
    #[serde(default = "yes")]
    pub casts_shadows: bool,
    #[serde(default = "yes")]
    pub receives_shadows: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MaterialUse {
    #[default]
    Gltf,
    Plain,
}

fn one() -> [f64; 3] {
    [1.0; 3]
}
fn default_generated_albedo() -> [f32; 3] {
    [0.7, 0.7, 0.7]
}
