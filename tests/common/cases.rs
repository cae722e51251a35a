//! Scenes built in code for the shadow hard cases: meshes that are open, non-manifold,
//! degenerate or far from the origin, with the sun and camera placed exactly.

#![allow(dead_code)]

use std::path::Path;

use daylit::camera::Camera;
use daylit::scene::description::CameraDesc;
use daylit::scene::generate::append_box;
use daylit::scene::geometry::{smooth_normals, MeshData, SceneGeometry};
use daylit::scene::gltf::GltfError;
use daylit::scene::{object_transform, Scene, ShadowTechnique};
use glam::{DVec3, Mat4, Vec3};

/// One object of a case.
pub struct Object {
    pub name: &'static str,
    pub mesh: MeshData,
    pub transform: Mat4,
    pub casts: bool,
    pub receives: bool,
}

impl Object {
    pub fn caster(name: &'static str, mesh: MeshData) -> Self {
        Object { name, mesh, transform: Mat4::IDENTITY, casts: true, receives: true }
    }
    pub fn at(mut self, translation: [f64; 3]) -> Self {
        self.transform = object_transform(translation, [0.0; 3], [1.0; 3]) * self.transform;
        self
    }
}

pub struct Case {
    pub objects: Vec<Object>,
    /// A ground square of this size centred below the camera's target (receives, never casts).
    pub ground: Option<f32>,
    pub eye: DVec3,
    pub target: DVec3,
    pub vfov_deg: f64,
    pub near: f64,
    pub to_sun: Vec3,
    pub size: (u32, u32),
}

impl Case {
    pub fn new(eye: [f64; 3], target: [f64; 3], to_sun: Vec3) -> Self {
        Case {
            objects: Vec::new(),
            ground: Some(60.0),
            eye: DVec3::from_array(eye),
            target: DVec3::from_array(target),
            vfov_deg: 50.0,
            near: 0.05,
            to_sun: to_sun.normalize(),
            size: (160, 120),
        }
    }

    pub fn scene(&self) -> Scene {
        let text = r#"
[site]
latitude = 1.56
longitude = 103.64
[time]
utc = "2011-05-14T02:16:00Z"
[shadows]
technique = "volumes"
[ground]
size_m = 1.0
[camera]
position = [10.0, 5.0, 10.0]
target = [0.0, 0.0, 0.0]
"#;
        // The file only sets site and time; geometry, camera and sun are replaced below.
        let mesh = |_: &Path, _: &daylit::scene::gltf::NodeFilter| -> Result<MeshData, GltfError> {
            Err(GltfError::File("no files in a built case".into()))
        };
        let mut scene = Scene::from_toml_with(Path::new("case.toml"), text, &mesh).unwrap();
        let mut g = SceneGeometry::default();
        if let Some(size) = self.ground {
            let h = 0.5 * size;
            let centre = Vec3::new(self.target.x as f32, 0.0, self.target.z as f32);
            let ground = MeshData {
                positions: vec![
                    centre + Vec3::new(-h, 0.0, -h),
                    centre + Vec3::new(-h, 0.0, h),
                    centre + Vec3::new(h, 0.0, h),
                    centre + Vec3::new(h, 0.0, -h),
                ],
                normals: vec![Vec3::Y; 4],
                albedo: vec![Vec3::splat(0.3); 4],
                indices: vec![0, 1, 2, 0, 2, 3],
                ..MeshData::default()
            };
            g.push_object("ground", &ground, Mat4::IDENTITY, false, true);
        }
        for o in &self.objects {
            g.push_object(o.name, &o.mesh, o.transform, o.casts, o.receives);
        }
        scene.set_geometry(g);
        scene.file.shadows.technique = ShadowTechnique::Volumes;
        let desc = CameraDesc {
            position: self.eye.to_array(),
            target: self.target.to_array(),
            vfov_deg: self.vfov_deg,
            intrinsics: None,
            near_m: Some(self.near),
            gltf_camera: None,
        };
        scene.camera = Camera::from_desc(&desc, self.size.0, self.size.1).unwrap();
        scene.set_sun_direction(self.to_sun);
        scene
    }
}

fn mesh(positions: Vec<Vec3>, indices: Vec<u32>) -> MeshData {
    let normals = smooth_normals(&positions, &indices);
    let n = positions.len();
    MeshData { positions, normals, albedo: vec![Vec3::splat(0.7); n], indices, ..MeshData::default() }
}

