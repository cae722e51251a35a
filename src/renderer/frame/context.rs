//! What a pass's recording closure sees: the command buffer and the physical resources the
//! executor bound to the graph's resource ids.

use std::collections::BTreeMap;
use std::sync::Arc;

use ash::vk;

use crate::gpu::memory::ImageDesc;
use crate::gpu::pipeline::Bound;
use crate::gpu::{Device, GpuError};
use crate::graph::ResourceId;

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
    pub fn buffer(&self, id: ResourceId) -> vk::Buffer {
        self.buffers[&id]
    }
    pub fn fail(&mut self, r: Result<(), GpuError>) {
        if let Err(e) = r {
            self.error.get_or_insert(e);
        }
    }
}
