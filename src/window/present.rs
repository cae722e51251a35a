//! Presenting frames to a window's Vulkan surface: the swapchain (FIFO by default, MAILBOX
//! on request where the surface offers it), two frames in flight, and recreation when the
//! window is resized or the surface says the swapchain is out of date.
//!
//! A frame arrives as 8-bit sRGB RGBA pixels (a composited AR frame, or the renderer's
//! tone-mapped image). It is copied through a staging buffer into an image of its own size and
//! blitted onto the swapchain image, scaled to fit the window with its aspect kept (black
//! bars). The swapchain is UNORM, so the sRGB bytes reach the screen as they are. A screenshot
//! copies the swapchain image itself back, so it shows what was presented.

use std::sync::Arc;

use ash::{khr, vk};
use gpu_allocator::MemoryLocation;

use crate::gpu::commands::{command_pool_with_buffer, pipeline_barrier, wait_fence};
use crate::gpu::memory::{subresource_range, Buffer, BufferDesc, Image, ImageDesc};
use crate::gpu::{Device, GpuError};

/// The swapchain's present mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PresentMode {
    /// Wait for the display's refresh (vsync; always available).
    Fifo,
    /// The newest frame replaces a waiting one (no tearing, no wait); FIFO where absent.
    Mailbox,
}

/// One frame in flight: its commands, fence, acquire semaphore and the buffers and image
/// that carry its pixels.
struct InFlight {
    pool: vk::CommandPool,
    cmd: vk::CommandBuffer,
    fence: vk::Fence,
    acquired: vk::Semaphore,
    staging: Option<Buffer>,
    content: Option<Image>,
    readback: Option<Buffer>,
}

pub struct Presenter {
    device: Arc<Device>,
    surface_fn: khr::surface::Instance,
    swapchain_fn: khr::swapchain::Device,
    surface: vk::SurfaceKHR,
    swapchain: vk::SwapchainKHR,
    images: Vec<vk::Image>,
    /// Signalled when a swapchain image's commands are done, one per image (a semaphore a
    /// presentation waits on can be reused only once that image comes round again).
    rendered: Vec<vk::Semaphore>,
    pub format: vk::Format,
    pub extent: vk::Extent2D,
    pub mode: vk::PresentModeKHR,
    frames: Vec<InFlight>,
    next: usize,
    /// The window's framebuffer size, as its events last said.
    wanted: (u32, u32),
    stale: bool,
}

/// A screenshot: width, height and RGB rows.
pub type Screenshot = (u32, u32, Vec<u8>);

/// What a present did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Presented {
    Shown,
    /// Nothing to show on (a minimised window) or the swapchain was being recreated.
    Skipped,
}

impl Presenter {
    /// Takes ownership of `surface` (made by the window for the device's instance).
    pub fn new(
        device: &Arc<Device>,
        surface: vk::SurfaceKHR,
        size: (u32, u32),
        mode: PresentMode,
    ) -> Result<Self, GpuError> {
        let instance = &device.instance;
        let surface_fn = khr::surface::Instance::new(&instance.entry, &instance.raw);
        let swapchain_fn = khr::swapchain::Device::new(&instance.raw, &device.raw);
        // SAFETY: a live surface and the device's own queue family.
        let supported =
            unsafe { surface_fn.get_physical_device_surface_support(device.physical, device.queue_family, surface) };
        if !matches!(supported, Ok(true)) {
            unsafe { surface_fn.destroy_surface(surface, None) };
            return Err(GpuError::Unsupported(format!("{} cannot present to this window", device.info.name)));
        }
        let modes = unsafe { surface_fn.get_physical_device_surface_present_modes(device.physical, surface) }?;
        let mode = match mode {
            PresentMode::Mailbox if modes.contains(&vk::PresentModeKHR::MAILBOX) => vk::PresentModeKHR::MAILBOX,
            _ => vk::PresentModeKHR::FIFO,
        };
        let mut p = Presenter {
            device: device.clone(),
            surface_fn,
            swapchain_fn,
            surface,
            swapchain: vk::SwapchainKHR::null(),
            images: Vec::new(),
            rendered: Vec::new(),
            format: vk::Format::B8G8R8A8_UNORM,
            extent: vk::Extent2D::default(),
            mode,
            frames: Vec::new(),
            next: 0,
            wanted: size,
            stale: true,
        };
        for _ in 0..2 {
            let (pool, cmd) = command_pool_with_buffer(device)?;
            let d = &device.raw;
            // SAFETY: plain object creation; each is destroyed in Drop.
            let fence =
                unsafe { d.create_fence(&vk::FenceCreateInfo::default().flags(vk::FenceCreateFlags::SIGNALED), None) }?;
            let acquired = unsafe { d.create_semaphore(&vk::SemaphoreCreateInfo::default(), None) }?;
            p.frames.push(InFlight { pool, cmd, fence, acquired, staging: None, content: None, readback: None });
        }
        p.recreate()?;
        Ok(p)
    }

