//! Full-screen compute passes over storage images: binding i of the shader is the i-th
//! resource given, each with the access the pass makes of it. Without a pipeline the pass is
//! only declared (for device-free graph tests and `--explain`).

use std::sync::Arc;

use bytemuck::{Pod, Zeroable};

use super::context::RecordCtx;
use crate::gpu::pipeline::Pipeline;
use crate::graph::{Access, Effect, GraphBuilder, ResourceId};

/// Mirrors `shaders/include/image_constants.glsl`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, Default)]
pub struct ImageConstants {
    pub a: [f32; 4],
    pub b: [f32; 4],
    pub size: [u32; 4],
}

impl ImageConstants {
    pub fn new(width: u32, height: u32) -> Self {
        Self { size: [width, height, 0, 0], ..Default::default() }
    }
}

pub fn add(
    g: &mut GraphBuilder<RecordCtx>,
    name: &str,
    effect: Effect,
    pipeline: Option<Arc<Pipeline>>,
    bindings: &[(ResourceId, Access)],
    constants: ImageConstants,
) {
    let size = (constants.size[0], constants.size[1]);
    add_with(g, name, effect, pipeline, bindings, constants, size)
}

/// As `add`, with any push-constant block; `size` is the invocation grid.
pub fn add_with<T: Pod + 'static>(
    g: &mut GraphBuilder<RecordCtx>,
    name: &str,
    effect: Effect,
    pipeline: Option<Arc<Pipeline>>,
    bindings: &[(ResourceId, Access)],
    constants: T,
    size: (u32, u32),
) {
    let mut pass = g.pass(name, effect);
    for &(r, a) in bindings {
        pass = if a.info().writes { pass.writes(r, a) } else { pass.reads(r, a) };
    }
    let Some(pipeline) = pipeline else { return };
    let ids: Vec<ResourceId> = bindings.iter().map(|b| b.0).collect();
    pass.record(move |ctx| {
        let resources: Vec<_> = ids.iter().enumerate().map(|(i, &r)| (i as u32, ctx.storage(r))).collect();
        // Nothing is dispatched if binding failed; the executor reports the first error.
        let done =
            pipeline.bind(ctx.cmd, &resources, &constants).and_then(|_| pipeline.dispatch_2d(ctx.cmd, size.0, size.1));
        ctx.fail(done);
    });
}
