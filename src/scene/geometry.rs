//! Scene geometry flattened into world space: one vertex and index array for everything, with
//! per-object ranges kept so that later passes (shadow casters, receivers) can select objects.

use std::sync::Arc;

use bytemuck::{Pod, Zeroable};
use glam::{Mat3, Mat4, Vec2, Vec3};

use crate::scene::material::{sampling, Material, Materials, Texture};
use crate::scene::InvalidScene;

/// The farthest a vertex may lie from the scene origin on any axis, metres. f32 spacing there
/// is 6 cm; outdoor scenes (and the 10 km hard case) fit easily.
pub const MAX_COORDINATE_M: f32 = 1e6;

/// The vertex layout the GPU reads (locations 0 to 5, in this order) and the CPU twin
/// interpolates.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct Vertex {
    pub position: [f32; 3],
    pub normal: [f32; 3],
    /// Base colour factor times `COLOR_0` (linear); the material's texture multiplies it.
    pub albedo: [f32; 3],
    /// The factor's and `COLOR_0`'s alpha; the texture's multiplies it.
    pub alpha: f32,
    /// The material's texture coordinate (its set chosen and `KHR_texture_transform` applied).
    pub uv: [f32; 2],
    /// Index into `SceneGeometry::materials`; 0 is the plain material.
    pub material: u32,
}

#[derive(Debug, Clone)]
pub struct ObjectRange {
    pub name: String,
    pub first_index: u32,
    pub index_count: u32,
    pub casts_shadows: bool,
    pub receives_shadows: bool,
    /// Whether the mesh's vertices are already spaced as finely as the sky light's elements
    /// need (the graded ground), so its triangles get no element grid of their own.
    pub vertices_are_elements: bool,
}

#[derive(Debug, Clone, Default)]
pub struct SceneGeometry {
    pub vertices: Vec<Vertex>,
    pub indices: Vec<u32>,
    pub objects: Vec<ObjectRange>,
    /// Per triangle: its geometric normal (unit, from the winding; straight up for a
    /// zero-area triangle) and, in w, 1.0 if its object receives shadows. Both backends read
    /// these same values, so their "facing the sun" tests agree bit for bit.
    pub face_normals: Vec<[f32; 4]>,
    /// Per triangle: the index of its object in `objects`.
    pub triangle_object: Vec<u32>,
    /// The materials vertices name, and their textures.
    pub materials: Materials,
    /// Per triangle: log2 of its texture-coordinate units per metre
    /// (`sampling::uv_density_log2`), what the level of detail of its textures starts from.
    pub uv_density_log2: Vec<f32>,
}

/// The unit normal of triangle (a, b, c) by its winding, computed in f64 so that long thin
/// triangles keep an accurate direction; `None` for a zero-area triangle.
pub fn face_normal(a: Vec3, b: Vec3, c: Vec3) -> Option<Vec3> {
    let (a, b, c) = (a.as_dvec3(), b.as_dvec3(), c.as_dvec3());
    (b - a).cross(c - a).try_normalize().map(|n| n.as_vec3())
}

/// One mesh in its own space, before placement. `uvs`, `alpha` and `material` may be left
/// empty (texture coordinate 0, alpha 1, the plain material).
#[derive(Debug, Clone, Default)]
pub struct MeshData {
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    pub albedo: Vec<Vec3>,
    pub indices: Vec<u32>,
    pub uvs: Vec<Vec2>,
    pub alpha: Vec<f32>,
    /// Per vertex: an index into `materials`, or `NO_MATERIAL` for the plain one.
    pub material: Vec<u32>,
    pub materials: Vec<Material>,
    /// The textures `materials` name by index.
    pub textures: Vec<Arc<Texture>>,
    /// The file's perspective cameras, placed by their nodes.
    pub cameras: Vec<MeshCamera>,
}

/// A glTF perspective camera: the world transform of its node (it looks down the node's -Z,
/// +Y up), its vertical field of view and, when the file gives one, its aspect ratio.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshCamera {
    /// The camera's name, and its node's (either selects it).
    pub names: Vec<String>,
    pub node_to_mesh: Mat4,
    pub yfov_rad: f32,
    pub aspect_ratio: Option<f32>,
    pub znear: f32,
}

/// A vertex of a primitive without a material.
pub const NO_MATERIAL: u32 = u32::MAX;

