//! The Vulkan instance, loaded at run time, with the Khronos validation layer and a debug
//! messenger that counts every warning and error so a test can fail on any message.

use std::ffi::{c_void, CStr};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use ash::{ext, vk};

use crate::gpu::GpuError;

pub const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

#[derive(Debug, Clone, Copy, Default)]
pub struct ValidationSettings {
    /// Enable `VK_LAYER_KHRONOS_validation` and the debug messenger.
    pub enabled: bool,
    /// Also enable synchronization validation (hazards between passes).
    pub synchronization: bool,
}

impl ValidationSettings {
    pub fn full() -> Self {
        Self { enabled: true, synchronization: true }
    }
}

/// Every warning or error the validation layer reported (the loader's notices are not counted).
#[derive(Debug, Default)]
pub struct ValidationLog {
    count: AtomicUsize,
    messages: Mutex<Vec<String>>,
}

impl ValidationLog {
    pub fn count(&self) -> usize {
        self.count.load(Ordering::SeqCst)
    }
    pub fn messages(&self) -> Vec<String> {
        self.messages.lock().map(|m| m.clone()).unwrap_or_default()
    }
}

/// Who said it. The loader reports through the same messenger (for example that an
/// environment variable forced a layer on); that is news for the user, not a validation
/// finding, so it is shown and not counted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MessageSource {
    Loader,
    Layer,
}

/// Classifies a message: the loader names its messages "Loader Message" (Vulkan-Loader's
/// `loader_log`), and only ever as GENERAL; everything else comes from a layer.
pub fn message_source(id_name: &str, kind: vk::DebugUtilsMessageTypeFlagsEXT) -> MessageSource {
    if id_name == "Loader Message" && kind == vk::DebugUtilsMessageTypeFlagsEXT::GENERAL {
        MessageSource::Loader
    } else {
        MessageSource::Layer
    }
}

unsafe extern "system" fn on_message(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    kind: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user: *mut c_void,
) -> vk::Bool32 {
    // SAFETY: `user` is the `ValidationLog` kept alive by the `Instance` that owns the messenger,
    // and `data` is valid for the duration of the callback per the Vulkan spec.
    let log = unsafe { &*(user as *const ValidationLog) };
    let text = |p: *const std::ffi::c_char| unsafe {
        if p.is_null() {
            String::new()
        } else {
            CStr::from_ptr(p).to_string_lossy().into_owned()
        }
    };
    let (id_name, message) = unsafe { (text((*data).p_message_id_name), text((*data).p_message)) };
    if message_source(&id_name, kind) == MessageSource::Loader {
        eprintln!("vulkan loader: {message}");
        return vk::FALSE;
    }
    let line = format!("vulkan {severity:?} {kind:?}: {message}");
    eprintln!("{line}");
    log.count.fetch_add(1, Ordering::SeqCst);
    if let Ok(mut m) = log.messages.lock() {
        m.push(line);
    }
    vk::FALSE
}

pub struct Instance {
    pub entry: ash::Entry,
    pub raw: ash::Instance,
    pub debug_utils: Option<ext::debug_utils::Instance>,
    messenger: vk::DebugUtilsMessengerEXT,
    pub validation: Arc<ValidationLog>,
    pub settings: ValidationSettings,
}

fn messenger_info(log: &ValidationLog) -> vk::DebugUtilsMessengerCreateInfoEXT<'_> {
    vk::DebugUtilsMessengerCreateInfoEXT::default()
        .message_severity(vk::DebugUtilsMessageSeverityFlagsEXT::WARNING | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR)
        .message_type(
            vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
        )
        .pfn_user_callback(Some(on_message))
        .user_data(log as *const ValidationLog as *mut c_void)
}

impl Instance {
    pub fn new(settings: ValidationSettings) -> Result<Self, GpuError> {
        Self::with_extensions(settings, &[])
    }

