//! Command recording helpers: one-time submissions, object names and debug labels (so a
//! RenderDoc capture reads well), and barriers in synchronization2 form.

use std::ffi::CString;

use ash::vk;

use crate::gpu::device::Device;
use crate::gpu::limits;
use crate::gpu::GpuError;

/// A transient command pool on the device's queue family, with one primary command buffer.
pub fn command_pool_with_buffer(device: &Device) -> Result<(vk::CommandPool, vk::CommandBuffer), GpuError> {
    let d = &device.raw;
    // SAFETY: plain object creation; the caller destroys the pool (and with it the buffer).
    unsafe {
        let pool = d.create_command_pool(
            &vk::CommandPoolCreateInfo::default()
                .queue_family_index(device.queue_family)
                .flags(vk::CommandPoolCreateFlags::TRANSIENT),
            None,
        )?;
        match d.allocate_command_buffers(
            &vk::CommandBufferAllocateInfo::default().command_pool(pool).command_buffer_count(1),
        ) {
            Ok(cmds) => Ok((pool, cmds[0])),
            Err(e) => {
                d.destroy_command_pool(pool, None);
                Err(e.into())
            }
        }
    }
}

/// Records `f` into a fresh command buffer, submits it and waits for it to finish.
pub fn one_time_submit(device: &Device, f: impl FnOnce(vk::CommandBuffer)) -> Result<(), GpuError> {
    let d = &device.raw;
    let (pool, cmd) = command_pool_with_buffer(device)?;
    // SAFETY: the pool and buffer are used and destroyed within this call, and the wait ensures
    // the GPU is done before destruction.
    unsafe {
        let result = (|| {
            d.begin_command_buffer(
                cmd,
                &vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT),
            )?;
            f(cmd);
            d.end_command_buffer(cmd)?;
            submit_and_wait(device, cmd)
        })();
        d.destroy_command_pool(pool, None);
        result
    }
}

/// Submits one command buffer and blocks on a fence until it completes.
pub fn submit_and_wait(device: &Device, cmd: vk::CommandBuffer) -> Result<(), GpuError> {
    let d = &device.raw;
    // SAFETY: `cmd` is a finished command buffer; the fence lives until the wait returns.
    unsafe {
        let fence = d.create_fence(&vk::FenceCreateInfo::default(), None)?;
        let cmds = [vk::CommandBufferSubmitInfo::default().command_buffer(cmd)];
        let submit = [vk::SubmitInfo2::default().command_buffer_infos(&cmds)];
        let r = d
            .queue_submit2(device.queue, &submit, fence)
            .map_err(GpuError::from)
            .and_then(|_| wait_fence(device, fence, "a transfer"));
        d.destroy_fence(fence, None);
        r?;
    }
    Ok(())
}

/// Waits for `fence`, but not forever: a lost or hung device ends in an error naming `what`.
pub fn wait_fence(device: &Device, fence: vk::Fence, what: &str) -> Result<(), GpuError> {
    let timeout_s = limits::fence_timeout_s();
    // SAFETY: the fence belongs to this device and was submitted.
    match unsafe { device.raw.wait_for_fences(&[fence], true, timeout_s.saturating_mul(1_000_000_000)) } {
        Ok(()) => Ok(()),
        Err(vk::Result::TIMEOUT) => Err(GpuError::Timeout(what.to_string(), timeout_s)),
        Err(e) => Err(e.into()),
    }
}

pub fn set_name<H: vk::Handle>(device: &Device, handle: H, name: &str) {
    if let (Some(du), Ok(name)) = (&device.debug_utils, CString::new(name)) {
        let info = vk::DebugUtilsObjectNameInfoEXT::default().object_handle(handle).object_name(&name);
        // SAFETY: the handle is a live object of this device.
        let _ = unsafe { du.set_debug_utils_object_name(&info) };
    }
}

pub fn begin_label(device: &Device, cmd: vk::CommandBuffer, name: &str) {
    if let (Some(du), Ok(name)) = (&device.debug_utils, CString::new(name)) {
        let label = vk::DebugUtilsLabelEXT::default().label_name(&name);
        // SAFETY: `cmd` is recording.
        unsafe { du.cmd_begin_debug_utils_label(cmd, &label) };
    }
}

pub fn end_label(device: &Device, cmd: vk::CommandBuffer) {
    if let Some(du) = &device.debug_utils {
        // SAFETY: paired with `begin_label` on the same recording command buffer.
        unsafe { du.cmd_end_debug_utils_label(cmd) };
    }
}

/// Records image and buffer barriers in one `vkCmdPipelineBarrier2`.
pub fn pipeline_barrier(
    device: &Device,
    cmd: vk::CommandBuffer,
    images: &[vk::ImageMemoryBarrier2],
    buffers: &[vk::BufferMemoryBarrier2],
    memory: &[vk::MemoryBarrier2],
) {
    if images.is_empty() && buffers.is_empty() && memory.is_empty() {
        return;
    }
    let info = vk::DependencyInfo::default()
        .image_memory_barriers(images)
        .buffer_memory_barriers(buffers)
        .memory_barriers(memory);
    // SAFETY: `cmd` is recording outside a render pass instance.
    unsafe { device.raw.cmd_pipeline_barrier2(cmd, &info) };
}
