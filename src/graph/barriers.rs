//! Barrier placement from declared accesses: read-after-write, write-after-read,
//! write-after-write and layout transitions, in synchronization2 terms.

use std::collections::BTreeMap;

use ash::vk;

use crate::graph::{Access, ResourceDecl, ResourceDesc, ResourceId};

/// One barrier before a pass. For buffers the layouts are `UNDEFINED` and ignored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Barrier {
    pub resource: ResourceId,
    pub is_image: bool,
    pub src_stage: vk::PipelineStageFlags2,
    pub src_access: vk::AccessFlags2,
    pub dst_stage: vk::PipelineStageFlags2,
    pub dst_access: vk::AccessFlags2,
    pub old_layout: vk::ImageLayout,
    pub new_layout: vk::ImageLayout,
}

#[derive(Clone, Copy)]
struct State {
    layout: vk::ImageLayout,
    touched: bool,
    write_stage: vk::PipelineStageFlags2,
    write_access: vk::AccessFlags2,
    /// Stages that read since the last write (a later write must wait for them).
    read_stages: vk::PipelineStageFlags2,
    /// Stages and accesses the last write has already been made visible to.
    visible_stages: vk::PipelineStageFlags2,
    visible_access: vk::AccessFlags2,
}

/// What `place` finds: the barriers before each pass and after the last, and the usage each
/// resource needs.
pub(super) struct Placement {
    pub before: Vec<Vec<Barrier>>,
    /// Presented images into `PRESENT_SRC_KHR`.
    pub after: Vec<Barrier>,
    pub image_usage: BTreeMap<ResourceId, vk::ImageUsageFlags>,
    pub buffer_usage: BTreeMap<ResourceId, vk::BufferUsageFlags>,
}

/// `passes[k]` are the accesses of the k-th scheduled pass.
pub(super) fn place(resources: &[ResourceDecl], imported: &[bool], passes: &[Vec<(ResourceId, Access)>]) -> Placement {
    let none = vk::PipelineStageFlags2::NONE;
    let mut states: Vec<State> = resources
        .iter()
        .map(|_| State {
            layout: vk::ImageLayout::UNDEFINED,
            touched: false,
            write_stage: none,
            write_access: vk::AccessFlags2::NONE,
            read_stages: none,
            visible_stages: none,
            visible_access: vk::AccessFlags2::NONE,
        })
        .collect();
    let mut image_usage = BTreeMap::new();
    let mut buffer_usage = BTreeMap::new();
    let mut out = Vec::with_capacity(passes.len());
    for accesses in passes {
        let mut barriers = Vec::new();
        for &(r, a) in accesses {
            let info = a.info();
            let is_image = resources[r.0 as usize].desc.is_image();
            let presented = matches!(resources[r.0 as usize].desc, ResourceDesc::PresentImage { .. });
            if is_image {
                *image_usage.entry(r).or_insert(vk::ImageUsageFlags::empty()) |= a.image_usage();
            } else {
                *buffer_usage.entry(r).or_insert(vk::BufferUsageFlags::empty()) |= a.buffer_usage();
            }
            let s = &mut states[r.0 as usize];
            let layout = if is_image { info.layout } else { vk::ImageLayout::UNDEFINED };
            let transition = is_image && s.layout != layout;
            let barrier = |src_stage, src_access, old_layout| Barrier {
                resource: r,
                is_image,
                src_stage,
                src_access,
                dst_stage: info.stage,
                dst_access: info.access,
                old_layout,
                new_layout: layout,
            };
            if info.writes {
                if !s.touched {
                    // First use: previous contents are discarded (transient) or already visible
                    // (imported), so only a layout transition is needed. A presented image's
                    // transition waits, at this pass's stage, for the semaphore the submission
                    // waits on there (the image's acquisition).
                    let after = if presented { info.stage } else { none };
                    if transition {
                        barriers.push(barrier(after, vk::AccessFlags2::NONE, vk::ImageLayout::UNDEFINED));
                    }
                } else {
                    barriers.push(barrier(s.write_stage | s.read_stages, s.write_access, s.layout));
                }
                s.write_stage = info.stage;
                s.write_access = info.access & write_bits();
                s.read_stages = none;
                // This pass's own reads saw the previous contents; its write is visible to nobody yet.
                s.visible_stages = none;
                s.visible_access = vk::AccessFlags2::NONE;
            } else {
                let covered = s.visible_stages.contains(info.stage) && s.visible_access.contains(info.access);
                let imported_untouched = imported[r.0 as usize] && !s.touched;
                if transition || (!covered && !imported_untouched) {
                    let src_stage = if transition { s.write_stage | s.read_stages } else { s.write_stage };
                    barriers.push(barrier(src_stage, s.write_access, s.layout));
                    if transition {
                        s.visible_stages = none;
                        s.visible_access = vk::AccessFlags2::NONE;
                        // The transition writes the image too, before this reader's stage: a
                        // later reader at another stage waits for it through that stage.
                        s.write_stage |= info.stage;
                    }
                }
                s.read_stages |= info.stage;
                s.visible_stages |= info.stage;
                s.visible_access |= info.access;
            }
            s.layout = layout;
            s.touched = true;
        }
        out.push(barriers);
    }
    let after = resources
        .iter()
        .enumerate()
        .filter(|(i, r)| matches!(r.desc, ResourceDesc::PresentImage { .. }) && states[*i].touched)
        .map(|(i, _)| {
            let s = &states[i];
            Barrier {
                resource: ResourceId(i as u32),
                is_image: true,
                src_stage: s.write_stage | s.read_stages,
                src_access: s.write_access,
                // The presentation engine waits on the submission's semaphore, signalled after
                // everything: no stage of this queue follows.
                dst_stage: none,
                dst_access: vk::AccessFlags2::NONE,
                old_layout: s.layout,
                new_layout: vk::ImageLayout::PRESENT_SRC_KHR,
            }
        })
        .collect();
    Placement { before: out, after, image_usage, buffer_usage }
}

fn write_bits() -> vk::AccessFlags2 {
    vk::AccessFlags2::SHADER_STORAGE_WRITE
        | vk::AccessFlags2::COLOR_ATTACHMENT_WRITE
        | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE
        | vk::AccessFlags2::TRANSFER_WRITE
}
