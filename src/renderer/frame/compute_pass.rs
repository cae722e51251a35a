//! Compute passes over storage images and buffers (uniform blocks and sampled images where the
//! access says so): binding i of the shader is the i-th resource given, each with the access the
//! pass makes of it. Without a pipeline the pass is only
//! declared (for device-free graph tests and `--explain`).

use std::sync::Arc;

use ash::vk;
use bytemuck::Pod;

use crate::gpu::pipeline::Pipeline;
use crate::graph::{Access, Effect, GraphBuilder, PassBuilder, ResourceId};
use crate::renderer::frame::context::RecordCtx;

/// How many invocations a compute pass runs.
#[derive(Debug, Clone, Copy)]
pub enum Dispatch {
    /// One invocation per pixel of a `width` x `height` image.
    Grid(u32, u32),
    /// `n` invocations of a 1D shader; past 65535 groups in x the groups spread over y and
    /// the shader rebuilds the index (`linear_invocation` in `src/renderer/glsl/dispatch.glsl`).
    Linear(u64),
    /// Group counts read from a buffer the GPU wrote (`VkDispatchIndirectCommand` at offset 0).
    Indirect(ResourceId),
}

/// Work groups for `n` invocations of a shader with `local` invocations per group, spread over
/// y past the 65535 groups every device allows in x.
pub fn linear_groups(n: u64, local: u32) -> [u32; 3] {
    let groups = n.div_ceil(local.max(1) as u64).max(1);
    let x = groups.min(max_groups_x() as u64);
    let y = groups.div_ceil(x);
    [x as u32, y.min(u32::MAX as u64) as u32, 1]
}

thread_local! {
    static MAX_GROUPS_X: std::cell::Cell<u32> = const { std::cell::Cell::new(65_535) };
}

/// The most work groups a linear dispatch puts in x: 65535, the least every device allows.
pub fn max_groups_x() -> u32 {
    MAX_GROUPS_X.with(|m| m.get())
}

/// Runs `f` (which builds and records frames on this thread) with linear dispatches limited
/// to `groups` in x, so that tests reach the spread over y with small scenes.
pub fn with_max_groups_x<R>(groups: u32, f: impl FnOnce() -> R) -> R {
    let before = MAX_GROUPS_X.with(|m| m.replace(groups.clamp(1, 65_535)));
    let out = f();
    MAX_GROUPS_X.with(|m| m.set(before));
    out
}

/// Declares a compute pass with the pass's own typed push constants. For an indirect dispatch
/// the argument buffer is declared as read by the pass.
pub fn add<T: Pod + 'static>(
    g: &mut GraphBuilder<RecordCtx>,
    name: &str,
    effect: Effect,
    pipeline: Option<Arc<Pipeline>>,
    bindings: &[(ResourceId, Access)],
    constants: T,
    dispatch: Dispatch,
) {
    add_with(g, name, effect, pipeline, bindings, constants, dispatch, |pass| pass);
}

/// `add`, with the pass's declaration finished by `configure` (notes for `--explain`, reuse).
#[allow(clippy::too_many_arguments)]
pub fn add_with<T: Pod + 'static>(
    g: &mut GraphBuilder<RecordCtx>,
    name: &str,
    effect: Effect,
    pipeline: Option<Arc<Pipeline>>,
    bindings: &[(ResourceId, Access)],
    constants: T,
    dispatch: Dispatch,
    configure: impl FnOnce(PassBuilder<'_, RecordCtx>) -> PassBuilder<'_, RecordCtx>,
) {
    let mut pass = g.pass(name, effect);
    for &(r, a) in bindings {
        pass = if a.info().writes { pass.writes(r, a) } else { pass.reads(r, a) };
    }
    if let Dispatch::Indirect(args) = dispatch {
        pass = pass.reads(args, Access::IndirectArgs);
    }
    let pass = configure(pass);
    let Some(pipeline) = pipeline else { return };
    let ids: Vec<(ResourceId, Access)> = bindings.to_vec();
    pass.record(move |ctx| {
        let resources: Vec<_> = ids.iter().enumerate().map(|(i, &(r, a))| (i as u32, ctx.bound(r, a))).collect();
        // Nothing is dispatched if binding failed; the executor reports the first error.
        let done = pipeline.bind(ctx.cmd, &resources, &constants).and_then(|_| match dispatch {
            Dispatch::Grid(w, h) => pipeline.dispatch_2d(ctx.cmd, w, h),
            Dispatch::Linear(n) => pipeline.dispatch_groups(ctx.cmd, linear_groups(n, pipeline.workgroup_size[0])),
            Dispatch::Indirect(args) => {
                // SAFETY: the pipeline is bound; the graph ordered the writer of `args` before us.
                unsafe { ctx.device.raw.cmd_dispatch_indirect(ctx.cmd, ctx.buffer(args), 0) };
                Ok(())
            }
        });
        ctx.fail(done);
    });
}

/// Fills `buffer` with zeros (counters a frame accumulates into).
pub fn add_clear(g: &mut GraphBuilder<RecordCtx>, name: &str, effect: Effect, buffer: ResourceId) {
    g.pass(name, effect).writes(buffer, Access::TransferWrite).record(move |ctx| {
        // SAFETY: the buffer was created with TRANSFER_DST (inferred from this access).
        unsafe { ctx.device.raw.cmd_fill_buffer(ctx.cmd, ctx.buffer(buffer), 0, vk::WHOLE_SIZE, 0) };
    });
}

#[cfg(test)]
mod tests {
    use crate::renderer::frame::compute_pass::linear_groups;

    #[test]
    fn linear_dispatch_spreads_past_the_group_limit_and_covers_every_invocation() {
        assert_eq!(linear_groups(0, 64), [1, 1, 1]);
        assert_eq!(linear_groups(64 * 65_535, 64), [65_535, 1, 1]);
        let [x, y, _] = linear_groups(6_000_000, 64);
        assert!(x <= 65_535 && (x as u64) * (y as u64) * 64 >= 6_000_000, "{x} x {y}");
    }
}
