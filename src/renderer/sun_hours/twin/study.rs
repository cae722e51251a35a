//! The study: the sun sampled every `step` seconds over the interval, each receiver's
//! visibility asked at every sample in batches, and every pair of neighbouring samples whose
//! answers differ refined by bisection to `refine` seconds. Between two samples that agree the
//! receiver is taken to keep that answer (a shadow that comes and goes within one step is
//! missed: the step must be shorter than the briefest passage of a shadow, which is what
//! `daylit bench sun-hours` measures). A crossing refined to `refine` seconds is off by at
//! most half of it; without refinement the middle of the step is taken (off by up to half a
//! step).

use glam::{DVec3, Vec3};
use rayon::prelude::*;

use crate::renderer::sun_hours::twin::clock::SunClock;
use crate::renderer::sun_hours::twin::light::SampleLight;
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
    /// With irradiation: the direct sun's and the sky's energy, J/m².
    pub direct_j: f64,
    pub diffuse_j: f64,
}

impl Exposure {
    pub fn hours(&self) -> f64 {
        self.seconds / 3600.0
    }

    /// Direct and diffuse, kWh/m².
    pub fn irradiation_kwh(&self) -> f64 {
        (self.direct_j + self.diffuse_j) / 3.6e6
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

/// |a - reference| per entry in minutes, from seconds: median, 95th percentile and largest.
pub fn error_minutes(seconds: &[f64], reference: &[f64]) -> [f64; 3] {
    let mut e: Vec<f64> = seconds.iter().zip(reference).map(|(a, b)| (a - b).abs() / 60.0).collect();
    e.sort_by(f64::total_cmp);
    let at = |q: f64| e.get(((e.len().max(1) - 1) as f64 * q).round() as usize).copied().unwrap_or(0.0);
    [at(0.5), at(0.95), e.last().copied().unwrap_or(0.0)]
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
    /// With irradiation: the direct irradiance on the receiver at `t0` and `t1`, W/m².
    direct: [f64; 2],
}

/// What irradiation needs: the light per sample and each receiver's normal.
pub struct Irradiation<'a> {
    pub light: &'a (dyn Fn(f64) -> SampleLight + Sync),
    /// Scene space, per receiver.
    pub normals: Vec<Vec3>,
    /// The same in the sky's east-north-up frame.
    pub normals_enu: Vec<DVec3>,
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
    run_with(interval, clock, vis, None, progress)
}

/// As `run`, with irradiation when asked: the direct irradiance integrated over the time each
/// receiver sees the sun (linear between samples, cut at the refined crossings) and the sky's
/// by the trapezoid rule.
pub fn run_with<V: SunVisibility>(
    interval: &Interval,
    clock: &SunClock,
    vis: &mut V,
    irradiation: Option<&Irradiation>,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<(Vec<Exposure>, StudyStats), V::Error> {
    let n = vis.receiver_count();
    let samples = interval.samples();
    let mut stats = StudyStats { samples, ..Default::default() };
    let mut exposure = vec![Exposure::default(); n];
    let mut flips: Vec<Flip> = Vec::new();
    // The previous sample's answers, a bit per receiver, and with irradiation its direct and
    // diffuse irradiance per receiver.
    let mut previous: Option<(f64, Vec<bool>)> = None;
    let mut previous_light: Vec<[f64; 2]> = Vec::new();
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
        let lights: Option<Vec<SampleLight>> = irradiation.map(|i| times.par_iter().map(|&t| (i.light)(t)).collect());
        // Per receiver and sample: the direct irradiance on it (facing or not) and the sky's.
        let light_at = |r: usize, s: usize| -> [f64; 2] {
            match (irradiation, &lights) {
                (Some(i), Some(l)) => {
                    let cos = (i.normals[r].dot(suns[s].dir()) as f64).max(0.0);
                    [l[s].direct_normal * cos, l[s].diffuse(i.normals_enu[r])]
                }
                _ => [0.0; 2],
            }
        };
        let found: Vec<(Vec<Flip>, [f64; 2])> = exposure
            .par_iter_mut()
            .enumerate()
            .map(|(r, e)| {
                let mut out = Vec::new();
                let mut last =
                    previous.as_ref().map(|(t, v)| (*t, v[r], previous_light.get(r).copied().unwrap_or_default()));
                for (s, &t) in times.iter().enumerate() {
                    let v = bit(r, s);
                    let light = light_at(r, s);
                    if let Some((t_prev, v_prev, light_prev)) = last {
                        e.diffuse_j += 0.5 * (light_prev[1] + light[1]) * (t - t_prev);
                        if v_prev && v {
                            e.add(t_prev, t);
                            e.direct_j += 0.5 * (light_prev[0] + light[0]) * (t - t_prev);
                        } else if v_prev != v {
                            out.push(Flip {
                                receiver: r as u32,
                                t0: t_prev,
                                t1: t,
                                lo: t_prev,
                                hi: t,
                                before: v_prev,
                                direct: [light_prev[0], light[0]],
                            });
                        }
                    }
                    last = Some((t, v, light));
                }
                (out, last.map_or([0.0; 2], |l| l.2))
            })
            .collect();
        previous_light = found.iter().map(|f| f.1).collect();
        flips.extend(found.into_iter().flat_map(|f| f.0));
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
            let (a, b) = if f.before { (f.t0, crossing) } else { (crossing, f.t1) };
            e.add(a, b);
            // The direct irradiance runs linearly across the step; its visible part is cut out.
            let at = |t: f64| f.direct[0] + (f.direct[1] - f.direct[0]) * (t - f.t0) / (f.t1 - f.t0).max(1e-9);
            e.direct_j += 0.5 * (at(a) + at(b)) * (b - a);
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn error_minutes_are_the_median_p95_and_worst_of_the_differences() {
        let reference = vec![0.0; 21];
        let seconds: Vec<f64> = (0..21).map(|i| 60.0 * i as f64).collect();
        assert_eq!(error_minutes(&seconds, &reference), [10.0, 19.0, 20.0]);
        assert_eq!(error_minutes(&[], &[]), [0.0; 3]);
    }
}
