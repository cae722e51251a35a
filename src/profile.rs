//! Timing records: CPU spans around frame building, recording, submission and readback, and GPU
//! timestamp scopes around every pass, on one time base so a trace shows them side by side;
//! per pass, the pipeline statistics the device counted and the memory the graph declared.

use std::collections::BTreeMap;
use std::time::Instant;

/// One scheduled pass's memory in bytes, from its graph's declarations (`graph::memory`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct PassMemory {
    /// Resources the pass reads (a read-write access counts here and in `written`).
    pub read: u64,
    pub written: u64,
    /// Transient resources whose lifetime (first to last scheduled use) spans this pass: what
    /// an allocator that aliases transients would need at this point of the frame.
    pub transient_alive: u64,
    /// Imported (persistent) buffers the frame uses: alive for the whole frame.
    pub persistent: u64,
}

/// The frame's memory, from its compiled graph.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct FrameMemory {
    /// Per scheduled pass, in schedule order.
    pub passes: Vec<(String, PassMemory)>,
    /// Every transient resource the frame uses (what the executor allocates: it keeps a
    /// resource per name and does not alias).
    pub transient_total: u64,
    pub persistent_total: u64,
    /// The largest transient-alive plus persistent memory over the passes, and where.
    pub peak: u64,
    pub peak_pass: Option<String>,
}

impl FrameMemory {
    /// One line: the transient memory as allocated, what is alive at the peak and where, and the
    /// persistent memory.
    pub fn summary(&self) -> String {
        format!(
            "{} transient (as allocated; {} alive at the peak, during {}), {} persistent",
            human_bytes(self.transient_total),
            human_bytes(self.peak.saturating_sub(self.persistent_total)),
            self.peak_pass.as_deref().unwrap_or("-"),
            human_bytes(self.persistent_total)
        )
    }

    pub fn pass(&self, name: &str) -> Option<&PassMemory> {
        self.passes.iter().find(|(n, _)| n == name).map(|(_, m)| m)
    }
}

/// What the device counted during one pass (`VK_QUERY_TYPE_PIPELINE_STATISTICS`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct PipelineStatistics {
    pub input_vertices: u64,
    pub input_primitives: u64,
    pub vertex_invocations: u64,
    /// Primitives that reached the clipper, and those it passed on.
    pub clipping_invocations: u64,
    pub clipping_primitives: u64,
    pub fragment_invocations: u64,
    pub compute_invocations: u64,
}

impl PipelineStatistics {
    /// The counters by name, in a fixed order (table columns, CSV columns, trace counters).
    pub fn named(&self) -> [(&'static str, u64); 7] {
        [
            ("input_vertices", self.input_vertices),
            ("input_primitives", self.input_primitives),
            ("vertex_invocations", self.vertex_invocations),
            ("clipping_invocations", self.clipping_invocations),
            ("clipping_primitives", self.clipping_primitives),
            ("fragment_invocations", self.fragment_invocations),
            ("compute_invocations", self.compute_invocations),
        ]
    }
}

/// One pass's statistics in one frame.
#[derive(Debug, Clone, serde::Serialize)]
pub struct PassStatistics {
    pub frame: u32,
    pub name: String,
    pub stats: PipelineStatistics,
}

/// How GPU spans were placed on the host's time line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum GpuClock {
    /// Device and host clocks read together at each submission (`VK_EXT_calibrated_timestamps`):
    /// a GPU span sits where the device ran it, to within the calibration's deviation.
    Calibrated,
    /// Without calibration: the frame's first timestamp taken as the submission's host time (the
    /// passes keep their durations and gaps, but the frame may sit early by the queue's latency).
    Submission,
}
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, serde::Serialize)]
pub enum Track {
    Cpu,
    Gpu,
}

#[derive(Debug, Clone, serde::Serialize)]
pub struct Span {
    pub name: String,
    pub track: Track,
    /// Nanoseconds since the profiler's epoch.
    pub start_ns: u64,
    pub duration_ns: u64,
    pub frame: u32,
}

/// Collects spans over several frames.
#[derive(Debug)]
pub struct Profiler {
    epoch: Instant,
    /// The epoch on the host's monotonic clock (what calibrated device timestamps map to).
    epoch_monotonic_ns: u64,
    pub spans: Vec<Span>,
    pub frame: u32,
    /// Per pass, the frames that reused its earlier output instead of running it.
    pub reused: BTreeMap<String, u32>,
    /// Per pass and frame, what the device counted (empty where it cannot count).
    pub statistics: Vec<PassStatistics>,
    /// Per frame that ran, the memory its graph declared per pass.
    pub memory: BTreeMap<u32, FrameMemory>,
    /// How the GPU spans were placed on the host's time line (None: no GPU frame ran).
    pub gpu_clock: Option<GpuClock>,
}

