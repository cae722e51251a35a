//! How a pass touches a resource, and what that means in Vulkan synchronization2 terms. The
//! table is plain data: the graph derives barriers from it without a device.

use ash::vk;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Access {
    /// Colour attachment, cleared or fully overwritten by the pass.
    ColorAttachmentWrite,
    /// Colour attachment loaded and blended over (text drawn over a finished image).
    ColorAttachmentBlend,
    /// Depth attachment cleared at the start of the pass: tested and written, but the pass
    /// does not depend on what an earlier pass left in it.
    DepthAttachmentCleared,
    /// Depth attachment loaded from an earlier pass, tested and written.
    DepthAttachmentLoaded,
    /// Depth-stencil attachment loaded from an earlier pass: depth tested (not written), stencil
    /// read and written (shadow volumes counting into the stencil).
    StencilCount,
    /// Depth-stencil attachment tested read-only (a pass masked by the stencil).
    StencilTest,
    /// Buffer of indirect draw or dispatch arguments.
    IndirectArgs,
    /// Storage image or buffer read by a compute shader.
    ComputeRead,
    /// Storage image or buffer written (every texel) by a compute shader.
    ComputeWrite,
    /// Storage image or buffer read and written by a compute shader (accumulation).
    ComputeReadWrite,
    /// Sampled image read by a fragment shader.
    FragmentSampled,
    /// Buffer read as a uniform block by a compute shader.
    ComputeUniform,
    /// Buffer read as a uniform block by a fragment shader.
    FragmentUniform,
    /// Depth attachment tested, never written (a full-screen pass that runs only where the
    /// G-buffer left the far plane).
    DepthTest,
    /// Storage buffer or image read by a fragment shader.
    FragmentStorageRead,
    /// Storage buffer read by a vertex shader.
    VertexStorageRead,
    TransferRead,
    TransferWrite,
    VertexBuffer,
    IndexBuffer,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AccessInfo {
    pub stage: vk::PipelineStageFlags2,
    pub access: vk::AccessFlags2,
    /// Layout an image must be in for this access (ignored for buffers).
    pub layout: vk::ImageLayout,
    pub reads: bool,
    pub writes: bool,
}

impl Access {
    pub fn info(self) -> AccessInfo {
        use vk::{AccessFlags2 as A, ImageLayout as L, PipelineStageFlags2 as S};
        let (stage, access, layout, reads, writes) = match self {
            Access::ColorAttachmentWrite => {
                (S::COLOR_ATTACHMENT_OUTPUT, A::COLOR_ATTACHMENT_WRITE, L::COLOR_ATTACHMENT_OPTIMAL, false, true)
            }
            Access::ColorAttachmentBlend => (
                S::COLOR_ATTACHMENT_OUTPUT,
                A::COLOR_ATTACHMENT_READ | A::COLOR_ATTACHMENT_WRITE,
                L::COLOR_ATTACHMENT_OPTIMAL,
                true,
                true,
            ),
            // One layout for depth with or without stencil, so the graph never has to split
            // the aspects of a combined depth-stencil image.
            Access::DepthAttachmentCleared | Access::DepthAttachmentLoaded | Access::StencilCount => (
                S::EARLY_FRAGMENT_TESTS | S::LATE_FRAGMENT_TESTS,
                A::DEPTH_STENCIL_ATTACHMENT_READ | A::DEPTH_STENCIL_ATTACHMENT_WRITE,
                L::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
                self != Access::DepthAttachmentCleared,
                true,
            ),
            Access::StencilTest | Access::DepthTest => (
                S::EARLY_FRAGMENT_TESTS | S::LATE_FRAGMENT_TESTS,
                A::DEPTH_STENCIL_ATTACHMENT_READ,
                L::DEPTH_STENCIL_READ_ONLY_OPTIMAL,
                true,
                false,
            ),
            Access::IndirectArgs => (S::DRAW_INDIRECT, A::INDIRECT_COMMAND_READ, L::UNDEFINED, true, false),
            Access::ComputeRead => (S::COMPUTE_SHADER, A::SHADER_STORAGE_READ, L::GENERAL, true, false),
            Access::ComputeWrite => (S::COMPUTE_SHADER, A::SHADER_STORAGE_WRITE, L::GENERAL, false, true),
            Access::ComputeReadWrite => {
                (S::COMPUTE_SHADER, A::SHADER_STORAGE_READ | A::SHADER_STORAGE_WRITE, L::GENERAL, true, true)
            }
            Access::FragmentSampled => {
                (S::FRAGMENT_SHADER, A::SHADER_SAMPLED_READ, L::SHADER_READ_ONLY_OPTIMAL, true, false)
            }
            Access::ComputeUniform => (S::COMPUTE_SHADER, A::UNIFORM_READ, L::UNDEFINED, true, false),
            Access::FragmentUniform => (S::FRAGMENT_SHADER, A::UNIFORM_READ, L::UNDEFINED, true, false),
            Access::FragmentStorageRead => (S::FRAGMENT_SHADER, A::SHADER_STORAGE_READ, L::GENERAL, true, false),
            Access::VertexStorageRead => (S::VERTEX_SHADER, A::SHADER_STORAGE_READ, L::GENERAL, true, false),
            Access::TransferRead => (S::COPY, A::TRANSFER_READ, L::TRANSFER_SRC_OPTIMAL, true, false),
            Access::TransferWrite => (S::COPY, A::TRANSFER_WRITE, L::TRANSFER_DST_OPTIMAL, false, true),
            Access::VertexBuffer => (S::VERTEX_ATTRIBUTE_INPUT, A::VERTEX_ATTRIBUTE_READ, L::UNDEFINED, true, false),
            Access::IndexBuffer => (S::INDEX_INPUT, A::INDEX_READ, L::UNDEFINED, true, false),
        };
        AccessInfo { stage, access, layout, reads, writes }
    }

    /// Image usage this access requires.
    pub fn image_usage(self) -> vk::ImageUsageFlags {
        use vk::ImageUsageFlags as U;
        match self {
            Access::ColorAttachmentWrite | Access::ColorAttachmentBlend => U::COLOR_ATTACHMENT,
            Access::DepthAttachmentCleared
            | Access::DepthAttachmentLoaded
            | Access::StencilCount
            | Access::StencilTest
            | Access::DepthTest => U::DEPTH_STENCIL_ATTACHMENT,
            Access::ComputeRead | Access::ComputeWrite | Access::ComputeReadWrite => U::STORAGE,
            Access::FragmentStorageRead | Access::VertexStorageRead => U::STORAGE,
            Access::FragmentSampled => U::SAMPLED,
            Access::ComputeUniform | Access::FragmentUniform => U::empty(),
            Access::TransferRead => U::TRANSFER_SRC,
            Access::TransferWrite => U::TRANSFER_DST,
            Access::VertexBuffer | Access::IndexBuffer | Access::IndirectArgs => U::empty(),
        }
    }

    /// Buffer usage this access requires.
    pub fn buffer_usage(self) -> vk::BufferUsageFlags {
        use vk::BufferUsageFlags as U;
        match self {
            Access::ComputeRead | Access::ComputeWrite | Access::ComputeReadWrite => U::STORAGE_BUFFER,
            Access::FragmentStorageRead | Access::VertexStorageRead => U::STORAGE_BUFFER,
            Access::ComputeUniform | Access::FragmentUniform => U::UNIFORM_BUFFER,
            Access::TransferRead => U::TRANSFER_SRC,
            Access::TransferWrite => U::TRANSFER_DST,
            Access::VertexBuffer => U::VERTEX_BUFFER,
            Access::IndexBuffer => U::INDEX_BUFFER,
            Access::IndirectArgs => U::INDIRECT_BUFFER,
            _ => U::empty(),
        }
    }
}
