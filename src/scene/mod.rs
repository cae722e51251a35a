//! A scene ready to render: the TOML description checked and resolved (time, sun, camera),
//! its glTF objects loaded and flattened into world space. Backend-neutral.

pub mod ar_settings;
pub mod description;
pub mod fields;
pub mod generate;
pub mod geometry;
pub mod gltf;
pub mod gltf_camera;
pub mod material;
pub mod object;
pub mod random_scene;
pub mod shadow_settings;
pub mod sky_light_settings;
pub mod sun_hours_settings;
pub mod time;

use std::path::{Path, PathBuf};
use std::sync::Arc;

use chrono::{DateTime, Utc};
use glam::{DMat4, DQuat, DVec3, Mat4, Vec3};

use crate::sky::lut;
use crate::sky::model::{Sky, SkyModel, SkySettings};
use crate::sky::{colour, sh};
use crate::sun::{self, Atmosphere, SunDirection, SunError, SunPosition};
use time::TimeError;

pub use crate::camera::Camera;
pub use description::{SceneFile, ShadowTechnique, SilhouetteMethod};
pub use geometry::{SceneGeometry, Vertex};

/// Extra output channels. Each is written to the EXR next to RGBA.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Aov {
    /// Distance along the camera's optical axis, metres; 0 where no surface was hit.
    Depth,
    /// World-space shading normal, facing the camera side of its face; 0 where no surface.
    Normal,
    /// Surface base colour; 0 where no surface.
    Albedo,
    /// Fraction of the sun visible from the surface point; 1 where no shadow technique runs.
    Visibility,
    /// The bounce light the pixel reflects (radiosity; 0 in the other sky-light modes and
    /// where no surface).
    Indirect,
}

impl Aov {
    pub const ALL: [Aov; 5] = [Aov::Depth, Aov::Normal, Aov::Albedo, Aov::Visibility, Aov::Indirect];

    pub fn name(self) -> &'static str {
        match self {
            Aov::Depth => "depth",
            Aov::Normal => "normal",
            Aov::Albedo => "albedo",
            Aov::Visibility => "visibility",
            Aov::Indirect => "indirect",
        }
    }

    pub fn channels(self) -> usize {
        match self {
            Aov::Depth | Aov::Visibility => 1,
            Aov::Normal | Aov::Albedo | Aov::Indirect => 3,
        }
    }

    pub fn parse(name: &str) -> Result<Aov, InvalidScene> {
        Aov::ALL.into_iter().find(|a| a.name() == name).ok_or_else(|| {
            InvalidScene::Value(format!(
                "unknown AOV '{name}' (expected one of depth, normal, albedo, visibility, indirect)"
            ))
        })
    }
}

/// The light of the scene, derived from the sun's position and the sky model (the "coherent
/// formula": nothing is placed by hand). The same values drive the GPU passes and the CPU twin.
#[derive(Debug, Clone)]
pub struct Lighting {
    pub sun: SunPosition,
    pub sun_direction: SunDirection,
    pub north_heading_deg: f64,
    pub sky: Sky,
    /// The sun term's colour, E_sun/π in the renderer's unit (kcd/m²), E_sun integrated over
    /// the solar disc; or the scene's `[sun] colour`.
    pub sun_colour: Vec3,
    /// The sky's radiance (east-north-up) projected onto 9 SH coefficients, on the CPU: what
    /// the CPU twin lights with and auto exposure meters. The GPU projects its own.
    pub sky_sh: [DVec3; 9],
    /// The sky-view LUT (`[sky] lut = "on"`): the CPU twin's sky, and the SH's source.
    pub sky_lut: Option<std::sync::Arc<lut::SkyLut>>,
    /// The HDR image is multiplied by this before tone mapping.
    pub exposure_scale: f32,
    /// The sun's angular diameter, degrees: the disc of soft shadows and the CPU twin's
    /// `--sun disc` truth (`[sun] angular_diameter_deg`, else the apparent one on the date).
    pub sun_angular_diameter_deg: f64,
}

impl Lighting {
    /// What a view that meets no surface sees: the sky (from the LUT when it is on, as the
    /// GPU's `sky-background`) and the sun disc (always analytic).
    pub fn sky_background(&self, view_enu: DVec3) -> DVec3 {
        let sky = match &self.sky_lut {
            Some(lut) => lut.sample(view_enu.normalize_or(DVec3::Z).as_vec3()).as_dvec3(),
            None => self.sky.radiance(view_enu),
        };
        sky + self.sky.sun_disc(view_enu)
    }

