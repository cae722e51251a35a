//! Telling a regression from noise: two benchmark runs compared span by span (a GPU pass, a CPU
//! stage) from every frame's time, not from one summary each.
//!
//! On a shared machine two runs of one binary differ as a whole: measured on lavapipe on 2
//! cores, the median of a pass moved by up to ±25% from run to run, and all passes of a run
//! moved together. No resampling of frames within a run can see that, so the comparison first
//! takes out the shift common to a track: the median over its spans of their ratios of medians
//! (new over base), robust to a few spans that really changed. Each span is then judged by its
//! ratio relative to that common factor. Its confidence interval is a percentile bootstrap that
//! resamples every span's frames in both runs and recomputes the common factor in each
//! replicate. The intervals are Bonferroni-widened over the spans compared, so the stated
//! confidence holds for the whole table at once. The verdict is "slower" or "faster" only when
//! the whole interval lies beyond a smallest effect worth reporting: what is left of the
//! run-to-run noise once the common shift is out (up to about ±15% there).
//!
//! The common factor is reported beside the table: a change common to every span cannot be
//! told from the machine's noise with one run per side. `absolute` compares raw ratios, for
//! quiet machines. Plain data, no device: `daylit bench --compare` reads the samples CSVs the
//! benches write.

use std::collections::BTreeMap;

use crate::rng::SplitMix64;

/// A span as benches name it: backend (gpu, cpu), track (gpu, cpu) and span name.
pub type SpanKey = (String, String, String);

/// Per span, the time of every frame in ms.
pub type Samples = BTreeMap<SpanKey, Vec<f64>>;

/// The span `daylit bench` adds for each frame's GPU passes together: a sum, not a pass, so it
/// is judged but leaves the common factor alone.
pub const FRAME_TOTAL: &str = "gpu frame (all passes)";

/// Fewer spans than this in a track: its common factor is not estimated (taken as 1).
const MIN_SPANS_FOR_FACTOR: usize = 4;

/// The columns of a samples file, as `daylit bench` writes it.
pub const SAMPLES_HEADER: &str = "backend,track,span,frame,ms";

#[derive(Debug, thiserror::Error)]
pub enum SamplesError {
    #[error("{file}: not a samples file (its first line is not `{SAMPLES_HEADER}`)")]
    Header { file: String },
    #[error("{file}, line {line}: {what}")]
    Line { file: String, line: usize, what: String },
}

crate::message_of!(SamplesError);

/// Reads a samples CSV (`SAMPLES_HEADER`); `file` names it in errors.
pub fn parse_samples(text: &str, file: &str) -> Result<Samples, SamplesError> {
    let mut lines = text.lines();
    if lines.next().map(str::trim) != Some(SAMPLES_HEADER) {
        return Err(SamplesError::Header { file: file.to_string() });
    }
    let mut out = Samples::new();
    for (i, line) in lines.enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let at = |what: String| SamplesError::Line { file: file.to_string(), line: i + 2, what };
        // The span name is the only field that may hold a comma: split the fixed fields off
        // both ends.
        let mut head = line.splitn(3, ',');
        let (Some(backend), Some(track), Some(rest)) = (head.next(), head.next(), head.next()) else {
            return Err(at("expected 5 comma-separated fields".into()));
        };
        let mut tail = rest.rsplitn(3, ',');
        let (Some(ms), Some(_frame), Some(span)) = (tail.next(), tail.next(), tail.next()) else {
            return Err(at("expected 5 comma-separated fields".into()));
        };
        let ms: f64 = ms.trim().parse().map_err(|_| at(format!("time `{ms}` is not a number")))?;
        if !ms.is_finite() || ms < 0.0 {
            return Err(at(format!("time {ms} ms is not a finite, non-negative number")));
        }
        out.entry((backend.to_string(), track.to_string(), span.to_string())).or_default().push(ms);
    }
    Ok(out)
}

/// Writes samples as CSV (`SAMPLES_HEADER`), frames numbered per span in their order.
pub fn samples_csv(samples: &Samples) -> String {
    let mut out = format!("{SAMPLES_HEADER}\n");
    for ((backend, track, span), values) in samples {
        for (frame, ms) in values.iter().enumerate() {
            out.push_str(&format!("{backend},{track},{span},{frame},{ms:.6}\n"));
        }
    }
    out
}

