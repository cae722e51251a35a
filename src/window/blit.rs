//! The copies of the window's staging path (`Presenter::present`): a frame's pixels from the
//! staging buffer into an image of their size, blitted onto the swapchain image to fit; and the
//! swapchain image copied back for a screenshot.

use ash::vk;

use crate::gpu::commands::pipeline_barrier;
use crate::gpu::memory::subresource_range;
use crate::gpu::Device;
use crate::renderer::frame::present_target::fit;

pub(super) fn image_barrier(
    image: vk::Image,
    src: (vk::PipelineStageFlags2, vk::AccessFlags2),
    dst: (vk::PipelineStageFlags2, vk::AccessFlags2),
    old: vk::ImageLayout,
    new: vk::ImageLayout,
) -> vk::ImageMemoryBarrier2<'static> {
    vk::ImageMemoryBarrier2::default()
        .image(image)
        .src_stage_mask(src.0)
        .src_access_mask(src.1)
        .dst_stage_mask(dst.0)
        .dst_access_mask(dst.1)
        .old_layout(old)
        .new_layout(new)
        .subresource_range(subresource_range(vk::ImageAspectFlags::COLOR))
}

/// The staging pixels into the content image, and the content image onto the swapchain
/// image, scaled to fit with its aspect kept over black.
pub(super) fn record_blit(
    device: &Device,
    cmd: vk::CommandBuffer,
    staging: vk::Buffer,
    content: vk::Image,
    target: vk::Image,
    (width, height): (u32, u32),
    extent: vk::Extent2D,
) {
    let transfer = vk::PipelineStageFlags2::ALL_TRANSFER;
    let none = (vk::PipelineStageFlags2::NONE, vk::AccessFlags2::NONE);
    let write = (transfer, vk::AccessFlags2::TRANSFER_WRITE);
    // The swapchain image's wait on its acquire semaphore is at ALL_TRANSFER: the barrier's
    // source stage chains to it.
    let start = [
        image_barrier(content, none, write, vk::ImageLayout::UNDEFINED, vk::ImageLayout::TRANSFER_DST_OPTIMAL),
        image_barrier(
            target,
            (transfer, vk::AccessFlags2::NONE),
            write,
            vk::ImageLayout::UNDEFINED,
            vk::ImageLayout::TRANSFER_DST_OPTIMAL,
        ),
    ];
    pipeline_barrier(device, cmd, &start, &[], &[]);
    let layers = vk::ImageSubresourceLayers::default().aspect_mask(vk::ImageAspectFlags::COLOR).layer_count(1);
    let copy =
        vk::BufferImageCopy::default().image_subresource(layers).image_extent(vk::Extent3D { width, height, depth: 1 });
    let clear = vk::ClearColorValue { float32: [0.0, 0.0, 0.0, 1.0] };
    let range = [subresource_range(vk::ImageAspectFlags::COLOR)];
    // SAFETY: both images are in TRANSFER_DST_OPTIMAL and sized as recorded.
    unsafe {
        device.raw.cmd_copy_buffer_to_image(cmd, staging, content, vk::ImageLayout::TRANSFER_DST_OPTIMAL, &[copy]);
        device.raw.cmd_clear_color_image(cmd, target, vk::ImageLayout::TRANSFER_DST_OPTIMAL, &clear, &range);
    }
    let read = (transfer, vk::AccessFlags2::TRANSFER_READ);
    let middle = [
        image_barrier(
            content,
            write,
            read,
            vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
        ),
        image_barrier(
            target,
            write,
            write,
            vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            vk::ImageLayout::TRANSFER_DST_OPTIMAL,
        ),
    ];
    pipeline_barrier(device, cmd, &middle, &[], &[]);
    let (x0, y0, x1, y1) = fit(width, height, extent.width, extent.height);
    let blit = vk::ImageBlit::default()
        .src_subresource(layers)
        .src_offsets([vk::Offset3D::default(), vk::Offset3D { x: width as i32, y: height as i32, z: 1 }])
        .dst_subresource(layers)
        .dst_offsets([vk::Offset3D { x: x0, y: y0, z: 0 }, vk::Offset3D { x: x1, y: y1, z: 1 }]);
    let same_size = (x1 - x0, y1 - y0) == (width as i32, height as i32);
    let filter = if same_size { vk::Filter::NEAREST } else { vk::Filter::LINEAR };
    unsafe {
        device.raw.cmd_blit_image(
            cmd,
            content,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            target,
            vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            &[blit],
            filter,
        );
    }
}

/// The swapchain image into `buffer` (a screenshot); leaves it in TRANSFER_SRC_OPTIMAL.
pub(super) fn record_readback(
    device: &Device,
    cmd: vk::CommandBuffer,
    target: vk::Image,
    buffer: vk::Buffer,
    extent: vk::Extent2D,
) {
    let transfer = vk::PipelineStageFlags2::ALL_TRANSFER;
    let barrier = image_barrier(
        target,
        (transfer, vk::AccessFlags2::TRANSFER_WRITE),
        (transfer, vk::AccessFlags2::TRANSFER_READ),
        vk::ImageLayout::TRANSFER_DST_OPTIMAL,
        vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
    );
    pipeline_barrier(device, cmd, &[barrier], &[], &[]);
    let layers = vk::ImageSubresourceLayers::default().aspect_mask(vk::ImageAspectFlags::COLOR).layer_count(1);
    let copy = vk::BufferImageCopy::default().image_subresource(layers).image_extent(vk::Extent3D {
        width: extent.width,
        height: extent.height,
        depth: 1,
    });
    unsafe {
        device.raw.cmd_copy_image_to_buffer(cmd, target, vk::ImageLayout::TRANSFER_SRC_OPTIMAL, buffer, &[copy]);
    }
    // The host reads the buffer after the fence: make the copy's writes available to it.
    let host = vk::BufferMemoryBarrier2::default()
        .buffer(buffer)
        .size(vk::WHOLE_SIZE)
        .src_stage_mask(transfer)
        .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
        .dst_stage_mask(vk::PipelineStageFlags2::HOST)
        .dst_access_mask(vk::AccessFlags2::HOST_READ);
    pipeline_barrier(device, cmd, &[], &[host], &[]);
}
