//! Buffers and images with explicit descriptions, memory from gpu-allocator. Uploads and
//! readbacks always go through a staging buffer, so they also work on devices whose fast
//! memory is not host-visible (lavapipe's is, real GPUs' often is not).

use std::sync::Arc;

use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;

use crate::gpu::commands;
use crate::gpu::commands::one_time_submit;
use crate::gpu::device::Device;
use crate::gpu::limits;
use crate::gpu::GpuError;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct BufferDesc {
    pub size: u64,
    pub usage: vk::BufferUsageFlags,
    pub location: MemoryLocation,
}

pub struct Buffer {
    pub raw: vk::Buffer,
    pub desc: BufferDesc,
    allocation: Option<Allocation>,
    device: Arc<Device>,
}

/// Memory for a buffer or image, from gpu-allocator.
fn allocate(
    device: &Device,
    name: &str,
    requirements: vk::MemoryRequirements,
    location: MemoryLocation,
    linear: bool,
) -> Result<Allocation, GpuError> {
    let desc = AllocationCreateDesc {
        name,
        requirements,
        location,
        linear,
        allocation_scheme: AllocationScheme::GpuAllocatorManaged,
    };
    let mut allocator = device.allocator.lock().map_err(|_| GpuError::Allocation("allocator lock poisoned".into()))?;
    allocator.allocate(&desc).map_err(|e| match e {
        gpu_allocator::AllocationError::OutOfMemory => {
            GpuError::OutOfMemory(format!("{name}: {} bytes did not fit", requirements.size))
        }
        other => GpuError::Allocation(format!("{name}: {other}")),
    })
}

impl Buffer {
    /// Checks the size against the device's limits first; on any failure, nothing created is
    /// left behind.
    pub fn new(device: &Arc<Device>, name: &str, desc: BufferDesc) -> Result<Self, GpuError> {
        limits::check_buffer(device, name, desc.size, desc.usage)?;
        let info = vk::BufferCreateInfo::default().size(desc.size.max(4)).usage(desc.usage);
        // SAFETY: valid create info; the buffer is destroyed in Drop (or below on failure).
        let raw = unsafe { device.raw.create_buffer(&info, None) }?;
        // From here on the struct owns the handle, so an early return destroys it.
        let mut buffer = Self { raw, desc, allocation: None, device: device.clone() };
        let requirements = unsafe { device.raw.get_buffer_memory_requirements(raw) };
        let allocation = allocate(device, name, requirements, desc.location, true)?;
        let bound = unsafe { device.raw.bind_buffer_memory(raw, allocation.memory(), allocation.offset()) };
        buffer.allocation = Some(allocation);
        bound?;
        commands::set_name(device, raw, name);
        Ok(buffer)
    }

    /// The mapped bytes of a host-visible buffer.
    pub fn mapped(&self) -> Option<&[u8]> {
        self.allocation.as_ref()?.mapped_slice().map(|s| &s[..self.desc.size as usize])
    }

    pub fn mapped_mut(&mut self) -> Option<&mut [u8]> {
        let size = self.desc.size as usize;
        self.allocation.as_mut()?.mapped_slice_mut().map(|s| &mut s[..size])
    }

    /// A device-local buffer filled with `data` through a staging copy.
    pub fn with_data(
        device: &Arc<Device>,
        name: &str,
        usage: vk::BufferUsageFlags,
        data: &[u8],
    ) -> Result<Self, GpuError> {
        // An empty buffer (a scene with no shadow casters has no volume edges) is still bound:
        // give it 16 zero bytes, as copies and bindings of size 0 are invalid.
        let padding = [0u8; 16];
        let data = if data.is_empty() { &padding[..] } else { data };
        let size = data.len() as u64;
        let buffer = Buffer::new(
            device,
            name,
            BufferDesc { size, usage: usage | vk::BufferUsageFlags::TRANSFER_DST, location: MemoryLocation::GpuOnly },
        )?;
        let mut staging = Buffer::new(
            device,
            &format!("{name} staging"),
            BufferDesc { size, usage: vk::BufferUsageFlags::TRANSFER_SRC, location: MemoryLocation::CpuToGpu },
        )?;
        staging
            .mapped_mut()
            .ok_or_else(|| GpuError::Allocation("staging buffer is not mapped".into()))?
            .copy_from_slice(data);
        one_time_submit(device, |cmd| unsafe {
            let region = vk::BufferCopy::default().size(size);
            device.raw.cmd_copy_buffer(cmd, staging.raw, buffer.raw, &[region]);
            // Later submissions read it as vertex, index or storage data; make the copy visible
            // to them (barriers order against everything later in submission order).
            let barrier = vk::MemoryBarrier2::default()
                .src_stage_mask(vk::PipelineStageFlags2::COPY)
                .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
                .dst_stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS)
                .dst_access_mask(vk::AccessFlags2::MEMORY_READ);
            let barriers = [barrier];
            device.raw.cmd_pipeline_barrier2(cmd, &vk::DependencyInfo::default().memory_barriers(&barriers));
        })?;
        Ok(buffer)
    }
}

