//! The frame graph. Passes declare what they read and write and which effect they serve; the
//! graph is built from the scene every frame and compiled: passes whose effect the scene does
//! not call for are dropped with the reason, then (as in Granite's bake) everything that does
//! not contribute to a requested output is dropped, the rest keep declaration order (which is
//! already a valid order, since a pass can only depend on passes declared before it), and
//! barriers are derived from the declared accesses. No device is needed to compile a graph;
//! the renderer executes the result.

pub mod access;
mod barriers;
mod explain;
pub mod memory;

use std::collections::{BTreeMap, BTreeSet};

use ash::vk;

pub use crate::profile::{FrameMemory, PassMemory};
pub use access::{Access, AccessInfo};
pub use barriers::Barrier;
pub use explain::explain;

/// What a pass is for. The scene decides which effects it calls for (`EffectPolicy`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Effect {
    /// Visible geometry: the G-buffer.
    Surfaces,
    /// The sky (or background) behind the geometry.
    Sky,
    /// Light from the whole sky on surfaces (constant ambient until sky irradiance lands).
    SkyLight,
    /// How much of the sky each surface sees (the occluded sky light's precomputation and
    /// lookup).
    SkyOcclusion,
    /// Direct sunlight on surfaces.
    SunShading,
    /// Light the surfaces emit themselves (emissive materials).
    Emission,
    /// The visibility image: the sun's facing test on every surface (what the frame uses when
    /// no shadow pass runs; shadow techniques then add occlusion).
    Visibility,
    /// Anything that computes shadows from the sun.
    Shadows,
    /// Tone mapping and compositing into the displayable image.
    Composition,
    /// Extra output channels.
    Aov,
    /// Copies of outputs to host memory.
    Readback,
    /// A sun-hours study's visibility of its receivers (not part of a frame).
    SunHours,
}

impl Effect {
    pub fn name(self) -> &'static str {
        match self {
            Effect::Surfaces => "surfaces",
            Effect::Sky => "sky",
            Effect::SkyLight => "sky light",
            Effect::SkyOcclusion => "sky occlusion",
            Effect::SunShading => "sun shading",
            Effect::Emission => "emission",
            Effect::Visibility => "visibility",
            Effect::Shadows => "shadows",
            Effect::Composition => "composition",
            Effect::Aov => "aov",
            Effect::Readback => "readback",
            Effect::SunHours => "sun hours",
        }
    }
}

/// Effects the scene does not call for, each with the reason why.
#[derive(Debug, Clone, Default)]
pub struct EffectPolicy {
    pub disabled: BTreeMap<Effect, String>,
}

impl EffectPolicy {
    pub fn disable(&mut self, effect: Effect, reason: impl Into<String>) {
        self.disabled.entry(effect).or_insert_with(|| reason.into());
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct ResourceId(pub u32);

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct PassId(pub u32);

/// A transient image the graph creates, or a buffer the caller owns (imported).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ResourceDesc {
    Image {
        width: u32,
        height: u32,
        format: vk::Format,
    },
    /// A transient buffer the graph creates.
    Buffer {
        size: u64,
    },
    /// A buffer that lives outside the graph (vertex data, readback targets). Its contents are
    /// taken as already visible to the device when the frame starts.
    ImportedBuffer {
        size: u64,
    },
    /// An image the frame is handed from outside and gives back to be shown: a window's
    /// swapchain image. Its contents are undefined when the frame starts (its acquisition is
    /// waited on at the stage of its first access, `CompiledGraph::present_wait_stage`), and
    /// the frame ends by moving it to the presentation layout (`CompiledGraph::final_barriers`).
    PresentImage {
        width: u32,
        height: u32,
        format: vk::Format,
    },
}

impl ResourceDesc {
    /// An image the graph synchronises by layout (transient or presented).
    pub fn is_image(&self) -> bool {
        matches!(self, ResourceDesc::Image { .. } | ResourceDesc::PresentImage { .. })
    }