    pub fn new(file: &SceneFile, sun: SunPosition, instant: &DateTime<Utc>) -> Self {
        let settings = SkySettings {
            model: file.sky.model,
            turbidity: file.sky.turbidity,
            ground_albedo: file.sky.ground_albedo,
            constant: Vec3::from(file.sky.background).as_dvec3(),
        };
        let sky = Sky::new(settings, &sun);
        let sun_colour = match file.sun.colour {
            Some(c) => Vec3::from(c),
            None if file.sky.model == SkyModel::Constant => Vec3::new(3.0, 2.85, 2.6),
            None => (sky.sun_irradiance() / std::f64::consts::PI).as_vec3(),
        };
        // With the LUT on, both twins project the sampled sky (as the GPU's `sky-sh` does).
        let sky_lut = (file.sky.lut == description::SkyLutMode::On)
            .then(|| std::sync::Arc::new(lut::SkyLut::build(&sky, file.sky.lut_size)));
        let sky_sh = match &sky_lut {
            Some(lut) => sh::project(|d| if d.z > 0.0 { lut.sample(d.as_vec3()).as_dvec3() } else { DVec3::ZERO }),
            None => sh::project(|d| if d.z > 0.0 { sky.radiance(d) } else { DVec3::ZERO }),
        };
        let above = sun.apparent_elevation_deg() > 0.0;
        let exposure_scale = match file.sky.exposure_ev {
            Some(ev) => ev.exp2(),
            None => {
                // Auto: a white horizontal Lambertian surface maps to 1 before the tone curve.
                let sun_on_ground = if above {
                    sun_colour.as_dvec3() * sun.apparent_elevation_deg().to_radians().sin()
                } else {
                    DVec3::ZERO
                };
                let white = sun_on_ground + sh::irradiance(&sky_sh, DVec3::Z) / std::f64::consts::PI;
                (1.0 / colour::luminance(white).max(1e-9)).min(1e8) as f32
            }
        };
        // An explicit direction is used as given (normalised), not rebuilt through angles: a
        // sun exactly in the plane of a face must stay exactly there.
        let sun_direction = match file.sun.direction {
            Some(d) => SunDirection(DVec3::from_array(d).normalize().as_vec3()),
            None => SunDirection::in_scene(&sun, file.site.north_heading_deg),
        };
        Self {
            sun,
            sun_direction,
            sun_angular_diameter_deg: file
                .sun
                .angular_diameter_deg
                .unwrap_or_else(|| sun::apparent_diameter_deg(instant)),
            north_heading_deg: file.site.north_heading_deg,
            sky,
            sun_colour,
            sky_sh,
            sky_lut,
            exposure_scale,
        }
    }

    pub fn sun_above_horizon(&self) -> bool {
        self.sun.apparent_elevation_deg() > 0.0
    }

    /// Scene-space unit vectors of east and north.
    pub fn east_north(&self) -> (Vec3, Vec3) {
        let e = sun::enu_to_scene(DVec3::X, self.north_heading_deg).as_vec3();
        let n = sun::enu_to_scene(DVec3::Y, self.north_heading_deg).as_vec3();
        (e, n)
    }

    pub fn scene_to_enu(&self, v: Vec3) -> DVec3 {
        let (e, n) = self.east_north();
        DVec3::new(v.dot(e) as f64, v.dot(n) as f64, v.y as f64)
    }
}

#[derive(Debug, Clone)]
pub struct Scene {
    pub path: PathBuf,
    pub file: SceneFile,
    pub instant: DateTime<Utc>,
    pub lighting: Lighting,
    pub camera: Camera,
    pub geometry: SceneGeometry,
    pub aovs: Vec<Aov>,
    /// What techniques derive from the geometry alone (shadow volumes' welded casters, the
    /// sky light's receiver elements), built on first use; see `Scene::derived`.
    derived: DerivedCache,
    /// A hash of the geometry (the renderer's "nothing changed" test), computed once.
    geometry_hash: std::sync::OnceLock<u64>,
}

/// A scene's derived data by type and key. A clone starts with what was built so far and
/// goes on on its own, so changing one scene's geometry never reaches another's.
#[derive(Default)]
struct DerivedCache(std::sync::Mutex<DerivedMap>);

impl Clone for DerivedCache {
    fn clone(&self) -> Self {
        Self(std::sync::Mutex::new(self.0.lock().unwrap_or_else(|e| e.into_inner()).clone()))
    }
}

type DerivedMap = std::collections::HashMap<(std::any::TypeId, u64), Arc<dyn std::any::Any + Send + Sync>>;