#[derive(Debug, Clone, Copy)]
pub struct CompareSettings {
    /// For the whole table (Bonferroni over the spans compared).
    pub confidence: f64,
    /// The smallest relative change reported: a ratio within [1/(1+f), 1+f] is no change.
    pub min_effect: f64,
    pub resamples: usize,
    /// Spans with fewer frames than this on either side are listed, not judged.
    pub min_samples: usize,
    pub seed: u64,
    /// Raw ratios, without taking out the shift common to a track.
    pub absolute: bool,
}

impl Default for CompareSettings {
    fn default() -> Self {
        Self { confidence: 0.95, min_effect: 0.15, resamples: 10_000, min_samples: 5, seed: 1, absolute: false }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    Faster,
    Slower,
    NoChange,
    /// Too few frames on one side to judge.
    TooFewSamples,
}

impl Verdict {
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Faster => "faster",
            Verdict::Slower => "slower",
            Verdict::NoChange => "no change",
            Verdict::TooFewSamples => "too few samples",
        }
    }
}

#[derive(Debug, Clone, serde::Serialize)]
pub struct SpanComparison {
    pub backend: String,
    pub track: String,
    pub span: String,
    pub base_median_ms: f64,
    pub new_median_ms: f64,
    pub base_frames: usize,
    pub new_frames: usize,
    /// New median over base median.
    pub ratio: f64,
    /// The ratio over its track's common factor, and that relative ratio's interval: what
    /// the verdict judges.
    pub relative: f64,
    pub low: f64,
    pub high: f64,
    pub verdict: Verdict,
}

/// The shift common to a track's spans (new over base), with its interval.
#[derive(Debug, Clone, serde::Serialize)]
pub struct CommonFactor {
    pub backend: String,
    pub track: String,
    pub factor: f64,
    pub low: f64,
    pub high: f64,
    /// Spans it was taken over.
    pub spans: usize,
}

#[derive(Debug, Clone, serde::Serialize)]
pub struct Comparison {
    pub rows: Vec<SpanComparison>,
    /// Spans in one run only.
    pub only_in_base: Vec<SpanKey>,
    pub only_in_new: Vec<SpanKey>,
    /// Per track, the shift common to its spans (empty when `absolute`).
    pub common: Vec<CommonFactor>,
    /// The confidence of each row's interval (the table's, Bonferroni-widened).
    pub per_span_confidence: f64,
    pub confidence: f64,
    pub min_effect: f64,
}

impl Comparison {
    /// Rows judged slower whose relative ratio exceeds 1 + `threshold`.
    pub fn regressions_above(&self, threshold: f64) -> Vec<&SpanComparison> {
        self.rows.iter().filter(|r| r.verdict == Verdict::Slower && r.relative > 1.0 + threshold).collect()
    }
}

pub fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    match n {
        0 => f64::NAN,
        _ if n % 2 == 1 => s[n / 2],
        _ => 0.5 * (s[n / 2 - 1] + s[n / 2]),
    }
}

fn resampled_median(v: &[f64], rng: &mut SplitMix64, scratch: &mut Vec<f64>) -> f64 {
    scratch.clear();
    scratch.extend((0..v.len()).map(|_| v[rng.below(v.len())]));
    median(scratch)
}

fn ratio_of(base: f64, new: f64) -> f64 {
    if base > 0.0 {
        new / base
    } else if new > 0.0 {
        f64::INFINITY
    } else {
        1.0
    }
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

/// One track's spans: their relative ratios' intervals and the common factor, from one joint
/// bootstrap (every replicate resamples every span and recomputes the factor).
struct TrackBootstrap {
    /// Per span (in the order given): point relative ratio and its interval.
    relative: Vec<(f64, f64, f64)>,
    factor: (f64, f64, f64),
    factor_spans: usize,
}

fn bootstrap_track(
    spans: &[(&[f64], &[f64], bool)],
    confidence: f64,
    settings: &CompareSettings,
    seed: u64,
) -> TrackBootstrap {
    // Spans that set the factor: passes, not sums of them.
    let in_factor: Vec<usize> = (0..spans.len()).filter(|&i| spans[i].2).collect();
    let normalise = !settings.absolute && in_factor.len() >= MIN_SPANS_FOR_FACTOR;
    let factor_of = |ratios: &[f64]| {
        if !normalise {
            return 1.0;
        }
        let finite: Vec<f64> = in_factor.iter().map(|&i| ratios[i]).filter(|r| r.is_finite()).collect();
        if finite.is_empty() {
            1.0
        } else {
            median(&finite)
        }
    };
    let point: Vec<f64> = spans.iter().map(|(b, n, _)| ratio_of(median(b), median(n))).collect();
    let point_factor = factor_of(&point);
    let mut rng = SplitMix64(seed);
    let mut scratch = Vec::new();
    let replicates = settings.resamples.max(1);
    let mut per_span: Vec<Vec<f64>> = vec![Vec::with_capacity(replicates); spans.len()];
    let mut factors = Vec::with_capacity(replicates);
    let mut ratios = vec![0.0; spans.len()];
    for _ in 0..replicates {
        for (i, (b, n, _)) in spans.iter().enumerate() {
            let rb = resampled_median(b, &mut rng, &mut scratch);
            ratios[i] = ratio_of(rb, resampled_median(n, &mut rng, &mut scratch));
        }
        let f = factor_of(&ratios);
        factors.push(f);
        for (i, r) in ratios.iter().enumerate() {
            per_span[i].push(r / f);
        }
    }
    let tail = 0.5 * (1.0 - confidence);
    let interval = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        (percentile(v, tail), percentile(v, 1.0 - tail))
    };
    let relative = per_span
        .iter_mut()
        .zip(&point)
        .map(|(v, p)| {
            let (lo, hi) = interval(v);
            (p / point_factor, lo, hi)
        })
        .collect();
    let (flo, fhi) = interval(&mut factors);
    TrackBootstrap {
        relative,
        factor: (point_factor, flo, fhi),
        factor_spans: if normalise { in_factor.len() } else { 0 },
    }
}

