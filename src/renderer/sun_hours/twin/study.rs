//! The study: the sun sampled every `step` seconds over the interval, each receiver's
//! visibility asked at every sample in batches, and every pair of neighbouring samples whose
//! answers differ refined by bisection to `refine` seconds. Between two samples that agree the
//! receiver is taken to keep that answer (a shadow that comes and goes within one step is
//! missed: the step must be shorter than the briefest passage of a shadow, which is what
//! `daylit bench sun-hours` measures). A crossing refined to `refine` seconds is off by at
//! most half of it; without refinement the middle of the step is taken (off by up to half a
//! step).

use rayon::prelude::*;

use crate::renderer::sun_hours::twin::clock::SunClock;
use crate::renderer::sun_hours::twin::{SunQuery, SunSample, SunVisibility};

/// The interval in Unix seconds, its step and the refinement, seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    pub from_s: f64,
    pub to_s: f64,
    pub step_s: f64,
    /// 0: no refinement.
    pub refine_s: f64,
}

impl Interval {
    /// Samples, both ends included (the last step may be shorter).
    pub fn samples(&self) -> usize {
        ((self.to_s - self.from_s) / self.step_s).ceil().max(0.0) as usize + 1
    }

    pub fn at(&self, k: usize) -> f64 {
        (self.from_s + k as f64 * self.step_s).min(self.to_s)
    }
}

/// What one receiver got: seconds of sun, and the first and last instants it saw the sun.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Exposure {
    pub seconds: f64,
    pub first_s: Option<f64>,
    pub last_s: Option<f64>,
    /// Flips of visibility found between samples (each refined to `refine_s`, so the
    /// seconds are exact to `crossings x refine_s / 2`).
    pub crossings: u32,
}

impl Exposure {
    pub fn hours(&self) -> f64 {
        self.seconds / 3600.0
    }

    /// The receiver saw the sun from `a` to `b`.
    fn add(&mut self, a: f64, b: f64) {
        if b > a {
            self.seconds += b - a;
            self.first_s = Some(self.first_s.map_or(a, |f| f.min(a)));
            self.last_s = Some(self.last_s.map_or(b, |l| l.max(b)));
        }
    }
}

/// How much work the study did.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StudyStats {
    pub samples: usize,
    /// Samples with the sun's centre above the horizon (the others are answered without a ray).
    pub above_horizon: usize,
    /// Pairs of samples whose answers differ, per receiver, summed.
    pub flips: usize,
    /// Bisection steps, summed over the flips.
    pub refinement_queries: usize,
    /// Receiver-sample answers asked of the visibility.
    pub grid_answers: usize,
    pub grid_seconds: f64,
    pub refine_seconds: f64,
}

/// A flip between two samples: the receiver's answer at `t0` and the bracket still open.
#[derive(Debug, Clone, Copy)]
struct Flip {
    receiver: u32,
    t0: f64,
    t1: f64,
    lo: f64,
    hi: f64,
    /// The answer at `t0` (and at `lo`).
    before: bool,
}

/// Suns per batch: bits for every receiver and sun of a batch stay within 2^27 (16 MiB).
fn batch_size(receivers: usize) -> usize {
    ((1usize << 27) / receivers.max(1)).clamp(32, 1024) / 32 * 32
}

/// Most flips refined at once (each query 32 bytes).
const FLIPS_PER_ROUND: usize = 1 << 20;