impl Drop for Buffer {
    fn drop(&mut self) {
        // SAFETY: owners keep a buffer alive until the GPU is done with it (frames in flight
        // retire resources only after their fence).
        unsafe { self.device.raw.destroy_buffer(self.raw, None) };
        if let Some(a) = self.allocation.take() {
            let _ = self.device.allocator.lock().map(|mut al| al.free(a));
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ImageDesc {
    pub width: u32,
    pub height: u32,
    pub format: vk::Format,
    pub usage: vk::ImageUsageFlags,
}

impl ImageDesc {
    pub fn aspect(&self) -> vk::ImageAspectFlags {
        aspect_of(self.format)
    }
}

pub fn aspect_of(format: vk::Format) -> vk::ImageAspectFlags {
    match format {
        vk::Format::D32_SFLOAT | vk::Format::D16_UNORM | vk::Format::X8_D24_UNORM_PACK32 => vk::ImageAspectFlags::DEPTH,
        vk::Format::D24_UNORM_S8_UINT | vk::Format::D32_SFLOAT_S8_UINT => {
            vk::ImageAspectFlags::DEPTH | vk::ImageAspectFlags::STENCIL
        }
        _ => vk::ImageAspectFlags::COLOR,
    }
}

/// Bytes per texel of the formats daylit reads back.
pub fn texel_size(format: vk::Format) -> Option<u64> {
    Some(match format {
        vk::Format::R8G8B8A8_UNORM
        | vk::Format::B8G8R8A8_UNORM
        | vk::Format::R32_SFLOAT
        | vk::Format::R32_UINT
        | vk::Format::D32_SFLOAT => 4,
        vk::Format::R16G16B16A16_SFLOAT => 8,
        vk::Format::R32G32B32A32_SFLOAT => 16,
        _ => return None,
    })
}

pub struct Image {
    pub raw: vk::Image,
    pub view: vk::ImageView,
    pub desc: ImageDesc,
    allocation: Option<Allocation>,
    device: Arc<Device>,
}

impl Image {
    /// Checks the size against the device's limits first; on any failure, nothing created is
    /// left behind.
    pub fn new(device: &Arc<Device>, name: &str, desc: ImageDesc) -> Result<Self, GpuError> {
        let texel = texel_size(desc.format).unwrap_or(16);
        let bytes = desc.width as u64 * desc.height as u64 * texel;
        limits::check_image(device, name, desc.width, desc.height, bytes)?;
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(desc.format)
            .extent(vk::Extent3D { width: desc.width, height: desc.height, depth: 1 })
            .mip_levels(1)
            .array_layers(1)
            .samples(vk::SampleCountFlags::TYPE_1)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(desc.usage)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        // SAFETY: valid create info; destroyed in Drop (the struct owns it from the next line).
        let raw = unsafe { device.raw.create_image(&info, None) }?;
        let mut image = Self { raw, view: vk::ImageView::null(), desc, allocation: None, device: device.clone() };
        let requirements = unsafe { device.raw.get_image_memory_requirements(raw) };
        limits::check_allocation(device, &format!("image '{name}'"), requirements.size)?;
        let allocation = allocate(device, name, requirements, MemoryLocation::GpuOnly, false)?;
        let bound = unsafe { device.raw.bind_image_memory(raw, allocation.memory(), allocation.offset()) };
        image.allocation = Some(allocation);
        bound?;
        let view_info = vk::ImageViewCreateInfo::default()
            .image(raw)
            .view_type(vk::ImageViewType::TYPE_2D)
            .format(desc.format)
            .subresource_range(subresource_range(desc.aspect()));
        image.view = unsafe { device.raw.create_image_view(&view_info, None) }?;
        commands::set_name(device, raw, name);
        Ok(image)
    }
}

pub fn subresource_range(aspect: vk::ImageAspectFlags) -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange::default().aspect_mask(aspect).level_count(1).layer_count(1)
}

impl Drop for Image {
    fn drop(&mut self) {
        // SAFETY: as for Buffer. A null view (creation failed) is a valid no-op to destroy.
        unsafe {
            self.device.raw.destroy_image_view(self.view, None);
            self.device.raw.destroy_image(self.raw, None);
        }
        if let Some(a) = self.allocation.take() {
            let _ = self.device.allocator.lock().map(|mut al| al.free(a));
        }
    }
}
