//! Summary of a time response: COG velocities (mm/s), angular velocities (rad/s), mount
//! forces (N), their RMS and peak, amplitude spectra over a steady window, decimated traces.

use nalgebra::{Vector3, Vector6};
use rustfft::FftPlanner;
use rustfft::num_complex::Complex;
use serde::Serialize;

use super::matrices::point_transform;
use super::{System, VibrationError};
use crate::units::MM_S_PER_M_S;

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SummaryOptions {
    /// Length of the window at the end of the record for the spectra (s).
    pub steady_window_s: f64,
    /// Traces keep at most this many samples (stride decimation).
    pub max_points: usize,
    /// Dominant spectral peaks reported per component.
    pub peaks: usize,
    /// Spectra are reported up to this frequency (Hz).
    pub spectrum_max_hz: f64,
}

impl Default for SummaryOptions {
    fn default() -> Self {
        SummaryOptions {
            steady_window_s: 1.0,
            max_points: 2000,
            peaks: 5,
            spectrum_max_hz: 200.0,
        }
    }
}

/// RMS = sqrt(mean of squares over all samples) and peak = max |value| (SPEC §2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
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

/// The force one mount transmits to the ground, f_i = k_i u_i + c_i u̇_i in the engine
/// frame, u_i = δ + θ × r_i (N).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MountForceStats {
    /// 1-based mount number.
    pub mount: usize,
    /// RMS and peak of |f_i| (N).
    pub magnitude_n: ChannelStats,
    /// RMS of f_i's x, y, z components (N).
    pub component_rms_n: [f64; 3],
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpectralPeak {
    /// "Yx", "Yy" or "Yz".
    pub output: &'static str,
    pub frequency_hz: f64,
    pub amplitude_mm_s: f64,
}

/// Single-sided amplitude spectra of the COG velocities over the last window, Hann-windowed
/// and amplitude-corrected (a sinusoid of amplitude a shows a peak of height ≈ a).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Spectrum {
    pub window_s: f64,
    pub frequencies_hz: Vec<f64>,
    /// Yx, Yy, Yz amplitudes (mm/s).
    pub amplitude_mm_s: [Vec<f64>; 3],
    /// Largest local maxima per component, parabolically interpolated between bins.
    pub peaks: Vec<SpectralPeak>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Traces {
    pub time_s: Vec<f64>,
    pub velocity_mm_s: [Vec<f64>; 3],
    pub angular_velocity_rad_s: [Vec<f64>; 3],
    /// |f_i| per mount (N).
    pub mount_force_n: Vec<Vec<f64>>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResponseSummary {
    /// COG velocities Yx, Yy, Yz (mm/s), the paper's Fig. 8.
    pub velocity_mm_s: [ChannelStats; 3],
    /// Angular velocities about x, y, z (rad/s).
    pub angular_velocity_rad_s: [ChannelStats; 3],
    pub mount_forces: Vec<MountForceStats>,
    pub spectrum: Spectrum,
    pub traces: Traces,
}

/// Summarises states z_k = [x, ẋ] sampled at `dt` (from [`super::simulate`]).
pub fn response_summary(
    system: &System,
    states: &[[f64; 12]],
    dt: f64,
    options: &SummaryOptions,
) -> Result<ResponseSummary, VibrationError> {
    let invalid = |name, value, reason| VibrationError::InvalidParameter {
        name,
        value,
        reason,
    };
    if !(dt.is_finite() && dt > 0.0) {
        return Err(invalid("dt", dt, "must be finite and > 0"));
    }
    let w = options.steady_window_s;
    if !(w.is_finite() && w > 0.0) {
        return Err(invalid("steady_window_s", w, "must be finite and > 0"));
    }
    if options.max_points < 2 {
        return Err(invalid(
            "max_points",
            options.max_points as f64,
            "must be ≥ 2",
        ));
    }
    if states.len() < 2 {
        return Err(invalid("samples", states.len() as f64, "need at least 2"));
    }
    let velocity = |c: usize| states.iter().map(move |z| z[6 + c] * MM_S_PER_M_S);
    let angular = |c: usize| states.iter().map(move |z| z[9 + c]);
    let forces: Vec<Vec<Vector3<f64>>> = system
        .mounts
        .iter()
        .map(|mount| {
            let t = point_transform(&mount.position);
            states
                .iter()
                .map(|z| {
                    let x = Vector6::from_column_slice(&z[..6]);
                    let v = Vector6::from_column_slice(&z[6..]);
                    mount.stiffness * (t * x) + mount.damping * (t * v)
                })
                .collect()
        })
        .collect();
    let mount_forces = forces
        .iter()
        .enumerate()
        .map(|(i, f)| MountForceStats {
            mount: i + 1,
            magnitude_n: ChannelStats::of(f.iter().map(|v| v.norm())),
            component_rms_n: [0, 1, 2].map(|c| ChannelStats::of(f.iter().map(|v| v[c])).rms),
        })
        .collect();
    let stride = states.len().div_ceil(options.max_points);
    let pick = |v: Vec<f64>| v.into_iter().step_by(stride).collect::<Vec<f64>>();
    let traces = Traces {
        time_s: (0..states.len())
            .step_by(stride)
            .map(|k| k as f64 * dt)
            .collect(),
        velocity_mm_s: [0, 1, 2].map(|c| pick(velocity(c).collect())),
        angular_velocity_rad_s: [0, 1, 2].map(|c| pick(angular(c).collect())),
        mount_force_n: forces
            .iter()
            .map(|f| f.iter().step_by(stride).map(|v| v.norm()).collect())
            .collect(),
    };
    let spectrum = spectrum(states, dt, options);
    Ok(ResponseSummary {
        velocity_mm_s: [0, 1, 2].map(|c| ChannelStats::of(velocity(c))),
        angular_velocity_rad_s: [0, 1, 2].map(|c| ChannelStats::of(angular(c))),
        mount_forces,
        spectrum,
        traces,
    })
}

fn spectrum(states: &[[f64; 12]], dt: f64, options: &SummaryOptions) -> Spectrum {
    let n = ((options.steady_window_s / dt).round() as usize).clamp(2, states.len());
    let tail = &states[states.len() - n..];
    let df = 1.0 / (n as f64 * dt);
    let bins = ((options.spectrum_max_hz / df).floor() as usize + 1).min(n / 2 + 1);
    let hann: Vec<f64> = (0..n)
        .map(|k| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * k as f64 / n as f64).cos())
        .collect();
    let gain: f64 = hann.iter().sum();
    let fft = FftPlanner::new().plan_fft_forward(n);
    let mut amplitude_mm_s: [Vec<f64>; 3] = Default::default();
    let mut peaks = Vec::new();
    for (c, amp) in amplitude_mm_s.iter_mut().enumerate() {
        let mut buf: Vec<Complex<f64>> = tail
            .iter()
            .zip(&hann)
            .map(|(z, w)| Complex::new(z[6 + c] * MM_S_PER_M_S * w, 0.0))
            .collect();
        fft.process(&mut buf);
        *amp = (0..bins)
            .map(|k| buf[k].norm() * if k == 0 { 1.0 } else { 2.0 } / gain)
            .collect();
        let mut local: Vec<SpectralPeak> = (1..bins.saturating_sub(1))
            .filter(|&k| amp[k] > amp[k - 1] && amp[k] >= amp[k + 1])
            .map(|k| {
                let (a, b, cc) = (amp[k - 1], amp[k], amp[k + 1]);
                let den = a - 2.0 * b + cc;
                let delta = if den != 0.0 {
                    0.5 * (a - cc) / den
                } else {
                    0.0
                };
                SpectralPeak {
                    output: ["Yx", "Yy", "Yz"][c],
                    frequency_hz: (k as f64 + delta) * df,
                    amplitude_mm_s: b - 0.25 * (a - cc) * delta,
                }
            })
            .collect();
        local.sort_by(|p, q| q.amplitude_mm_s.total_cmp(&p.amplitude_mm_s));
        local.truncate(options.peaks);
        peaks.extend(local);
    }
    Spectrum {
        window_s: n as f64 * dt,
        frequencies_hz: (0..bins).map(|k| k as f64 * df).collect(),
        amplitude_mm_s,
        peaks,
    }
}

