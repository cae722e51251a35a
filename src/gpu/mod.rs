//! The Vulkan layer: explicit and small. Instance and validation, device, memory, reflected
//! pipelines with push descriptors, barriers, timestamp queries. It knows nothing of scenes.

pub mod commands;
pub mod device;
pub mod instance;
pub mod limits;
pub mod memory;
pub mod pipeline;
pub mod reflect;
pub mod renderdoc;
pub mod sampler;
pub mod statistics;
pub mod timing;

pub use device::{Device, DeviceInfo};
pub use instance::{Instance, ValidationSettings};

impl From<ash::vk::Result> for GpuError {
    fn from(r: ash::vk::Result) -> Self {
        use ash::vk::Result as R;
        match r {
            R::ERROR_DEVICE_LOST => GpuError::DeviceLost(format!("{r:?}")),
            R::ERROR_OUT_OF_DEVICE_MEMORY | R::ERROR_OUT_OF_HOST_MEMORY => GpuError::OutOfMemory(format!("{r:?}")),
            other => GpuError::Vulkan(other),
        }
    }
}

/// The shaders under `src/renderer/`, compiled by build.rs: one `Shader` per shader and variant.
pub mod shaders {
    pub use super::Shader;
    include!(concat!(env!("OUT_DIR"), "/shaders.rs"));
}

/// A compiled shader: where it lives (its path under `src/renderer/`), which variant of it
/// (the defines of its `// variant` line; "" for the shader as written) and its SPIR-V.
#[derive(Debug, Clone, Copy)]
pub struct Shader {
    pub path: &'static str,
    pub variant: &'static str,
    pub spirv: &'static [u32],
}

impl Shader {
    /// What the pipeline cache keys it by.
    pub fn key(&self) -> (&'static str, &'static str) {
        (self.path, self.variant)
    }
}

#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    #[error(
        "no Vulkan loader found ({0}). Install the loader and a driver: `apt-get install libvulkan1 mesa-vulkan-drivers` \
         (lavapipe runs on the CPU), or render with `--backend cpu`"
    )]
    NoLoader(String),
    #[error(
        "no Vulkan device found. Install a driver, for example Mesa's CPU driver lavapipe: \
         `apt-get install mesa-vulkan-drivers`, or render with `--backend cpu`"
    )]
    NoDevice,
    #[error("device {0} does not exist; `daylit info` lists {1} device(s)")]
    BadDeviceIndex(usize, usize),
    #[error("validation was requested but VK_LAYER_KHRONOS_validation is not installed: `apt-get install vulkan-validationlayers`")]
    NoValidationLayer,
    #[error("no usable Vulkan device: {0}")]
    Unsupported(String),
    #[error("Vulkan call failed: {0}")]
    Vulkan(ash::vk::Result),
    /// A size the device cannot take, found before anything was submitted.
    #[error("{what} is {value}; the device allows at most {limit} ({limit_name})")]
    Limit { what: String, value: u64, limit: u64, limit_name: &'static str },
    #[error(
        "the GPU was lost ({0}): the driver reset or the device crashed. The run stops; rendering again \
         (or with --backend cpu) starts afresh"
    )]
    DeviceLost(String),
    #[error("the GPU ran out of memory ({0}); render smaller (--width, --height) or with fewer AOVs")]
    OutOfMemory(String),
    #[error("the GPU did not finish {0} within {1} s; the device may be hung (DAYLIT_GPU_TIMEOUT_S sets the wait)")]
    Timeout(String, u64),
    #[error("interrupted")]
    Interrupted,
    #[error("GPU memory: {0}")]
    Allocation(String),
    #[error("shader: {0}")]
    Shader(String),
    /// A RenderDoc capture asked for and not made.
    #[error(transparent)]
    Capture(#[from] renderdoc::RenderDocError),
}
