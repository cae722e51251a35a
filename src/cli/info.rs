use std::sync::Arc;

use crate::cli::DeviceArgs;
use crate::gpu;
use crate::gpu::{device::list_devices, Instance, ValidationSettings};

pub fn run(args: DeviceArgs) -> Result<(), String> {
    let settings = ValidationSettings { enabled: args.validate, synchronization: false };
    let instance = Arc::new(Instance::new(settings).map_err(|e| e.to_string())?);
    let devices = list_devices(&instance).map_err(|e| e.to_string())?;
    if devices.is_empty() {
        return Err(gpu::GpuError::NoDevice.to_string());
    }
    for d in &devices {
        println!("device {}: {} ({:?})", d.index, d.name, d.kind);
        println!(
            "  Vulkan {}.{}.{}, driver {}",
            ash::vk::api_version_major(d.api_version),
            ash::vk::api_version_minor(d.api_version),
            ash::vk::api_version_patch(d.api_version),
            d.driver.trim()
        );
        println!("  timestamps: period {} ns, {} valid bits", d.timestamp_period_ns, d.timestamp_valid_bits);
        println!(
            "  limits: push constants {} B, compute shared memory {} KiB, 2D images up to {}, storage buffer range {} MiB, subgroup {}",
            d.max_push_constants,
            d.max_compute_shared_memory / 1024,
            d.max_image_dimension_2d,
            d.max_storage_buffer_range / (1024 * 1024),
            d.subgroup_size
        );
        println!(
            "  memory: largest allocation {} MiB, device-local heap {} MiB; compute work groups up to {:?}",
            d.max_memory_allocation_size >> 20,
            d.device_local_heap >> 20,
            d.max_compute_work_group_count
        );
        for (name, ok) in &d.features {
            println!("  {} {name}", if *ok { "yes" } else { "NO " });
        }
        let yes = |b: bool| if b { "yes" } else { "no " };
        println!("  {} pipeline statistics per pass (optional, for profiling)", yes(d.profiling.pipeline_statistics));
        println!("  {} calibrated timestamps (optional, for traces)", yes(d.profiling.calibrated_timestamps));
        println!("  usable by daylit: {}", if d.usable() { "yes" } else { "no" });
    }
    Ok(())
}
