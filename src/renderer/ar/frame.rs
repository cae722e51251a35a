//! Both AR renderings in one frame graph, composed on the GPU: the scene with its virtual
//! objects (the graph's own names), the scene without them (`without/` names), and the
//! composition (`composition`) that reads both. What does not depend on the virtual objects
//! is computed once: the sun and sky (parameters, sky-view LUT, SH) come from the first
//! rendering and the second reads them; and where the scenes allow (`virtual_triangles`), the
//! second lights the first's G-buffer rather than drawing its own, the virtual objects' pixels
//! marked in it, and starts from the first's HDR with the sky and the unoccluded sky light in
//! it (the same on every pixel). So the second runs only what differs: its shadows (the
//! proxies' alone) and its sun light. The frame reads back only the composited image and the exposure state
//! (and, for tests, the composition's inputs).

use std::sync::Arc;

use crate::graph::{Access, CompiledGraph, GraphBuilder, ResourceId};
use crate::renderer::ar::camera;
use crate::renderer::ar::composition::{self, CompositeTarget, RenderingIds};
pub use crate::renderer::ar::composition::{CameraFrame, CameraLens};
use crate::renderer::frame::context::RecordCtx;
use crate::renderer::frame::persistent::Imports;
use crate::renderer::frame::pipeline_cache::PipelineCache;
use crate::renderer::frame::present_target::fit;
pub use crate::renderer::frame::present_target::{WindowOutput, WINDOW_IMAGE};
use crate::renderer::frame::readback::{self, Readback};
use crate::renderer::overlay;
use crate::renderer::{add_view, Captures, FrameGraph, Reuse, ViewOptions};
use crate::scene::description::SkyLightMode;
use crate::scene::{Aov, Scene};

/// The scope of the rendering without the virtual objects.
pub const WITHOUT: &str = "without";

/// Where an AR frame's composited image goes.
#[derive(Debug, Clone)]
pub enum FrameOutput {
    /// Read back to the host (a headless run writes it): the composited image and the
    /// exposure state; with `inputs`, both renderings too (tests hold the composition to its
    /// twin with them).
    Host { inputs: bool },
    /// Drawn into a window's image, which nothing reads back.
    Window(WindowOutput),
}