/// Runs the study over every receiver `vis` knows. `progress(done, total)` is called after
/// each batch of samples and each round of bisection (total: samples plus flips).
pub fn run<V: SunVisibility>(
    interval: &Interval,
    clock: &SunClock,
    vis: &mut V,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<(Vec<Exposure>, StudyStats), V::Error> {
    let n = vis.receiver_count();
    let samples = interval.samples();
    let mut stats = StudyStats { samples, ..Default::default() };
    let mut exposure = vec![Exposure::default(); n];
    let mut flips: Vec<Flip> = Vec::new();
    // The previous sample's answers, a bit per receiver.
    let mut previous: Option<(f64, Vec<bool>)> = None;
    let batch = batch_size(n);
    let started = std::time::Instant::now();
    let mut k = 0;
    while k < samples {
        let count = batch.min(samples - k);
        let times: Vec<f64> = (k..k + count).map(|i| interval.at(i)).collect();
        let suns: Vec<SunSample> = times.par_iter().map(|&t| clock.sample(t)).collect();
        let above = suns.iter().filter(|s| s.above()).count();
        stats.above_horizon += above;
        let words = count.div_ceil(32);
        // A batch with the sun below the horizon throughout is dark without asking.
        let bits = if above == 0 {
            vec![0u32; n * words]
        } else {
            stats.grid_answers += n * count;
            vis.grid(&suns)?
        };
        let bit = |r: usize, s: usize| bits[r * words + s / 32] >> (s % 32) & 1 == 1;
        let found: Vec<Flip> = exposure
            .par_iter_mut()
            .enumerate()
            .flat_map_iter(|(r, e)| {
                let mut out = Vec::new();
                let mut last = previous.as_ref().map(|(t, v)| (*t, v[r]));
                for (s, &t) in times.iter().enumerate() {
                    let v = bit(r, s);
                    if let Some((t_prev, v_prev)) = last {
                        if v_prev && v {
                            e.add(t_prev, t);
                        } else if v_prev != v {
                            out.push(Flip { receiver: r as u32, t0: t_prev, t1: t, lo: t_prev, hi: t, before: v_prev });
                        }
                    }
                    last = Some((t, v));
                }
                out
            })
            .collect();
        flips.extend(found);
        previous = Some((times[count - 1], (0..n).map(|r| bit(r, count - 1)).collect()));
        k += count;
        progress(k as u64, (samples + flips.len()) as u64);
    }
    stats.grid_seconds = started.elapsed().as_secs_f64();
    stats.flips = flips.len();
    let started = std::time::Instant::now();
    let total = (samples + flips.len()) as u64;
    let mut done = samples as u64;
    for round in flips.chunks_mut(FLIPS_PER_ROUND) {
        if interval.refine_s > 0.0 {
            stats.refinement_queries += bisect(round, interval.refine_s, clock, vis)?;
        }
        for f in round.iter() {
            let crossing = 0.5 * (f.lo + f.hi);
            let e = &mut exposure[f.receiver as usize];
            e.crossings += 1;
            if f.before {
                e.add(f.t0, crossing);
            } else {
                e.add(crossing, f.t1);
            }
        }
        done += round.len() as u64;
        progress(done, total);
    }
    stats.refine_seconds = started.elapsed().as_secs_f64();
    Ok((exposure, stats))
}

/// Narrows every flip's bracket to `refine_s`, all flips one level at a time (each level one
/// batch of queries). Returns the queries asked.
fn bisect<V: SunVisibility>(
    flips: &mut [Flip],
    refine_s: f64,
    clock: &SunClock,
    vis: &mut V,
) -> Result<usize, V::Error> {
    let mut asked = 0;
    loop {
        let open: Vec<usize> = (0..flips.len()).filter(|&i| flips[i].hi - flips[i].lo > refine_s).collect();
        if open.is_empty() {
            return Ok(asked);
        }
        let queries: Vec<SunQuery> = open
            .par_iter()
            .map(|&i| {
                let f = &flips[i];
                SunQuery { sun: clock.sample(0.5 * (f.lo + f.hi)), receiver: [f.receiver, 0, 0, 0] }
            })
            .collect();
        let answers = vis.queries(&queries)?;
        asked += queries.len();
        for (&i, &a) in open.iter().zip(&answers) {
            let f = &mut flips[i];
            let mid = 0.5 * (f.lo + f.hi);
            if (a == 1) == f.before {
                f.lo = mid;
            } else {
                f.hi = mid;
            }
        }
    }
}