/// A box from `min` of `size` with flat faces (24 vertices, welded by position later).
pub fn cuboid(min: Vec3, size: Vec3) -> MeshData {
    let mut m = MeshData::default();
    append_box(&mut m, min, size, Vec3::splat(0.7));
    m
}

/// A box with its top face missing: open along the four top edges.
pub fn open_box(min: Vec3, size: Vec3) -> MeshData {
    let mut m = cuboid(min, size);
    // append_box writes the +Y face fourth (vertices 12..16, indices 18..24).
    m.indices.drain(18..24);
    m
}

/// Three quads sharing one vertical edge (a fin of three blades, one wound the other way) and
/// a triangle touching the fin's top at a single vertex: non-manifold, inconsistent winding.
pub fn fin(base: Vec3) -> MeshData {
    let top = base + Vec3::Y * 3.0;
    let mut p = vec![base, top];
    let mut idx = Vec::new();
    for (k, angle) in [0.0f32, 2.1, 4.2].iter().enumerate() {
        let d = Vec3::new(angle.cos(), 0.0, angle.sin()) * 1.5;
        let (b, t) = (p.len() as u32, p.len() as u32 + 1);
        p.push(base + d);
        p.push(top + d);
        if k == 1 {
            idx.extend([0, 1, t, 0, t, b]);
        } else {
            idx.extend([0, b, t, 0, t, 1]);
        }
    }
    let s = p.len() as u32;
    p.extend([top, top + Vec3::new(-1.0, 0.8, 0.3), top + Vec3::new(-0.2, 0.8, -1.0)]);
    idx.extend([s, s + 1, s + 2]);
    mesh(p, idx)
}

/// A unit box stored as a triangle soup (every triangle its own vertices), with zero-area
/// triangles, a sliver on a face, a T-junction along one edge and the bottom face duplicated
/// with the opposite winding.
pub fn soup_box(min: Vec3) -> MeshData {
    let c = |i: u32| min + Vec3::new((i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32) * 1.5;
    let mut tris: Vec<[Vec3; 3]> = Vec::new();
    // -Z, +Z, -Y (bottom), -X, +X faces as two triangles each.
    for [a, b, cc, d] in [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [0, 4, 6, 2], [1, 3, 7, 5]] {
        tris.push([c(a), c(b), c(cc)]);
        tris.push([c(a), c(cc), c(d)]);
    }
    // +Y face (2, 6, 7, 3) with a T-junction: its edge 2-3 is split at the midpoint m, so the
    // -Z face's edge 2-3 meets two edges (2-m, m-3) instead of one.
    let m = (c(2) + c(3)) * 0.5;
    tris.push([c(2), c(6), m]);
    tris.push([m, c(6), c(7)]);
    tris.push([m, c(7), c(3)]);
    // A sliver lying on the +X face: area 1e-4 of the face, exactly in its plane.
    let x = c(1).x;
    tris.push([
        Vec3::new(x, min.y + 0.2, min.z + 0.2),
        Vec3::new(x, min.y + 0.2001, min.z + 1.2),
        Vec3::new(x, min.y + 0.2, min.z + 1.3),
    ]);
    // Zero-area triangles: a repeated corner and three collinear points.
    tris.push([c(4), c(4), c(5)]);
    tris.push([c(0), (c(0) + c(1)) * 0.5, c(1)]);
    // The bottom face again, wound the other way.
    tris.push([c(0), c(5), c(1)]);
    tris.push([c(0), c(4), c(5)]);
    let positions: Vec<Vec3> = tris.iter().flatten().copied().collect();
    let indices = (0..positions.len() as u32).collect();
    mesh(positions, indices)
}

/// A single-sided rectangle standing upright, facing +Z (two triangles).
pub fn sheet(centre: Vec3, width: f32, height: f32) -> MeshData {
    let (w, h) = (0.5 * width, height);
    let p = vec![
        centre + Vec3::new(-w, 0.0, 0.0),
        centre + Vec3::new(w, 0.0, 0.0),
        centre + Vec3::new(w, h, 0.0),
        centre + Vec3::new(-w, h, 0.0),
    ];
    mesh(p, vec![0, 1, 2, 0, 2, 3])
}