impl Default for Profiler {
    fn default() -> Self {
        let epoch = Instant::now();
        Self {
            epoch,
            epoch_monotonic_ns: monotonic_ns().saturating_sub(epoch.elapsed().as_nanos() as u64),
            spans: Vec::new(),
            frame: 0,
            reused: BTreeMap::new(),
            statistics: Vec::new(),
            memory: BTreeMap::new(),
            gpu_clock: None,
        }
    }
}

/// The host's monotonic clock in ns (`CLOCK_MONOTONIC`, the clock Rust's `Instant` reads on
/// Linux and the one Vulkan calibrates against).
fn monotonic_ns() -> u64 {
    let mut t = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `t` is a valid timespec to write into.
    if unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut t) } != 0 {
        return 0;
    }
    t.tv_sec as u64 * 1_000_000_000 + t.tv_nsec as u64
}

/// The CPU time the calling thread has used, in ms (`CLOCK_THREAD_CPUTIME_ID`): what a call
/// cost the host, apart from the time it spent waiting.
pub fn thread_cpu_ms() -> f64 {
    let mut t = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `t` is a valid timespec to write into.
    if unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) } != 0 {
        return 0.0;
    }
    t.tv_sec as f64 * 1e3 + t.tv_nsec as f64 * 1e-6
}

impl Profiler {
    pub fn now_ns(&self) -> u64 {
        self.epoch.elapsed().as_nanos() as u64
    }

    /// A host monotonic-clock time in this profiler's time base.
    pub fn from_monotonic_ns(&self, t: u64) -> u64 {
        t.saturating_sub(self.epoch_monotonic_ns)
    }

    /// Records what the device counted during `pass` in the current frame.
    pub fn statistics(&mut self, pass: &str, stats: PipelineStatistics) {
        self.statistics.push(PassStatistics { frame: self.frame, name: pass.to_string(), stats });
    }

    /// Per pass: the median of each counter over the frames that ran it.
    pub fn median_statistics(&self) -> BTreeMap<String, PipelineStatistics> {
        let mut per_pass: BTreeMap<String, Vec<PipelineStatistics>> = BTreeMap::new();
        for s in &self.statistics {
            per_pass.entry(s.name.clone()).or_default().push(s.stats);
        }
        per_pass
            .into_iter()
            .map(|(name, v)| {
                let median = |f: fn(&PipelineStatistics) -> u64| {
                    let mut c: Vec<u64> = v.iter().map(f).collect();
                    c.sort_unstable();
                    c[c.len() / 2]
                };
                let stats = PipelineStatistics {
                    input_vertices: median(|s| s.input_vertices),
                    input_primitives: median(|s| s.input_primitives),
                    vertex_invocations: median(|s| s.vertex_invocations),
                    clipping_invocations: median(|s| s.clipping_invocations),
                    clipping_primitives: median(|s| s.clipping_primitives),
                    fragment_invocations: median(|s| s.fragment_invocations),
                    compute_invocations: median(|s| s.compute_invocations),
                };
                (name, stats)
            })
            .collect()
    }

    /// The memory of the last frame that ran, if any.
    pub fn last_memory(&self) -> Option<&FrameMemory> {
        self.memory.values().next_back()
    }

    /// Times `f` as a CPU span.
    pub fn cpu<T>(&mut self, name: &str, f: impl FnOnce(&mut Self) -> T) -> T {
        let start = self.now_ns();
        let out = f(self);
        let end = self.now_ns();
        self.record(name, Track::Cpu, start, end - start);
        out
    }

    /// A frame reused `pass`'s earlier output.
    pub fn reused(&mut self, pass: &str) {
        *self.reused.entry(pass.to_string()).or_default() += 1;
    }

    pub fn record(&mut self, name: &str, track: Track, start_ns: u64, duration_ns: u64) {
        self.spans.push(Span { name: name.to_string(), track, start_ns, duration_ns, frame: self.frame });
    }

    /// Per frame, in frame order: the summed GPU time in ms of the spans named (a set of
    /// passes, as the benches time them).
    pub fn gpu_ms_per_frame(&self, names: &[String]) -> Vec<f64> {
        self.gpu_ms_per_frame_where(|n| names.iter().any(|m| m == n))
    }

    /// As `gpu_ms_per_frame`, for the passes whose names `keep` selects.
    pub fn gpu_ms_per_frame_where(&self, keep: impl Fn(&str) -> bool) -> Vec<f64> {
        let mut per_frame: BTreeMap<u32, f64> = BTreeMap::new();
        for s in self.spans.iter().filter(|s| s.track == Track::Gpu && keep(&s.name)) {
            *per_frame.entry(s.frame).or_default() += s.duration_ns as f64 * 1e-6;
        }
        per_frame.into_values().collect()
    }

    /// Per (track, name): durations in ms over all frames.
    pub fn durations_ms(&self) -> BTreeMap<(Track, String), Vec<f64>> {
        let mut out: BTreeMap<(Track, String), Vec<f64>> = BTreeMap::new();
        for s in &self.spans {
            out.entry((s.track, s.name.clone())).or_default().push(s.duration_ns as f64 * 1e-6);
        }
        out
    }

