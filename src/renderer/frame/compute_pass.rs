//! Compute passes over storage images and buffers (uniform blocks and sampled images where the
//! access says so): binding i of the shader is the i-th resource given, each with the access the
//! pass makes of it. Without a pipeline the pass is only declared (for device-free graph tests
//! and `--explain`).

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
    add_in_chunks(g, name, effect, pipeline, bindings, vec![constants], dispatch, configure);
}

/// A long invocation's work split into chunks: lavapipe (llvmpipe) ends every loop of a shader
/// invocation once all its loops together have run 65535 iterations, silently, so a shader that
/// traces hundreds of rays through a BVH per invocation would stop part way. A pass that could
/// go past that takes the rays (or whatever it loops over) a chunk per dispatch.
pub const RAYS_PER_CHUNK: u32 = 32;

/// The chunks of `n` items at `per` a chunk: (first, count) each, at least one.
pub fn chunks(n: u32, per: u32) -> Vec<(u32, u32)> {
    let per = per.max(1);
    let mut out: Vec<(u32, u32)> = (0..n.div_ceil(per)).map(|c| (c * per, per.min(n - c * per))).collect();
    if out.is_empty() {
        out.push((0, 0));
    }
    out
}

/// Declares one compute pass recorded as one dispatch of `pipeline` per block of `chunks`, in
/// order, each after a barrier that makes what the one before wrote visible to it (a chunk may
/// read and add to it). The graph sees one pass with `bindings`.
#[allow(clippy::too_many_arguments)]
pub fn add_in_chunks<T: Pod + 'static>(
    g: &mut GraphBuilder<RecordCtx>,
    name: &str,
    effect: Effect,
    pipeline: Option<Arc<Pipeline>>,
    bindings: &[(ResourceId, Access)],
    chunks: Vec<T>,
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
        for (c, constants) in chunks.iter().enumerate() {
            if c > 0 {
                chunk_barrier(ctx);
            }
            // Nothing is dispatched if binding failed; the executor reports the first error.
            let done = pipeline.bind(ctx.cmd, &resources, constants).and_then(|_| match dispatch {
                Dispatch::Grid(w, h) => pipeline.dispatch_2d(ctx.cmd, w, h),
                Dispatch::Linear(n) => pipeline.dispatch_groups(ctx.cmd, linear_groups(n, pipeline.workgroup_size[0])),
                Dispatch::Indirect(args) => {
                    // SAFETY: the pipeline is bound; the graph ordered the writer of `args` before us.
                    unsafe { ctx.device.raw.cmd_dispatch_indirect(ctx.cmd, ctx.buffer(args), 0) };
                    Ok(())
                }
            });
            if done.is_err() {
                ctx.fail(done);
                return;
            }
        }
    });
}

/// Compute writes of one chunk made visible to the next chunk's reads and writes.
fn chunk_barrier(ctx: &RecordCtx) {
    use vk::{AccessFlags2 as A, PipelineStageFlags2 as S};
    let barrier = [vk::MemoryBarrier2::default()
        .src_stage_mask(S::COMPUTE_SHADER)
        .src_access_mask(A::SHADER_STORAGE_WRITE)
        .dst_stage_mask(S::COMPUTE_SHADER)
        .dst_access_mask(A::SHADER_STORAGE_READ | A::SHADER_STORAGE_WRITE)];
    // SAFETY: the command buffer is recording, outside a render pass.
    unsafe { ctx.device.raw.cmd_pipeline_barrier2(ctx.cmd, &vk::DependencyInfo::default().memory_barriers(&barrier)) };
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

    #[test]
    fn chunks_cover_every_item_once_in_order() {
        use crate::renderer::frame::compute_pass::chunks;
        assert_eq!(chunks(0, 32), vec![(0, 0)]);
        assert_eq!(chunks(32, 32), vec![(0, 32)]);
        assert_eq!(chunks(70, 32), vec![(0, 32), (32, 32), (64, 6)]);
        assert_eq!(chunks(5, 0), vec![(0, 1), (1, 1), (2, 1), (3, 1), (4, 1)]);
    }
}
