//! Clip-bootstrap 95 % intervals for every cell of the table.
//!
//! Why the clip is the unit: the windows of one clip are strongly correlated (the same scene a
//! third of a second apart), so resampling windows would pretend to far more evidence than
//! there is. A scenario's clips are drawn with replacement [`RESAMPLES`] times, each draw's
//! per-clip tallies are summed ([`Tally::merge`]: every metric is a ratio of sums) and the
//! metrics recomputed; the interval is the 2.5th and 97.5th percentile of the draws (linear
//! interpolation, numpy's default). A draw in which a metric is undefined (no sample in any
//! drawn clip) does not count towards that metric's interval.
//!
//! Seeded ([`SEED`]) and the same for every method: a scenario with `n` clips draws the same
//! clips for every method, so two methods' intervals come from the same resamples (a paired
//! bootstrap), and the table is identical run after run. Hand-written because it is a loop
//! over indices; the ChaCha8 stream is the kept library.

use causeway_core::metrics::{Intervals, Metrics, Tally};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Resamples per cell.
pub const RESAMPLES: usize = 1000;
/// The bootstrap's seed.
pub const SEED: u64 = 24;

/// The pooled metrics of `per_clip` with their intervals and clip count.
pub fn with_intervals(per_clip: &[Tally], resamples: usize, seed: u64) -> Metrics {
    let mut pooled = Tally::default();
    for tally in per_clip {
        pooled.merge(tally);
    }
    let mut metrics = pooled.metrics();
    let intervals = intervals(per_clip, resamples, seed);
    // An interval only where the point estimate exists.
    let kept = intervals
        .values()
        .into_iter()
        .zip(metrics.interval_values())
        .map(|(interval, value)| interval.filter(|_| value.is_some()));
    let mut values = [None; 10];
    for (slot, interval) in values.iter_mut().zip(kept) {
        *slot = interval;
    }
    metrics.ci95 = Intervals::from_values(values);
    metrics
}

/// The 95 % percentile intervals of `per_clip`'s metrics over `resamples` clip resamples.
pub fn intervals(per_clip: &[Tally], resamples: usize, seed: u64) -> Intervals {
    if per_clip.is_empty() || resamples == 0 {
        return Intervals::default();
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut draws: [Vec<f64>; 10] = Default::default();
    for _ in 0..resamples {
        let mut drawn = Tally::default();
        for _ in 0..per_clip.len() {
            drawn.merge(&per_clip[rng.random_range(0..per_clip.len())]);
        }
        for (values, value) in draws.iter_mut().zip(drawn.metrics().interval_values()) {
            values.extend(value.filter(|v| v.is_finite()));
        }
    }
    Intervals::from_values(draws.map(|mut values| percentile_interval(&mut values)))
}

/// `[q 2.5 %, q 97.5 %]` of the values, `None` without any.
fn percentile_interval(values: &mut [f64]) -> Option<[f64; 2]> {
    if values.is_empty() {
        return None;
    }
    values.sort_by(f64::total_cmp);
    Some([quantile(values, 0.025), quantile(values, 0.975)])
}

/// Linear-interpolation quantile of sorted values (numpy's `linear` method).
fn quantile(sorted: &[f64], q: f64) -> f64 {
    let position = q * (sorted.len() - 1) as f64;
    let below = position.floor() as usize;
    let above = position.ceil() as usize;
    let weight = position - below as f64;
    sorted[below] * (1.0 - weight) + sorted[above] * weight
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A clip with `samples` ground-truth samples of which `correct` are right at every θ.
    fn clip(samples: u64, correct: u64) -> Tally {
        Tally {
            clips: 1,
            samples,
            samples_with_result: samples,
            named: correct,
            correct: [correct; 10],
            ..Tally::default()
        }
    }

    /// `n` clips, 60 % of them all right, the rest all wrong (10 samples each).
    fn clips(n: usize) -> Vec<Tally> {
        (0..n)
            .map(|i| if i % 5 < 3 { clip(10, 10) } else { clip(10, 0) })
            .collect()
    }

    #[test]
    fn the_same_seed_gives_the_same_intervals_and_another_seed_others() {
        let tallies = clips(20);
        let a = intervals(&tallies, RESAMPLES, SEED);
        assert_eq!(a, intervals(&tallies, RESAMPLES, SEED));
        assert_ne!(a, intervals(&tallies, RESAMPLES, SEED + 1));
    }

    #[test]
    fn the_interval_contains_the_point_estimate() {
        let m = with_intervals(&clips(20), RESAMPLES, SEED);
        let point = m.macc.expect("samples");
        assert!((point - 0.6).abs() < 1e-12);
        let [lo, hi] = m.ci95.macc.expect("an interval");
        assert!(lo < point && point < hi, "{lo} {point} {hi}");
        // Coverage here equals accuracy by construction: the same interval (up to rounding).
        let [clo, chi] = m.ci95.coverage.expect("an interval");
        assert!((clo - lo).abs() < 1e-12 && (chi - hi).abs() < 1e-12);
        assert_eq!(m.clips, 20);
    }

    #[test]
    fn the_interval_narrows_with_more_clips_of_the_same_mix() {
        let width = |n: usize| {
            let [lo, hi] = intervals(&clips(n), RESAMPLES, SEED)
                .macc
                .expect("interval");
            hi - lo
        };
        let (few, many) = (width(20), width(200));
        // Roughly 1/√10 as wide; allow slack for the resampling.
        assert!(many < few * 0.5, "{few} {many}");
        // 60 % over 20 clips: the binomial SE on clips is √(.6·.4/20) ≈ 0.11, so ±0.21.
        assert!((0.3..0.55).contains(&few), "{few}");
    }

    #[test]
    fn clips_not_windows_are_resampled() {
        // One clip of 1,000 samples: nothing to resample, the interval is a point.
        let [lo, hi] = intervals(&[clip(1000, 600)], RESAMPLES, SEED)
            .macc
            .expect("interval");
        assert!(
            (lo - 0.6).abs() < 1e-12 && (hi - 0.6).abs() < 1e-12,
            "{lo} {hi}"
        );
    }

    #[test]
    fn an_undefined_metric_has_no_interval() {
        let m = with_intervals(&clips(5), RESAMPLES, SEED);
        assert_eq!(m.false_alarm, None);
        assert_eq!(m.ci95.false_alarm, None);
        assert_eq!(
            with_intervals(&[], RESAMPLES, SEED).ci95,
            Intervals::default()
        );
    }
}
