//! Decimation of long series to at most `max_points` points for the result document.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// Indices 0, s, 2s, … with s = ⌈N / max_points⌉, so at most `max_points` samples.
pub fn decimation(samples: usize, max_points: usize) -> impl Iterator<Item = usize> {
    (0..samples).step_by(stride(samples, max_points))
}

/// The stride s = ⌈N / max_points⌉ (at least 1).
pub fn stride(samples: usize, max_points: usize) -> usize {
    samples.div_ceil(max_points.max(1)).max(1)
}

/// A series decimated by its extremes: some of its samples, each at its own time, so two
/// series of one trace generally keep different times.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Extrema {
    pub time_s: Vec<f64>,
    pub values: Vec<f64>,
}

/// The least and the greatest sample of each of ⌊max_points / 2⌋ buckets of consecutive
/// samples (in time order; once where they are the same sample), so at most `max_points`
/// samples and every peak and trough of the series is among them; sample k is at
/// `time(k)`. A series of at most `max_points` samples is kept whole.
pub fn extrema(values: &[f64], max_points: usize, time: impl Fn(usize) -> f64) -> Extrema {
    let mut out = Extrema::default();
    let mut keep = |k: usize| {
        out.time_s.push(time(k));
        out.values.push(values[k]);
    };
    if values.len() <= max_points {
        (0..values.len()).for_each(&mut keep);
        return out;
    }
    let per = values.len().div_ceil((max_points / 2).max(1));
    for (b, chunk) in values.chunks(per).enumerate() {
        let (mut lo, mut hi) = (0, 0);
        for (i, v) in chunk.iter().enumerate() {
            if *v < chunk[lo] {
                lo = i;
            }
            if *v > chunk[hi] {
                hi = i;
            }
        }
        keep(b * per + lo.min(hi));
        if lo != hi {
            keep(b * per + lo.max(hi));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extrema_keep_every_peak_a_stride_steps_over_within_max_points() {
        // A slow sine with one narrow spike and one narrow dip between stride picks.
        let n = 10_007;
        let mut v: Vec<f64> = (0..n).map(|k| (k as f64 * 1e-3).sin()).collect();
        v[4_321] = 7.5;
        v[8_765] = -3.25;
        let s = stride(n, 500);
        assert!(4_321 % s != 0 && 8_765 % s != 0, "the stride misses both");
        let e = extrema(&v, 500, |k| k as f64 * 0.5);
        assert!(e.values.len() <= 500 && e.values.len() == e.time_s.len());
        let at = |t: f64| e.time_s.iter().position(|&x| x == t);
        assert_eq!(e.values[at(4_321.0 * 0.5).unwrap()], 7.5);
        assert_eq!(e.values[at(8_765.0 * 0.5).unwrap()], -3.25);
        // Times ascend, and every value is the series' own sample at its time.
        assert!(e.time_s.windows(2).all(|w| w[0] < w[1]));
        for (t, x) in e.time_s.iter().zip(&e.values) {
            assert_eq!(v[(t / 0.5) as usize], *x);
        }
        // The kept range is the series' range.
        let (lo, hi) = v
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
        let (klo, khi) = e
            .values
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
        assert_eq!((klo, khi), (lo, hi));
    }

    #[test]
    fn short_and_constant_series() {
        let e = extrema(&[1.0, 2.0, 3.0], 4, |k| k as f64);
        assert_eq!(e.values, vec![1.0, 2.0, 3.0]);
        // A constant bucket keeps one sample.
        let e = extrema(&[5.0; 100], 10, |k| k as f64);
        assert_eq!(e.values.len(), 5);
        assert!(e.values.iter().all(|&x| x == 5.0));
    }
}
