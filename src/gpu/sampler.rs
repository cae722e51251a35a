//! Samplers: what a pass that filters an image in hardware binds beside it.

use std::sync::Arc;

use ash::vk;

use crate::gpu::commands;
use crate::gpu::device::Device;
use crate::gpu::GpuError;

/// A sampler, destroyed with its last owner.
pub struct Sampler {
    pub raw: vk::Sampler,
    device: Arc<Device>,
}

impl Sampler {
    /// Bilinear, one mip level, clamped to the edge: the filter a LUT's
    /// CPU twin applies by hand (its cell clamped to the last one).
    pub fn linear_clamp(device: &Arc<Device>, name: &str) -> Result<Self, GpuError> {
        let info = vk::SamplerCreateInfo::default()
            .mag_filter(vk::Filter::LINEAR)
            .min_filter(vk::Filter::LINEAR)
            .mipmap_mode(vk::SamplerMipmapMode::NEAREST)
            .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .max_lod(0.0);
        // SAFETY: the device is alive (held by the Arc) and the create info is complete.
        let raw = unsafe { device.raw.create_sampler(&info, None) }?;
        commands::set_name(device, raw, name);
        Ok(Self { raw, device: device.clone() })
    }
}

impl Drop for Sampler {
    fn drop(&mut self) {
        // SAFETY: a sampler is dropped after the command buffers that bound it retired (passes
        // hold it until the renderer goes, which waits for the device first).
        unsafe { self.device.raw.destroy_sampler(self.raw, None) };
    }
}

impl Device {
    /// Whether images of `format` (optimal tiling) can be sampled with a linear filter: not
    /// every format must be (32-bit float RGBA is optional in Vulkan).
    pub fn filters_linearly(&self, format: vk::Format) -> bool {
        // SAFETY: the physical device belongs to the instance, which outlives the device.
        let props = unsafe { self.instance.raw.get_physical_device_format_properties(self.physical, format) };
        props.optimal_tiling_features.contains(vk::FormatFeatureFlags::SAMPLED_IMAGE_FILTER_LINEAR)
    }
}
