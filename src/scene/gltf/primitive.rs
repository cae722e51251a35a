//! A glTF mesh's triangle primitives: their attributes read and checked (positions, normals,
//! `COLOR_0`, the material's `TEXCOORD_n`), lists, strips and fans made triangle lists, flat
//! normals where the file gives none, and the vertices placed by the node's world transform.

use ::gltf::json::accessor::{ComponentType, Type};
use ::gltf::json::mesh::{Mode, Primitive as JsonPrimitive, Semantic};
use ::gltf::json::validation::Checked;
use ::gltf::json::Root;
use glam::{Mat4, Vec2, Vec3};

use crate::scene::geometry::{MeshData, NO_MATERIAL};
use crate::scene::gltf::accessor::{self, Expect};
use crate::scene::gltf::material::FileMaterial;
use crate::scene::gltf::{GltfError, MAX_TRIANGLES};

/// With `KHR_mesh_quantization`, positions may be (normalised or plain) 8- or 16-bit integers
/// (the node's transform usually scales them back) and normals normalised 8- or 16-bit
/// integers; the reader turns each into f32 as the accessor's `normalized` flag says.
/// Without the extension, both are floats.
const QUANTIZED_POSITION: Expect = Expect {
    types: &[Type::Vec3],
    components: &[ComponentType::F32, ComponentType::I8, ComponentType::U8, ComponentType::I16, ComponentType::U16],
};
const QUANTIZED_NORMAL: Expect =
    Expect { types: &[Type::Vec3], components: &[ComponentType::F32, ComponentType::I8, ComponentType::I16] };
const POSITION: Expect = Expect { types: &[Type::Vec3], components: &[ComponentType::F32] };
const NORMAL: Expect = Expect { types: &[Type::Vec3], components: &[ComponentType::F32] };
const QUANTIZATION: &str = "KHR_mesh_quantization";
/// Texture coordinates: floats, or normalised unsigned 8- and 16-bit integers (glTF 2.0,
/// 3.7.2.1); with `KHR_mesh_quantization` also signed and unnormalised ones.
const TEXCOORD: Expect =
    Expect { types: &[Type::Vec2], components: &[ComponentType::F32, ComponentType::U8, ComponentType::U16] };
const QUANTIZED_TEXCOORD: Expect = Expect {
    types: &[Type::Vec2],
    components: &[ComponentType::F32, ComponentType::I8, ComponentType::U8, ComponentType::I16, ComponentType::U16],
};
const COLOUR: Expect = Expect {
    types: &[Type::Vec3, Type::Vec4],
    components: &[ComponentType::F32, ComponentType::U8, ComponentType::U16],
};

/// One primitive's vertices as the file gives them, and its triangle list.
struct Vertices {
    positions: Vec<Vec3>,
    normals: Option<Vec<Vec3>>,
    colours: Option<Vec<[f32; 4]>>,
    uvs: Option<Vec<Vec2>>,
    indices: Vec<u32>,
}

/// Where a primitive's attributes are read: the file, its buffers and the message prefix.
struct Reader<'a> {
    root: &'a Root,
    buffers: &'a [Vec<u8>],
    prim: &'a JsonPrimitive,
    at: String,
    quantized: bool,
}

