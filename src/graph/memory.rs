//! Memory per pass, from the graph's declarations alone (no device): the bytes of every
//! resource a pass reads and writes, the transient memory alive while it runs and the
//! persistent (imported) memory the frame touches. A declaration names a whole resource, so the
//! bytes read and written are upper bounds: a pass that samples a quarter of an image is
//! charged the whole image, as a bandwidth estimate from declarations must be.

use ash::vk;

use crate::graph::{CompiledGraph, ResourceDesc};
use crate::profile::{FrameMemory, PassMemory};

/// Bytes one texel of `format` takes (0 for formats the graph never declares).
pub fn texel_bytes(format: vk::Format) -> u64 {
    match format {
        vk::Format::R8G8B8A8_UNORM | vk::Format::B8G8R8A8_UNORM | vk::Format::R8G8B8A8_SRGB => 4,
        vk::Format::B8G8R8A8_SRGB => 4,
        vk::Format::D16_UNORM => 2,
        vk::Format::D24_UNORM_S8_UINT | vk::Format::X8_D24_UNORM_PACK32 | vk::Format::D32_SFLOAT => 4,
        vk::Format::R32_SFLOAT | vk::Format::R32_UINT => 4,
        // Depth and stencil planes: 4 + 1 bytes, as drivers store them apart.
        vk::Format::D32_SFLOAT_S8_UINT => 5,
        vk::Format::R32G32_SFLOAT | vk::Format::R16G16B16A16_SFLOAT => 8,
        vk::Format::R32G32B32_SFLOAT => 12,
        vk::Format::R32G32B32A32_SFLOAT | vk::Format::R32G32B32A32_UINT => 16,
        _ => 0,
    }
}

/// Bytes of a declared resource.
pub fn resource_bytes(desc: &ResourceDesc) -> u64 {
    match *desc {
        ResourceDesc::Image { width, height, format } | ResourceDesc::PresentImage { width, height, format } => {
            width as u64 * height as u64 * texel_bytes(format)
        }
        ResourceDesc::Buffer { size } | ResourceDesc::ImportedBuffer { size } => size,
    }
}

impl<C> CompiledGraph<C> {
    /// Memory per scheduled pass and for the frame, from the declarations.
    pub fn memory(&self) -> FrameMemory {
        let n = self.resources.len();
        // First and last scheduled pass that touches each resource.
        let mut span: Vec<Option<(usize, usize)>> = vec![None; n];
        for (k, p) in self.scheduled.iter().enumerate() {
            for (r, _) in &p.accesses {
                let s = &mut span[r.0 as usize];
                *s = Some(s.map_or((k, k), |(a, _)| (a, k)));
            }
        }
        let bytes: Vec<u64> = self.resources.iter().map(|r| resource_bytes(&r.desc)).collect();
        let imported: Vec<bool> =
            // A presented image is the window's, not the frame's to allocate.
            self.resources
                .iter()
                .map(|r| matches!(r.desc, ResourceDesc::ImportedBuffer { .. } | ResourceDesc::PresentImage { .. }))
                .collect();
        let used = |i: usize| span[i].is_some();
        let transient_total = (0..n).filter(|&i| used(i) && !imported[i]).map(|i| bytes[i]).sum();
        let persistent_total = (0..n).filter(|&i| used(i) && imported[i]).map(|i| bytes[i]).sum();
        let mut out = FrameMemory { transient_total, persistent_total, ..Default::default() };
        for (k, p) in self.scheduled.iter().enumerate() {
            let mut m = PassMemory { persistent: persistent_total, ..Default::default() };
            // A resource declared twice by one pass (read, then written) is charged once per
            // direction.
            let mut seen_read = Vec::new();
            let mut seen_written = Vec::new();
            for (r, a) in &p.accesses {
                let info = a.info();
                if info.reads && !seen_read.contains(r) {
                    seen_read.push(*r);
                    m.read += bytes[r.0 as usize];
                }
                if info.writes && !seen_written.contains(r) {
                    seen_written.push(*r);
                    m.written += bytes[r.0 as usize];
                }
            }
            m.transient_alive = (0..n)
                .filter(|&i| !imported[i])
                .filter(|&i| span[i].is_some_and(|(a, b)| a <= k && k <= b))
                .map(|i| bytes[i])
                .sum();
            let total = m.transient_alive + m.persistent;
            if out.peak_pass.is_none() || total > out.peak {
                out.peak = total;
                out.peak_pass = Some(p.name.clone());
            }
            out.passes.push((p.name.clone(), m));
        }
        out
    }
}
