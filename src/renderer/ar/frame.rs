//! Both AR renderings in one frame graph, composed on the GPU: the scene with its virtual
//! objects (the graph's own names), the scene without them (`without/` names), and the
//! composition (`composition`) that reads both. What does not depend on the virtual objects
//! is computed once: the sun and sky (parameters, sky-view LUT, SH) come from the first
//! rendering and the second reads them. The frame reads back only the composited image and the
//! exposure state (and, for tests, the composition's inputs).

use std::sync::Arc;

use crate::ar::composite::ExposureMode;
use crate::gpu::GpuError;
use crate::graph::{CompiledGraph, GraphBuilder, ResourceId};
use crate::profile::Profiler;
use crate::renderer::ar::composition::{self, RenderingIds};
use crate::renderer::frame::context::RecordCtx;
use crate::renderer::frame::executor::Computed;
use crate::renderer::frame::frame_context::read_back_sized;
use crate::renderer::frame::persistent::Imports;
use crate::renderer::frame::pipeline_cache::PipelineCache;
use crate::renderer::frame::readback::{self, Readback};
use crate::renderer::{add_view, effect_policy, Captures, GpuRenderer, Reuse};
use crate::scene::{Aov, Scene};

/// The scope of the rendering without the virtual objects.
pub const WITHOUT: &str = "without";

/// One AR frame's inputs: the camera frame (8-bit sRGB RGB rows, the renderings' size) and
/// how its exposure is found.
#[derive(Debug, Clone, Copy)]
pub struct CameraFrame<'a> {
    pub rgb: &'a [u8],
    pub exposure: ExposureMode,
}

/// The AR frame's graph and what the executor binds for it: each rendering's persistent
/// buffers come from its own scene.
pub struct DifferentialGraph {
    pub graph: GraphBuilder<RecordCtx>,
    pub readbacks: Vec<Readback>,
    pub uploads: Vec<(ResourceId, Vec<u8>)>,
    pub with_imports: Imports,
    pub without_imports: Imports,
}

/// Why the GPU composition cannot run a scene (the CPU path can): radiosity's progressive
/// solve keeps state per renderer across frames, one solve per graph.
pub fn unsupported(scene: &Scene) -> Option<String> {
    scene.file.sky_light.mode.radiosity().then(|| {
        format!(
            "{}: the GPU composition does not run radiosity's two solves in one graph yet (sky_light.mode)",
            scene.path.display()
        )
    })
}

/// Declares both renderings and the composition. With `pipes == None` nothing records:
/// enough to compile and explain the graph without a device.
#[allow(clippy::too_many_arguments)]
pub fn build(
    with: &Scene,
    without: &Scene,
    pipes: Option<&Arc<PipelineCache>>,
    reuse: (&Reuse, &Reuse),
    camera: CameraFrame,
    capture_inputs: bool,
) -> DifferentialGraph {
    let mut g = GraphBuilder::<RecordCtx>::default();
    let w = add_view(&mut g, with, pipes, Captures::default(), reuse.0, None);
    g.set_scope(WITHOUT);
    let wo = add_view(&mut g, without, pipes, Captures::default(), reuse.1, Some(w.sky));
    // The shadow technique's own statistics stay on the device: this frame reads back only
    // what it shows.
    for rb in w.shadow_readbacks.iter().chain(&wo.shadow_readbacks) {
        g.unrequest(rb.buffer);
    }
    g.set_scope("composition");
    let size = (with.camera.width, with.camera.height);
    let with_ids = RenderingIds { hdr: w.hdr, depth: w.gbuffer.view_depth };
    let without_ids = RenderingIds { hdr: wo.hdr, depth: wo.gbuffer.view_depth };
    let c = composition::add(&mut g, pipes, size, with_ids, without_ids, camera.rgb, camera.exposure);
    let mut readbacks = composition::readbacks(&mut g, &c);
    if capture_inputs {
        readbacks.extend(input_readbacks(&mut g, with_ids, without_ids));
    }
    let mut uploads = w.uploads;
    uploads.extend(wo.uploads);
    uploads.extend(c.uploads);
    g.set_scope("");
    DifferentialGraph { graph: g, readbacks, uploads, with_imports: w.imports, without_imports: wo.imports }
}

