//! Pipeline statistics queries (`VK_QUERY_TYPE_PIPELINE_STATISTICS`): one query per pass in a
//! pool per frame in flight, where the device has `pipelineStatisticsQuery`. A query spans the
//! whole pass, barriers included, like its timestamp scope.

use std::sync::Arc;

use ash::vk;

use crate::gpu::device::Device;
use crate::gpu::GpuError;
use crate::profile::PipelineStatistics;

/// The counters asked for, in the order the device writes them (ascending bit order).
const COUNTERS: [vk::QueryPipelineStatisticFlags; 7] = [
    vk::QueryPipelineStatisticFlags::INPUT_ASSEMBLY_VERTICES,
    vk::QueryPipelineStatisticFlags::INPUT_ASSEMBLY_PRIMITIVES,
    vk::QueryPipelineStatisticFlags::VERTEX_SHADER_INVOCATIONS,
    vk::QueryPipelineStatisticFlags::CLIPPING_INVOCATIONS,
    vk::QueryPipelineStatisticFlags::CLIPPING_PRIMITIVES,
    vk::QueryPipelineStatisticFlags::FRAGMENT_SHADER_INVOCATIONS,
    vk::QueryPipelineStatisticFlags::COMPUTE_SHADER_INVOCATIONS,
];

pub struct StatisticsPool {
    pool: vk::QueryPool,
    capacity: u32,
    names: Vec<String>,
    device: Arc<Device>,
}

impl StatisticsPool {
    /// None where the device cannot count (no `pipelineStatisticsQuery`).
    pub fn new(device: &Arc<Device>, max_passes: u32) -> Result<Option<Self>, GpuError> {
        if !device.info.profiling.pipeline_statistics {
            return Ok(None);
        }
        let flags = COUNTERS.iter().fold(vk::QueryPipelineStatisticFlags::empty(), |a, &b| a | b);
        let info = vk::QueryPoolCreateInfo::default()
            .query_type(vk::QueryType::PIPELINE_STATISTICS)
            .query_count(max_passes)
            .pipeline_statistics(flags);
        // SAFETY: valid create info (the feature was enabled on this device); destroyed in Drop.
        let pool = unsafe { device.raw.create_query_pool(&info, None) }?;
        Ok(Some(Self { pool, capacity: max_passes, names: Vec::new(), device: device.clone() }))
    }

    /// Resets the pool for a new frame; recorded at the start of the command buffer.
    pub fn reset(&mut self, cmd: vk::CommandBuffer) {
        self.names.clear();
        // SAFETY: outside any render pass; the pool belongs to this device.
        unsafe { self.device.raw.cmd_reset_query_pool(cmd, self.pool, 0, self.capacity) };
    }

    /// Starts counting for a pass (outside any render pass: a pass begins and ends its own);
    /// returns its index for `end`, or None when the pool is full.
    pub fn begin(&mut self, cmd: vk::CommandBuffer, name: &str) -> Option<u32> {
        let i = self.names.len() as u32;
        if i >= self.capacity {
            return None;
        }
        self.names.push(name.to_string());
        // SAFETY: query i was reset this frame and is used once.
        unsafe { self.device.raw.cmd_begin_query(cmd, self.pool, i, vk::QueryControlFlags::empty()) };
        Some(i)
    }

    pub fn end(&mut self, cmd: vk::CommandBuffer, query: Option<u32>) {
        if let Some(i) = query {
            // SAFETY: begun in `begin` on this command buffer, outside a render pass.
            unsafe { self.device.raw.cmd_end_query(cmd, self.pool, i) };
        }
    }

    /// The counts per pass after the frame's fence has signalled; queries not available are
    /// left out.
    pub fn read(&self) -> Result<Vec<(String, PipelineStatistics)>, GpuError> {
        let n = self.names.len();
        if n == 0 {
            return Ok(Vec::new());
        }
        // Per query: the counters, then the availability word.
        let mut data = vec![[0u64; COUNTERS.len() + 1]; n];
        // SAFETY: `data` has room for n results of (counters + availability) u64 each.
        unsafe {
            self.device.raw.get_query_pool_results(
                self.pool,
                0,
                &mut data,
                vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WITH_AVAILABILITY,
            )
        }?;
        Ok(self
            .names
            .iter()
            .zip(&data)
            .filter(|(_, d)| d[COUNTERS.len()] != 0)
            .map(|(name, d)| {
                let stats = PipelineStatistics {
                    input_vertices: d[0],
                    input_primitives: d[1],
                    vertex_invocations: d[2],
                    clipping_invocations: d[3],
                    clipping_primitives: d[4],
                    fragment_invocations: d[5],
                    compute_invocations: d[6],
                };
                (name.clone(), stats)
            })
            .collect())
    }
}

impl Drop for StatisticsPool {
    fn drop(&mut self) {
        // SAFETY: the owning frame context waits for its fence before dropping.
        unsafe { self.device.raw.destroy_query_pool(self.pool, None) };
    }
}
