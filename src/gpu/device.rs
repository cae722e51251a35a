//! Physical device choice and the logical device: one queue that does graphics, compute and
//! transfer (lavapipe has exactly one), dynamic rendering and synchronization2 (Vulkan 1.3, or
//! a 1.2 device with `VK_KHR_dynamic_rendering` and `VK_KHR_synchronization2`: RenderDoc's layer
//! reports lavapipe as one), push descriptors (lavapipe has no descriptor indexing, so no
//! bindless), gpu-allocator.

use std::mem::ManuallyDrop;
use std::sync::{Arc, Mutex};

use ash::{ext, khr, vk};
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};

use crate::gpu::instance::Instance;
use crate::gpu::GpuError;

/// What `daylit info` prints about one device.
#[derive(Debug, Clone)]
pub struct DeviceInfo {
    pub index: usize,
    pub name: String,
    pub kind: vk::PhysicalDeviceType,
    pub api_version: u32,
    pub driver: String,
    pub timestamp_period_ns: f32,
    pub timestamp_valid_bits: u32,
    pub max_push_constants: u32,
    pub max_compute_shared_memory: u32,
    pub max_image_dimension_2d: u32,
    pub max_storage_buffer_range: u32,
    pub max_compute_work_group_count: [u32; 3],
    pub max_compute_work_group_invocations: u32,
    /// The largest single allocation (Vulkan 1.1 `maxMemoryAllocationSize`).
    pub max_memory_allocation_size: u64,
    /// The largest device-local heap, bytes.
    pub device_local_heap: u64,
    pub max_draw_indirect_count: u32,
    pub subgroup_size: u32,
    /// Features daylit uses, with whether the device has them.
    pub features: Vec<(&'static str, bool)>,
    /// What profiling uses where the device has it (a device without them still renders).
    pub profiling: ProfilingSupport,
    pub queue_family: Option<u32>,
}

/// Optional capabilities behind the profiling: pipeline statistics queries per pass, and
/// device timestamps calibrated against the host's monotonic clock (so a trace can put GPU
/// passes and CPU spans on one time base).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ProfilingSupport {
    pub pipeline_statistics: bool,
    pub calibrated_timestamps: bool,
}

impl DeviceInfo {
    pub fn usable(&self) -> bool {
        self.queue_family.is_some() && self.features.iter().all(|f| f.1)
    }

    /// Dynamic rendering and synchronization2 come from their KHR extensions (a Vulkan 1.2
    /// device), not from the core.
    pub fn promoted_from_extensions(&self) -> bool {
        self.api_version < vk::API_VERSION_1_3
    }
    pub fn missing(&self) -> Vec<&'static str> {
        self.features.iter().filter(|f| !f.1).map(|f| f.0).collect()
    }
}

