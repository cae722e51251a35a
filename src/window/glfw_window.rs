//! The GLFW window: opening it for Vulkan, its surface, and its events turned into `Input`.

use std::ffi::CString;
use std::sync::{Arc, Mutex};

use ash::vk;

use crate::gpu;
use crate::window::{Input, WindowError};

pub struct Window {
    glfw: glfw::Glfw,
    window: glfw::PWindow,
    events: glfw::GlfwReceiver<(f64, glfw::WindowEvent)>,
    dragging: bool,
    cursor: Option<(f64, f64)>,
}

/// GLFW reports errors through a callback; the last one names what went wrong.
static LAST_ERROR: Mutex<String> = Mutex::new(String::new());

fn last_error() -> String {
    LAST_ERROR.lock().map(|e| e.clone()).unwrap_or_default()
}

impl Window {
    /// A window of `width` × `height` pixels for Vulkan (no OpenGL context).
    pub fn open(title: &str, width: u32, height: u32) -> Result<Window, WindowError> {
        let mut glfw = glfw::init(|_, description: String| {
            if let Ok(mut e) = LAST_ERROR.lock() {
                *e = description;
            }
        })
        .map_err(|_| {
            WindowError::Window(format!(
                "cannot open a window: {} (no display? set DISPLAY, or run under xvfb-run; --headless needs none)",
                last_error()
            ))
        })?;
        if !glfw.vulkan_supported() {
            return Err(WindowError::Window(format!(
                "cannot open a window: GLFW finds no Vulkan loader ({}); install libvulkan1 and a driver",
                last_error()
            )));
        }
        glfw.window_hint(glfw::WindowHint::ClientApi(glfw::ClientApiHint::NoApi));
        glfw.window_hint(glfw::WindowHint::Resizable(true));
        let (mut window, events) = glfw
            .create_window(width, height, title, glfw::WindowMode::Windowed)
            .ok_or_else(|| WindowError::Window(format!("cannot open a {width}x{height} window: {}", last_error())))?;
        window.set_key_polling(true);
        window.set_framebuffer_size_polling(true);
        window.set_close_polling(true);
        window.set_mouse_button_polling(true);
        window.set_cursor_pos_polling(true);
        window.set_scroll_polling(true);
        Ok(Window { glfw, window, events, dragging: false, cursor: None })
    }

    /// The instance extensions a surface for this window needs.
    pub fn required_extensions(&self) -> Vec<CString> {
        self.glfw
            .get_required_instance_extensions()
            .unwrap_or_default()
            .into_iter()
            .filter_map(|e| CString::new(e).ok())
            .collect()
    }

    /// A surface for this window on `instance` (the presenter owns and destroys it).
    pub fn create_surface(&self, instance: &gpu::Instance) -> Result<vk::SurfaceKHR, WindowError> {
        let mut surface = vk::SurfaceKHR::null();
        let r = self.window.create_window_surface(instance.raw.handle(), std::ptr::null(), &mut surface);
        if r != vk::Result::SUCCESS {
            return Err(WindowError::Surface(format!(
                "cannot make a Vulkan surface for the window: {r:?} ({})",
                last_error()
            )));
        }
        Ok(surface)
    }

    pub fn framebuffer_size(&self) -> (u32, u32) {
        let (w, h) = self.window.get_framebuffer_size();
        (w.max(0) as u32, h.max(0) as u32)
    }

    /// Asks the window for a new size (what a user's drag of its border does).
    pub fn set_size(&mut self, width: u32, height: u32) {
        self.window.set_size(width as i32, height as i32);
    }

    pub fn set_title(&mut self, title: &str) {
        self.window.set_title(title);
    }

    /// What happened since the last call.
    pub fn poll(&mut self) -> Vec<Input> {
        use glfw::{Action, Key, WindowEvent};
        self.glfw.poll_events();
        let mut out = Vec::new();
        for (_, event) in glfw::flush_messages(&self.events) {
            match event {
                WindowEvent::Key(key, _, Action::Press | Action::Repeat, _) => out.extend(match key {
                    Key::Left => Some(Input::ShiftTime(-15)),
                    Key::Right => Some(Input::ShiftTime(15)),
                    Key::T => Some(Input::NextShadowTechnique),
                    Key::E => Some(Input::ToggleExposure),
                    Key::P => Some(Input::TogglePause),
                    Key::S => Some(Input::Screenshot),
                    Key::H => Some(Input::ToggleHelp),
                    Key::Escape | Key::Q => Some(Input::Quit),
                    _ => None,
                }),
                WindowEvent::FramebufferSize(w, h) => out.push(Input::Resized(w.max(0) as u32, h.max(0) as u32)),
                WindowEvent::Close => out.push(Input::Quit),
                WindowEvent::MouseButton(glfw::MouseButtonLeft, action, _) => {
                    self.dragging = action == Action::Press;
                }
                WindowEvent::CursorPos(x, y) => {
                    if let (true, Some((px, py))) = (self.dragging, self.cursor) {
                        out.push(Input::Drag(x - px, y - py));
                    }
                    self.cursor = Some((x, y));
                }
                WindowEvent::Scroll(_, dy) => out.push(Input::Scroll(dy)),
                _ => {}
            }
        }
        if self.window.should_close() && !out.contains(&Input::Quit) {
            out.push(Input::Quit);
        }
        out
    }
}

/// Opens the window, then a Vulkan instance with its surface extensions (validation as
/// `settings` says) and a device that can present.
pub fn open_gpu(
    title: &str,
    width: u32,
    height: u32,
    settings: gpu::ValidationSettings,
    device: Option<usize>,
) -> Result<(Window, Arc<gpu::Instance>, Arc<gpu::Device>), WindowError> {
    let window = Window::open(title, width, height)?;
    let extensions = window.required_extensions();
    let names: Vec<&std::ffi::CStr> = extensions.iter().map(|e| e.as_c_str()).collect();
    let instance = Arc::new(gpu::Instance::with_extensions(settings, &names)?);
    let device = gpu::Device::with_swapchain(instance.clone(), device, true)?;
    Ok((window, instance, device))
}