impl Reader<'_> {
    fn attribute(&self, s: Semantic) -> Option<u32> {
        self.prim.attributes.get(&Checked::Valid(s)).map(|i| i.value() as u32)
    }

    fn hint(&self) -> &'static str {
        if self.quantized {
            ""
        } else {
            " (integer attributes need KHR_mesh_quantization in extensionsUsed)"
        }
    }

    /// Accessor `index` as `N`-vectors, `count` of them (the positions').
    fn vectors<const N: usize>(
        &self,
        what: &str,
        index: u32,
        expect: &Expect,
        count: usize,
    ) -> Result<Vec<[f32; N]>, GltfError> {
        let at = &self.at;
        let v = accessor::read_vectors(self.root, self.buffers, index, expect)
            .map_err(|e| GltfError::Invalid(format!("{at}.attributes.{what}: {e}{}", self.hint())))?;
        if v.len() != count {
            return Err(GltfError::Invalid(format!(
                "{at}.attributes.{what}: {} elements, POSITION has {count}",
                v.len()
            )));
        }
        Ok(v)
    }

    /// Positions (finite), the triangle list (every index within them), normals and colours.
    fn vertices(&self, mode: Mode) -> Result<Vertices, GltfError> {
        let at = &self.at;
        let pos_index = self
            .attribute(Semantic::Positions)
            .ok_or_else(|| GltfError::Invalid(format!("{at}: has no POSITION attribute")))?;
        let (position_types, normal_types) =
            if self.quantized { (&QUANTIZED_POSITION, &QUANTIZED_NORMAL) } else { (&POSITION, &NORMAL) };
        let positions: Vec<[f32; 3]> = accessor::read_vectors(self.root, self.buffers, pos_index, position_types)
            .map_err(|e| GltfError::Invalid(format!("{at}.attributes.POSITION: {e}{}", self.hint())))?;
        if let Some(bad) = positions.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
            return Err(GltfError::Invalid(format!(
                "{at}: vertex {bad} has a non-finite position {:?}",
                positions[bad]
            )));
        }
        let raw_indices = match self.prim.indices {
            Some(ix) => accessor::read_indices(self.root, self.buffers, ix.value() as u32)
                .map_err(|e| GltfError::Invalid(format!("{at}.indices: {e}")))?,
            None => (0..positions.len() as u32).collect(),
        };
        let indices = triangle_list(mode, &raw_indices).map_err(|e| GltfError::Invalid(format!("{at}: {e}")))?;
        if let Some(bad) = indices.iter().find(|&&i| i as usize >= positions.len()) {
            return Err(GltfError::Invalid(format!(
                "{at}.indices: index {bad} is past the {} vertices",
                positions.len()
            )));
        }
        let count = positions.len();
        let normals = match self.attribute(Semantic::Normals) {
            Some(i) => Some(self.vectors::<3>("NORMAL", i, normal_types, count)?.into_iter().map(Vec3::from).collect()),
            None => None,
        };
        let colours = match self.attribute(Semantic::Colors(0)) {
            Some(i) => Some(self.vectors::<4>("COLOR_0", i, &COLOUR, count)?),
            None => None,
        };
        let positions = positions.into_iter().map(Vec3::from).collect();
        Ok(Vertices { positions, normals, colours, uvs: None, indices })
    }

    /// The texture coordinates the material's textures read, its transform applied; `None`
    /// for a material without textures.
    fn texture_coordinates(&self, material: &FileMaterial, count: usize) -> Result<Option<Vec<Vec2>>, GltfError> {
        let Some(mapping) = material.uv.filter(|_| material.image.is_some() || material.emissive_image.is_some())
        else {
            return Ok(None);
        };
        let set = mapping.set;
        let i = self.attribute(Semantic::TexCoords(set)).ok_or_else(|| {
            GltfError::Invalid(format!(
                "{}: its material's base colour texture reads TEXCOORD_{set}, which it does not have",
                self.at
            ))
        })?;
        let expect = if self.quantized { &QUANTIZED_TEXCOORD } else { &TEXCOORD };
        let uv = self.vectors::<2>(&format!("TEXCOORD_{set}"), i, expect, count)?;
        Ok(Some(uv.into_iter().map(|t| mapping.apply(Vec2::from(t))).collect()))
    }
}

impl Vertices {
    /// A primitive without normals is flat shaded (glTF 2.0, 3.7.2.1: "When normals are not
    /// specified, client implementations MUST calculate flat normals"): every triangle gets
    /// corners of its own carrying its face normal, and its other attributes follow them.
    fn with_normals(mut self) -> (Vertices, Vec<Vec3>) {
        if let Some(normals) = self.normals.take() {
            return (self, normals);
        }
        let corners = &self.indices;
        let pick = |i: &u32| *i as usize;
        let p: Vec<Vec3> = corners.iter().map(|i| self.positions[pick(i)]).collect();
        let n = p.chunks_exact(3).flat_map(|t| [(t[1] - t[0]).cross(t[2] - t[0]).normalize_or_zero(); 3]).collect();
        let colours = self.colours.as_ref().map(|c| corners.iter().map(|i| c[pick(i)]).collect());
        let uvs = self.uvs.as_ref().map(|u| corners.iter().map(|i| u[pick(i)]).collect());
        let indices = (0..corners.len() as u32).collect();
        (Vertices { positions: p, normals: None, colours, uvs, indices }, n)
    }