impl SceneGeometry {
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// Appends `mesh` transformed by `transform`. Normals go through the inverse transpose and
    /// are renormalised; a normal that cannot be (zero, or NaN from a degenerate file) is
    /// replaced by the face normal, or straight up for a zero-area face, so that no shading
    /// input is ever NaN. A mirroring transform (negative determinant) turns the triangles'
    /// winding around with it, so that they keep facing the way their normals say.
    pub fn push_object(
        &mut self,
        name: &str,
        mesh: &MeshData,
        transform: Mat4,
        casts_shadows: bool,
        receives_shadows: bool,
    ) {
        let base = self.vertices.len() as u32;
        let normal_matrix = Mat3::from_mat4(transform).inverse().transpose();
        let first_index = self.indices.len() as u32;
        let first_material = self.materials.append(&mesh.materials, &mesh.textures);
        for i in 0..mesh.positions.len() {
            let p = transform.transform_point3(mesh.positions[i]);
            let n = (normal_matrix * mesh.normals[i]).normalize_or_zero();
            let material = match mesh.material.get(i) {
                Some(&m) if (m as usize) < mesh.materials.len() => first_material + m,
                _ => 0,
            };
            self.vertices.push(Vertex {
                position: p.to_array(),
                normal: n.to_array(),
                albedo: mesh.albedo[i].to_array(),
                alpha: mesh.alpha.get(i).copied().unwrap_or(1.0),
                uv: mesh.uvs.get(i).copied().unwrap_or(Vec2::ZERO).to_array(),
                material,
            });
        }
        let mirrored = transform.determinant() < 0.0;
        self.indices.extend(
            mesh.indices
                .chunks_exact(3)
                .flat_map(|t| if mirrored { [t[0], t[2], t[1]] } else { [t[0], t[1], t[2]] })
                .map(|i| i + base),
        );
        // Repair normals that did not survive the transform.
        for tri in self.indices[first_index as usize..].chunks_exact(3) {
            let [a, b, c] = [tri[0], tri[1], tri[2]].map(|i| Vec3::from(self.vertices[i as usize].position));
            let face = (b - a).cross(c - a).normalize_or(Vec3::Y);
            for &i in tri {
                let v = &mut self.vertices[i as usize];
                if Vec3::from(v.normal).length_squared() < 0.5 {
                    v.normal = face.to_array();
                }
            }
        }
        let object = self.objects.len() as u32;
        let receives = if receives_shadows { 1.0 } else { 0.0 };
        for tri in self.indices[first_index as usize..].chunks_exact(3) {
            let [a, b, c] = [tri[0], tri[1], tri[2]].map(|i| Vec3::from(self.vertices[i as usize].position));
            let n = face_normal(a, b, c).unwrap_or(Vec3::Y);
            self.face_normals.push(n.extend(receives).to_array());
            self.triangle_object.push(object);
            let uv = [tri[0], tri[1], tri[2]].map(|i| Vec2::from(self.vertices[i as usize].uv));
            self.uv_density_log2.push(sampling::uv_density_log2([a, b, c], uv));
        }
        self.objects.push(ObjectRange {
            name: name.to_string(),
            first_index,
            index_count: mesh.indices.len() as u32,
            casts_shadows,
            receives_shadows,
            vertices_are_elements: false,
        });
    }

    /// Every vertex finite and within `MAX_COORDINATE_M` of the origin, so that no later sum or
    /// square in f32 overflows; the message names the object and the vertex.
    pub fn check_extent(&self) -> Result<(), InvalidScene> {
        for o in &self.objects {
            let range = o.first_index as usize..(o.first_index + o.index_count) as usize;
            for &i in &self.indices[range] {
                let p = Vec3::from(self.vertices[i as usize].position);
                if !p.is_finite() || p.abs().max_element() > MAX_COORDINATE_M {
                    return Err(InvalidScene::Value(format!(
                        "object '{}': a vertex lies at {p} after placement; daylit draws scenes within {MAX_COORDINATE_M:e} m of the origin",
                        o.name
                    )));
                }
            }
        }
        Ok(())
    }

    /// Bounding box of one object's vertices.
    pub fn object_bounds(&self, object: &ObjectRange) -> (Vec3, Vec3) {
        let range = object.first_index as usize..(object.first_index + object.index_count) as usize;
        let mut lo = Vec3::splat(f32::MAX);
        let mut hi = Vec3::splat(f32::MIN);
        for &i in &self.indices[range] {
            let p = Vec3::from(self.vertices[i as usize].position);
            lo = lo.min(p);
            hi = hi.max(p);
        }
        (lo, hi)
    }

    pub fn bounds(&self) -> (Vec3, Vec3) {
        let mut lo = Vec3::splat(f32::MAX);
        let mut hi = Vec3::splat(f32::MIN);
        for v in &self.vertices {
            lo = lo.min(v.position.into());
            hi = hi.max(v.position.into());
        }
        (lo, hi)
    }
}