/// The AR frame's graph and what the executor binds for it: each rendering's persistent
/// buffers come from its own scene.
pub struct DifferentialGraph {
    pub graph: GraphBuilder<RecordCtx>,
    pub readbacks: Vec<Readback>,
    pub uploads: Vec<(ResourceId, Vec<u8>)>,
    pub with_imports: Imports,
    pub without_imports: Imports,
    /// Buffers the renderer keeps by name (the overlay's atlas).
    pub kept: Vec<(ResourceId, &'static str)>,
}

/// The triangles of `with` that are its virtual objects, where the rendering of `without`
/// can light `with`'s G-buffer instead of drawing its own: `with`'s objects are `without`'s
/// with the virtual ones inserted after the ground (`Renderings::scenes`), and the sky light
/// keeps nothing per triangle (the two scenes number their triangles differently). None
/// where either does not hold: each rendering draws its own G-buffer.
pub fn virtual_triangles(with: &Scene, without: &Scene) -> Option<(u32, u32)> {
    if with.file.sky_light.mode != SkyLightMode::Unoccluded {
        return None;
    }
    let (all, real) = (&with.geometry.objects, &without.geometry.objects);
    let prefix = usize::from(with.file.ground.is_some());
    let virtual_count = all.len().checked_sub(real.len())?;
    let names = |o: &[crate::scene::geometry::ObjectRange]| o.iter().map(|r| r.name.clone()).collect::<Vec<_>>();
    let mut kept = names(&all[..prefix.min(all.len())]);
    kept.extend(names(all.get(prefix + virtual_count..)?));
    if kept != names(real) {
        return None;
    }
    let virtual_objects = all.get(prefix..prefix + virtual_count)?;
    let first = virtual_objects.first().map_or(0, |o| o.first_index);
    let end = virtual_objects.last().map_or(first, |o| o.first_index + o.index_count);
    Some((first / 3, end / 3))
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

/// Declares both renderings and the composition into `output`. With `pipes == None` nothing
/// records: enough to compile and explain the graph without a device.
pub fn build(
    with: &Scene,
    without: &Scene,
    pipes: Option<&Arc<PipelineCache>>,
    reuse: (&Reuse, &Reuse),
    camera: CameraFrame,
    output: &FrameOutput,
) -> DifferentialGraph {
    let mut g = GraphBuilder::<RecordCtx>::default();
    let virtual_triangles = virtual_triangles(with, without);
    let shared = virtual_triangles.is_some();
    let options = ViewOptions { virtual_triangles, keep_sky_lit: shared, ..Default::default() };
    let w = add_view(&mut g, with, pipes, Captures::default(), reuse.0, options);
    g.set_scope(WITHOUT);
    let options = ViewOptions {
        shared_sky: Some(w.sky),
        shared_gbuffer: shared.then_some(w.gbuffer),
        shared_sky_lit: w.sky_lit,
        ..Default::default()
    };
    let wo = add_view(&mut g, without, pipes, Captures::default(), reuse.1, options);
    // The shadow technique's own statistics stay on the device: this frame reads back only
    // what it shows.
    for rb in w.shadow_readbacks.iter().chain(&wo.shadow_readbacks) {
        g.unrequest(rb.buffer);
    }
    g.set_scope("composition");
    let size = (with.camera.width, with.camera.height);
    let with_ids = RenderingIds { hdr: w.hdr, depth: w.gbuffer.view_depth, normal: w.gbuffer.normal };
    let without_ids = RenderingIds { hdr: wo.hdr, depth: wo.gbuffer.view_depth, normal: wo.gbuffer.normal };
    let target = match output {
        FrameOutput::Host { .. } => {
            let image = g.image("composited", size.0, size.1, composition::COMPOSITED_FORMAT);
            CompositeTarget::whole(image, composition::COMPOSITED_FORMAT, size)
        }
        FrameOutput::Window(win) => CompositeTarget {
            image: g.present_image(WINDOW_IMAGE, win.width, win.height, win.format),
            format: win.format,
            extent: (win.width, win.height),
            rect: fit(size.0, size.1, win.width, win.height),
        },
    };
    let mut c = composition::add(&mut g, pipes, size, (with_ids, without_ids), &camera, target);
    let mut uploads = w.uploads;
    uploads.extend(wo.uploads);
    uploads.append(&mut c.uploads);
    let (mut readbacks, mut kept) = (Vec::new(), Vec::new());
    match output {
        FrameOutput::Host { inputs } => {
            readbacks = composition::readbacks(&mut g, &c);
            if *inputs {
                readbacks.extend(input_readbacks(&mut g, with_ids, without_ids));
                readbacks.push(composition::camera_readback(&mut g, &c, (size.0 * size.1) as usize));
            }
        }
        FrameOutput::Window(win) => {
            let text = overlay::add(
                &mut g,
                pipes,
                (target.image, win.format, (win.width, win.height)),
                &win.overlay,
                win.atlas,
            );
            uploads.extend(text.uploads);
            kept = text.kept;
            if win.screenshot {
                readbacks.push(readback::window_screenshot(&mut g, target.image));
            }
        }
    }
    g.set_scope("");
    DifferentialGraph { graph: g, readbacks, uploads, with_imports: w.imports, without_imports: wo.imports, kept }
}

/// A window frame without a pose: the camera frame uploaded, its lens taken out, drawn into
/// the window (fitted) with the overlay over it. Nothing is rendered and nothing read back (a
/// screenshot aside).
pub fn build_camera_only(
    (width, height): (u32, u32),
    pipes: Option<&Arc<PipelineCache>>,
    camera: CameraFrame,
    win: &WindowOutput,
) -> FrameGraph {
    let mut g = GraphBuilder::<RecordCtx>::default();
    g.set_scope("composition");
    let (camera_frame, upload) = camera::add_upload(&mut g, pipes, (width, height), &camera);
    let target = CompositeTarget {
        image: g.present_image(WINDOW_IMAGE, win.width, win.height, win.format),
        format: win.format,
        extent: (win.width, win.height),
        rect: fit(width, height, win.width, win.height),
    };
    composition::add_camera_only(&mut g, pipes, camera_frame, (width, height), target);
    let text =
        overlay::add(&mut g, pipes, (target.image, win.format, (win.width, win.height)), &win.overlay, win.atlas);
    let mut uploads = vec![upload];
    uploads.extend(text.uploads);
    let readbacks = if win.screenshot { vec![readback::window_screenshot(&mut g, target.image)] } else { Vec::new() };
    g.set_scope("");
    FrameGraph { graph: g, readbacks, uploads, imports: Vec::new(), radiosity_plan: None, kept: text.kept }
}

/// Which scheduled passes of the first rendering the second depends on (computed once for
/// both), and which each runs on its own: what `daylit ar --explain` ends with.
pub fn sharing(graph: &CompiledGraph<RecordCtx>) -> String {
    fn scope_of(name: &str) -> &str {
        name.split_once('/').map_or("", |(scope, _)| scope)
    }
    let second = format!("{WITHOUT}/");
    // Backwards through the schedule: a pass of the first rendering is shared if it writes
    // what a later pass of the second (or a shared pass) reads before anything rewrites it.
    let mut needed: Vec<ResourceId> = Vec::new();
    let mut shared: Vec<&str> = Vec::new();
    for p in graph.scheduled.iter().rev() {
        let reads = p.accesses.iter().filter(|(_, a)| a.info().reads).map(|(r, _)| *r);
        if p.name.starts_with(&second) {
            needed.extend(reads);
        } else if scope_of(&p.name).is_empty() {
            // A stencil count writes only the stencil, which every counting pass clears first
            // (`RecordCtx::stencil_counting`): it orders the second rendering's count after it
            // but gives it nothing.
            let writes: Vec<ResourceId> = p
                .accesses
                .iter()
                .filter(|(_, a)| a.info().writes && *a != Access::StencilCount)
                .map(|(r, _)| *r)
                .collect();
            if writes.iter().any(|r| needed.contains(r)) {
                shared.push(&p.name);
                needed.retain(|r| !writes.contains(r));
                needed.extend(reads);
            }
        }
    }
    shared.reverse();
    let first: Vec<&str> = graph
        .scheduled
        .iter()
        .filter(|p| scope_of(&p.name).is_empty() && !shared.contains(&p.name.as_str()))
        .map(|p| p.name.as_str())
        .collect();
    let second_own: Vec<&str> = graph.scheduled.iter().filter_map(|p| p.name.strip_prefix(&second)).collect();
    format!(
        "shared (the rendering with the virtual objects computes them, the one without reads them): {}\n\
         with the virtual objects only: {}\n\
         without them only ({WITHOUT}/): {}",
        shared.join(", "),
        first.join(", "),
        second_own.join(", ")
    )
}

/// The composition's inputs, for tests that hold it to its CPU twin: the first rendering's
/// HDR and depth into the frame's `hdr` and depth AOV, the second's HDR, depth and normal's w
/// into `without`.
fn input_readbacks(g: &mut GraphBuilder<RecordCtx>, with: RenderingIds, without: RenderingIds) -> Vec<Readback> {
    #[derive(Clone, Copy)]
    enum Part {
        Hdr,
        Depth,
        NormalW,
    }
    let into_without = |part: Part| {
        readback::into(move |_, bytes, _, f| {
            let entry = f.without.get_or_insert_with(Default::default);
            match part {
                Part::Hdr => entry.hdr = bytemuck::pod_collect_to_vec(bytes),
                Part::Depth => entry.depth = readback::floats(bytes),
                Part::NormalW => entry.normal_w = readback::floats(bytes).chunks_exact(4).map(|n| n[3]).collect(),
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
        readback::add(g, "without-hdr", without.hdr, into_without(Part::Hdr)),
        readback::add(g, "without-depth", without.depth, into_without(Part::Depth)),
        readback::add(g, "without-normal", without.normal, into_without(Part::NormalW)),
    ]
}