    /// Appends the vertices to `out`, placed by `world`, with base colour `factor` times
    /// `COLOR_0` and the material index (`NO_MATERIAL` for none). A mirroring node transform
    /// flips the winding (glTF 2.0, 3.7.4: "When a mesh primitive uses any triangle-based
    /// topology, the determinant of the node's global transform defines the winding order").
    fn append_to(self, normals: &[Vec3], out: &mut MeshData, world: Mat4, factor: [f32; 4], material: u32) {
        let base = out.positions.len() as u32;
        let normal_matrix = world.inverse().transpose();
        let mirrored = world.determinant() < 0.0;
        for i in 0..self.positions.len() {
            out.positions.push(world.transform_point3(self.positions[i]));
            out.normals.push(normal_matrix.transform_vector3(normals[i]).normalize_or_zero());
            let c = self.colours.as_ref().map_or([1.0; 4], |c| c[i]);
            let albedo = (Vec3::from_slice(&factor[..3]) * Vec3::from_slice(&c[..3])).clamp(Vec3::ZERO, Vec3::ONE);
            out.albedo.push(if albedo.is_finite() { albedo } else { Vec3::ONE });
            let alpha = (factor[3] * c[3]).clamp(0.0, 1.0);
            out.alpha.push(if alpha.is_finite() { alpha } else { 1.0 });
            let uv = self.uvs.as_ref().map_or(Vec2::ZERO, |u| u[i]);
            out.uvs.push(if uv.is_finite() { uv } else { Vec2::ZERO });
            out.material.push(material);
        }
        out.indices.extend(
            self.indices
                .chunks_exact(3)
                .flat_map(|t| if mirrored { [t[0], t[2], t[1]] } else { [t[0], t[1], t[2]] })
                .map(|i| i + base),
        );
    }
}

/// Appends every triangle primitive of mesh `mesh_index`, placed by `world`, to `out`.
pub fn add_mesh(
    root: &Root,
    buffers: &[Vec<u8>],
    materials: &[FileMaterial],
    mesh_index: usize,
    world: Mat4,
    out: &mut MeshData,
    warn: &mut dyn FnMut(String),
) -> Result<(), GltfError> {
    let mesh = root.meshes.get(mesh_index).ok_or_else(|| {
        GltfError::Invalid(format!("mesh {mesh_index} does not exist (the file has {} meshes)", root.meshes.len()))
    })?;
    let quantized = root.extensions_used.iter().any(|e| e == QUANTIZATION);
    for (pi, prim) in mesh.primitives.iter().enumerate() {
        let at = format!("meshes[{mesh_index}].primitives[{pi}]");
        let mode = match prim.mode {
            Checked::Valid(m) => m,
            Checked::Invalid => return Err(GltfError::Invalid(format!("{at}.mode is not a glTF primitive mode"))),
        };
        if !matches!(mode, Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan) {
            warn(format!("{at}: mode {mode:?} is not triangles, skipped"));
            continue;
        }
        let reader = Reader { root, buffers, prim, at, quantized };
        let mut vertices = reader.vertices(mode)?;
        let material = match prim.material {
            None => None,
            Some(m) => Some((
                m.value() as u32,
                materials.get(m.value()).ok_or_else(|| {
                    GltfError::Invalid(format!(
                        "{}.material {} does not exist (the file has {} materials)",
                        reader.at,
                        m.value(),
                        materials.len()
                    ))
                })?,
            )),
        };
        if let Some((_, m)) = material {
            vertices.uvs = reader.texture_coordinates(m, vertices.positions.len())?;
        }
        if out.indices.len() / 3 + vertices.indices.len() / 3 > MAX_TRIANGLES {
            return Err(GltfError::Invalid(format!(
                "{}: the file has more than the {MAX_TRIANGLES} triangles daylit loads (counting every instance)",
                reader.at
            )));
        }
        let (vertices, normals) = vertices.with_normals();
        let factor = material.map_or([1.0; 4], |(_, m)| m.factor);
        vertices.append_to(&normals, out, world, factor, material.map_or(NO_MATERIAL, |(m, _)| m));
    }
    Ok(())
}

/// Triangle list indices for a list, strip or fan (glTF 2.0, 3.7.2.1).
fn triangle_list(mode: Mode, ix: &[u32]) -> Result<Vec<u32>, GltfError> {
    match mode {
        Mode::Triangles => {
            if !ix.len().is_multiple_of(3) {
                return Err(GltfError::Invalid(format!("{} indices is not a whole number of triangles", ix.len())));
            }
            Ok(ix.to_vec())
        }
        Mode::TriangleStrip => Ok((2..ix.len())
            .flat_map(|i| if i % 2 == 0 { [ix[i - 2], ix[i - 1], ix[i]] } else { [ix[i - 1], ix[i - 2], ix[i]] })
            .collect()),
        Mode::TriangleFan => Ok((2..ix.len()).flat_map(|i| [ix[i - 1], ix[i], ix[0]]).collect()),
        _ => Ok(Vec::new()),
    }
}