    /// Chrome trace-event JSON (opens in Perfetto and chrome://tracing): the host's spans in
    /// one process, the GPU queue's passes in another (its own track), both on the profiler's
    /// time base; per GPU pass, counters of the invocations the device counted and the memory
    /// the graph declared alive.
    pub fn chrome_trace(&self) -> serde_json::Value {
        const HOST: u32 = 1;
        const GPU: u32 = 2;
        let meta = |ph_name: &str, pid: u32, tid: u32, name: &str| serde_json::json!({"name": ph_name, "ph": "M", "pid": pid, "tid": tid, "args": {"name": name}});
        let mut events = vec![
            meta("process_name", HOST, 1, "daylit (host)"),
            meta("thread_name", HOST, 1, "CPU"),
            meta("process_name", GPU, 1, "GPU"),
            meta("thread_name", GPU, 1, "queue (graphics + compute)"),
            serde_json::json!({"name": "process_sort_index", "ph": "M", "pid": GPU, "args": {"sort_index": 2}}),
        ];
        let us = |ns: u64| ns as f64 / 1000.0;
        let stats: BTreeMap<(u32, &str), &PipelineStatistics> =
            self.statistics.iter().map(|s| ((s.frame, s.name.as_str()), &s.stats)).collect();
        for s in &self.spans {
            let pid = match s.track {
                Track::Cpu => HOST,
                Track::Gpu => GPU,
            };
            events.push(serde_json::json!({
                "name": s.name,
                "cat": match s.track { Track::Cpu => "cpu", Track::Gpu => "gpu" },
                "ph": "X",
                "pid": pid,
                "tid": 1,
                "ts": us(s.start_ns),
                "dur": us(s.duration_ns),
                "args": {"frame": s.frame},
            }));
            if s.track != Track::Gpu {
                continue;
            }
            let (start, end) = (us(s.start_ns), us(s.start_ns + s.duration_ns));
            if let Some(st) = stats.get(&(s.frame, s.name.as_str())) {
                let counts = |v: u64, f: u64, c: u64| serde_json::json!({"vertex": v, "fragment": f, "compute": c});
                let during = counts(st.vertex_invocations, st.fragment_invocations, st.compute_invocations);
                events.push(
                    serde_json::json!({"name": "invocations", "ph": "C", "pid": GPU, "ts": start, "args": during}),
                );
                events.push(serde_json::json!({"name": "invocations", "ph": "C", "pid": GPU, "ts": end, "args": counts(0, 0, 0)}));
            }
            if let Some(m) = self.memory.get(&s.frame).and_then(|m| m.pass(&s.name)) {
                let mib = |b: u64| b as f64 / (1024.0 * 1024.0);
                let args = serde_json::json!({
                    "transient alive": mib(m.transient_alive),
                    "persistent": mib(m.persistent),
                });
                events.push(
                    serde_json::json!({"name": "memory (MiB)", "ph": "C", "pid": GPU, "ts": start, "args": args}),
                );
                let touched = serde_json::json!({"read": mib(m.read), "written": mib(m.written)});
                events.push(serde_json::json!({"name": "declared traffic (MiB)", "ph": "C", "pid": GPU, "ts": start, "args": touched}));
                let none = serde_json::json!({"read": 0.0, "written": 0.0});
                events.push(serde_json::json!({"name": "declared traffic (MiB)", "ph": "C", "pid": GPU, "ts": end, "args": none}));
            }
        }
        serde_json::json!({
            "traceEvents": events,
            "displayTimeUnit": "ms",
            "otherData": {"gpu_clock": self.gpu_clock},
        })
    }
}

/// Min, median and max of a sample, in its unit.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct Summary {
    pub min: f64,
    pub median: f64,
    pub max: f64,
    pub count: usize,
}

pub fn summarise(values: &[f64]) -> Summary {
    let mut v: Vec<f64> = values.to_vec();
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    let median = if n == 0 {
        0.0
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    };
    Summary { min: v.first().copied().unwrap_or(0.0), median, max: v.last().copied().unwrap_or(0.0), count: n }
}

/// Bytes as a short human figure (KiB, MiB, GiB).
pub fn human_bytes(b: u64) -> String {
    let b = b as f64;
    if b >= 1024.0 * 1024.0 * 1024.0 {
        format!("{:.2} GiB", b / (1024.0 * 1024.0 * 1024.0))
    } else if b >= 1024.0 * 1024.0 {
        format!("{:.1} MiB", b / (1024.0 * 1024.0))
    } else if b >= 1024.0 {
        format!("{:.1} KiB", b / 1024.0)
    } else {
        format!("{b:.0} B")
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn median_of_even_count_is_mean_of_middle_pair() {
        let s = crate::profile::summarise(&[4.0, 1.0, 3.0, 2.0]);
        assert_eq!((s.min, s.median, s.max), (1.0, 2.5, 4.0));
    }
}