    /// The image's size and format, where it is one.
    pub fn image_shape(&self) -> Option<(u32, u32, vk::Format)> {
        match *self {
            ResourceDesc::Image { width, height, format } | ResourceDesc::PresentImage { width, height, format } => {
                Some((width, height, format))
            }
            _ => None,
        }
    }
}

#[derive(Debug, Clone)]
pub struct ResourceDecl {
    pub name: String,
    pub desc: ResourceDesc,
}

/// What a pass records when the graph runs it.
pub type RecordFn<C> = Box<dyn FnOnce(&mut C)>;

pub struct PassDecl<C> {
    pub name: String,
    pub effect: Effect,
    pub accesses: Vec<(ResourceId, Access)>,
    pub record: Option<RecordFn<C>>,
    /// Lines `--explain` prints under the pass when it is scheduled (a technique's per-object
    /// decisions, for example).
    pub notes: Vec<String>,
    /// Set when an earlier frame's output of this pass still holds (its inputs have not
    /// changed): the pass is not run, and `--explain` says why.
    pub reused: Option<String>,
}

/// A graph under construction.
pub struct GraphBuilder<C> {
    pub resources: Vec<ResourceDecl>,
    pub passes: Vec<PassDecl<C>>,
    pub outputs: Vec<ResourceId>,
    /// Put before the name of every pass and resource declared from now on (`set_scope`).
    scope: String,
}

impl<C> Default for GraphBuilder<C> {
    fn default() -> Self {
        Self { resources: Vec::new(), passes: Vec::new(), outputs: Vec::new(), scope: String::new() }
    }
}

/// Adds accesses to a pass just declared.
pub struct PassBuilder<'g, C> {
    pass: &'g mut PassDecl<C>,
}

impl<C> PassBuilder<'_, C> {
    pub fn reads(self, r: ResourceId, access: Access) -> Self {
        debug_assert!(access.info().reads && !access.info().writes);
        self.pass.accesses.push((r, access));
        self
    }
    pub fn writes(self, r: ResourceId, access: Access) -> Self {
        self.pass.accesses.push((r, access));
        self
    }
    pub fn record(self, f: impl FnOnce(&mut C) + 'static) {
        self.pass.record = Some(Box::new(f));
    }
    /// Adds a line for `--explain` to print under the pass.
    pub fn note(self, text: impl Into<String>) -> Self {
        self.pass.notes.push(text.into());
        self
    }
    /// Marks the pass as reused: what it wrote (an imported buffer that outlives the frame)
    /// still holds, for `reason`, so it is not run this frame.
    pub fn reused(self, reason: impl Into<String>) -> Self {
        self.pass.reused = Some(reason.into());
        self
    }
}

impl<C> GraphBuilder<C> {
    pub fn image(&mut self, name: &str, width: u32, height: u32, format: vk::Format) -> ResourceId {
        self.resource(name, ResourceDesc::Image { width, height, format })
    }

    pub fn buffer(&mut self, name: &str, size: u64) -> ResourceId {
        self.resource(name, ResourceDesc::Buffer { size })
    }

    pub fn import_buffer(&mut self, name: &str, size: u64) -> ResourceId {
        self.resource(name, ResourceDesc::ImportedBuffer { size })
    }

    /// Declares the image the frame is shown in (`ResourceDesc::PresentImage`) and requests it.
    pub fn present_image(&mut self, name: &str, width: u32, height: u32, format: vk::Format) -> ResourceId {
        let r = self.resource(name, ResourceDesc::PresentImage { width, height, format });
        self.request(r);
        r
    }

    /// Names every pass and resource declared from now on `SCOPE/NAME` (none for ""): one
    /// graph holds two renderings of a scene (AR's with and without its virtual objects), each
    /// declared by the same code, and their passes, images and kept buffers stay apart.
    pub fn set_scope(&mut self, scope: &str) {
        self.scope = if scope.is_empty() { String::new() } else { format!("{scope}/") };
    }

    fn scoped(&self, name: &str) -> String {
        format!("{}{name}", self.scope)
    }

    fn resource(&mut self, name: &str, desc: ResourceDesc) -> ResourceId {
        self.resources.push(ResourceDecl { name: self.scoped(name), desc });
        ResourceId(self.resources.len() as u32 - 1)
    }

