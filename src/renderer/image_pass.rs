//! Full-screen compute passes over storage images: binding i of the shader is the i-th
//! resource given, each with the access the pass makes of it. Without a pipeline the pass is
//! only declared (for device-free graph tests and `--explain`).

use std::sync::Arc;

use bytemuck::Pod;

use super::context::RecordCtx;
use crate::gpu::pipeline::Pipeline;
use crate::graph::{Access, Effect, GraphBuilder, ResourceId};

/// Declares a compute pass over `size` (width, height) invocations with the pass's own typed
/// push constants.
pub fn add<T: Pod + 'static>(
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