/// Coordinates along one axis of the ground from `lo` to `hi`: steps of at most `cell` over
/// `focus` (the objects' extent and a margin), growing by half each step outside it. Every
/// row and column spans the whole ground, so the grid has no T-junctions.
fn graded_axis(lo: f32, hi: f32, focus: Option<(f32, f32)>, cell: f32) -> Vec<f32> {
    let Some((a, b)) = focus.map(|(a, b)| (a.clamp(lo, hi), b.clamp(lo, hi))).filter(|(a, b)| b > a) else {
        return vec![lo, hi];
    };
    // At most 1024 fine cells along an axis: a huge focus gets coarser elements.
    let n = ((b - a) / cell).ceil().clamp(1.0, 1024.0) as u32;
    let step = (b - a) / n as f32;
    let mut xs: Vec<f32> = (0..=n).map(|i| a + step * i as f32).collect();
    let outward = |from: f32, to: f32, xs: &mut Vec<f32>| {
        let (mut x, mut s) = (from, step);
        let dir = (to - from).signum();
        while (to - x) * dir > 0.0 {
            s *= 1.5;
            x += dir * s;
            // Merge a sliver at the edge into the last step.
            if (to - x) * dir < 0.5 * s {
                x = to;
            }
            xs.push(x);
        }
    };
    outward(b, hi, &mut xs);
    outward(a, lo, &mut xs);
    xs.sort_by(f32::total_cmp);
    xs.dedup();
    xs
}

/// The ground square on y = 0 centred at the origin, facing up, as a grid: cells of at most
/// `cell` under and around `focus` (the objects' bounds), growing away from it. With no
/// objects it is the two triangles of the whole square.
pub fn ground_grid(size: f32, albedo: Vec3, focus: Option<(Vec3, Vec3)>, cell: f32) -> MeshData {
    let h = 0.5 * size;
    // The objects shade the ground out to about twice their height.
    let around = |lo: f32, hi: f32, height: f32| {
        let margin = (2.0 * height).clamp(2.0, 0.5 * size);
        (lo - margin, hi + margin)
    };
    let height = focus.map_or(0.0, |(_, hi)| hi.y.max(0.0));
    let xs = graded_axis(-h, h, focus.map(|(lo, hi)| around(lo.x, hi.x, height)), cell);
    let zs = graded_axis(-h, h, focus.map(|(lo, hi)| around(lo.z, hi.z, height)), cell);
    let mut mesh = MeshData::default();
    for &z in &zs {
        for &x in &xs {
            mesh.positions.push(Vec3::new(x, 0.0, z));
        }
    }
    let nx = xs.len() as u32;
    for j in 0..zs.len() as u32 - 1 {
        for i in 0..nx - 1 {
            let (a, b, c, d) = (j * nx + i, (j + 1) * nx + i, (j + 1) * nx + i + 1, j * nx + i + 1);
            // The winding of `ground_plane`: (x0, z0), (x0, z1), (x1, z1) faces +Y.
            mesh.indices.extend([a, b, c, a, c, d]);
        }
    }
    let n = mesh.positions.len();
    mesh.normals = vec![Vec3::Y; n];
    mesh.albedo = vec![albedo; n];
    mesh
}

/// Area-weighted vertex normals, for meshes that ship without them.
pub fn smooth_normals(positions: &[Vec3], indices: &[u32]) -> Vec<Vec3> {
    let mut normals = vec![Vec3::ZERO; positions.len()];
    for tri in indices.chunks_exact(3) {
        let [a, b, c] = [tri[0], tri[1], tri[2]].map(|i| positions[i as usize]);
        let n = (b - a).cross(c - a);
        for &i in tri {
            normals[i as usize] += n;
        }
    }
    normals.iter().map(|n| n.normalize_or_zero()).collect()
}

#[cfg(test)]
mod tests {
    use crate::scene::geometry::*;

    #[test]
    fn degenerate_triangles_and_bad_normals_never_give_nan_normals() {
        let mesh = MeshData {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::X * 2.0, Vec3::Y],
            // A zero normal, a NaN normal and two fine ones.
            normals: vec![Vec3::ZERO, Vec3::NAN, Vec3::Z, Vec3::Z],
            albedo: vec![Vec3::ONE; 4],
            indices: vec![0, 1, 2, 0, 1, 3],
            ..MeshData::default()
        };
        let mut g = SceneGeometry::default();
        g.push_object("degenerate", &mesh, Mat4::from_scale(Vec3::new(1.0, 2.0, 3.0)), true, true);
        for v in &g.vertices {
            let n = Vec3::from(v.normal);
            assert!(n.is_finite() && (n.length() - 1.0).abs() < 1e-5, "{n}");
        }
    }
}
