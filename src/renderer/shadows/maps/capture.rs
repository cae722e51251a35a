//! The shadow maps' intermediate results read back for tests that hold the compute filters to
//! their CPU twins: the depth atlas, the moments after any blur, and the layer bounds.

use ash::vk;

use crate::renderer::frame::readback::{floats, into, ReadInto};
use crate::renderer::shadows::maps::twin::moments::f16_to_f32;

pub fn depth_atlas() -> ReadInto {
    into(|rb, bytes, _, frame| {
        let c = frame.shadow_maps.get_or_insert_with(Default::default);
        c.depth = floats(bytes);
        c.depth_size = (rb.width, rb.height);
        Ok(())
    })
}

/// RGBA per texel, converted to f32 from the storage format.
pub fn moments() -> ReadInto {
    into(|rb, bytes, _, frame| {
        let c = frame.shadow_maps.get_or_insert_with(Default::default);
        c.moments = if rb.format == vk::Format::R16G16B16A16_SFLOAT {
            let halves: Vec<u16> = bytemuck::pod_collect_to_vec(bytes);
            halves.chunks_exact(4).map(|h| std::array::from_fn(|k| f16_to_f32(h[k]))).collect()
        } else {
            floats(bytes).chunks_exact(4).map(|v| [v[0], v[1], v[2], v[3]]).collect()
        };
        c.moments_size = (rb.width, rb.height);
        Ok(())
    })
}

pub fn layer_bounds() -> ReadInto {
    into(|_, bytes, _, frame| {
        let c = frame.shadow_maps.get_or_insert_with(Default::default);
        c.layer_bounds = floats(bytes).chunks_exact(4).map(|v| [v[0], v[1], v[2], v[3]]).collect();
        Ok(())
    })
}
