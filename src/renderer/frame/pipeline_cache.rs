//! Pipelines made when a pass first asks for them, keyed by shader and variant (compute) or by
//! name and shaders (graphics, whose fixed-function state the name stands for), and shared by
//! every pass and frame after that. A pass names its shader where it is declared; nothing
//! lists the pipelines in one place.
//!
//! Passes are declared while the frame graph is built, which cannot fail; a pipeline that
//! cannot be made is kept here and the executor reports it before the frame is recorded.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use ash::vk;

use crate::gpu::pipeline::{GraphicsDesc, Pipeline};
use crate::gpu::sampler::Sampler;
use crate::gpu::{Device, GpuError, Shader};

type ShaderKey = (&'static str, &'static str);
/// A graphics pipeline's name (its fixed-function state) and its vertex and fragment shaders.
type GraphicsKey = (&'static str, ShaderKey, Option<ShaderKey>);

pub struct PipelineCache {
    pub device: Arc<Device>,
    compute: Mutex<HashMap<ShaderKey, Arc<Pipeline>>>,
    graphics: Mutex<HashMap<GraphicsKey, Arc<Pipeline>>>,
    linear_sampler: Mutex<Option<Arc<Sampler>>>,
    /// The first pipeline that could not be made, until the executor takes it.
    error: Mutex<Option<GpuError>>,
}

impl PipelineCache {
    pub fn new(device: &Arc<Device>) -> Self {
        Self {
            device: device.clone(),
            compute: Default::default(),
            graphics: Default::default(),
            linear_sampler: Default::default(),
            error: Default::default(),
        }
    }

    /// The compute pipeline of `shader` (`name` labels it in debuggers and messages).
    pub fn compute(&self, name: &str, shader: Shader) -> Option<Arc<Pipeline>> {
        let mut made = self.compute.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(p) = made.get(&shader.key()) {
            return Some(p.clone());
        }
        let p = self.keep(Pipeline::compute(&self.device, name, shader.spirv))?;
        made.insert(shader.key(), p.clone());
        Some(p)
    }

    /// The graphics pipeline `name` of these shaders; `desc` is read the first time only, so
    /// one name is one fixed-function state.
    pub fn graphics(
        &self,
        name: &'static str,
        vertex: Shader,
        fragment: Option<Shader>,
        desc: &GraphicsDesc,
    ) -> Option<Arc<Pipeline>> {
        let key = (name, vertex.key(), fragment.map(|f| f.key()));
        let mut made = self.graphics.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(p) = made.get(&key) {
            return Some(p.clone());
        }
        let p = self.keep(Pipeline::graphics(&self.device, name, vertex.spirv, fragment.map(|f| f.spirv), desc))?;
        made.insert(key, p.clone());
        Some(p)
    }

    /// The bilinear, edge-clamped sampler (made on first use, shared by every pass).
    pub fn linear_sampler(&self) -> Option<Arc<Sampler>> {
        let mut made = self.linear_sampler.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(s) = made.as_ref() {
            return Some(s.clone());
        }
        match Sampler::linear_clamp(&self.device, "linear-clamp") {
            Ok(s) => Some(made.insert(Arc::new(s)).clone()),
            Err(e) => {
                self.error.lock().unwrap_or_else(|e| e.into_inner()).get_or_insert(e);
                None
            }
        }
    }

    fn keep(&self, made: Result<Pipeline, GpuError>) -> Option<Arc<Pipeline>> {
        match made {
            Ok(p) => Some(Arc::new(p)),
            Err(e) => {
                self.error.lock().unwrap_or_else(|e| e.into_inner()).get_or_insert(e);
                None
            }
        }
    }

    /// Notes an error a pass found while declaring its pipeline (a target it cannot draw
    /// into): the frame reports it as it would a pipeline that failed to build.
    pub fn fail(&self, e: GpuError) {
        self.error.lock().unwrap_or_else(|e| e.into_inner()).get_or_insert(e);
    }

    /// The first pipeline error since the last call, if any.
    pub fn take_error(&self) -> Option<GpuError> {
        self.error.lock().unwrap_or_else(|e| e.into_inner()).take()
    }

    /// How many pipelines have been made (tests and `--explain`).
    pub fn len(&self) -> usize {
        self.compute.lock().map(|m| m.len()).unwrap_or(0) + self.graphics.lock().map(|m| m.len()).unwrap_or(0)
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// The name of a pipeline drawing into an 8-bit image of `format` (the cache keys pipelines
/// by name, and the attachment's format is part of the pipeline): `names.0` for RGBA (a
/// frame's own image), `names.1` for BGRA (a swapchain's). Another format is reported as the
/// frame's pipeline error (`what` cannot draw into it) and gives None.
pub fn presentable_pipeline(
    pipes: Option<&Arc<PipelineCache>>,
    names: (&'static str, &'static str),
    format: vk::Format,
    what: &str,
) -> Option<&'static str> {
    match format {
        vk::Format::R8G8B8A8_UNORM => Some(names.0),
        vk::Format::B8G8R8A8_UNORM => Some(names.1),
        other => {
            if let Some(p) = pipes {
                p.fail(GpuError::Unsupported(format!("{what} cannot draw into {other:?}")));
            }
            None
        }
    }
}
