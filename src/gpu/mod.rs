//! The Vulkan layer: explicit and small. Instance and validation, device, memory, reflected
//! pipelines with push descriptors, barriers, timestamp queries. It knows nothing of scenes.

pub mod commands;
pub mod device;
pub mod instance;
pub mod memory;
pub mod pipeline;
pub mod reflect;
pub mod timing;

pub use device::{Device, DeviceInfo};
pub use instance::{Instance, ValidationSettings};

/// SPIR-V compiled from `shaders/` by build.rs.
pub mod shaders {
    include!(concat!(env!("OUT_DIR"), "/shaders.rs"));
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
    Vulkan(#[from] ash::vk::Result),
    #[error("GPU memory: {0}")]
    Allocation(String),
    #[error("shader: {0}")]
    Shader(String),
}
