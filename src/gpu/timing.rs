//! GPU timestamp scopes: two queries per pass in a pool per frame in flight, checked against
//! the queue's `timestampValidBits` and scaled by `timestampPeriod`.

use std::sync::Arc;

use ash::vk;

use crate::gpu::device::Device;
use crate::gpu::GpuError;

pub struct TimestampPool {
    pool: vk::QueryPool,
    capacity: u32,
    names: Vec<String>,
    device: Arc<Device>,
}

/// A frame's measured scopes, and the device tick of its first timestamp (what a calibration
/// of device against host clock places on the host's time line).
#[derive(Debug, Clone, Default)]
pub struct FrameScopes {
    pub origin_ticks: u64,
    pub scopes: Vec<GpuScope>,
}

/// One measured scope, in nanoseconds relative to the first timestamp of the frame.
#[derive(Debug, Clone)]
pub struct GpuScope {
    pub name: String,
    pub begin_ns: u64,
    pub end_ns: u64,
}

impl TimestampPool {
    pub fn new(device: &Arc<Device>, max_scopes: u32) -> Result<Self, GpuError> {
        let info = vk::QueryPoolCreateInfo::default().query_type(vk::QueryType::TIMESTAMP).query_count(max_scopes * 2);
        // SAFETY: valid create info; destroyed in Drop.
        let pool = unsafe { device.raw.create_query_pool(&info, None) }?;
        Ok(Self { pool, capacity: max_scopes, names: Vec::new(), device: device.clone() })
    }

    /// Resets the pool for a new frame; recorded at the start of the command buffer.
    pub fn reset(&mut self, cmd: vk::CommandBuffer) {
        self.names.clear();
        // SAFETY: outside any render pass; the pool belongs to this device.
        unsafe { self.device.raw.cmd_reset_query_pool(cmd, self.pool, 0, self.capacity * 2) };
    }

    /// Starts a scope; returns its index for `end`, or None when the pool is full.
    pub fn begin(&mut self, cmd: vk::CommandBuffer, name: &str) -> Option<u32> {
        let i = self.names.len() as u32;
        if i >= self.capacity {
            return None;
        }
        self.names.push(name.to_string());
        // SAFETY: query 2i was reset this frame and is written once.
        unsafe { self.device.raw.cmd_write_timestamp2(cmd, vk::PipelineStageFlags2::NONE, self.pool, 2 * i) };
        Some(i)
    }

    pub fn end(&mut self, cmd: vk::CommandBuffer, scope: Option<u32>) {
        if let Some(i) = scope {
            // SAFETY: as in `begin`.
            unsafe {
                self.device.raw.cmd_write_timestamp2(cmd, vk::PipelineStageFlags2::ALL_COMMANDS, self.pool, 2 * i + 1)
            };
        }
    }

    /// The mask of the valid timestamp bits and nanoseconds per tick.
    pub fn clock(&self) -> (u64, f64) {
        let bits = self.device.info.timestamp_valid_bits;
        (if bits >= 64 { u64::MAX } else { (1u64 << bits) - 1 }, self.device.info.timestamp_period_ns as f64)
    }

    /// Reads the scopes after the frame's fence has signalled. Scopes whose queries are not
    /// available are left out rather than reported as garbage.
    pub fn read(&self) -> Result<FrameScopes, GpuError> {
        let n = self.names.len();
        if n == 0 {
            return Ok(FrameScopes::default());
        }
        let mut data = vec![[0u64; 2]; 2 * n];
        // SAFETY: `data` has room for 2n (value, availability) pairs of u64.
        unsafe {
            self.device.raw.get_query_pool_results(
                self.pool,
                0,
                &mut data,
                vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WITH_AVAILABILITY,
            )
        }?;
        let bits = self.device.info.timestamp_valid_bits;
        let mask = if bits >= 64 { u64::MAX } else { (1u64 << bits) - 1 };
        let period = self.device.info.timestamp_period_ns as f64;
        let origin = data[0][0] & mask;
        let ns = |t: u64| ((t & mask).wrapping_sub(origin) & mask) as f64 * period;
        let mut out = Vec::with_capacity(n);
        for (i, name) in self.names.iter().enumerate() {
            let (b, e) = (data[2 * i], data[2 * i + 1]);
            if b[1] == 0 || e[1] == 0 {
                continue;
            }
            let (begin, end) = (ns(b[0]), ns(e[0]));
            out.push(GpuScope { name: name.clone(), begin_ns: begin as u64, end_ns: end.max(begin) as u64 });
        }
        Ok(FrameScopes { origin_ticks: origin, scopes: out })
    }
}

impl Drop for TimestampPool {
    fn drop(&mut self) {
        // SAFETY: the owning frame context waits for its fence before dropping.
        unsafe { self.device.raw.destroy_query_pool(self.pool, None) };
    }
}
