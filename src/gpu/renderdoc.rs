//! Frame captures through RenderDoc's in-application API: `librenderdoc.so` (Debian's
//! `librenderdoc`) is loaded at run time, before the Vulkan instance exists, so that its
//! implicit layer wraps the instance; a frame is then captured between `start` and `end`, with
//! the passes' debug labels as RenderDoc's markers. A build without RenderDoc installed runs as
//! before; only `--renderdoc` needs it.

use std::ffi::{c_void, CStr, CString};
use std::path::{Path, PathBuf};

use ash::vk::Handle;

/// Where RenderDoc is looked for: the dynamic linker's path (Debian's package installs it in
/// /usr/lib), or this variable's file (a RenderDoc unpacked elsewhere).
pub const LIBRARY_VARIABLE: &str = "DAYLIT_RENDERDOC_LIB";

#[derive(Debug, thiserror::Error)]
pub enum RenderDocError {
    #[error(
        "RenderDoc is not installed ({0}): install Debian's librenderdoc package (and renderdoccmd to open captures)"
    )]
    Missing(String),
    #[error("RenderDoc's in-application API: {0}")]
    Api(String),
    #[error("RenderDoc wrote no capture of frame {0} (did the frame run? a reused frame submits nothing)")]
    NoCapture(u32),
}

pub struct RenderDoc {
    api: renderdoc::RenderDoc<renderdoc::V141>,
}

impl RenderDoc {
    /// Loads RenderDoc into the process; captures go to `template` + RenderDoc's suffix
    /// (`_frameN.rdc`). Call before the Vulkan instance is created: RenderDoc's layer is only
    /// in the instances made after it is loaded.
    pub fn load(template: &Path) -> Result<Self, RenderDocError> {
        let library = std::env::var(LIBRARY_VARIABLE).unwrap_or_else(|_| "librenderdoc.so".into());
        let name = CString::new(library.clone())
            .map_err(|_| RenderDocError::Missing(format!("{LIBRARY_VARIABLE} holds a NUL byte")))?;
        // SAFETY: dlopen with a valid C string; the library stays loaded for the life of the
        // process (RenderDoc's hooks must not be unloaded under a live instance).
        let handle = unsafe { libc::dlopen(name.as_ptr(), libc::RTLD_NOW | libc::RTLD_GLOBAL) };
        if handle.is_null() {
            // SAFETY: dlerror returns a thread-local C string or null.
            let why = unsafe {
                let e = libc::dlerror();
                if e.is_null() {
                    format!("{library} not found")
                } else {
                    CStr::from_ptr(e).to_string_lossy().into_owned()
                }
            };
            return Err(RenderDocError::Missing(why));
        }
        let mut api = renderdoc::RenderDoc::<renderdoc::V141>::new().map_err(|e| RenderDocError::Api(e.to_string()))?;
        api.set_capture_file_path_template(template);
        // No overlay: the frames are headless, and an overlay would change what is captured.
        api.mask_overlay_bits(renderdoc::OverlayBits::NONE, renderdoc::OverlayBits::NONE);
        Ok(Self { api })
    }

    /// RenderDoc's version, "major.minor.patch".
    pub fn version(&self) -> String {
        let (a, b, c) = self.api.get_api_version();
        format!("{a}.{b}.{c}")
    }

    /// Starts capturing everything submitted through `instance`'s devices.
    pub fn start(&mut self, instance: &ash::Instance) {
        self.api.start_frame_capture(device_pointer(instance), std::ptr::null());
    }

    /// Ends the capture begun by `start` and returns the file RenderDoc wrote.
    pub fn end(&mut self, instance: &ash::Instance, frame: u32) -> Result<PathBuf, RenderDocError> {
        let before = self.api.get_num_captures();
        self.api.end_frame_capture(device_pointer(instance), std::ptr::null());
        let after = self.api.get_num_captures();
        if after <= before {
            return Err(RenderDocError::NoCapture(frame));
        }
        self.api.get_capture(after - 1).map(|(path, _)| path).ok_or(RenderDocError::NoCapture(frame))
    }
}

/// RENDERDOC_DEVICEPOINTER_FROM_VKINSTANCE: RenderDoc identifies a Vulkan instance by the
/// dispatch table pointer its handle points at.
fn device_pointer(instance: &ash::Instance) -> *const c_void {
    let handle = instance.handle().as_raw() as *const *const c_void;
    // SAFETY: a dispatchable Vulkan handle points at its loader dispatch table pointer.
    unsafe { *handle }
}
