//! Copies between a frame's buffers and images as graph passes (timed and synchronised like
//! any other): a buffer the host or a pass filled, laid out as an image, into that image; an
//! image into a buffer, texels packed row by row; an image into another of its size and format.

use ash::vk;

use crate::graph::{Access, Effect, GraphBuilder, ResourceDesc, ResourceId};
use crate::renderer::frame::context::RecordCtx;

/// Declares the pass `name` copying `buffer` (tightly packed texels, row by row) into
/// `image`, whole, and notes `what` for `--explain`.
pub fn add_buffer_to_image(
    g: &mut GraphBuilder<RecordCtx>,
    name: &str,
    effect: Effect,
    (buffer, image): (ResourceId, ResourceId),
    what: String,
) {
    let Some((width, height, _)) = g.resources[image.0 as usize].desc.image_shape() else {
        panic!("{name}: a copy into a resource that is not an image");
    };
    g.pass(name, effect).reads(buffer, Access::TransferRead).writes(image, Access::TransferWrite).note(what).record(
        move |ctx| {
            let region = whole_image(width, height);
            // SAFETY: the graph put the image in TRANSFER_DST_OPTIMAL and ordered the buffer's
            // writer (or the host's upload) before this; the buffer holds the image's texels.
            unsafe {
                ctx.device.raw.cmd_copy_buffer_to_image(
                    ctx.cmd,
                    ctx.buffer(buffer),
                    ctx.image(image).raw,
                    vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                    &[region],
                )
            };
        },
    );
}

/// Declares the pass `name` copying `image`, whole, into `buffer` (tightly packed texels, row
/// by row), and notes `what` for `--explain`.
pub fn add_image_to_buffer(
    g: &mut GraphBuilder<RecordCtx>,
    name: &str,
    effect: Effect,
    (image, buffer): (ResourceId, ResourceId),
    what: String,
) {
    let Some((width, height, _)) = g.resources[image.0 as usize].desc.image_shape() else {
        panic!("{name}: a copy from a resource that is not an image");
    };
    g.pass(name, effect).reads(image, Access::TransferRead).writes(buffer, Access::TransferWrite).note(what).record(
        move |ctx| {
            let region = whole_image(width, height);
            // SAFETY: the graph put the image in TRANSFER_SRC_OPTIMAL after its writer; the
            // caller made the buffer hold its texels.
            unsafe {
                ctx.device.raw.cmd_copy_image_to_buffer(
                    ctx.cmd,
                    ctx.image(image).raw,
                    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                    ctx.buffer(buffer),
                    &[region],
                )
            };
        },
    );
}

/// A copy of a colour image's whole first layer, to or from tightly packed texels.
fn whole_image(width: u32, height: u32) -> vk::BufferImageCopy {
    vk::BufferImageCopy::default()
        .image_subresource(vk::ImageSubresourceLayers {
            aspect_mask: vk::ImageAspectFlags::COLOR,
            mip_level: 0,
            base_array_layer: 0,
            layer_count: 1,
        })
        .image_extent(vk::Extent3D { width, height, depth: 1 })
}

/// Declares the pass `name` copying image `from` into `to` (the same size and format), whole.
pub fn add_image_copy(
    g: &mut GraphBuilder<RecordCtx>,
    name: &str,
    effect: Effect,
    (from, to): (ResourceId, ResourceId),
) {
    let ResourceDesc::Image { width, height, .. } = g.resources[from.0 as usize].desc else {
        panic!("{name}: a copy from a resource that is not an image");
    };
    g.pass(name, effect).reads(from, Access::TransferRead).writes(to, Access::TransferWrite).record(move |ctx| {
        let layers = vk::ImageSubresourceLayers {
            aspect_mask: vk::ImageAspectFlags::COLOR,
            mip_level: 0,
            base_array_layer: 0,
            layer_count: 1,
        };
        let region = vk::ImageCopy::default().src_subresource(layers).dst_subresource(layers).extent(vk::Extent3D {
            width,
            height,
            depth: 1,
        });
        // SAFETY: the graph put `from` in TRANSFER_SRC_OPTIMAL after its writer and `to` in
        // TRANSFER_DST_OPTIMAL; the caller made them the same size and format.
        unsafe {
            ctx.device.raw.cmd_copy_image(
                ctx.cmd,
                ctx.image(from).raw,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                ctx.image(to).raw,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &[region],
            )
        };
    });
}
