//! AR's use of the renderer: the scene rendered from the marker's pose with and without the
//! virtual objects (`DifferentialRenderer`, whose two renderings `ar::composite` turns into
//! r = L_with / L_without on the real ground and on the proxies of real objects, which both
//! renderings hold), and daylit's own test clip (`clip`).
//!
//! Both renderings run the scene's whole frame graph, so r comes from whatever shadow
//! technique and sky-light mode the scene selects: its `visibility`, its sky occlusion and
//! its bounce light, with no AR-specific shading to drift from the renderer's.

pub mod camera;
pub mod clip;
pub mod composition;
pub mod executor;
pub mod frame;
pub mod view;

use std::sync::Arc;

use crate::ar;
use crate::ar::composite::Rendering;
use crate::gpu;
use crate::gpu::Device;
use crate::profile::Profiler;
use crate::renderer::frame::images::FrameImages;
use crate::renderer::GpuRenderer;
use crate::scene;
use crate::scene::gltf;
use crate::scene::object::ObjectDesc;
use crate::scene::{Aov, Camera, Scene};

/// Why an AR rendering could not be made.
#[derive(Debug, thiserror::Error)]
pub enum ArRenderError {
    #[error(transparent)]
    Gpu(#[from] gpu::GpuError),
    #[error(transparent)]
    Scene(#[from] scene::SceneError),
    #[error(transparent)]
    Ar(#[from] ar::ArError),
    /// The scene or a rendering lacks what AR needs (an `[ar]` table, a depth AOV).
    #[error("{0}")]
    Missing(String),
}

crate::message_of!(ArRenderError);

impl From<ArRenderError> for ar::ArError {
    fn from(e: ArRenderError) -> ar::ArError {
        match e {
            ArRenderError::Ar(e) => e,
            other => ar::ArError::Capture(other.to_string()),
        }
    }
}

/// The scene's description with `objects` in place of its `[[object]]`s, the camera kept.
pub fn with_objects(scene: &Scene, objects: Vec<ObjectDesc>) -> Result<Scene, ArRenderError> {
    if scene.file.ground.is_none() {
        return Err(ArRenderError::Missing(format!(
            "{}: daylit ar needs a [ground]: the real ground the virtual objects cast on",
            scene.path.display()
        )));
    }
    let mut file = scene.file.clone();
    file.objects = objects;
    let mut derived = Scene::from_file(&scene.path, file, &gltf::load_gltf_nodes)?;
    derived.camera = scene.camera;
    Ok(derived)
}

/// One scene with its own renderer (its geometry uploaded once; the camera moves per frame).
pub struct RenderedScene {
    pub scene: Scene,
    renderer: GpuRenderer,
}

impl RenderedScene {
    pub fn new(device: &Arc<Device>, scene: Scene) -> Result<Self, ArRenderError> {
        let renderer = GpuRenderer::new(device.clone(), &scene)?;
        Ok(RenderedScene { scene, renderer })
    }

    /// One frame from `camera` with the AOVs asked for (a still camera reuses the last frame).
    pub fn render(
        &mut self,
        camera: Camera,
        aovs: &[Aov],
        profiler: &mut Profiler,
    ) -> Result<FrameImages, ArRenderError> {
        self.scene.camera = camera;
        Ok(self.renderer.render(&self.scene, aovs, 1, profiler)?)
    }
}

/// The scene with its virtual objects and the same scene without them.
pub struct DifferentialRenderer {
    pub with: RenderedScene,
    pub without: RenderedScene,
}

/// The two renderings of one frame; each has the depth AOV.
pub struct Renderings {
    pub with: FrameImages,
    pub without: FrameImages,
}

impl Renderings {
    /// The scene with its virtual objects (and its proxies of real objects) and the scene
    /// with only the proxies: what the two renderings render.
    pub fn scenes(scene: &Scene) -> Result<(Scene, Scene), ArRenderError> {
        let proxies = scene.file.ar.as_ref().map(|a| a.proxies.clone()).unwrap_or_default();
        let with = with_objects(scene, scene.file.objects.iter().chain(&proxies).cloned().collect())?;
        Ok((with, with_objects(scene, proxies)?))
    }

    /// The two as `ar::composite` reads them.
    pub fn views(&self) -> Result<(Rendering<'_>, Rendering<'_>), ArRenderError> {
        Ok((view(&self.with)?, view(&self.without)?))
    }
}

fn view(f: &FrameImages) -> Result<Rendering<'_>, ArRenderError> {
    let depth =
        f.aovs.get(&Aov::Depth).ok_or_else(|| ArRenderError::Missing("a rendering without its depth AOV".into()))?;
    Ok(Rendering { hdr: &f.hdr, depth })
}

impl DifferentialRenderer {
    /// The scene's `[[object]]`s are the virtual objects; its `[[ar.proxy]]`s, the real
    /// objects, are in both renderings.
    pub fn new(device: &Arc<Device>, scene: &Scene) -> Result<Self, ArRenderError> {
        let (with, without) = Renderings::scenes(scene)?;
        Ok(DifferentialRenderer {
            with: RenderedScene::new(device, with)?,
            without: RenderedScene::new(device, without)?,
        })
    }

    /// Both renderings from `camera` in one frame graph, composed with `frame` on the GPU
    /// (`frame::build`); the result's `composition` holds the composited image.
    pub fn render_composited(
        &mut self,
        camera: Camera,
        frame: frame::CameraFrame,
        capture_inputs: bool,
        profiler: &mut Profiler,
    ) -> Result<FrameImages, ArRenderError> {
        self.with.scene.camera = camera;
        self.without.scene.camera = camera;
        let (with, without) = (&self.with.scene, &self.without.scene);
        Ok(self.with.renderer.render_differential(with, without, frame, capture_inputs, profiler)?)
    }

    /// Both renderings from `camera` in one frame graph, composed into the window's image that
    /// `acquire` gives, `window`'s overlay over it (`GpuRenderer::present_differential`); None
    /// where no image was given.
    pub fn present_composited(
        &mut self,
        camera: Camera,
        frame: frame::CameraFrame,
        window: executor::WindowFrame,
        acquire: executor::Acquire,
        profiler: &mut Profiler,
    ) -> Result<Option<FrameImages>, ArRenderError> {
        self.with.scene.camera = camera;
        self.without.scene.camera = camera;
        let scenes = (&self.with.scene, &self.without.scene);
        Ok(self.with.renderer.present_differential(scenes, frame, window, acquire, profiler)?)
    }

    /// A frame without a pose: the camera frame alone (`size` pixels), drawn into the window's image that
    /// `acquire` gives, `window`'s overlay over it (`GpuRenderer::present_camera_only`).
    pub fn present_camera_only(
        &mut self,
        size: (u32, u32),
        frame: frame::CameraFrame,
        window: executor::WindowFrame,
        acquire: executor::Acquire,
        profiler: &mut Profiler,
    ) -> Result<Option<FrameImages>, ArRenderError> {
        let scene = &self.with.scene;
        Ok(self.with.renderer.present_camera_only(scene, size, frame, window, acquire, profiler)?)
    }

    /// Keeps the overlay's glyph atlas on the device for window frames.
    pub fn keep_overlay_atlas(&mut self, atlas: &crate::overlay::GlyphAtlas) -> Result<(), ArRenderError> {
        Ok(self.with.renderer.keep_overlay_atlas(atlas)?)
    }

    /// Both renderings from `camera`, each by its own renderer, read back for the CPU
    /// composition (`ar::composite`).
    pub fn render(&mut self, camera: Camera, profiler: &mut Profiler) -> Result<Renderings, ArRenderError> {
        let with = self.with.render(camera, &[Aov::Depth], profiler)?;
        let without = self.without.render(camera, &[Aov::Depth], profiler)?;
        Ok(Renderings { with, without })
    }
}