    pub fn pass(&mut self, name: &str, effect: Effect) -> PassBuilder<'_, C> {
        let name = self.scoped(name);
        self.passes.push(PassDecl {
            name,
            effect,
            accesses: Vec::new(),
            record: None,
            notes: Vec::new(),
            reused: None,
        });
        PassBuilder { pass: self.passes.last_mut().unwrap() }
    }

    /// Marks every pass reused, for `reason` where it has none of its own: a frame with
    /// nothing to compute.
    pub fn reuse_all(&mut self, reason: &str) {
        for p in self.passes.iter_mut().filter(|p| p.reused.is_none()) {
            p.reused = Some(reason.to_string());
        }
    }

    /// Marks a resource as wanted at the end of the frame.
    pub fn request(&mut self, r: ResourceId) {
        self.outputs.push(r);
    }

    /// No longer wants `r` at the end of the frame: the passes that only it needed are culled.
    pub fn unrequest(&mut self, r: ResourceId) {
        self.outputs.retain(|&o| o != r);
    }

    /// Culls, orders and places barriers.
    pub fn compile(mut self, policy: &EffectPolicy) -> CompiledGraph<C> {
        let n = self.passes.len();
        let mut skip: Vec<Option<String>> = vec![None; n];
        for (i, p) in self.passes.iter().enumerate() {
            if let Some(reason) = policy.disabled.get(&p.effect) {
                skip[i] = Some(reason.clone());
            } else if let Some(reason) = &p.reused {
                skip[i] = Some(reason.clone());
            }
        }

        // Which earlier scheduled pass last wrote each resource, as seen by pass i. A pass that
        // reads something no scheduled pass produced cannot run, and is dropped before its own
        // writes count, so the loss propagates to everything downstream.
        let mut deps: Vec<BTreeSet<usize>> = vec![BTreeSet::new(); n];
        let mut last_writer: BTreeMap<ResourceId, usize> = BTreeMap::new();
        for (i, p) in self.passes.iter().enumerate() {
            if skip[i].is_some() {
                continue;
            }
            for &(r, a) in &p.accesses {
                if a.info().reads {
                    match last_writer.get(&r) {
                        Some(&w) => {
                            deps[i].insert(w);
                        }
                        None if self.is_imported(r) => {}
                        None => {
                            let name = &self.resources[r.0 as usize].name;
                            skip[i] = Some(format!("its input '{name}' is produced by no scheduled pass"));
                            break;
                        }
                    }
                }
            }
            if skip[i].is_some() {
                continue;
            }
            for &(r, a) in &p.accesses {
                if a.info().writes {
                    last_writer.insert(r, i);
                }
            }
        }

        // Walk back from the final writers of the requested outputs.
        let mut live = vec![false; n];
        let mut stack: Vec<usize> = self.outputs.iter().filter_map(|r| last_writer.get(r).copied()).collect();
        while let Some(i) = stack.pop() {
            if live[i] || skip[i].is_some() {
                continue;
            }
            live[i] = true;
            stack.extend(deps[i].iter().copied());
        }
        for i in 0..n {
            if skip[i].is_none() && !live[i] {
                let writes: Vec<ResourceId> =
                    self.passes[i].accesses.iter().filter(|(_, a)| a.info().writes).map(|(r, _)| *r).collect();
                let name = |r: &ResourceId| self.resources[r.0 as usize].name.clone();
                // A fallback that a later pass replaces (the unoccluded visibility when a shadow
                // technique runs) says so, rather than that nobody wanted its output.
                let overwritten = writes.iter().find_map(|r| {
                    let w = *last_writer.get(r)?;
                    (w != i && live[w]).then(|| (name(r), self.passes[w].name.clone()))
                });
                skip[i] = Some(match overwritten {
                    Some((r, by)) => format!("its output '{r}' is replaced by {by} before anything reads it"),
                    None => format!(
                        "nothing requested needs its output ({})",
                        writes.iter().map(name).collect::<Vec<_>>().join(", ")
                    ),
                });
            }
        }

        let order: Vec<usize> = (0..n).filter(|&i| skip[i].is_none()).collect();
        let accesses: Vec<Vec<(ResourceId, Access)>> = order.iter().map(|&i| self.passes[i].accesses.clone()).collect();
        let imported: Vec<bool> = (0..self.resources.len()).map(|r| self.is_imported(ResourceId(r as u32))).collect();
        let placed = barriers::place(&self.resources, &imported, &accesses);
        let present_wait_stage = accesses.iter().flatten().find_map(|&(r, a)| {
            matches!(self.resources[r.0 as usize].desc, ResourceDesc::PresentImage { .. }).then(|| a.info().stage)
        });

        let mut scheduled = Vec::new();
        let mut skipped = Vec::new();
        let mut records: Vec<Option<RecordFn<C>>> = self.passes.iter_mut().map(|p| p.record.take()).collect();
        for (k, &i) in order.iter().enumerate() {
            let p = &self.passes[i];
            scheduled.push(ScheduledPass {
                id: PassId(i as u32),
                name: p.name.clone(),
                effect: p.effect,
                accesses: p.accesses.clone(),
                barriers: placed.before[k].clone(),
                record: records[i].take(),
                notes: p.notes.clone(),
            });
        }
        let mut reused = Vec::new();
        for (i, reason) in skip.iter_mut().enumerate() {
            if let Some(reason) = reason.take() {
                let p = &self.passes[i];
                let entry = SkippedPass { id: PassId(i as u32), name: p.name.clone(), effect: p.effect, reason };
                // A pass whose effect the scene does not call for is skipped, reused or not.
                if p.reused.is_some() && !policy.disabled.contains_key(&p.effect) {
                    reused.push(entry);
                } else {
                    skipped.push(entry);
                }
            }
        }
        CompiledGraph {
            resources: self.resources,
            outputs: self.outputs,
            scheduled,
            skipped,
            reused,
            image_usage: placed.image_usage,
            buffer_usage: placed.buffer_usage,
            final_barriers: placed.after,
            present_wait_stage,
        }
    }

    fn is_imported(&self, r: ResourceId) -> bool {
        matches!(self.resources[r.0 as usize].desc, ResourceDesc::ImportedBuffer { .. })
    }
}