fn describe(instance: &ash::Instance, index: usize, pd: vk::PhysicalDevice) -> DeviceInfo {
    // SAFETY: `pd` comes from `enumerate_physical_devices` on this instance.
    unsafe {
        let mut driver = vk::PhysicalDeviceDriverProperties::default();
        let mut subgroup = vk::PhysicalDeviceSubgroupProperties::default();
        let mut maintenance3 = vk::PhysicalDeviceMaintenance3Properties::default();
        let mut props2 = vk::PhysicalDeviceProperties2::default()
            .push_next(&mut driver)
            .push_next(&mut subgroup)
            .push_next(&mut maintenance3);
        instance.get_physical_device_properties2(pd, &mut props2);
        let props = props2.properties;
        let memory = instance.get_physical_device_memory_properties(pd);
        let device_local_heap = memory.memory_heaps[..memory.memory_heap_count as usize]
            .iter()
            .filter(|h| h.flags.contains(vk::MemoryHeapFlags::DEVICE_LOCAL))
            .map(|h| h.size)
            .max()
            .unwrap_or(0);
        let exts = instance.enumerate_device_extension_properties(pd).unwrap_or_default();
        let has_ext = |name: &std::ffi::CStr| exts.iter().any(|e| e.extension_name_as_c_str().ok() == Some(name));
        // The promoted structures, valid to query on 1.3 and on 1.2 with the extensions.
        let core_1_3 = props.api_version >= vk::API_VERSION_1_3;
        let with_extensions = props.api_version >= vk::API_VERSION_1_2
            && has_ext(khr::dynamic_rendering::NAME)
            && has_ext(khr::synchronization2::NAME);
        let mut dynamic_rendering = vk::PhysicalDeviceDynamicRenderingFeatures::default();
        let mut synchronization2 = vk::PhysicalDeviceSynchronization2Features::default();
        let mut f2 = vk::PhysicalDeviceFeatures2::default();
        if core_1_3 || with_extensions {
            f2 = f2.push_next(&mut dynamic_rendering).push_next(&mut synchronization2);
        }
        instance.get_physical_device_features2(pd, &mut f2);
        let geometry_shader = f2.features.geometry_shader == vk::TRUE;
        let clip_distance = f2.features.shader_clip_distance == vk::TRUE;
        let pipeline_statistics = f2.features.pipeline_statistics_query == vk::TRUE;
        let dynamic_rendering = dynamic_rendering.dynamic_rendering == vk::TRUE;
        let synchronization2 = synchronization2.synchronization2 == vk::TRUE;
        let families = instance.get_physical_device_queue_family_properties(pd);
        let wanted = vk::QueueFlags::GRAPHICS | vk::QueueFlags::COMPUTE;
        let family = families.iter().position(|f| f.queue_flags.contains(wanted));
        let valid_bits = family.map(|f| families[f].timestamp_valid_bits).unwrap_or(0);
        let profiling =
            ProfilingSupport { pipeline_statistics, calibrated_timestamps: has_ext(ext::calibrated_timestamps::NAME) };
        DeviceInfo {
            index,
            name: props.device_name_as_c_str().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default(),
            kind: props.device_type,
            api_version: props.api_version,
            driver: format!(
                "{} {}",
                driver.driver_name_as_c_str().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default(),
                driver.driver_info_as_c_str().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default()
            ),
            timestamp_period_ns: props.limits.timestamp_period,
            timestamp_valid_bits: valid_bits,
            max_push_constants: props.limits.max_push_constants_size,
            max_compute_shared_memory: props.limits.max_compute_shared_memory_size,
            max_image_dimension_2d: props.limits.max_image_dimension2_d,
            max_storage_buffer_range: props.limits.max_storage_buffer_range,
            max_compute_work_group_count: props.limits.max_compute_work_group_count,
            max_compute_work_group_invocations: props.limits.max_compute_work_group_invocations,
            max_memory_allocation_size: maintenance3.max_memory_allocation_size,
            device_local_heap,
            max_draw_indirect_count: props.limits.max_draw_indirect_count,
            subgroup_size: subgroup.subgroup_size,
            features: vec![
                (
                    "Vulkan 1.3, or 1.2 with VK_KHR_dynamic_rendering and VK_KHR_synchronization2",
                    core_1_3 || with_extensions,
                ),
                ("dynamicRendering", dynamic_rendering),
                ("synchronization2", synchronization2),
                // gl_PrimitiveID in the G-buffer's fragment shader (the exact face normal).
                ("geometryShader", geometry_shader),
                // Projection shadows clip casters below the receiving plane.
                ("shaderClipDistance", clip_distance),
                ("VK_KHR_push_descriptor", has_ext(khr::push_descriptor::NAME)),
                ("timestamps on the graphics+compute queue", valid_bits > 0 && props.limits.timestamp_period > 0.0),
            ],
            profiling,
            queue_family: family.map(|f| f as u32),
        }
    }
}

/// The device's function table with the Vulkan 1.3 entry points daylit calls (dynamic
/// rendering, synchronization2) taken from their KHR extensions, so one code path records for
/// both kinds of device.
fn with_extension_entry_points(instance: &ash::Instance, device: ash::Device) -> ash::Device {
    let get = instance.fp_v1_0().get_device_proc_addr;
    let handle = device.handle();
    // SAFETY: names are valid C strings; a null pointer means "not offered", which ash's
    // loader turns into a panicking stub for functions daylit never calls.
    unsafe {
        ash::Device::load_with(
            |name| {
                let mut khr_name = name.to_bytes().to_vec();
                khr_name.extend_from_slice(b"KHR\0");
                let promoted = get(handle, khr_name.as_ptr().cast());
                let f = match promoted {
                    Some(f) => Some(f),
                    None => get(handle, name.as_ptr()),
                };
                f.map_or(std::ptr::null(), |f| f as *const std::ffi::c_void)
            },
            handle,
        )
    }
}

