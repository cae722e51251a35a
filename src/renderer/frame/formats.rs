//! Formats of the images that cross techniques: the HDR radiance every lighting pass adds
//! into, and the `visibility` image every shadow technique writes and sun shading reads. A
//! technique's own images keep their formats in its folder.

/// Linear HDR radiance, RGBA.
pub const HDR_FORMAT: ash::vk::Format = ash::vk::Format::R32G32B32A32_SFLOAT;
/// The fraction of the sun each pixel sees.
pub const VISIBILITY_FORMAT: ash::vk::Format = ash::vk::Format::R32_SFLOAT;
