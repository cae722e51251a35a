//! Sun-hours studies (`daylit sun-hours`): hours of direct sun on every receiver over an
//! interval. `twin/` holds the study and the CPU twin; here is the GPU's visibility: one job
//! per batch of sun positions (`sun-visibility`, every receiver against up to a thousand suns)
//! or per round of the bisection (`sun-visibility-queries`), each a one-pass graph through
//! the sky light's flat BVH. The BVH is a scene buffer and the receivers a kept buffer, both
//! uploaded once for the whole study: only the suns travel per submission.

pub mod frames;
pub mod twin;

use bytemuck::{Pod, Zeroable};

use crate::gpu::{shaders, GpuError};
use crate::graph::{Access, Effect, GraphBuilder};
use crate::profile::Profiler;
use crate::renderer::frame::compute_pass::{self, Dispatch};
use crate::renderer::frame::context::RecordCtx;
use crate::renderer::frame::executor::Job;
use crate::renderer::frame::persistent::Imports;
use crate::renderer::frame::readback;
use crate::renderer::sky_light;
use crate::renderer::GpuRenderer;
use crate::scene::Scene;
use twin::{Receiver, SunQuery, SunSample, SunVisibility};

/// Mirrors the push constants of `src/renderer/sun_hours/sun_visibility.comp`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct SunVisibilityConstants {
    /// Grid: receivers, suns, words per receiver; queries: queries.
    pub counts: [u32; 4],
}

/// The kept buffer of the study's receivers.
const RECEIVERS: &str = "sun-hours-receivers";

/// The GPU's answers for a fixed set of receivers, through `renderer`.
pub struct GpuSunVisibility<'a> {
    renderer: &'a mut GpuRenderer,
    scene: &'a Scene,
    receivers: usize,
    /// The jobs' passes and host work, frame by frame.
    pub profiler: Profiler,
}

impl<'a> GpuSunVisibility<'a> {
    pub fn new(renderer: &'a mut GpuRenderer, scene: &'a Scene, receivers: &[Receiver]) -> Result<Self, GpuError> {
        renderer.keep_buffer(RECEIVERS, bytemuck::cast_slice(receivers))?;
        Ok(GpuSunVisibility { renderer, scene, receivers: receivers.len(), profiler: Profiler::default() })
    }

    /// One pass over `invocations`, reading `input` (suns or queries), its answers read back.
    fn run(&mut self, queries: bool, input: &[u8], counts: [u32; 4], answers: u64) -> Result<Vec<u32>, GpuError> {
        let scene = self.scene;
        let mut g = GraphBuilder::<RecordCtx>::default();
        let mut imports = Imports::new();
        let bvh = sky_light::import_bvh(&mut g, scene, &mut imports);
        let receivers = g.import_buffer(RECEIVERS, (self.receivers as u64 * 32).max(16));
        let input_id = g.import_buffer(if queries { "sun-queries" } else { "suns" }, input.len() as u64);
        let visible = g.buffer("sun-visibility", (answers * 4).max(16));
        let mut bindings = vec![
            (receivers, Access::ComputeRead),
            (bvh.nodes, Access::ComputeRead),
            (bvh.triangles, Access::ComputeRead),
            (bvh.ids, Access::ComputeRead),
            (input_id, Access::ComputeRead),
            (visible, Access::ComputeWrite),
        ];
        let shader = match (queries, &bvh.alpha) {
            (false, None) => shaders::SUN_HOURS_SUN_VISIBILITY_COMP,
            (true, None) => shaders::SUN_HOURS_SUN_VISIBILITY_QUERIES_COMP,
            (false, Some(_)) => shaders::SUN_HOURS_SUN_VISIBILITY_ALPHA_COMP,
            (true, Some(_)) => shaders::SUN_HOURS_SUN_VISIBILITY_QUERIES_ALPHA_COMP,
        };
        if let Some(alpha) = &bvh.alpha {
            bindings.extend(alpha.bindings());
        }
        let name = if queries { "sun-visibility-queries" } else { "sun-visibility" };
        let pipeline = self.renderer.pipelines().compute(name, shader);
        let note = if queries {
            format!("{} receivers, each at its own instant", counts[0])
        } else {
            format!("{} receivers x {} suns", counts[0], counts[1])
        };
        compute_pass::add_with(
            &mut g,
            name,
            Effect::SunHours,
            pipeline,
            &bindings,
            SunVisibilityConstants { counts },
            Dispatch::Linear(answers),
            |pass| pass.note(note),
        );
        let read = readback::add_buffer(
            &mut g,
            "sun-visibility",
            visible,
            (answers * 4).max(16),
            readback::into(|_, bytes, _, frame| {
                frame.sun_visibility = Some(bytemuck::pod_collect_to_vec(bytes));
                Ok(())
            }),
        );
        let job = Job {
            graph: g,
            readbacks: vec![read],
            uploads: vec![(input_id, input.to_vec())],
            imports,
            kept: vec![(receivers, RECEIVERS)],
        };
        let frame = self.renderer.run_job(scene, job, &mut self.profiler)?;
        let mut out =
            frame.sun_visibility.ok_or_else(|| GpuError::Shader("sun-visibility was not read back".into()))?;
        out.truncate(answers as usize);
        Ok(out)
    }
}

impl SunVisibility for GpuSunVisibility<'_> {
    type Error = GpuError;

    fn receiver_count(&self) -> usize {
        self.receivers
    }

    fn grid(&mut self, suns: &[SunSample]) -> Result<Vec<u32>, GpuError> {
        let words = suns.len().div_ceil(32) as u32;
        let counts = [self.receivers as u32, suns.len() as u32, words, 0];
        self.run(false, bytemuck::cast_slice(suns), counts, self.receivers as u64 * words as u64)
    }

    fn queries(&mut self, queries: &[SunQuery]) -> Result<Vec<u32>, GpuError> {
        if queries.is_empty() {
            return Ok(Vec::new());
        }
        self.run(true, bytemuck::cast_slice(queries), [queries.len() as u32, 0, 0, 0], queries.len() as u64)
    }
}
