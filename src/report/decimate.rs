//! Decimation of long series to at most `max_points` points for the result document.

/// Indices 0, s, 2s, … with s = ⌈N / max_points⌉, so at most `max_points` samples.
pub fn decimation(samples: usize, max_points: usize) -> impl Iterator<Item = usize> {
    (0..samples).step_by(stride(samples, max_points))
}

/// The stride s = ⌈N / max_points⌉ (at least 1).
pub fn stride(samples: usize, max_points: usize) -> usize {
    samples.div_ceil(max_points.max(1)).max(1)
}