    /// The window's framebuffer changed size: the swapchain follows before the next frame.
    pub fn resized(&mut self, width: u32, height: u32) {
        self.wanted = (width, height);
        self.stale = true;
    }

    fn recreate(&mut self) -> Result<(), GpuError> {
        self.device.wait_idle();
        let caps =
            unsafe { self.surface_fn.get_physical_device_surface_capabilities(self.device.physical, self.surface) }?;
        let extent = if caps.current_extent.width != u32::MAX {
            caps.current_extent
        } else {
            vk::Extent2D {
                width: self.wanted.0.clamp(caps.min_image_extent.width, caps.max_image_extent.width),
                height: self.wanted.1.clamp(caps.min_image_extent.height, caps.max_image_extent.height),
            }
        };
        if extent.width == 0 || extent.height == 0 {
            // Minimised: nothing to make until it has a size again.
            self.extent = extent;
            return Ok(());
        }
        let formats =
            unsafe { self.surface_fn.get_physical_device_surface_formats(self.device.physical, self.surface) }?;
        let format = [vk::Format::B8G8R8A8_UNORM, vk::Format::R8G8B8A8_UNORM]
            .into_iter()
            .find(|f| formats.iter().any(|s| s.format == *f && s.color_space == vk::ColorSpaceKHR::SRGB_NONLINEAR))
            .ok_or_else(|| GpuError::Unsupported("the window offers no 8-bit UNORM swapchain format".into()))?;
        let usage = vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::TRANSFER_SRC;
        if !caps.supported_usage_flags.contains(usage) {
            return Err(GpuError::Unsupported("the window's swapchain images cannot be copied to and from".into()));
        }
        let mut count = caps.min_image_count + 1;
        if caps.max_image_count > 0 {
            count = count.min(caps.max_image_count);
        }
        let old = self.swapchain;
        let info = vk::SwapchainCreateInfoKHR::default()
            .surface(self.surface)
            .min_image_count(count)
            .image_format(format)
            .image_color_space(vk::ColorSpaceKHR::SRGB_NONLINEAR)
            .image_extent(extent)
            .image_array_layers(1)
            .image_usage(usage)
            .image_sharing_mode(vk::SharingMode::EXCLUSIVE)
            .pre_transform(caps.current_transform)
            .composite_alpha(vk::CompositeAlphaFlagsKHR::OPAQUE)
            .present_mode(self.mode)
            .clipped(true)
            .old_swapchain(old);
        // SAFETY: the device is idle, so the old swapchain's images are no longer in use.
        let swapchain = unsafe { self.swapchain_fn.create_swapchain(&info, None) }?;
        unsafe {
            if old != vk::SwapchainKHR::null() {
                self.swapchain_fn.destroy_swapchain(old, None);
            }
            for s in self.rendered.drain(..) {
                self.device.raw.destroy_semaphore(s, None);
            }
        }
        self.swapchain = swapchain;
        self.images = unsafe { self.swapchain_fn.get_swapchain_images(swapchain) }?;
        for _ in &self.images {
            self.rendered.push(unsafe { self.device.raw.create_semaphore(&vk::SemaphoreCreateInfo::default(), None) }?);
        }
        self.format = format;
        self.extent = extent;
        self.stale = false;
        Ok(())
    }