/// 100·(1 − after/before) (%): positive when `after` is smaller; None when before = 0.
pub fn reduction_pct(before: f64, after: f64) -> Option<f64> {
    (before > 0.0).then(|| 100.0 * (1.0 - after / before))
}

/// RMS reductions of `improved` against `baseline` (e.g. balanced vs unbalanced).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Reduction {
    pub velocity_pct: [Option<f64>; 3],
    pub angular_velocity_pct: [Option<f64>; 3],
    pub mount_force_pct: Vec<Option<f64>>,
}

pub fn reduction(baseline: &ResponseSummary, improved: &ResponseSummary) -> Reduction {
    Reduction {
        velocity_pct: [0, 1, 2]
            .map(|c| reduction_pct(baseline.velocity_mm_s[c].rms, improved.velocity_mm_s[c].rms)),
        angular_velocity_pct: [0, 1, 2].map(|c| {
            reduction_pct(
                baseline.angular_velocity_rad_s[c].rms,
                improved.angular_velocity_rad_s[c].rms,
            )
        }),
        mount_force_pct: baseline
            .mount_forces
            .iter()
            .zip(&improved.mount_forces)
            .map(|(b, i)| reduction_pct(b.magnitude_n.rms, i.magnitude_n.rms))
            .collect(),
    }
}

/// One excitation case of a time response ("unbalanced", "balanced", "cs_balanced", …).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CaseSummary {
    pub name: String,
    pub summary: ResponseSummary,
    /// RMS reductions against the first case; None for the first case itself.
    pub reduction: Option<Reduction>,
}

/// Simulates each case from rest with `discretised` (the excitation sampled at its dt),
/// summarises it, and gives the reductions of every later case against the first (the
/// unbalanced baseline).
pub fn response_cases(
    system: &System,
    discretised: &super::Discretised,
    cases: &[(&str, &[[f64; 6]])],
    options: &SummaryOptions,
) -> Result<Vec<CaseSummary>, VibrationError> {
    let mut out: Vec<CaseSummary> = Vec::with_capacity(cases.len());
    for (name, excitation) in cases {
        let states = super::simulate(discretised, excitation)?;
        let summary = response_summary(system, &states, discretised.dt, options)?;
        let reduction = out.first().map(|base| reduction(&base.summary, &summary));
        out.push(CaseSummary {
            name: (*name).to_string(),
            summary,
            reduction,
        });
    }
    Ok(out)
}
