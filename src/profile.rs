//! Timing records: CPU spans around frame building, recording, submission and readback, and GPU
//! timestamp scopes around every pass, on one time base so a trace shows them side by side.

use std::collections::BTreeMap;
use std::time::Instant;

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
    pub spans: Vec<Span>,
    pub frame: u32,
    /// Per pass, the frames that reused its earlier output instead of running it.
    pub reused: BTreeMap<String, u32>,
}

impl Default for Profiler {
    fn default() -> Self {
        Self { epoch: Instant::now(), spans: Vec::new(), frame: 0, reused: BTreeMap::new() }
    }
}

impl Profiler {
    pub fn now_ns(&self) -> u64 {
        self.epoch.elapsed().as_nanos() as u64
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

    /// Chrome trace-event JSON (opens in Perfetto and chrome://tracing): one process, a CPU
    /// thread and a GPU thread.
    pub fn chrome_trace(&self) -> serde_json::Value {
        let mut events = vec![
            serde_json::json!({"name": "thread_name", "ph": "M", "pid": 1, "tid": 1, "args": {"name": "CPU"}}),
            serde_json::json!({"name": "thread_name", "ph": "M", "pid": 1, "tid": 2, "args": {"name": "GPU queue"}}),
        ];
        for s in &self.spans {
            events.push(serde_json::json!({
                "name": s.name,
                "cat": match s.track { Track::Cpu => "cpu", Track::Gpu => "gpu" },
                "ph": "X",
                "pid": 1,
                "tid": match s.track { Track::Cpu => 1, Track::Gpu => 2 },
                "ts": s.start_ns as f64 / 1000.0,
                "dur": s.duration_ns as f64 / 1000.0,
                "args": {"frame": s.frame},
            }));
        }
        serde_json::json!({"traceEvents": events, "displayTimeUnit": "ms"})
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

#[cfg(test)]
mod tests {
    #[test]
    fn median_of_even_count_is_mean_of_middle_pair() {
        let s = crate::profile::summarise(&[4.0, 1.0, 3.0, 2.0]);
        assert_eq!((s.min, s.median, s.max), (1.0, 2.5, 4.0));
    }
}