/// Lists the devices the loader sees.
pub fn list_devices(instance: &Instance) -> Result<Vec<DeviceInfo>, GpuError> {
    let pds = unsafe { instance.raw.enumerate_physical_devices() }?;
    Ok(pds.iter().enumerate().map(|(i, &pd)| describe(&instance.raw, i, pd)).collect())
}

fn rank(kind: vk::PhysicalDeviceType) -> u32 {
    match kind {
        vk::PhysicalDeviceType::DISCRETE_GPU => 0,
        vk::PhysicalDeviceType::INTEGRATED_GPU => 1,
        vk::PhysicalDeviceType::VIRTUAL_GPU => 2,
        vk::PhysicalDeviceType::CPU => 3,
        _ => 4,
    }
}

pub struct Device {
    pub instance: Arc<Instance>,
    pub physical: vk::PhysicalDevice,
    pub raw: ash::Device,
    pub queue: vk::Queue,
    pub queue_family: u32,
    pub info: DeviceInfo,
    pub push_descriptor: khr::push_descriptor::Device,
    pub debug_utils: Option<ext::debug_utils::Device>,
    /// Device and host clocks read together (`VK_EXT_calibrated_timestamps` with both the
    /// device and the monotonic clock), where the device has them.
    pub calibration: Option<ext::calibrated_timestamps::Device>,
    pub allocator: ManuallyDrop<Mutex<Allocator>>,
}

impl Device {
    /// `choice`: a device index from `daylit info`, or `None` for the best one (discrete, then
    /// integrated GPU, then anything else such as lavapipe).
    pub fn new(instance: Arc<Instance>, choice: Option<usize>) -> Result<Arc<Self>, GpuError> {
        Self::with_swapchain(instance, choice, false)
    }