    /// Shows `rgba` (width × height, 8-bit sRGB) in the window; with `screenshot`, also
    /// returns the presented image as RGB rows (window size).
    pub fn present(
        &mut self,
        rgba: &[u8],
        width: u32,
        height: u32,
        screenshot: bool,
    ) -> Result<(Presented, Option<Screenshot>), GpuError> {
        if rgba.len() != 4 * width as usize * height as usize || width == 0 || height == 0 {
            return Err(GpuError::Unsupported(format!("a {width}x{height} frame of {} bytes", rgba.len())));
        }
        if self.stale {
            self.recreate()?;
        }
        if self.extent.width == 0 || self.extent.height == 0 {
            self.stale = true;
            return Ok((Presented::Skipped, None));
        }
        let slot = self.next;
        self.next = (self.next + 1) % self.frames.len();
        let d = self.device.raw.clone();
        wait_fence(&self.device, self.frames[slot].fence, "the last present")?;
        let acquired = self.frames[slot].acquired;
        let index = match unsafe {
            self.swapchain_fn.acquire_next_image(self.swapchain, u64::MAX, acquired, vk::Fence::null())
        } {
            Ok((index, suboptimal)) => {
                self.stale |= suboptimal;
                index
            }
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => {
                self.stale = true;
                return Ok((Presented::Skipped, None));
            }
            Err(e) => return Err(e.into()),
        };
        self.prepare_slot(slot, width, height, screenshot)?;
        let frame = &mut self.frames[slot];
        let staging = frame.staging.as_mut().expect("prepared");
        staging.mapped_mut().ok_or_else(|| GpuError::Allocation("staging is not mapped".into()))?[..rgba.len()]
            .copy_from_slice(rgba);
        let target = self.images[index as usize];
        let content = frame.content.as_ref().expect("prepared").raw;
        let cmd = frame.cmd;
        unsafe {
            d.reset_command_pool(frame.pool, vk::CommandPoolResetFlags::empty())?;
            d.begin_command_buffer(
                cmd,
                &vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT),
            )?;
        }
        record_blit(&self.device, cmd, staging.raw, content, target, (width, height), self.extent);
        let readback = frame.readback.as_ref().filter(|_| screenshot).map(|b| b.raw);
        if let Some(buffer) = readback {
            record_readback(&self.device, cmd, target, buffer, self.extent);
        }
        let to_present = image_barrier(
            target,
            (vk::PipelineStageFlags2::ALL_TRANSFER, vk::AccessFlags2::TRANSFER_WRITE | vk::AccessFlags2::TRANSFER_READ),
            (vk::PipelineStageFlags2::NONE, vk::AccessFlags2::NONE),
            if readback.is_some() {
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL
            } else {
                vk::ImageLayout::TRANSFER_DST_OPTIMAL
            },
            vk::ImageLayout::PRESENT_SRC_KHR,
        );
        pipeline_barrier(&self.device, cmd, &[to_present], &[], &[]);
        let rendered = self.rendered[index as usize];
        unsafe {
            d.end_command_buffer(cmd)?;
            d.reset_fences(&[frame.fence])?;
            let waits = [vk::SemaphoreSubmitInfo::default()
                .semaphore(acquired)
                .stage_mask(vk::PipelineStageFlags2::ALL_TRANSFER)];
            let signals = [vk::SemaphoreSubmitInfo::default()
                .semaphore(rendered)
                .stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS)];
            let cmds = [vk::CommandBufferSubmitInfo::default().command_buffer(cmd)];
            let submit = [vk::SubmitInfo2::default()
                .wait_semaphore_infos(&waits)
                .command_buffer_infos(&cmds)
                .signal_semaphore_infos(&signals)];
            d.queue_submit2(self.device.queue, &submit, frame.fence)?;
            let (swapchains, indices, wait) = ([self.swapchain], [index], [rendered]);
            let info =
                vk::PresentInfoKHR::default().wait_semaphores(&wait).swapchains(&swapchains).image_indices(&indices);
            match self.swapchain_fn.queue_present(self.device.queue, &info) {
                Ok(suboptimal) => self.stale |= suboptimal,
                Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => self.stale = true,
                Err(e) => return Err(e.into()),
            }
        }
        let shot = match &self.frames[slot].readback {
            Some(buffer) if screenshot => {
                wait_fence(&self.device, self.frames[slot].fence, "a screenshot")?;
                let bytes = buffer.mapped().ok_or_else(|| GpuError::Allocation("readback is not mapped".into()))?;
                let bgra = self.format == vk::Format::B8G8R8A8_UNORM;
                let rgb = bytes
                    .chunks_exact(4)
                    .take((self.extent.width * self.extent.height) as usize)
                    .flat_map(|p| if bgra { [p[2], p[1], p[0]] } else { [p[0], p[1], p[2]] })
                    .collect();
                Some((self.extent.width, self.extent.height, rgb))
            }
            _ => None,
        };
        Ok((Presented::Shown, shot))
    }

    /// Sizes the slot's staging buffer, content image and (for a screenshot) readback buffer;
    /// the slot's fence has been waited on, so they are free.
    fn prepare_slot(&mut self, slot: usize, width: u32, height: u32, screenshot: bool) -> Result<(), GpuError> {
        let bytes = 4 * width as u64 * height as u64;
        let frame = &mut self.frames[slot];
        if frame.staging.as_ref().is_none_or(|b| b.desc.size < bytes) {
            let desc = BufferDesc {
                size: bytes,
                usage: vk::BufferUsageFlags::TRANSFER_SRC,
                location: MemoryLocation::CpuToGpu,
            };
            frame.staging = Some(Buffer::new(&self.device, "present staging", desc)?);
        }
        if frame.content.as_ref().is_none_or(|i| (i.desc.width, i.desc.height) != (width, height)) {
            let desc = ImageDesc {
                width,
                height,
                format: vk::Format::R8G8B8A8_UNORM,
                // SAMPLED only because every `Image` has a view, which needs a viewable usage.
                usage: vk::ImageUsageFlags::TRANSFER_DST
                    | vk::ImageUsageFlags::TRANSFER_SRC
                    | vk::ImageUsageFlags::SAMPLED,
            };
            frame.content = Some(Image::new(&self.device, "present content", desc)?);
        }
        let shot = 4 * self.extent.width as u64 * self.extent.height as u64;
        if screenshot && frame.readback.as_ref().is_none_or(|b| b.desc.size < shot) {
            let desc = BufferDesc {
                size: shot,
                usage: vk::BufferUsageFlags::TRANSFER_DST,
                location: MemoryLocation::GpuToCpu,
            };
            frame.readback = Some(Buffer::new(&self.device, "screenshot", desc)?);
        }
        Ok(())
    }
}

