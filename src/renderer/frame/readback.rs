//! Copies of output images into host-visible buffers: ordinary graph passes, so they are
//! timed and synchronised like any other work.

use ash::vk;

use crate::renderer::frame::context::RecordCtx;
use crate::gpu::memory::{aspect_of, texel_size};
use crate::graph::{Access, Effect, GraphBuilder, ResourceDesc, ResourceId};

/// What a readback buffer holds once the frame is done.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum ReadbackKind {
    Hdr,
    Ldr,
    Aov(crate::scene::Aov),
    /// The sky's SH coefficients (9 x vec4).
    SkySh,
    /// The shadow volumes' counters.
    VolumeCounters,
    /// The shadow volumes' silhouette records (2 x u32 each), for tests.
    Silhouettes,
    /// The shadow maps' depth atlas, moments (after any blur) and layer bounds, for tests.
    ShadowDepthAtlas,
    ShadowMoments,
    ShadowLayerBounds,
    /// The sky occlusion's transfer buffer (9 floats per element and side), for tests.
    SkyTransfer,
    /// Radiosity's state (`radiosity::RadiosityState`) of a frame solving for this key.
    RadiosityState(u64),
    /// Radiosity caster culling's flags per element side, for tests.
    CullingFlags,
    /// The sky-view LUT's texels (vec4 each), for tests.
    SkyLut,
}

#[derive(Debug, Clone, Copy)]
pub struct Readback {
    pub kind: ReadbackKind,
    /// Bytes of a buffer readback (images: from the format and size).
    pub bytes: u64,
    pub buffer: ResourceId,
    pub format: vk::Format,
    pub width: u32,
    pub height: u32,
}

impl Readback {
    pub fn size(&self) -> u64 {
        if self.bytes > 0 {
            return self.bytes;
        }
        self.width as u64 * self.height as u64 * texel_size(self.format).unwrap_or(16)
    }
}

/// Declares a host buffer for `image`, the pass that fills it, and requests it.
pub fn add(g: &mut GraphBuilder<RecordCtx>, kind: ReadbackKind, image: ResourceId) -> Readback {
    let decl = g.resources[image.0 as usize].clone();
    let ResourceDesc::Image { width, height, format } = decl.desc else {
        panic!("readback of a non-image resource {}", decl.name);
    };
    let texel = texel_size(format).expect("readback format has a known texel size");
    let size = width as u64 * height as u64 * texel;
    let buffer = g.import_buffer(&format!("{}-host", decl.name), size);
    g.pass(&format!("readback-{}", decl.name), Effect::Readback)
        .reads(image, Access::TransferRead)
        .writes(buffer, Access::TransferWrite)
        .record(move |ctx| {
            let img = ctx.image(image);
            let region = vk::BufferImageCopy::default()
                .image_subresource(vk::ImageSubresourceLayers::default().aspect_mask(aspect_of(format)).layer_count(1))
                .image_extent(vk::Extent3D { width, height, depth: 1 });
            // SAFETY: the graph put the image in TRANSFER_SRC_OPTIMAL; the buffer holds the image.
            unsafe {
                ctx.device.raw.cmd_copy_image_to_buffer(
                    ctx.cmd,
                    img.raw,
                    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                    ctx.buffer(buffer),
                    &[region],
                )
            };
        });
    g.request(buffer);
    Readback { kind, bytes: 0, buffer, format, width, height }
}

/// Declares a host copy of a device buffer and requests it.
pub fn add_buffer(g: &mut GraphBuilder<RecordCtx>, kind: ReadbackKind, source: ResourceId, size: u64) -> Readback {
    let name = g.resources[source.0 as usize].name.clone();
    let buffer = g.import_buffer(&format!("{name}-host"), size);
    g.pass(&format!("readback-{name}"), Effect::Readback)
        .reads(source, Access::TransferRead)
        .writes(buffer, Access::TransferWrite)
        .record(move |ctx| {
            let region = vk::BufferCopy::default().size(size);
            // SAFETY: both buffers hold `size` bytes; the graph ordered the copy after the writer.
            unsafe { ctx.device.raw.cmd_copy_buffer(ctx.cmd, ctx.buffer(source), ctx.buffer(buffer), &[region]) };
        });
    g.request(buffer);
    Readback { kind, bytes: size, buffer, format: vk::Format::UNDEFINED, width: 0, height: 0 }
}
