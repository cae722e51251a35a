//! Scenes nobody tuned for: a seeded generator of shadow cases, for sweeps of every shadow
//! technique against the ray-traced truth (`daylit bench shadows --sweep N --seed S`, and the
//! fixed seed set of `tests/shadows/sweep.rs`).
//!
//! Two families (`Family`):
//! - general: a ground plane (200 m, or 10 km when the camera looks to the horizon) and one to
//!   three casters drawn from closed boxes, open boxes, thin single-sided sheets, triangle soups
//!   and spheres, standing on the ground, floating above it, tilted, or overlapping one
//!   another; a sun from grazing (3°) to the zenith; and a camera close to the casters
//!   (4-9 m), far from them (15-35 m), inside a caster's shadow, or at eye height looking to
//!   the horizon. The camera aims between the casters and their shadow, so the shadow is in
//!   view.
//! - deck (`deck`): a camera 10-50 m up on a deck behind a railing of thin bars, or on a roof
//!   behind a parapet with posts and wires (casters 1-10 cm across), a bracket a hand's width
//!   from the lens, and a city of blocks from 40 m out to 5 km: thin shadows near an elevated
//!   camera over kilometres, which one map cannot resolve.
//!
//! The same seed gives the same scene on every machine: the generator is SplitMix64
//! (`crate::rng`), and every number is drawn in a fixed order.

use std::path::Path;

use glam::{EulerRot, Mat4, Quat, Vec3};

use crate::rng::SplitMix64;
use crate::scene::generate::{append_box, sphere};
use crate::scene::geometry::{smooth_normals, MeshData};
use crate::scene::gltf::{GltfError, NodeFilter};
use crate::scene::{Scene, SceneError};

pub mod deck;

/// The scene's draws, in a fixed order.
struct Rng(SplitMix64);

impl Rng {
    fn new(seed: u64) -> Self {
        Rng(SplitMix64(seed ^ 0x6461_796C_6974)) // "daylit": seeds 0, 1, 2 are not near zero.
    }
    fn range(&mut self, lo: f32, hi: f32) -> f32 {
        self.0.range_f32(lo, hi)
    }
    fn pick(&mut self, n: usize) -> usize {
        (self.0.next_u64() % n as u64) as usize
    }
}

/// Which kind of scene a seed makes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Family {
    /// One to three casters of every kind near a camera at ground level.
    General,
    /// Thin casters near a camera 10-50 m up, over a city out to 5 km.
    Deck,
}