fn image_barrier(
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
fn record_blit(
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
fn record_readback(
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

/// The rectangle a width × height frame fills in a window, its aspect kept, centred.
pub fn fit(width: u32, height: u32, window_w: u32, window_h: u32) -> (i32, i32, i32, i32) {
    let scale = (window_w as f64 / width as f64).min(window_h as f64 / height as f64);
    let (w, h) = ((width as f64 * scale).round() as i32, (height as f64 * scale).round() as i32);
    let (x0, y0) = ((window_w as i32 - w) / 2, (window_h as i32 - h) / 2);
    (x0, y0, x0 + w.max(1), y0 + h.max(1))
}

impl Drop for Presenter {
    fn drop(&mut self) {
        self.device.wait_idle();
        let d = &self.device.raw;
        // SAFETY: the device is idle; everything here was made by this presenter.
        unsafe {
            for f in self.frames.drain(..) {
                d.destroy_fence(f.fence, None);
                d.destroy_semaphore(f.acquired, None);
                d.destroy_command_pool(f.pool, None);
            }
            for s in self.rendered.drain(..) {
                d.destroy_semaphore(s, None);
            }
            if self.swapchain != vk::SwapchainKHR::null() {
                self.swapchain_fn.destroy_swapchain(self.swapchain, None);
            }
            self.surface_fn.destroy_surface(self.surface, None);
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::window::present::fit;

    #[test]
    fn a_frame_fits_the_window_with_its_aspect_kept() {
        assert_eq!(fit(640, 480, 640, 480), (0, 0, 640, 480));
        assert_eq!(fit(640, 480, 800, 480), (80, 0, 720, 480));
        assert_eq!(fit(640, 480, 640, 960), (0, 240, 640, 720));
        assert_eq!(fit(320, 240, 1, 1), (0, 0, 1, 1));
    }
}