    /// As `new`; with `swapchain` the device can also present to a window's surface
    /// (`VK_KHR_swapchain`).
    pub fn with_swapchain(
        instance: Arc<Instance>,
        choice: Option<usize>,
        swapchain: bool,
    ) -> Result<Arc<Self>, GpuError> {
        let pds = unsafe { instance.raw.enumerate_physical_devices() }?;
        if pds.is_empty() {
            return Err(GpuError::NoDevice);
        }
        let infos: Vec<DeviceInfo> = pds.iter().enumerate().map(|(i, &pd)| describe(&instance.raw, i, pd)).collect();
        let info = match choice {
            Some(i) => {
                let info = infos.get(i).ok_or(GpuError::BadDeviceIndex(i, infos.len()))?.clone();
                if !info.usable() {
                    return Err(GpuError::Unsupported(format!(
                        "device {i} ({}) lacks {}",
                        info.name,
                        info.missing().join(", ")
                    )));
                }
                info
            }
            None => infos.iter().filter(|d| d.usable()).min_by_key(|d| (rank(d.kind), d.index)).cloned().ok_or_else(
                || {
                    GpuError::Unsupported(
                        infos
                            .iter()
                            .map(|d| format!("{} lacks {}", d.name, d.missing().join(", ")))
                            .collect::<Vec<_>>()
                            .join("; "),
                    )
                },
            )?,
        };
        let physical = pds[info.index];
        let queue_family = info.queue_family.expect("usable device has a queue family");
        let priorities = [1.0];
        let queues =
            [vk::DeviceQueueCreateInfo::default().queue_family_index(queue_family).queue_priorities(&priorities)];
        let mut extensions = vec![khr::push_descriptor::NAME.as_ptr()];
        if swapchain {
            let offered = unsafe { instance.raw.enumerate_device_extension_properties(physical) }?;
            if !offered.iter().any(|e| e.extension_name_as_c_str().ok() == Some(khr::swapchain::NAME)) {
                return Err(GpuError::Unsupported(format!(
                    "{} cannot present to a window (no VK_KHR_swapchain)",
                    info.name
                )));
            }
            extensions.push(khr::swapchain::NAME.as_ptr());
        }
        let calibrated = info.profiling.calibrated_timestamps && {
            let domains = ext::calibrated_timestamps::Instance::new(&instance.entry, &instance.raw);
            // SAFETY: `physical` belongs to this instance and offers the extension.
            let offered =
                unsafe { domains.get_physical_device_calibrateable_time_domains(physical) }.unwrap_or_default();
            offered.contains(&vk::TimeDomainEXT::DEVICE) && offered.contains(&vk::TimeDomainEXT::CLOCK_MONOTONIC)
        };
        if calibrated {
            extensions.push(ext::calibrated_timestamps::NAME.as_ptr());
        }
        if info.promoted_from_extensions() {
            extensions.push(khr::dynamic_rendering::NAME.as_ptr());
            extensions.push(khr::synchronization2::NAME.as_ptr());
        }
        let mut dynamic_rendering = vk::PhysicalDeviceDynamicRenderingFeatures::default().dynamic_rendering(true);
        let mut synchronization2 = vk::PhysicalDeviceSynchronization2Features::default().synchronization2(true);
        let mut f12 = vk::PhysicalDeviceVulkan12Features::default().host_query_reset(true);
        let core = vk::PhysicalDeviceFeatures::default()
            .geometry_shader(true)
            .shader_clip_distance(true)
            .pipeline_statistics_query(info.profiling.pipeline_statistics);
        let create = vk::DeviceCreateInfo::default()
            .enabled_features(&core)
            .queue_create_infos(&queues)
            .enabled_extension_names(&extensions)
            .push_next(&mut dynamic_rendering)
            .push_next(&mut synchronization2)
            .push_next(&mut f12);
        // SAFETY: the features and extensions were checked in `describe`.
        let raw = unsafe { instance.raw.create_device(physical, &create, None) }?;
        let raw = match info.promoted_from_extensions() {
            true => with_extension_entry_points(&instance.raw, raw),
            false => raw,
        };
        let queue = unsafe { raw.get_device_queue(queue_family, 0) };
        let push_descriptor = khr::push_descriptor::Device::new(&instance.raw, &raw);
        let debug_utils = instance.debug_utils.as_ref().map(|_| ext::debug_utils::Device::new(&instance.raw, &raw));
        let calibration = calibrated.then(|| ext::calibrated_timestamps::Device::new(&instance.raw, &raw));
        let mut info = info;
        info.profiling.calibrated_timestamps = calibrated;
        let allocator = Allocator::new(&AllocatorCreateDesc {
            instance: instance.raw.clone(),
            device: raw.clone(),
            physical_device: physical,
            debug_settings: Default::default(),
            buffer_device_address: false,
            allocation_sizes: Default::default(),
        })
        .map_err(|e| GpuError::Allocation(e.to_string()))?;
        Ok(Arc::new(Self {
            instance,
            physical,
            raw,
            queue,
            queue_family,
            info,
            push_descriptor,
            debug_utils,
            calibration,
            allocator: ManuallyDrop::new(Mutex::new(allocator)),
        }))
    }

    /// Device memory in use: (bytes in live allocations, bytes of the blocks holding them,
    /// number of live allocations), from the allocator's report.
    pub fn memory_in_use(&self) -> (u64, u64, usize) {
        match self.allocator.lock() {
            Ok(a) => {
                let r = a.generate_report();
                (r.total_allocated_bytes, r.total_capacity_bytes, r.allocations.len())
            }
            Err(_) => (0, 0, 0),
        }
    }

    /// The device's timestamp counter and the host's monotonic clock (ns) read together, or
    /// None where the device cannot calibrate.
    pub fn calibrated_now(&self) -> Option<(u64, u64)> {
        let calibration = self.calibration.as_ref()?;
        let infos = [
            vk::CalibratedTimestampInfoEXT::default().time_domain(vk::TimeDomainEXT::DEVICE),
            vk::CalibratedTimestampInfoEXT::default().time_domain(vk::TimeDomainEXT::CLOCK_MONOTONIC),
        ];
        // SAFETY: both domains were offered for this device.
        let (t, _deviation) = unsafe { calibration.get_calibrated_timestamps(&infos) }.ok()?;
        Some((t[0], t[1]))
    }

    pub fn wait_idle(&self) {
        // SAFETY: waiting is always valid on a live device.
        let _ = unsafe { self.raw.device_wait_idle() };
    }
}

impl Drop for Device {
    fn drop(&mut self) {
        self.wait_idle();
        // SAFETY: all resources were destroyed by their owners (which hold an `Arc<Device>`),
        // so the allocator can go, then the device.
        unsafe {
            ManuallyDrop::drop(&mut self.allocator);
            self.raw.destroy_device(None);
        }
    }
}
