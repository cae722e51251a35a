//! A window's swapchain image lent to one frame (`graph::ResourceDesc::PresentImage`): the
//! frame's last passes draw into it, its submission waits for the image's acquisition at the
//! stage that first touches it and signals `rendered`, which the presentation waits on. No
//! host copy of the frame exists on this path.

use ash::vk;

use crate::gpu::memory::ImageDesc;
use crate::gpu::GpuError;
use crate::overlay::OverlayQuad;
use crate::renderer::frame::context::ImageHandle;

#[derive(Debug, Clone, Copy)]
pub struct PresentTarget {
    pub image: vk::Image,
    pub view: vk::ImageView,
    pub width: u32,
    pub height: u32,
    pub format: vk::Format,
    /// The usage the swapchain's images were made with (what the frame may do with it).
    pub usage: vk::ImageUsageFlags,
    /// Signalled by the acquisition; the frame waits on it.
    pub acquired: vk::Semaphore,
    /// Signalled when the frame is done with the image; the presentation waits on it.
    pub rendered: vk::Semaphore,
}

impl PresentTarget {
    pub(in crate::renderer) fn handle(&self) -> ImageHandle {
        let desc = ImageDesc { width: self.width, height: self.height, format: self.format, usage: self.usage };
        ImageHandle { raw: self.image, view: self.view, desc }
    }
}

/// What a window frame draws besides the frame itself: the overlay's quads (in the window's
/// pixels) from the atlas kept by `keep_overlay_atlas` (its width in texels and bytes), and
/// whether to read the window's image back as shown.
#[derive(Debug, Clone, Default)]
pub struct WindowFrame {
    pub overlay: Vec<OverlayQuad>,
    pub atlas: (u32, u64),
    pub screenshot: bool,
}

/// Gives the frame a window's image once its frame context (the argument: which of the
/// renderer's frames in flight) has retired, or None (the window is minimised, or its
/// swapchain out of date): the frame is then not rendered.
pub type Acquire<'a> = &'a mut dyn FnMut(usize) -> Result<Option<PresentTarget>, GpuError>;

/// A window's image as a frame draws into it: the overlay's quads over the frame; `screenshot`
/// reads the image back as shown.
#[derive(Debug, Clone)]
pub struct WindowOutput {
    pub width: u32,
    pub height: u32,
    pub format: vk::Format,
    pub overlay: Vec<OverlayQuad>,
    /// The kept glyph atlas's width in texels and its bytes (`GlyphAtlas::words`).
    pub atlas: (u32, u64),
    pub screenshot: bool,
}

impl WindowOutput {
    /// What `frame` asks of `target`.
    pub fn of(target: &PresentTarget, frame: WindowFrame) -> WindowOutput {
        WindowOutput {
            width: target.width,
            height: target.height,
            format: target.format,
            overlay: frame.overlay,
            atlas: frame.atlas,
            screenshot: frame.screenshot,
        }
    }
}

/// The name of the window's image in a frame's graph.
pub const WINDOW_IMAGE: &str = "window";

/// The rectangle a `width` × `height` frame fills in a `window_w` × `window_h` window, its
/// aspect kept, centred: x0, y0, x1, y1 (exclusive).
pub fn fit(width: u32, height: u32, window_w: u32, window_h: u32) -> (i32, i32, i32, i32) {
    let scale = (window_w as f64 / width as f64).min(window_h as f64 / height as f64);
    let (w, h) = ((width as f64 * scale).round() as i32, (height as f64 * scale).round() as i32);
    let (x0, y0) = ((window_w as i32 - w) / 2, (window_h as i32 - h) / 2);
    (x0, y0, x0 + w.max(1), y0 + h.max(1))
}

#[cfg(test)]
mod tests {
    use crate::renderer::frame::present_target::fit;

    #[test]
    fn a_frame_fits_the_window_with_its_aspect_kept() {
        assert_eq!(fit(640, 480, 640, 480), (0, 0, 640, 480));
        assert_eq!(fit(640, 480, 800, 480), (80, 0, 720, 480));
        assert_eq!(fit(640, 480, 640, 960), (0, 240, 640, 720));
        assert_eq!(fit(320, 240, 1, 1), (0, 0, 1, 1));
    }
}
