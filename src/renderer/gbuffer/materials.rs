//! The scene's materials on the GPU: the material, level and texel tables of
//! `scene::material::sampling` (which `renderer/glsl/material.glsl` reads) and each triangle's
//! texel density, uploaded once. Imported only when some material samples a texture or tests
//! alpha; a scene without either draws with the pipelines that do not bind them.

use ash::vk;

use crate::gpu::pipeline::Bound;
use crate::graph::{Access, GraphBuilder, PassBuilder, ResourceId};
use crate::renderer::frame::context::RecordCtx;
use crate::renderer::frame::persistent::{Imports, PersistentBuffer};
use crate::scene::material::sampling::{MaterialTables, SRGB_TABLE_LEN};
use crate::scene::Scene;

/// Storage buffers may not be empty: a table with nothing in it is 16 zero bytes.
fn at_least_16(mut bytes: Vec<u8>) -> Vec<u8> {
    bytes.resize(bytes.len().max(16), 0);
    bytes
}

pub const MATERIALS: PersistentBuffer = PersistentBuffer {
    name: "materials",
    usage: vk::BufferUsageFlags::STORAGE_BUFFER,
    contents: |s| at_least_16(bytemuck::cast_slice(&MaterialTables::headers(&s.geometry.materials).0).to_vec()),
};
pub const TEXTURE_LEVELS: PersistentBuffer = PersistentBuffer {
    name: "texture-levels",
    usage: vk::BufferUsageFlags::STORAGE_BUFFER,
    contents: |s| at_least_16(bytemuck::cast_slice(&MaterialTables::headers(&s.geometry.materials).1).to_vec()),
};
pub const TEXELS: PersistentBuffer = PersistentBuffer {
    name: "texels",
    usage: vk::BufferUsageFlags::STORAGE_BUFFER,
    contents: |s| at_least_16(bytemuck::cast_slice(&MaterialTables::texels(&s.geometry.materials)).to_vec()),
};
pub const TEXEL_DENSITY: PersistentBuffer = PersistentBuffer {
    name: "texel-density",
    usage: vk::BufferUsageFlags::STORAGE_BUFFER,
    contents: |s| at_least_16(bytemuck::cast_slice(&s.geometry.uv_density_log2).to_vec()),
};

/// The material tables in this frame's graph, bound at `MATERIAL_BINDING` and the two after
/// it; the texel densities beside them where a pass needs a level of detail.
#[derive(Debug, Clone, Copy)]
pub struct MaterialIds {
    pub materials: ResourceId,
    pub levels: ResourceId,
    pub texels: ResourceId,
    pub texel_density: ResourceId,
}

impl MaterialIds {
    /// The three tables `material.glsl` declares, bound from its `MATERIAL_BINDING` = `first`
    /// on (materials, texture levels, texels).
    pub fn tables(&self, ctx: &RecordCtx, first: u32) -> [(u32, Bound); 3] {
        [
            (first, ctx.storage(self.materials)),
            (first + 1, ctx.storage(self.levels)),
            (first + 2, ctx.storage(self.texels)),
        ]
    }

    /// Imports the tables when the scene's materials need them.
    pub fn import(g: &mut GraphBuilder<RecordCtx>, scene: &Scene, imports: &mut Imports) -> Option<MaterialIds> {
        let m = &scene.geometry.materials;
        if !m.any_sampled() {
            return None;
        }
        let (materials, levels) = MaterialTables::headers(m);
        let bytes = |n: usize| (n as u64).max(16);
        Some(MaterialIds {
            materials: MATERIALS.import(g, bytes(std::mem::size_of_val(materials.as_slice())), imports),
            levels: TEXTURE_LEVELS.import(g, bytes(std::mem::size_of_val(levels.as_slice())), imports),
            texels: TEXELS.import(g, bytes(4 * SRGB_TABLE_LEN + m.texture_bytes() as usize), imports),
            texel_density: TEXEL_DENSITY.import(g, bytes(4 * scene.geometry.uv_density_log2.len()), imports),
        })
    }

    /// Declares that a pass reads the three tables (and the densities, with `density`) in
    /// stage `access`.
    pub fn read_by<'a>(
        &self,
        pass: PassBuilder<'a, RecordCtx>,
        access: Access,
        density: bool,
    ) -> PassBuilder<'a, RecordCtx> {
        let pass = pass.reads(self.materials, access).reads(self.levels, access).reads(self.texels, access);
        if density {
            pass.reads(self.texel_density, access)
        } else {
            pass
        }
    }
}