pub struct ScheduledPass<C> {
    pub id: PassId,
    pub name: String,
    pub effect: Effect,
    pub accesses: Vec<(ResourceId, Access)>,
    /// Barriers to record before the pass.
    pub barriers: Vec<Barrier>,
    pub record: Option<RecordFn<C>>,
    pub notes: Vec<String>,
}

#[derive(Debug, Clone)]
pub struct SkippedPass {
    pub id: PassId,
    pub name: String,
    pub effect: Effect,
    pub reason: String,
}

pub struct CompiledGraph<C> {
    pub resources: Vec<ResourceDecl>,
    pub outputs: Vec<ResourceId>,
    pub scheduled: Vec<ScheduledPass<C>>,
    pub skipped: Vec<SkippedPass>,
    /// Passes not run because an earlier frame's output still holds, with the reason.
    pub reused: Vec<SkippedPass>,
    /// Usage each resource needs, inferred from every scheduled access to it.
    pub image_usage: BTreeMap<ResourceId, vk::ImageUsageFlags>,
    pub buffer_usage: BTreeMap<ResourceId, vk::BufferUsageFlags>,
    /// Barriers after the last pass: a presented image into the presentation layout.
    pub final_barriers: Vec<Barrier>,
    /// The stage at which the frame first touches its presented image, if it has one: where
    /// the submission waits for the image to be acquired, so the work before it need not.
    pub present_wait_stage: Option<vk::PipelineStageFlags2>,
}

impl<C> CompiledGraph<C> {
    pub fn is_scheduled(&self, name: &str) -> bool {
        self.scheduled.iter().any(|p| p.name == name)
    }
    pub fn skip_reason(&self, name: &str) -> Option<&str> {
        self.skipped.iter().find(|p| p.name == name).map(|p| p.reason.as_str())
    }
}

#[cfg(test)]
mod tests;