impl Family {
    pub fn name(self) -> &'static str {
        match self {
            Family::General => "general",
            Family::Deck => "deck",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CasterKind {
    ClosedBox,
    OpenBox,
    Sheet,
    Soup,
    Sphere,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Placement {
    Standing,
    Floating,
    Tilted,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CameraKind {
    Close,
    Far,
    InsideShadow,
    Horizon,
}

/// What a generated scene holds, in words a failing sweep can name.
#[derive(Debug, Clone)]
pub struct RandomScene {
    pub seed: u64,
    pub family: Family,
    /// The deck family's edge (None in the general family, whose casters are below).
    pub edge: Option<deck::Edge>,
    pub scene: Scene,
    pub casters: Vec<(CasterKind, Placement)>,
    pub camera: CameraKind,
    pub sun_elevation_deg: f32,
}

impl RandomScene {
    /// One line: the seed, the casters, the sun and the camera.
    pub fn describe(&self) -> String {
        let casters: Vec<String> = self.casters.iter().map(|(k, p)| format!("{k:?}/{p:?}")).collect();
        if let Some(edge) = &self.edge {
            return format!(
                "deck seed {}: {} under a sun {:.1}° up, camera {:.0} m up",
                self.seed,
                edge.describe(),
                self.sun_elevation_deg,
                self.scene.camera.position.y
            );
        }
        format!(
            "seed {}: {} under a sun {:.1}° up, camera {:?}",
            self.seed,
            casters.join(" + "),
            self.sun_elevation_deg,
            self.camera
        )
    }
}

/// The scene of `seed` in `family` at `width`×`height`, with shadow volumes (the caller picks
/// the technique).
pub fn random_scene_in(family: Family, seed: u64, width: u32, height: u32) -> Result<RandomScene, SceneError> {
    match family {
        Family::General => random_scene(seed, width, height),
        Family::Deck => deck::deck_scene(seed, width, height),
    }
}

/// The general family's scene of `seed` at `width`×`height`, with shadow volumes (the caller
/// picks the technique).
pub fn random_scene(seed: u64, width: u32, height: u32) -> Result<RandomScene, SceneError> {
    let mut rng = Rng::new(seed);
    let elevation = rng.range(3f32.to_radians(), 90f32.to_radians());
    let azimuth = rng.range(0.0, std::f32::consts::TAU);
    let to_sun = Vec3::new(elevation.cos() * azimuth.sin(), elevation.sin(), elevation.cos() * azimuth.cos());
    let camera = [CameraKind::Close, CameraKind::Far, CameraKind::InsideShadow, CameraKind::Horizon][rng.pick(4)];

    let count = 1 + rng.pick(3);
    let mut casters = Vec::new();
    let mut meshes = Vec::new();
    let mut centre_sum = Vec3::ZERO;
    for k in 0..count {
        let kind =
            [CasterKind::ClosedBox, CasterKind::OpenBox, CasterKind::Sheet, CasterKind::Soup, CasterKind::Sphere]
                [rng.pick(5)];
        let placement = [Placement::Standing, Placement::Floating, Placement::Tilted][rng.pick(3)];
        let size = Vec3::new(rng.range(0.3, 3.0), rng.range(0.3, 4.0), rng.range(0.3, 3.0));
        // Overlapping: the second and third casters sit within a metre or two of the first.
        let spread = if k == 0 { 0.0 } else { 2.0 };
        let at = Vec3::new(rng.range(-spread, spread), 0.0, rng.range(-spread, spread));
        let lift = match placement {
            Placement::Standing => 0.0,
            _ => rng.range(0.3, 2.5),
        };
        let rotation = match placement {
            Placement::Tilted => Quat::from_euler(
                EulerRot::YXZ,
                rng.range(0.0, std::f32::consts::TAU),
                rng.range(-0.8, 0.8),
                rng.range(-0.8, 0.8),
            ),
            _ => Quat::from_rotation_y(rng.range(0.0, std::f32::consts::TAU)),
        };
        let mesh = caster_mesh(kind, size);
        // Centred on its origin, turned, then raised by what keeps all of it above the ground:
        // half its height, or for a tilted caster half its diagonal.
        let half = if placement == Placement::Tilted { 0.5 * size.length() } else { 0.5 * size.y };
        let position = at + Vec3::Y * (lift + half);
        let transform = Mat4::from_rotation_translation(rotation, position) * Mat4::from_translation(-0.5 * size);
        centre_sum += position;
        casters.push((kind, placement));
        meshes.push(((kind, k), mesh, transform));
    }
    let centre = centre_sum / count as f32;
    // Where the casters' shadow falls, no further than 25 m along the ground for a grazing sun.
    let run = (centre.y / to_sun.y.max(1e-3)).min(25.0);
    let flat = Vec3::new(to_sun.x, 0.0, to_sun.z).normalize_or_zero();
    let shadow = Vec3::new(centre.x, 0.0, centre.z) - flat * run;
    let middle = 0.5 * (centre + shadow);
    let heading = rng.range(0.0, std::f32::consts::TAU);
    let around = Vec3::new(heading.sin(), 0.0, heading.cos());
    let (eye, target, near, ground) = match camera {
        CameraKind::Close => {
            (middle + around * rng.range(4.0, 9.0) + Vec3::Y * rng.range(1.5, 6.0), middle, 0.05, 200.0)
        }
        CameraKind::Far => {
            (middle + around * rng.range(15.0, 35.0) + Vec3::Y * rng.range(5.0, 20.0), middle, 0.5, 200.0)
        }
        CameraKind::InsideShadow => {
            // On the sun's ray through the casters' centre, low down: the camera's own position
            // is in shadow (or, for a grazing sun, far down the shadow). It looks away from the
            // sun, somewhere within 80° of straight down the shadow, and down at the ground.
            let t = (centre.y - 0.4) / to_sun.y.max(1e-3);
            let eye = centre - to_sun * t.min(run + 1.0).max(3.0);
            let eye = Vec3::new(eye.x, eye.y.max(0.4), eye.z);
            let away = Quat::from_rotation_y(rng.range(-1.4, 1.4)) * -flat;
            let away = if away.length_squared() > 0.5 { away } else { around };
            (eye, eye + away * 4.0 - Vec3::Y * eye.y.max(1.0), 0.05, 200.0)
        }
        CameraKind::Horizon => {
            let eye = middle + around * rng.range(6.0, 15.0);
            (Vec3::new(eye.x, 1.7, eye.z), Vec3::new(middle.x, 0.3, middle.z), 0.1, 10_000.0)
        }
    };
    let view = View { eye, target, vfov_deg: 55.0, near, ground, width, height, max_distance_m: None };
    let objects: Vec<(String, MeshData, Mat4)> =
        meshes.into_iter().map(|((kind, k), mesh, t)| (format!("{kind:?}-{k}").to_lowercase(), mesh, t)).collect();
    let scene = assemble(seed, to_sun, &view, &objects)?;
    let sun_elevation_deg = elevation.to_degrees();
    Ok(RandomScene { seed, family: Family::General, edge: None, scene, casters, camera, sun_elevation_deg })
}

/// Where a generated scene is seen from, and how far its ground and shadows reach.
struct View {
    eye: Vec3,
    target: Vec3,
    vfov_deg: f32,
    near: f32,
    /// The ground's side (metres).
    ground: f32,
    width: u32,
    height: u32,
    /// `[shadows] max_distance_m`; None: the default.
    max_distance_m: Option<f32>,
}

/// The scene file of a generated scene (the sun given by its direction, shadow volumes) with
/// `objects` added, each casting and receiving shadows.
fn assemble(seed: u64, to_sun: Vec3, view: &View, objects: &[(String, MeshData, Mat4)]) -> Result<Scene, SceneError> {
    let (eye, target) = (view.eye, view.target);
    let reach = view.max_distance_m.map_or(String::new(), |m| format!("max_distance_m = {m:.1}\n"));
    let text = format!(
        "[site]\nlatitude = 1.56\nlongitude = 103.64\n[time]\nutc = \"2011-05-14T02:16:00Z\"\n\
         [sun]\ndirection = [{}, {}, {}]\n[shadows]\ntechnique = \"volumes\"\n{reach}[ground]\nsize_m = {}\n\
         [camera]\nposition = [{}, {}, {}]\ntarget = [{}, {}, {}]\nvfov_deg = {}\nnear_m = {}\n\
         [output]\nwidth = {}\nheight = {}\n",
        to_sun.x,
        to_sun.y,
        to_sun.z,
        view.ground,
        eye.x,
        eye.y,
        eye.z,
        target.x,
        target.y,
        target.z,
        view.vfov_deg,
        view.near,
        view.width,
        view.height
    );
    let no_files = |p: &Path, _: &NodeFilter| -> Result<MeshData, GltfError> {
        Err(GltfError::File(format!("{}: a generated scene reads no files", p.display())))
    };
    let mut scene = Scene::from_toml_with(Path::new(&format!("generated-{seed}.toml")), &text, &no_files)?;
    let mut geometry = scene.geometry.clone();
    for (name, mesh, transform) in objects {
        geometry.push_object(name, mesh, *transform, true, true);
    }
    scene.set_geometry(geometry);
    Ok(scene)
}

/// A caster of `size` with its minimum corner at the origin.
fn caster_mesh(kind: CasterKind, size: Vec3) -> MeshData {
    let mut mesh = MeshData::default();
    let albedo = Vec3::splat(0.6);
    match kind {
        CasterKind::ClosedBox => append_box(&mut mesh, Vec3::ZERO, size, albedo),
        CasterKind::OpenBox => {
            append_box(&mut mesh, Vec3::ZERO, size, albedo);
            // append_box writes the +Y face fourth: its two triangles are indices 18..24.
            mesh.indices.drain(18..24);
        }
        CasterKind::Sheet => {
            // A single-sided sheet standing upright in x-y, zero thickness.
            mesh.positions = vec![
                Vec3::new(0.0, 0.0, 0.5 * size.z),
                Vec3::new(size.x, 0.0, 0.5 * size.z),
                Vec3::new(size.x, size.y, 0.5 * size.z),
                Vec3::new(0.0, size.y, 0.5 * size.z),
            ];
            mesh.normals = vec![Vec3::Z; 4];
            mesh.albedo = vec![albedo; 4];
            mesh.indices = vec![0, 1, 2, 0, 2, 3];
        }
        CasterKind::Soup => {
            // The box's triangles, each with its own corners, every other one wound backwards.
            let mut boxed = MeshData::default();
            append_box(&mut boxed, Vec3::ZERO, size, albedo);
            for (t, tri) in boxed.indices.chunks_exact(3).enumerate() {
                let corners = if t % 2 == 1 { [tri[0], tri[2], tri[1]] } else { [tri[0], tri[1], tri[2]] };
                for c in corners {
                    mesh.positions.push(boxed.positions[c as usize]);
                }
            }
            mesh.indices = (0..mesh.positions.len() as u32).collect();
            mesh.normals = smooth_normals(&mesh.positions, &mesh.indices);
            mesh.albedo = vec![albedo; mesh.positions.len()];
        }
        CasterKind::Sphere => {
            mesh = sphere(320, albedo);
            // The unit sphere rests on y = 0 with radius 1: scale it into the size's box.
            for p in &mut mesh.positions {
                *p = (*p + Vec3::new(1.0, 0.0, 1.0)) * 0.5 * size;
            }
            mesh.normals = smooth_normals(&mesh.positions, &mesh.indices);
        }
    }
    mesh
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_seed_gives_the_same_scene_and_seeds_differ() {
        let a = random_scene(7, 64, 36).unwrap();
        let b = random_scene(7, 64, 36).unwrap();
        assert_eq!(a.scene.geometry_hash(), b.scene.geometry_hash());
        assert_eq!(a.describe(), b.describe());
        let c = random_scene(8, 64, 36).unwrap();
        assert_ne!(a.scene.geometry_hash(), c.scene.geometry_hash());
    }

    #[test]
    fn every_kind_of_caster_placement_and_camera_comes_up() {
        let scenes: Vec<RandomScene> = (0..60).map(|s| random_scene(s, 32, 18).unwrap()).collect();
        for kind in
            [CasterKind::ClosedBox, CasterKind::OpenBox, CasterKind::Sheet, CasterKind::Soup, CasterKind::Sphere]
        {
            assert!(scenes.iter().any(|s| s.casters.iter().any(|c| c.0 == kind)), "{kind:?}");
        }
        for p in [Placement::Standing, Placement::Floating, Placement::Tilted] {
            assert!(scenes.iter().any(|s| s.casters.iter().any(|c| c.1 == p)), "{p:?}");
        }
        for c in [CameraKind::Close, CameraKind::Far, CameraKind::InsideShadow, CameraKind::Horizon] {
            assert!(scenes.iter().any(|s| s.camera == c), "{c:?}");
        }
        for s in &scenes {
            assert!((3.0..=90.0).contains(&s.sun_elevation_deg), "{}", s.describe());
            let (lo, _) = s.scene.geometry.bounds();
            assert!(lo.y >= -1e-3, "{}: geometry below the ground", s.describe());
        }
    }
}
