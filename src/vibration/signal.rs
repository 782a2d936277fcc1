//! Statistics and spectra of sampled signals, in the signal's own unit: RMS and peak
//! (the RMS: sqrt of the mean of squares over the samples), and the Hann-windowed
//! amplitude spectrum of a steady window with its dominant peaks (paper Fig. 10).

use rustfft::num_complex::Complex;
use rustfft::{Fft, FftPlanner};
use std::cell::RefCell;
use std::sync::Arc;

/// Distinct lengths a thread's planner keeps plans for before it starts afresh (a plan
/// holds O(n) twiddles; a worker sees a handful of lengths, a hostile series of jobs many).
const PLANNED_LENGTHS: usize = 16;

thread_local! {
    static PLANNER: RefCell<(FftPlanner<f64>, Vec<usize>)> =
        RefCell::new((FftPlanner::new(), Vec::new()));
}

/// A forward FFT of length `n` from this thread's planner: planning costs more than a
/// short transform, and a job (or a worker's next job) asks for the same lengths again.
/// The plan for a length is the same whichever planner makes it, so results do not change.
pub fn forward_fft(n: usize) -> Arc<dyn Fft<f64>> {
    PLANNER.with(|cell| {
        let (planner, lengths) = &mut *cell.borrow_mut();
        if !lengths.contains(&n) {
            if lengths.len() == PLANNED_LENGTHS {
                *planner = FftPlanner::new();
                lengths.clear();
            }
            lengths.push(n);
        }
        planner.plan_fft_forward(n)
    })
}

/// RMS = sqrt(mean of squares over all samples) and peak = max |value|.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChannelStats {
    pub rms: f64,
    pub peak: f64,
}

impl ChannelStats {
    pub fn of(values: impl Iterator<Item = f64>) -> ChannelStats {
        let (mut sum_sq, mut peak, mut n) = (0.0, 0.0f64, 0usize);
        for v in values {
            sum_sq += v * v;
            peak = peak.max(v.abs());
            n += 1;
        }
        let rms = if n > 0 {
            (sum_sq / n as f64).sqrt()
        } else {
            0.0
        };
        ChannelStats { rms, peak }
    }
}

/// A local maximum of an amplitude spectrum, interpolated between bins.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpectralPeak {
    pub frequency_hz: f64,
    pub amplitude: f64,
}

/// Single-sided amplitude spectrum of the last window of a signal, Hann-windowed and
/// amplitude-corrected: a sinusoid of amplitude a shows a peak of height ≈ a.
#[derive(Debug, Clone, PartialEq)]
pub struct Spectrum {
    /// The window actually used: a whole number of samples (s).
    pub window_s: f64,
    pub frequencies_hz: Vec<f64>,
    pub amplitude: Vec<f64>,
    /// The largest local maxima, by amplitude, parabolically interpolated between bins.
    pub peaks: Vec<SpectralPeak>,
}

/// What [`amplitude_spectrum`] covers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpectrumOptions {
    /// Length of the window at the end of the signal (s).
    pub window_s: f64,
    /// Bins are kept up to this frequency (Hz).
    pub max_hz: f64,
    /// Peaks reported.
    pub peaks: usize,
}

/// The spectrum of the last `options.window_s` of `signal`, sampled every `dt` seconds
/// (at least 2 samples, at most the whole signal).
pub fn amplitude_spectrum(signal: &[f64], dt: f64, options: &SpectrumOptions) -> Spectrum {
    let n = ((options.window_s / dt).round() as usize).clamp(2, signal.len().max(2));
    let tail = &signal[signal.len().saturating_sub(n)..];
    let n = tail.len();
    let df = 1.0 / (n as f64 * dt);
    let bins = ((options.max_hz / df).floor() as usize + 1).min(n / 2 + 1);
    let hann: Vec<f64> = (0..n)
        .map(|k| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * k as f64 / n as f64).cos())
        .collect();
    let gain: f64 = hann.iter().sum();
    let fft = forward_fft(n);
    let mut buf: Vec<Complex<f64>> = tail
        .iter()
        .zip(&hann)
        .map(|(v, w)| Complex::new(v * w, 0.0))
        .collect();
    fft.process(&mut buf);
    let amplitude: Vec<f64> = (0..bins)
        .map(|k| buf[k].norm() * if k == 0 { 1.0 } else { 2.0 } / gain)
        .collect();
    let mut peaks: Vec<SpectralPeak> = (1..bins.saturating_sub(1))
        .filter(|&k| amplitude[k] > amplitude[k - 1] && amplitude[k] >= amplitude[k + 1])
        .map(|k| {
            let (a, b, c) = (amplitude[k - 1], amplitude[k], amplitude[k + 1]);
            let den = a - 2.0 * b + c;
            let delta = if den != 0.0 { 0.5 * (a - c) / den } else { 0.0 };
            SpectralPeak {
                frequency_hz: (k as f64 + delta) * df,
                amplitude: b - 0.25 * (a - c) * delta,
            }
        })
        .collect();
    peaks.sort_by(|p, q| q.amplitude.total_cmp(&p.amplitude));
    peaks.truncate(options.peaks);
    Spectrum {
        window_s: n as f64 * dt,
        frequencies_hz: (0..bins).map(|k| k as f64 * df).collect(),
        amplitude,
        peaks,
    }
}
