//! Buffers a technique keeps for the scene's lifetime (geometry, welded casters, receiver
//! elements, the sky's LUT and SH, radiosity's links and solution). The technique declares
//! each one beside its passes, with its name, usage and first contents; the renderer makes it
//! the first time a frame imports it and keeps it under its name. Nothing lists them in one
//! place.

use ash::vk;

use crate::graph::{GraphBuilder, ResourceId};
use crate::renderer::frame::context::RecordCtx;
use crate::scene::Scene;

#[derive(Clone, Copy)]
pub struct PersistentBuffer {
    /// Its name in the graph, and what the renderer keeps it under.
    pub name: &'static str,
    pub usage: vk::BufferUsageFlags,
    /// Its contents when it is made, from the scene.
    pub contents: fn(&Scene) -> Vec<u8>,
}

impl std::fmt::Debug for PersistentBuffer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "PersistentBuffer({})", self.name)
    }
}

/// The persistent buffers a frame imports, by the id each has in its graph.
pub type Imports = Vec<(ResourceId, PersistentBuffer)>;

impl PersistentBuffer {
    /// Imports the buffer into this frame's graph as `bytes` long.
    pub fn import(self, g: &mut GraphBuilder<RecordCtx>, bytes: u64, imports: &mut Imports) -> ResourceId {
        let id = g.import_buffer(self.name, bytes);
        imports.push((id, self));
        id
    }
}

/// Usage flags joined in a constant.
pub const fn usage(flags: &[vk::BufferUsageFlags]) -> vk::BufferUsageFlags {
    let mut raw = 0;
    let mut i = 0;
    while i < flags.len() {
        raw |= flags[i].as_raw();
        i += 1;
    }
    vk::BufferUsageFlags::from_raw(raw)
}

/// Zeros of `bytes` (a buffer the GPU fills).
pub fn zeros(bytes: u64) -> Vec<u8> {
    vec![0; bytes as usize]
}