impl std::fmt::Debug for DerivedCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let n = self.0.lock().map(|m| m.len()).unwrap_or(0);
        write!(f, "DerivedCache({n} built)")
    }
}

/// What is wrong in a scene's values, before the file's name is put in front of it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InvalidScene {
    #[error(transparent)]
    Time(#[from] TimeError),
    #[error(transparent)]
    Sun(#[from] SunError),
    /// A value or a combination of values the scene file cannot have; the message names the key.
    #[error("{0}")]
    Value(String),
}

crate::message_of!(InvalidScene);

/// A scene that could not be loaded; the message names the file and what was wrong.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct SceneError(pub String);

impl Scene {
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| SceneError(format!("{}: cannot read scene: {e}", path.display())))?;
        Self::from_toml(path, &text)
    }

    /// `path` names the file in messages and anchors relative glTF paths.
    pub fn from_toml(path: &Path, text: &str) -> Result<Scene, SceneError> {
        Self::from_toml_with(path, text, &gltf::load_gltf_nodes)
    }

    /// As `from_toml`, with `load_mesh` reading each object's glTF (the fuzzer supplies one
    /// that never touches the disk).
    pub fn from_toml_with(path: &Path, text: &str, load_mesh: &MeshLoader) -> Result<Scene, SceneError> {
        let at = |msg: String| SceneError(format!("{}: {msg}", path.display()));
        let file: SceneFile = toml::from_str(text).map_err(|e| at(e.to_string()))?;
        Self::from_file(path, file, load_mesh)
    }

    /// A scene from a description already read (`daylit ar` derives its scenes with and
    /// without the virtual objects from one file). `path` as for `from_toml`.
    pub fn from_file(path: &Path, mut file: SceneFile, load_mesh: &MeshLoader) -> Result<Scene, SceneError> {
        let at = |msg: &dyn std::fmt::Display| SceneError(format!("{}: {msg}", path.display()));
        let instant = time::resolve(&file.time).map_err(|e| at(&e))?;
        if let Some(ar) = &mut file.ar {
            ar.camera.load_calibration(path.parent().unwrap_or(Path::new("."))).map_err(|e| at(&e))?;
            ar.check().map_err(|e| at(&e))?;
        }
        let sun = resolve_sun(&file, &instant).map_err(|e| at(&e))?;
        let lighting = Lighting::new(&file, sun, &instant);
        let (geometry, cameras) = load_geometry(path, &file, load_mesh)?;
        let camera = match &file.camera.gltf_camera {
            Some(name) => {
                gltf_camera::camera(name, &file, &cameras).map_err(|e| at(&format!("camera.gltf_camera: {e}")))?
            }
            None => Camera::from_desc(&file.camera, file.output.width, file.output.height)
                .map_err(|e| at(&format!("camera: {e}")))?,
        };
        let aovs = file
            .output
            .aovs
            .iter()
            .map(|a| Aov::parse(a).map_err(|e| at(&format!("output.aovs: {e}"))))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Scene {
            path: path.to_path_buf(),
            file,
            instant,
            lighting,
            camera,
            geometry,
            aovs,
            derived: Default::default(),
            geometry_hash: Default::default(),
        })
    }

    /// What a technique derives from the geometry alone, built by `build` on first use and kept
    /// until the geometry changes; `key` tells apart what one type is built from (a patch
    /// size). The scene knows no technique: each one asks for its own type.
    pub fn derived<T: Send + Sync + 'static>(&self, key: u64, build: impl FnOnce(&Scene) -> T) -> Arc<T> {
        let id = (std::any::TypeId::of::<T>(), key);
        let found = self.derived.0.lock().unwrap_or_else(|e| e.into_inner()).get(&id).cloned();
        let any = match found {
            Some(any) => any,
            None => {
                // Built outside the lock: building may take long and ask for other derived data.
                let built: Arc<dyn std::any::Any + Send + Sync> = Arc::new(build(self));
                self.derived.0.lock().unwrap_or_else(|e| e.into_inner()).entry(id).or_insert(built).clone()
            }
        };
        any.downcast::<T>().expect("keyed by its type")
    }

    /// Replaces the geometry (tests that build meshes in code); the derived meshes follow.
    pub fn set_geometry(&mut self, geometry: SceneGeometry) {
        self.geometry = geometry;
        self.derived = Default::default();
        self.geometry_hash = Default::default();
    }

    /// A hash of the vertices, indices and objects (computed on first use).
    pub fn geometry_hash(&self) -> u64 {
        *self.geometry_hash.get_or_init(|| {
            use std::hash::{Hash, Hasher};
            let g = &self.geometry;
            let mut h = std::collections::hash_map::DefaultHasher::new();
            bytemuck::cast_slice::<_, u8>(&g.vertices).hash(&mut h);
            g.indices.hash(&mut h);
            format!("{:?}", g.objects).hash(&mut h);
            h.finish()
        })
    }

    /// Changes the output size, keeping the field of view (intrinsics scale with the image).
    pub fn set_output_size(&mut self, width: u32, height: u32) {
        let sx = width as f64 / self.camera.width as f64;
        let sy = height as f64 / self.camera.height as f64;
        let c = &mut self.camera;
        c.fx *= sx;
        c.cx *= sx;
        c.fy *= sy;
        c.cy *= sy;
        c.width = width;
        c.height = height;
    }

    /// Replaces the sun (for sweeps and tests), keeping the scene's heading of north.
    /// Recomputes the light from the file's settings (after a change to `[sky]`), the sun
    /// where it is.
    pub fn relight(&mut self) {
        self.lighting = Lighting::new(&self.file, self.lighting.sun, &self.instant);
    }

    /// Moves the scene to another instant: the sun (unless the file fixes it) and its light
    /// follow.
    pub fn set_instant(&mut self, instant: DateTime<Utc>) -> Result<(), SceneError> {
        let sun = resolve_sun(&self.file, &instant).map_err(|e| SceneError(format!("{}: {e}", self.path.display())))?;
        self.instant = instant;
        self.lighting = Lighting::new(&self.file, sun, &instant);
        Ok(())
    }

    pub fn set_sun(&mut self, sun: SunPosition) {
        self.file.sun.direction = None;
        self.lighting = Lighting::new(&self.file, sun, &self.instant);
    }

    /// Puts the sun exactly along `direction` (scene space), as `[sun] direction` does.
    pub fn set_sun_direction(&mut self, direction: Vec3) {
        self.file.sun.direction = Some(direction.as_dvec3().to_array());
        let sun = sun_from_direction(direction.as_dvec3(), self.file.site.north_heading_deg);
        self.lighting = Lighting::new(&self.file, sun, &self.instant);
    }
}

