//! Copies of output images into host-visible buffers: ordinary graph passes, so they are
//! timed and synchronised like any other work.

use std::sync::Arc;

use ash::vk;

use crate::gpu::memory::{aspect_of, texel_size};
use crate::gpu::GpuError;
use crate::graph::{Access, Effect, GraphBuilder, ResourceId};
use crate::renderer::frame::context::RecordCtx;
use crate::renderer::frame::images::FrameImages;
use crate::scene::{Aov, Scene};

/// How a readback's bytes go into the frame's images, given by the technique that asked for
/// it (the executor only copies and maps). `Readback` gives the shape (width, height, format).
pub type ReadInto = Arc<dyn Fn(&Readback, &[u8], &Scene, &mut FrameImages) -> Result<(), GpuError> + Send + Sync>;

#[derive(Clone)]
pub struct Readback {
    /// What it holds, for messages and debuggers.
    pub what: &'static str,
    /// A technique's own tag (radiosity: the solve's key).
    pub tag: u64,
    /// Bytes of a buffer readback (images: from the format and size).
    pub bytes: u64,
    pub buffer: ResourceId,
    pub format: vk::Format,
    pub width: u32,
    pub height: u32,
    pub into: ReadInto,
}

impl std::fmt::Debug for Readback {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Readback({}, {} bytes)", self.what, self.size())
    }
}

/// A parser in a `ReadInto`.
pub fn into(
    f: impl Fn(&Readback, &[u8], &Scene, &mut FrameImages) -> Result<(), GpuError> + Send + Sync + 'static,
) -> ReadInto {
    Arc::new(f)
}

/// An AOV plane: vec4 texels cut to the AOV's channels.
pub fn aov(aov: Aov) -> ReadInto {
    into(move |_, bytes, _, frame| {
        let f = floats(bytes);
        let plane = match aov {
            Aov::Depth | Aov::Visibility => f,
            Aov::Normal | Aov::Albedo | Aov::Indirect => f.chunks_exact(4).flat_map(|c| [c[0], c[1], c[2]]).collect(),
        };
        frame.aovs.insert(aov, plane);
        Ok(())
    })
}

/// The bytes as f32s.
pub fn floats(bytes: &[u8]) -> Vec<f32> {
    bytemuck::pod_collect_to_vec(bytes)
}

impl Readback {
    /// Tagged with `tag` (a technique tells its readbacks of different frames apart).
    pub fn tagged(mut self, tag: u64) -> Readback {
        self.tag = tag;
        self
    }

    pub fn size(&self) -> u64 {
        if self.bytes > 0 {
            return self.bytes;
        }
        self.width as u64 * self.height as u64 * texel_size(self.format).unwrap_or(16)
    }
}

/// Declares a host buffer for `image`, the pass that fills it, and requests it.
pub fn add(g: &mut GraphBuilder<RecordCtx>, what: &'static str, image: ResourceId, into: ReadInto) -> Readback {
    let decl = g.resources[image.0 as usize].clone();
    let Some((width, height, format)) = decl.desc.image_shape() else {
        panic!("readback of a non-image resource {}", decl.name);
    };
    let texel = texel_size(format).expect("readback format has a known texel size");
    let size = width as u64 * height as u64 * texel;
    // The graph scopes the names again (`GraphBuilder::set_scope`).
    let base = decl.name.rsplit('/').next().unwrap_or_default();
    let buffer = g.import_buffer(&format!("{base}-host"), size);
    g.pass(&format!("readback-{base}"), Effect::Readback)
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
    Readback { what, tag: 0, bytes: 0, buffer, format, width, height, into }
}

/// Declares a host copy of a device buffer and requests it.
pub fn add_buffer(
    g: &mut GraphBuilder<RecordCtx>,
    what: &'static str,
    source: ResourceId,
    size: u64,
    into: ReadInto,
) -> Readback {
    let scoped = g.resources[source.0 as usize].name.clone();
    let name = scoped.rsplit('/').next().unwrap_or_default();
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
    Readback { what, tag: 0, bytes: size, buffer, format: vk::Format::UNDEFINED, width: 0, height: 0, into }
}

/// The window's image read back as the frame left it (a screenshot asked for), into
/// `FrameImages::presented`.
pub fn window_screenshot(g: &mut GraphBuilder<RecordCtx>, window: ResourceId) -> Readback {
    add(
        g,
        "window",
        window,
        into(|_, bytes, _, frame| {
            frame.presented = Some(bytes.to_vec());
            Ok(())
        }),
    )
}