    /// As `new`, with more instance extensions enabled (a window's surface extensions, as
    /// GLFW names them).
    pub fn with_extensions(settings: ValidationSettings, extra: &[&CStr]) -> Result<Self, GpuError> {
        // SAFETY: loading libvulkan runs its initialisers; we rely on the system loader being sane.
        let entry = unsafe { ash::Entry::load() }.map_err(|e| GpuError::NoLoader(e.to_string()))?;
        let version = unsafe { entry.try_enumerate_instance_version() }?.unwrap_or(vk::API_VERSION_1_0);
        if version < vk::API_VERSION_1_3 {
            return Err(GpuError::Unsupported(format!(
                "the Vulkan loader supports {}.{}, daylit needs 1.3",
                vk::api_version_major(version),
                vk::api_version_minor(version)
            )));
        }
        let validation = Arc::new(ValidationLog::default());
        let mut layers = Vec::new();
        let mut extensions: Vec<*const std::ffi::c_char> = extra.iter().map(|e| e.as_ptr()).collect();
        if settings.enabled {
            let available = unsafe { entry.enumerate_instance_layer_properties() }?;
            let found = available.iter().any(|l| l.layer_name_as_c_str().ok() == Some(VALIDATION_LAYER));
            if !found {
                return Err(GpuError::NoValidationLayer);
            }
            layers.push(VALIDATION_LAYER.as_ptr());
            extensions.push(ext::validation_features::NAME.as_ptr());
        }
        // Debug utils (object names and pass labels) whenever the loader offers it, so a
        // RenderDoc capture of a release build reads as well as one of a debug build.
        let offered = unsafe { entry.enumerate_instance_extension_properties(None) }?;
        let has_debug_utils = offered.iter().any(|e| e.extension_name_as_c_str().ok() == Some(ext::debug_utils::NAME));
        if settings.enabled || has_debug_utils {
            extensions.push(ext::debug_utils::NAME.as_ptr());
        }
        let app = vk::ApplicationInfo::default()
            .application_name(c"daylit")
            .engine_name(c"daylit")
            .api_version(vk::API_VERSION_1_3);
        let enables = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
        let mut features = vk::ValidationFeaturesEXT::default().enabled_validation_features(&enables);
        // Chained into the create info so instance creation and destruction are covered too.
        let mut early_messenger = messenger_info(&validation);
        let mut info = vk::InstanceCreateInfo::default()
            .application_info(&app)
            .enabled_layer_names(&layers)
            .enabled_extension_names(&extensions);
        if settings.enabled {
            info = info.push_next(&mut early_messenger);
            if settings.synchronization {
                info = info.push_next(&mut features);
            }
        }
        // SAFETY: every pointer in `info` refers to locals that outlive the call.
        let raw = match unsafe { entry.create_instance(&info, None) } {
            Ok(raw) => raw,
            // The loader is there but no driver (ICD) is.
            Err(vk::Result::ERROR_INCOMPATIBLE_DRIVER) => return Err(GpuError::NoDevice),
            Err(e) => return Err(e.into()),
        };
        let debug_utils = (settings.enabled || has_debug_utils).then(|| ext::debug_utils::Instance::new(&entry, &raw));
        let messenger = match (&debug_utils, settings.enabled) {
            (Some(du), true) => unsafe { du.create_debug_utils_messenger(&messenger_info(&validation), None) }?,
            _ => vk::DebugUtilsMessengerEXT::null(),
        };
        Ok(Self { entry, raw, debug_utils, messenger, validation, settings })
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        // SAFETY: the device and everything created from this instance is gone by now (the
        // `Device` holds an `Arc<Instance>`), so the instance can be destroyed.
        unsafe {
            if let (Some(du), false) = (&self.debug_utils, self.messenger == vk::DebugUtilsMessengerEXT::null()) {
                du.destroy_debug_utils_messenger(self.messenger, None);
            }
            self.raw.destroy_instance(None);
        }
    }
}
