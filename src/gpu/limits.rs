//! Sizes checked against the device's limits before anything is created or submitted, so an
//! image, buffer, dispatch or allocation the device cannot take ends in an error that names
//! the thing, its size and the limit, instead of a validation message, a driver crash or a
//! silently wrong frame.

use ash::vk;

use crate::gpu::device::Device;
use crate::gpu::GpuError;

fn limit(what: String, value: u64, limit: u64, limit_name: &'static str) -> Result<(), GpuError> {
    if value > limit {
        return Err(GpuError::Limit { what, value, limit, limit_name });
    }
    Ok(())
}

/// A 2D image of `width` x `height` and its memory.
pub fn check_image(device: &Device, name: &str, width: u32, height: u32, bytes: u64) -> Result<(), GpuError> {
    let max = device.info.max_image_dimension_2d as u64;
    limit(format!("image '{name}' width"), width as u64, max, "maxImageDimension2D")?;
    limit(format!("image '{name}' height"), height as u64, max, "maxImageDimension2D")?;
    check_allocation(device, &format!("image '{name}' ({width}x{height})"), bytes)
}

/// A buffer of `size` bytes; a storage buffer must also fit the range a shader can address.
pub fn check_buffer(device: &Device, name: &str, size: u64, usage: vk::BufferUsageFlags) -> Result<(), GpuError> {
    if usage.contains(vk::BufferUsageFlags::STORAGE_BUFFER) {
        let range = device.info.max_storage_buffer_range as u64;
        limit(format!("storage buffer '{name}' (bytes)"), size, range, "maxStorageBufferRange")?;
    }
    check_allocation(device, &format!("buffer '{name}'"), size)
}

/// One allocation of `bytes`.
pub fn check_allocation(device: &Device, what: &str, bytes: u64) -> Result<(), GpuError> {
    let info = &device.info;
    limit(format!("{what} memory (bytes)"), bytes, info.max_memory_allocation_size, "maxMemoryAllocationSize")?;
    limit(format!("{what} memory (bytes)"), bytes, info.device_local_heap, "the device-local heap size")
}

/// A dispatch of `groups` work groups.
pub fn check_dispatch(device: &Device, name: &str, groups: [u32; 3]) -> Result<(), GpuError> {
    for (axis, (&g, &max)) in ["x", "y", "z"].iter().zip(groups.iter().zip(&device.info.max_compute_work_group_count)) {
        limit(format!("dispatch '{name}' work groups along {axis}"), g as u64, max as u64, "maxComputeWorkGroupCount")?;
    }
    Ok(())
}

/// How long to wait for the GPU to finish a submission before calling it hung. Lavapipe renders
/// large frames slowly, so the default is generous; `DAYLIT_GPU_TIMEOUT_S` changes it.
pub fn fence_timeout_s() -> u64 {
    std::env::var("DAYLIT_GPU_TIMEOUT_S").ok().and_then(|v| v.parse().ok()).filter(|&s| s > 0).unwrap_or(600)
}