/// The sun position (for the sky) of a scene-space direction towards the sun.
fn sun_from_direction(d: DVec3, north_heading_deg: f64) -> SunPosition {
    let enu = sun::scene_to_enu(d, north_heading_deg);
    let elevation = enu.z.clamp(-1.0, 1.0).asin().to_degrees();
    let azimuth = enu.x.atan2(enu.y).to_degrees();
    SunPosition::from_elevation_azimuth(elevation, azimuth)
}

fn resolve_sun(file: &SceneFile, instant: &DateTime<Utc>) -> Result<SunPosition, InvalidScene> {
    if let Some(d) = file.sun.direction {
        if file.sun.fixed_elevation_deg.is_some() || file.sun.fixed_azimuth_deg.is_some() {
            return Err(InvalidScene::Value(
                "sun.direction and sun.fixed_elevation_deg/fixed_azimuth_deg both place the sun; give one".into(),
            ));
        }
        return Ok(sun_from_direction(DVec3::from_array(d), file.site.north_heading_deg));
    }
    match (file.sun.fixed_elevation_deg, file.sun.fixed_azimuth_deg) {
        // Both are range-checked as they are read.
        (Some(el), Some(az)) => Ok(SunPosition::from_elevation_azimuth(el, az)),
        (None, None) => {
            let s = &file.site;
            let site = sun::Site::new(s.latitude, s.longitude, s.elevation_m)?;
            let atm = Atmosphere {
                pressure_hpa: file.sun.pressure_hpa,
                temperature_c: file.sun.temperature_c,
                delta_t_s: file.sun.delta_t_s.unwrap_or_else(|| sun::estimate_delta_t(instant)),
            };
            Ok(sun::position(file.sun.algorithm, &site, instant, &atm)?)
        }
        _ => Err(InvalidScene::Value("sun.fixed_elevation_deg and sun.fixed_azimuth_deg go together".into())),
    }
}

/// world = T · R · S with R = Rz · Ry · Rx (column vectors; right-handed rotations about the
/// fixed world axes, X first). Built in f64 so a large translation keeps its precision.
pub fn object_transform(translation: [f64; 3], rotation_deg: [f64; 3], scale: [f64; 3]) -> Mat4 {
    let [rx, ry, rz] = rotation_deg.map(f64::to_radians);
    let r = DQuat::from_rotation_z(rz) * DQuat::from_rotation_y(ry) * DQuat::from_rotation_x(rx);
    DMat4::from_scale_rotation_translation(DVec3::from_array(scale), r, DVec3::from_array(translation)).as_mat4()
}

