//! Presenting frames to a window's Vulkan surface: the swapchain (FIFO by default, MAILBOX
//! on request where the surface offers it), two frames in flight, and recreation when the
//! window is resized or the surface says the swapchain is out of date.
//!
//! A frame reaches the swapchain image one of two ways:
//! - The renderer draws it there (`acquire`, then `present_acquired`): AR's GPU composition
//!   and the viewer's tone map write the swapchain image as the last passes of their frame
//!   graphs, which wait for the acquisition and signal the image's `rendered` semaphore. No
//!   pixel passes the host.
//! - It arrives as 8-bit sRGB RGBA pixels (`present`: AR's CPU composition, a frame without a
//!   pose). It is copied through a staging buffer into an image
//!   of its own size and blitted onto the swapchain image, scaled to fit the window with its
//!   aspect kept (black bars). A screenshot copies the swapchain image itself back, so it shows
//!   what was presented.
//!
//! The swapchain is UNORM, so the sRGB bytes reach the screen as they are.

use std::sync::Arc;

use ash::{khr, vk};
use gpu_allocator::MemoryLocation;

use crate::gpu::commands::{command_pool_with_buffer, pipeline_barrier, wait_fence};
use crate::gpu::memory::{subresource_range, Buffer, BufferDesc, Image, ImageDesc};
use crate::gpu::{Device, GpuError};
use crate::renderer::frame::present_target::PresentTarget;
use crate::window::blit::{image_barrier, record_blit, record_readback};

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
    /// A view of each swapchain image, for the renderer's passes that draw into it.
    views: Vec<vk::ImageView>,
    usage: vk::ImageUsageFlags,
    /// The acquire semaphores of frames the renderer draws, one per renderer frame context:
    /// a context's last frame has retired before its semaphore is signalled again.
    graph_acquired: Vec<vk::Semaphore>,
    /// The image `acquire` handed out, to present.
    acquired_index: Option<u32>,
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
            views: Vec::new(),
            usage: vk::ImageUsageFlags::empty(),
            graph_acquired: Vec::new(),
            acquired_index: None,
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
        // Colour attachment: the renderer draws into it (every surface supports that usage).
        let usage = vk::ImageUsageFlags::TRANSFER_DST
            | vk::ImageUsageFlags::TRANSFER_SRC
            | vk::ImageUsageFlags::COLOR_ATTACHMENT;
        if !caps.supported_usage_flags.contains(usage) {
            return Err(GpuError::Unsupported(
                "the window's swapchain images cannot be copied to and from, or drawn into".into(),
            ));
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
            for v in self.views.drain(..) {
                self.device.raw.destroy_image_view(v, None);
            }
        }
        self.swapchain = swapchain;
        self.images = unsafe { self.swapchain_fn.get_swapchain_images(swapchain) }?;
        for &image in &self.images {
            self.rendered.push(unsafe { self.device.raw.create_semaphore(&vk::SemaphoreCreateInfo::default(), None) }?);
            let info = vk::ImageViewCreateInfo::default()
                .image(image)
                .view_type(vk::ImageViewType::TYPE_2D)
                .format(format)
                .subresource_range(subresource_range(vk::ImageAspectFlags::COLOR));
            // SAFETY: a live swapchain image; the view is destroyed before the swapchain.
            self.views.push(unsafe { self.device.raw.create_image_view(&info, None) }?);
        }
        self.usage = usage;
        self.format = format;
        self.extent = extent;
        self.stale = false;
        Ok(())
    }

    /// The swapchain remade if the window changed; its size, or None where the window has
    /// none (minimised). What `acquire` will hand out unless the window changes again.
    pub fn prepare(&mut self) -> Result<Option<vk::Extent2D>, GpuError> {
        if self.stale {
            self.recreate()?;
        }
        Ok((self.extent.width > 0 && self.extent.height > 0).then_some(self.extent))
    }

    /// The next swapchain image for the renderer to draw a frame into, on the renderer's frame
    /// context `slot` (whose last frame has retired); None where there is nothing to draw on
    /// (a minimised window, a swapchain out of date). `present_acquired` shows it.
    pub fn acquire(&mut self, slot: usize) -> Result<Option<PresentTarget>, GpuError> {
        if self.stale {
            self.recreate()?;
        }
        if self.extent.width == 0 || self.extent.height == 0 {
            self.stale = true;
            return Ok(None);
        }
        while self.graph_acquired.len() <= slot {
            // SAFETY: plain object creation; destroyed in Drop.
            let s = unsafe { self.device.raw.create_semaphore(&vk::SemaphoreCreateInfo::default(), None) }?;
            self.graph_acquired.push(s);
        }
        let acquired = self.graph_acquired[slot];
        let Some(index) = self.next_image(acquired)? else { return Ok(None) };
        self.acquired_index = Some(index);
        let i = index as usize;
        Ok(Some(PresentTarget {
            image: self.images[i],
            view: self.views[i],
            width: self.extent.width,
            height: self.extent.height,
            format: self.format,
            usage: self.usage,
            acquired,
            rendered: self.rendered[i],
        }))
    }

    /// The next swapchain image, `acquired` signalled when it is free; None where the swapchain
    /// is out of date (it is remade before the next frame).
    fn next_image(&mut self, acquired: vk::Semaphore) -> Result<Option<u32>, GpuError> {
        // SAFETY: a live swapchain; `acquired` has no pending signal or wait (its frame retired).
        match unsafe { self.swapchain_fn.acquire_next_image(self.swapchain, u64::MAX, acquired, vk::Fence::null()) } {
            Ok((index, suboptimal)) => {
                self.stale |= suboptimal;
                Ok(Some(index))
            }
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => {
                self.stale = true;
                Ok(None)
            }
            Err(e) => Err(e.into()),
        }
    }

    /// Presents the image `acquire` handed out, once the frame submitted on it signals.
    pub fn present_acquired(&mut self) -> Result<Presented, GpuError> {
        let Some(index) = self.acquired_index.take() else { return Ok(Presented::Skipped) };
        let (swapchains, indices, wait) = ([self.swapchain], [index], [self.rendered[index as usize]]);
        let info = vk::PresentInfoKHR::default().wait_semaphores(&wait).swapchains(&swapchains).image_indices(&indices);
        // SAFETY: the image was acquired and a submission that signals `wait` was made on it.
        match unsafe { self.swapchain_fn.queue_present(self.device.queue, &info) } {
            Ok(suboptimal) => self.stale |= suboptimal,
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => self.stale = true,
            Err(e) => return Err(e.into()),
        }
        Ok(Presented::Shown)
    }

    /// A screenshot from the bytes of the swapchain image as a frame left it (its format's
    /// byte order, the window's size).
    pub fn screenshot_of(&self, bytes: &[u8]) -> Screenshot {
        (self.extent.width, self.extent.height, to_rgb(bytes, self.format, self.extent))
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
        let Some(index) = self.next_image(acquired)? else { return Ok((Presented::Skipped, None)) };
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
                Some((self.extent.width, self.extent.height, to_rgb(bytes, self.format, self.extent)))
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

/// A swapchain image's bytes as RGB rows.
fn to_rgb(bytes: &[u8], format: vk::Format, extent: vk::Extent2D) -> Vec<u8> {
    let bgra = format == vk::Format::B8G8R8A8_UNORM;
    bytes
        .chunks_exact(4)
        .take((extent.width * extent.height) as usize)
        .flat_map(|p| if bgra { [p[2], p[1], p[0]] } else { [p[0], p[1], p[2]] })
        .collect()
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
            for s in self.rendered.drain(..).chain(self.graph_acquired.drain(..)) {
                d.destroy_semaphore(s, None);
            }
            for v in self.views.drain(..) {
                d.destroy_image_view(v, None);
            }
            if self.swapchain != vk::SwapchainKHR::null() {
                self.swapchain_fn.destroy_swapchain(self.swapchain, None);
            }
            self.surface_fn.destroy_surface(self.surface, None);
        }
    }
}