fn seed_for(key: &(String, String), seed: u64) -> u64 {
    // FNV-1a over the track: each its own reproducible stream.
    let mut h = 0xcbf2_9ce4_8422_2325u64 ^ seed;
    for b in key.0.bytes().chain([0]).chain(key.1.bytes()) {
        h = (h ^ b as u64).wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// Compares every span present in both runs.
pub fn compare(base: &Samples, new: &Samples, settings: &CompareSettings) -> Comparison {
    let judged = |k: &SpanKey| base[k].len() >= settings.min_samples && new[k].len() >= settings.min_samples;
    let shared: Vec<&SpanKey> = base.keys().filter(|k| new.contains_key(*k)).collect();
    let m = shared.iter().filter(|k| judged(k)).count().max(1);
    let per_span = 1.0 - (1.0 - settings.confidence) / m as f64;
    let band = (1.0 / (1.0 + settings.min_effect), 1.0 + settings.min_effect);
    // The judged spans by track.
    let mut tracks: BTreeMap<(String, String), Vec<&SpanKey>> = BTreeMap::new();
    for k in shared.iter().copied().filter(|k| judged(k)) {
        tracks.entry((k.0.clone(), k.1.clone())).or_default().push(k);
    }
    let mut judged_rows: BTreeMap<&SpanKey, (f64, f64, f64)> = BTreeMap::new();
    let mut common = Vec::new();
    for (track, keys) in &tracks {
        let spans: Vec<(&[f64], &[f64], bool)> =
            keys.iter().map(|k| (base[*k].as_slice(), new[*k].as_slice(), k.2 != FRAME_TOTAL)).collect();
        let b = bootstrap_track(&spans, per_span, settings, seed_for(track, settings.seed));
        for (k, rel) in keys.iter().zip(b.relative) {
            judged_rows.insert(k, rel);
        }
        if b.factor_spans > 0 {
            common.push(CommonFactor {
                backend: track.0.clone(),
                track: track.1.clone(),
                factor: b.factor.0,
                low: b.factor.1,
                high: b.factor.2,
                spans: b.factor_spans,
            });
        }
    }
    let rows = shared
        .iter()
        .map(|key| {
            let (b, n) = (&base[*key], &new[*key]);
            let (bm, nm) = (median(b), median(n));
            let ratio = ratio_of(bm, nm);
            let (relative, low, high, verdict) = match judged_rows.get(key) {
                Some(&(rel, low, high)) => {
                    let verdict = if low > band.1 {
                        Verdict::Slower
                    } else if high < band.0 {
                        Verdict::Faster
                    } else {
                        Verdict::NoChange
                    };
                    (rel, low, high, verdict)
                }
                None => (ratio, ratio, ratio, Verdict::TooFewSamples),
            };
            SpanComparison {
                backend: key.0.clone(),
                track: key.1.clone(),
                span: key.2.clone(),
                base_median_ms: bm,
                new_median_ms: nm,
                base_frames: b.len(),
                new_frames: n.len(),
                ratio,
                relative,
                low,
                high,
                verdict,
            }
        })
        .collect();
    Comparison {
        rows,
        only_in_base: base.keys().filter(|k| !new.contains_key(*k)).cloned().collect(),
        only_in_new: new.keys().filter(|k| !base.contains_key(*k)).cloned().collect(),
        common,
        per_span_confidence: per_span,
        confidence: settings.confidence,
        min_effect: settings.min_effect,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn noisy(n: usize, centre: f64, seed: u64) -> Vec<f64> {
        let mut rng = SplitMix64(seed);
        // Skewed noise, as frame times are: mostly within 10%, now and then a slow frame.
        (0..n)
            .map(|_| {
                let mut uniform = || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
                let (u, slow) = (uniform(), uniform() > 0.95);
                centre * (0.95 + 0.1 * u + if slow { 0.3 } else { 0.0 })
            })
            .collect()
    }

    #[test]
    fn samples_round_trip_and_span_names_may_hold_commas() {
        let mut s = Samples::new();
        s.insert(("gpu".into(), "gpu".into(), "gpu frame (all passes, x)".into()), vec![1.5, 2.25]);
        let back = parse_samples(&samples_csv(&s), "s.csv").unwrap();
        assert_eq!(back, s);
        let e = parse_samples("backend,track,span,frame,ms\ngpu,gpu,sky,0,fast\n", "s.csv").unwrap_err();
        assert_eq!(e.to_string(), "s.csv, line 2: time `fast` is not a number");
        assert!(parse_samples("a,b\n", "s.csv").unwrap_err().to_string().contains("not a samples file"));
    }

    #[test]
    fn the_same_distribution_is_no_change_and_a_thirty_percent_slowdown_is_slower() {
        let key = |s: &str| ("gpu".to_string(), "gpu".to_string(), s.to_string());
        let (mut base, mut new) = (Samples::new(), Samples::new());
        for (k, span) in ["gbuffer", "sky", "shade"].iter().enumerate() {
            base.insert(key(span), noisy(20, 10.0 + k as f64, 10 + k as u64));
            new.insert(key(span), noisy(20, 10.0 + k as f64, 20 + k as u64));
        }
        new.insert(key("sky"), new[&key("sky")].iter().map(|t| t * 1.3).collect());
        let c = compare(&base, &new, &CompareSettings::default());
        for r in &c.rows {
            let expected = if r.span == "sky" { Verdict::Slower } else { Verdict::NoChange };
            assert_eq!(r.verdict, expected, "{r:?}");
        }
        assert_eq!(c.regressions_above(0.10).len(), 1);
        assert!(c.regressions_above(0.40).is_empty());
        assert!((c.per_span_confidence - (1.0 - 0.05 / 3.0)).abs() < 1e-12);
        assert!(c.common.is_empty(), "three spans are too few for a common factor");
    }

    #[test]
    fn a_shift_common_to_every_pass_is_taken_out_and_reported_beside_the_table() {
        let key = |s: &str| ("gpu".to_string(), "gpu".to_string(), s.to_string());
        let (mut base, mut new) = (Samples::new(), Samples::new());
        let passes = ["gbuffer", "sky", "shade", "shadows", "tonemap", "readback"];
        for (k, span) in passes.iter().enumerate() {
            base.insert(key(span), noisy(40, 5.0 + k as f64, 30 + k as u64));
            // The whole machine 25% slower in the new run; the sky 30% slower on top.
            let extra = if *span == "sky" { 1.3 } else { 1.0 };
            new.insert(key(span), noisy(40, 5.0 + k as f64, 40 + k as u64).iter().map(|t| t * 1.25 * extra).collect());
        }
        let total = |s: &Samples| (0..40).map(|i| passes.iter().map(|p| s[&key(p)][i]).sum()).collect::<Vec<f64>>();
        base.insert(key(FRAME_TOTAL), total(&base));
        new.insert(key(FRAME_TOTAL), total(&new));
        let c = compare(&base, &new, &CompareSettings::default());
        assert_eq!(c.common.len(), 1);
        let f = &c.common[0];
        assert!(f.low < 1.25 && 1.25 < f.high && f.spans == passes.len(), "{f:?}");
        let verdict = |s: &str| c.rows.iter().find(|r| r.span == s).unwrap().verdict;
        assert_eq!(verdict("sky"), Verdict::Slower);
        for p in passes.iter().filter(|p| **p != "sky") {
            assert_eq!(verdict(p), Verdict::NoChange, "{p}");
        }
        // Raw ratios see the machine's shift everywhere.
        let absolute = compare(&base, &new, &CompareSettings { absolute: true, ..Default::default() });
        assert!(absolute.common.is_empty());
        assert!(absolute.rows.iter().all(|r| r.verdict == Verdict::Slower), "{:?}", absolute.rows);
    }
}