/// Reads the mesh of one `[[object]]` from its path.
pub type MeshLoader = dyn Fn(&Path, &gltf::NodeFilter) -> Result<geometry::MeshData, gltf::GltfError>;

fn load_geometry(
    path: &Path,
    file: &SceneFile,
    load_mesh: &MeshLoader,
) -> Result<(SceneGeometry, Vec<gltf_camera::PlacedCamera>), SceneError> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut objects = Vec::with_capacity(file.objects.len());
    for (i, obj) in file.objects.iter().enumerate() {
        let source = obj.gltf.clone().unwrap_or_else(|| "generated".into());
        let at = |msg: &str| SceneError(format!("{}: object {} ({source}): {msg}", path.display(), i + 1));
        let rotation = match (obj.yaw_deg, obj.rotation_deg) {
            (Some(_), Some(_)) => return Err(at("give yaw_deg or rotation_deg, not both")),
            (Some(yaw), None) => [0.0, yaw, 0.0],
            (None, Some(r)) => r,
            (None, None) => [0.0; 3],
        };
        let mesh = match (&obj.gltf, &obj.generate) {
            (Some(gltf), None) => {
                let filter = gltf::NodeFilter { include: obj.nodes.clone(), exclude: obj.exclude_nodes.clone() };
                let mut mesh = load_mesh(&dir.join(gltf), &filter).map_err(|e| at(&e.to_string()))?;
                if obj.materials == object::MaterialUse::Plain {
                    mesh.materials.clear();
                    mesh.textures.clear();
                }
                mesh
            }
            (None, Some(_)) if obj.nodes.is_some() || !obj.exclude_nodes.is_empty() => {
                return Err(at("nodes and exclude_nodes choose nodes of a glTF file; a generated mesh has none"))
            }
            (None, Some(g)) => generate::generate(g, Vec3::from(obj.albedo)),
            (Some(_), Some(_)) => return Err(at("give gltf or generate, not both")),
            (None, None) => return Err(at("needs gltf = \"FILE\" or generate = { shape = ..., triangles = N }")),
        };
        let transform = object_transform(obj.translation, rotation, obj.scale);
        let name = obj.name.clone().unwrap_or_else(|| format!("object{}", i + 1));
        objects.push((name, mesh, transform, obj));
    }
    let mut geometry = SceneGeometry::default();
    if let Some(g) = &file.ground {
        // The ground is a grid as fine as the sky light's elements near the objects (where
        // they shade it) and coarser away from them: its vertices are receiver elements.
        let mut bounds: Option<(Vec3, Vec3)> = None;
        for (_, mesh, transform, _) in &objects {
            for p in &mesh.positions {
                let q = transform.transform_point3(*p);
                if q.is_finite() {
                    bounds = Some(bounds.map_or((q, q), |(lo, hi)| (lo.min(q), hi.max(q))));
                }
            }
        }
        let plane =
            geometry::ground_grid(g.size_m as f32, Vec3::from(g.albedo), bounds, file.sky_light.patch_size_m as f32);
        geometry.push_object("ground", &plane, Mat4::IDENTITY, false, g.receives_shadows);
        if let Some(ground) = geometry.objects.last_mut() {
            ground.vertices_are_elements = true;
        }
    }
    for (name, mesh, transform, obj) in &objects {
        geometry.push_object(name, mesh, *transform, obj.casts_shadows, obj.receives_shadows);
    }
    if geometry.indices.is_empty() {
        return Err(SceneError(format!("{}: the scene has no geometry (no ground and no objects)", path.display())));
    }
    geometry.check_extent().map_err(|e| SceneError(format!("{}: {e}", path.display())))?;
    let texture_bytes = geometry.materials.texture_bytes();
    if texture_bytes > material::image::MAX_TEXTURE_BYTES {
        return Err(SceneError(format!(
            "{}: the objects' textures take {} MiB with their mips, more than the {} MiB daylit loads",
            path.display(),
            texture_bytes >> 20,
            material::image::MAX_TEXTURE_BYTES >> 20
        )));
    }
    let cameras = objects
        .iter()
        .flat_map(|(name, mesh, transform, _)| {
            mesh.cameras.iter().map(move |c| {
                let mut c = c.clone();
                c.node_to_mesh = *transform * c.node_to_mesh;
                (name.clone(), c)
            })
        })
        .collect();
    Ok((geometry, cameras))
}