/// Which scheduled passes of the first rendering the second reads (computed once for both),
/// and which each runs on its own: what `daylit ar --explain` ends with.
pub fn sharing(graph: &CompiledGraph<RecordCtx>) -> String {
    fn scope_of(name: &str) -> &str {
        name.split_once('/').map_or("", |(scope, _)| scope)
    }
    let second = format!("{WITHOUT}/");
    let read_by_second: Vec<ResourceId> = graph
        .scheduled
        .iter()
        .filter(|p| p.name.starts_with(&second))
        .flat_map(|p| p.accesses.iter().filter(|(_, a)| a.info().reads).map(|(r, _)| *r))
        .collect();
    let first: Vec<&str> =
        graph.scheduled.iter().filter(|p| scope_of(&p.name).is_empty()).map(|p| p.name.as_str()).collect();
    let shared: Vec<&str> = graph
        .scheduled
        .iter()
        .filter(|p| scope_of(&p.name).is_empty())
        .filter(|p| p.accesses.iter().any(|(r, a)| a.info().writes && read_by_second.contains(r)))
        .map(|p| p.name.as_str())
        .collect();
    let own: Vec<&str> = first.iter().copied().filter(|n| !shared.contains(n)).collect();
    let second_own: Vec<&str> =
        graph.scheduled.iter().filter(|p| p.name.starts_with(&second)).map(|p| p.name.as_str()).collect();
    format!(
        "shared (the rendering with the virtual objects computes them, the one without reads them): {}\n\
         with the virtual objects only: {}\n\
         without them only ({WITHOUT}/): {}",
        shared.join(", "),
        own.join(", "),
        second_own.iter().map(|n| n.trim_start_matches(&second)).collect::<Vec<_>>().join(", ")
    )
}

/// The composition's inputs, for tests that hold it to its CPU twin: the first rendering's
/// HDR and depth into the frame's `hdr` and depth AOV, the second's into `without`.
fn input_readbacks(g: &mut GraphBuilder<RecordCtx>, with: RenderingIds, without: RenderingIds) -> Vec<Readback> {
    let into_without = |hdr: bool| {
        readback::into(move |_, bytes, _, f| {
            let entry = f.without.get_or_insert_with(Default::default);
            if hdr {
                entry.0 = bytemuck::pod_collect_to_vec(bytes);
            } else {
                entry.1 = readback::floats(bytes);
            }
            Ok(())
        })
    };
    vec![
        readback::add(
            g,
            "hdr",
            with.hdr,
            readback::into(|_, b, _, f| {
                f.hdr = bytemuck::pod_collect_to_vec(b);
                Ok(())
            }),
        ),
        readback::add(g, "depth", with.depth, readback::aov(Aov::Depth)),
        readback::add(g, "without-hdr", without.hdr, into_without(true)),
        readback::add(g, "without-depth", without.depth, into_without(false)),
    ]
}

impl GpuRenderer {
    /// One AR frame: `with` (the scene with its virtual objects, this renderer's scene) and
    /// `without` rendered from the same camera in one graph, composed with `camera` on the
    /// GPU. The frame's `composition` holds the composited image; with `capture_inputs` the
    /// frame also reads back both renderings (`hdr`, the depth AOV, `without`).
    pub fn render_differential(
        &mut self,
        with: &Scene,
        without: &Scene,
        camera: CameraFrame,
        capture_inputs: bool,
        profiler: &mut Profiler,
    ) -> Result<crate::renderer::frame::images::FrameImages, GpuError> {
        if let Some(why) = unsupported(with) {
            return Err(GpuError::Unsupported(why));
        }
        profiler.frame = self.frame_number;
        let index = self.frame_number as usize % self.frames.len();
        self.frames[index].retire(profiler)?;
        let reuse_without = self.scoped_reuse.get(WITHOUT).copied().unwrap_or_default();
        let fg = profiler.cpu("build frame graph", |_| {
            build(with, without, Some(&self.pipes), (&self.reuse, &reuse_without), camera, capture_inputs)
        });
        if let Some(e) = self.pipes.take_error() {
            return Err(e);
        }
        let mut imports = self.imported_buffers(with, &fg.with_imports, &[], &fg.graph.resources)?;
        imports.extend(self.imported_buffers(without, &fg.without_imports, &[], &fg.graph.resources)?);
        let graph = profiler.cpu("compile frame graph", |_| fg.graph.compile(&effect_policy(with)));
        profiler.memory.insert(profiler.frame, graph.memory());
        let (computed_with, computed_without) = (Computed::of(&graph, ""), Computed::of(&graph, WITHOUT));
        for p in &graph.reused {
            profiler.reused(&p.name);
        }
        let ctx = &mut self.frames[index];
        let mut record = ctx.bind(&graph, imports, fg.readbacks, fg.uploads)?;
        profiler.cpu("record", |_| ctx.record(graph, &mut record))?;
        profiler.cpu("submit", |p| ctx.submit(p))?;
        ctx.frame_number = profiler.frame;
        let frame = profiler.frame;
        computed_with.note(&mut self.reuse, with, frame);
        let mut reuse_without = reuse_without;
        computed_without.note(&mut reuse_without, without, frame);
        self.scoped_reuse.insert(WITHOUT, reuse_without);
        self.frame_number += 1;
        // Not a frame `render` may reuse: its images are the composition's.
        self.last_run = None;
        self.frames[index].retire(profiler)?;
        // Sized 0 x 0: no HDR or LDR image to allocate, only what the readbacks fill.
        let mut images = profiler.cpu("readback", |_| read_back_sized(&self.frames[index], with, 0, 0))?;
        (images.width, images.height) = (with.camera.width, with.camera.height);
        Ok(images)
    }
}
