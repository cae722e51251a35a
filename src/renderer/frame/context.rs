//! What a pass's recording closure sees: the command buffer and the physical resources the
//! executor bound to the graph's resource ids.

use std::collections::BTreeMap;
use std::sync::Arc;

use ash::vk;

use crate::gpu::memory::ImageDesc;
use crate::gpu::pipeline::{Bound, Pipeline};
use crate::gpu::{Device, GpuError};
use crate::graph::{Access, ResourceId};

#[derive(Debug, Clone, Copy)]
pub struct ImageHandle {
    pub raw: vk::Image,
    pub view: vk::ImageView,
    pub desc: ImageDesc,
}

pub struct RecordCtx {
    pub device: Arc<Device>,
    pub cmd: vk::CommandBuffer,
    pub images: BTreeMap<ResourceId, ImageHandle>,
    pub buffers: BTreeMap<ResourceId, vk::Buffer>,
    /// The first error a pass hit while recording; the executor reports it after the pass.
    pub error: Option<GpuError>,
}

impl RecordCtx {
    pub fn image(&self, id: ResourceId) -> ImageHandle {
        self.images[&id]
    }
    /// The resource as a shader binding: a storage image or a storage buffer.
    pub fn storage(&self, id: ResourceId) -> Bound {
        match self.images.get(&id) {
            Some(img) => Bound::StorageImage(img.view),
            None => Bound::StorageBuffer(self.buffers[&id]),
        }
    }
    /// The resource as the binding its access reads it through: a uniform block, a sampled
    /// image, else storage.
    pub fn bound(&self, id: ResourceId, access: Access) -> Bound {
        match access {
            Access::ComputeUniform | Access::FragmentUniform => Bound::UniformBuffer(self.buffers[&id]),
            Access::FragmentSampled => Bound::SampledImage(self.images[&id].view),
            _ => self.storage(id),
        }
    }
    pub fn buffer(&self, id: ResourceId) -> vk::Buffer {
        self.buffers[&id]
    }
    /// Begins dynamic rendering into `info`'s attachments with the viewport and scissor over
    /// the whole `extent` (what every full-frame graphics pass starts with).
    pub fn begin_rendering(&self, info: &vk::RenderingInfo, extent: vk::Extent2D) {
        self.begin_rendering_in(info, extent.into());
    }
    /// Begins rendering into the one colour image `target` (`extent`), loaded by `load` (a
    /// clear is to opaque black), with the viewport and scissor on `rect`: the frame's last
    /// passes (the tone map, the composition, the overlay).
    pub fn begin_colour(&self, target: ResourceId, load: vk::AttachmentLoadOp, extent: vk::Extent2D, rect: vk::Rect2D) {
        let colour = [vk::RenderingAttachmentInfo::default()
            .image_view(self.image(target).view)
            .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
            .load_op(load)
            .clear_value(vk::ClearValue { color: vk::ClearColorValue { float32: [0.0, 0.0, 0.0, 1.0] } })
            .store_op(vk::AttachmentStoreOp::STORE)];
        let info = vk::RenderingInfo::default().render_area(extent.into()).layer_count(1).color_attachments(&colour);
        self.begin_rendering_in(&info, rect);
    }
    /// Begins rendering with the viewport and scissor on `rect` (a frame fitted into a window).
    pub fn begin_rendering_in(&self, info: &vk::RenderingInfo, rect: vk::Rect2D) {
        let viewport = vk::Viewport {
            x: rect.offset.x as f32,
            y: rect.offset.y as f32,
            width: rect.extent.width as f32,
            height: rect.extent.height as f32,
            min_depth: 0.0,
            max_depth: 1.0,
        };
        // SAFETY: the command buffer is recording (the executor records passes into it) and
        // the attachments are in the layouts the graph's barriers put them in.
        unsafe {
            self.device.raw.cmd_begin_rendering(self.cmd, info);
            self.device.raw.cmd_set_viewport(self.cmd, 0, &[viewport]);
            self.device.raw.cmd_set_scissor(self.cmd, 0, &[rect]);
        }
    }
    /// Begins rendering over the whole `extent` into `colour` images, each cleared to its value,
    /// depth-tested (never written) against the G-buffer's depth-stencil `depth`: how a pass that
    /// shades only where the G-buffer says starts (the sky behind the geometry, emission on it).
    pub fn begin_over_depth(&self, colour: &[(ResourceId, [f32; 4])], depth: ResourceId, extent: vk::Extent2D) {
        let colour: Vec<vk::RenderingAttachmentInfo> = colour
            .iter()
            .map(|&(image, clear)| {
                vk::RenderingAttachmentInfo::default()
                    .image_view(self.image(image).view)
                    .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
                    .load_op(vk::AttachmentLoadOp::CLEAR)
                    .store_op(vk::AttachmentStoreOp::STORE)
                    .clear_value(vk::ClearValue { color: vk::ClearColorValue { float32: clear } })
            })
            .collect();
        let ds = vk::RenderingAttachmentInfo::default()
            .image_view(self.image(depth).view)
            .image_layout(vk::ImageLayout::DEPTH_STENCIL_READ_ONLY_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::LOAD)
            .store_op(vk::AttachmentStoreOp::NONE);
        // The stencil aspect too: the pipelines name the depth-stencil format for both.
        let info = vk::RenderingInfo::default()
            .render_area(extent.into())
            .layer_count(1)
            .color_attachments(&colour)
            .depth_attachment(&ds)
            .stencil_attachment(&ds);
        self.begin_rendering(&info, extent);
    }
    /// Binds `pipeline` with `bindings` and `constants`, draws the first `count` indices of
    /// the scene's `vertices` and `indices`, and ends rendering: how a pass that draws the whole
    /// scene into the camera's view ends. If binding fails, nothing is drawn and the frame
    /// fails with the error.
    pub fn draw_all_and_end_rendering<T: bytemuck::Pod>(
        &mut self,
        pipeline: &Pipeline,
        bindings: &[(u32, Bound)],
        constants: &T,
        (vertices, indices): (vk::Buffer, vk::Buffer),
        count: u32,
    ) {
        let (d, cmd) = (&self.device.raw, self.cmd);
        let bound = pipeline.bind(cmd, bindings, constants);
        // SAFETY: rendering began (`begin_rendering`); the buffers live with the renderer and
        // hold `count` indices.
        unsafe {
            if bound.is_ok() {
                d.cmd_bind_vertex_buffers(cmd, 0, &[vertices], &[0]);
                d.cmd_bind_index_buffer(cmd, indices, 0, vk::IndexType::UINT32);
                d.cmd_draw_indexed(cmd, count, 1, 0, 0, 0);
            }
            d.cmd_end_rendering(cmd);
        }
        self.fail(bound);
    }
    /// Binds `pipeline` with `bindings` and `constants`, draws the one triangle over the whole
    /// viewport (its corners come from the vertex index: `sky/fullscreen.vert`) and ends
    /// rendering: how a full-screen graphics pass ends. If binding fails, nothing is drawn and
    /// the frame fails with the error.
    pub fn draw_fullscreen_and_end_rendering<T: bytemuck::Pod>(
        &mut self,
        pipeline: &Pipeline,
        bindings: &[(u32, Bound)],
        constants: &T,
    ) {
        let bound = pipeline.bind(self.cmd, bindings, constants);
        // SAFETY: rendering began (`begin_rendering`); the pipeline reads no vertex buffer.
        unsafe {
            if bound.is_ok() {
                self.device.raw.cmd_draw(self.cmd, 3, 1, 0, 0);
            }
            self.device.raw.cmd_end_rendering(self.cmd);
        }
        self.fail(bound);
    }
    /// The G-buffer's depth-stencil `depth` for a pass that counts in the stencil (shadow
    /// volumes, projection shadows): depth kept, stencil cleared to 0 here rather than trusted
    /// from the G-buffer, so a second rendering lighting the same G-buffer (AR's without the
    /// virtual objects) counts afresh. Returns the depth and stencil attachments.
    pub fn stencil_counting(
        &self,
        depth: ResourceId,
    ) -> (vk::RenderingAttachmentInfo<'static>, vk::RenderingAttachmentInfo<'static>) {
        let kept = vk::RenderingAttachmentInfo::default()
            .image_view(self.image(depth).view)
            .image_layout(vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::LOAD)
            .store_op(vk::AttachmentStoreOp::STORE);
        let cleared = kept
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .clear_value(vk::ClearValue { depth_stencil: vk::ClearDepthStencilValue { depth: 0.0, stencil: 0 } });
        (kept, cleared)
    }
    pub fn fail(&mut self, r: Result<(), GpuError>) {
        if let Err(e) = r {
            self.error.get_or_insert(e);
        }
    }
}
