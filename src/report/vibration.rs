//! Result sections of the vibration analyses (`modal`, `frf`,
//! `critical_speeds`, `response`, `verification`), from the pipeline's SI outcome.
//! Velocities in mm/s, frequencies in Hz, crank speeds in rpm, mobility in dB re
//! 1 (m/s)/N, points in mm.

use super::decimate::{Extrema, extrema, stride};
use super::{Xyz, reduction_pct};
use crate::domain::{Case, Dof, Output};
use crate::input::wire::{CriticalSpeedsDto, VsDto};
use crate::pipeline::{CaseResponse, ResponseOutcome, VibrationOutcome};
use crate::units::{MM, MM_S_PER_M_S, rad_s_to_rpm};
use crate::vibration::{
    self, ChannelStats, CriticalSpeeds, Frf, Modal, SpectrumOptions, Verification,
};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// A value per driving-point output (Yx, Yy, Yz).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, ToSchema)]
#[allow(non_snake_case)]
pub struct Outputs<T> {
    pub Yx: T,
    pub Yy: T,
    pub Yz: T,
}

impl<T> Outputs<T> {
    pub fn from_fn(mut f: impl FnMut(Output) -> T) -> Outputs<T> {
        Outputs {
            Yx: f(Output::Yx),
            Yy: f(Output::Yy),
            Yz: f(Output::Yz),
        }
    }

    pub fn get(&self, output: Output) -> &T {
        match output {
            Output::Yx => &self.Yx,
            Output::Yy => &self.Yy,
            Output::Yz => &self.Yz,
        }
    }
}

/// 20·log10(|Y| / (1 SI unit)) (dB), floored at −6000 dB for an exact zero.
pub fn db(magnitude: f64) -> f64 {
    20.0 * magnitude.max(1e-300).log10()
}

/// One natural mode of the block on its mounts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ModeReport {
    /// 1-based, in ascending frequency.
    pub number: usize,
    pub frequency_hz: f64,
    /// ω_r = 2π f_r (rad/s).
    pub omega_rad_s: f64,
    /// ζ_r = φ_rᵀCφ_r / (2ω_r) (dimensionless).
    pub damping_ratio: f64,
    /// Mass-normalised shape [δx, δy, δz (m/√kg), θx, θy, θz (rad/√kg)] at the centre of
    /// gravity: φᵀMφ = 1.
    pub shape: [f64; 6],
    /// Kinetic energy share of x, y, z, rx, ry, rz (%); sums to 100.
    pub energy_pct: [f64; 6],
    /// The degree of freedom with the largest energy share.
    pub dominant: Dof,
}

impl ModeReport {
    pub fn of(m: &vibration::Mode) -> ModeReport {
        ModeReport {
            number: m.number,
            frequency_hz: m.frequency_hz,
            omega_rad_s: m.omega_rad_s,
            damping_ratio: m.damping_ratio,
            shape: m.shape,
            energy_pct: m.energy_pct,
            dominant: m.dominant,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ModalSection {
    pub modes: Vec<ModeReport>,
    /// Every mount's position relative to the centre of gravity (mm): the outline the
    /// mode-shape plot displaces.
    pub mount_positions_mm: Vec<[f64; 3]>,
}

impl ModalSection {
    pub fn new(modal: &Modal, mount_positions: impl Iterator<Item = Vector3<f64>>) -> Self {
        ModalSection {
            modes: modal.modes.iter().map(ModeReport::of).collect(),
            mount_positions_mm: mount_positions.map(|p| (p / MM).into()).collect(),
        }
    }
}

/// Magnitude and phase of one output over the grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct FrfOutput {
    /// 20·log10(|Y| / (1 (m/s)/N)) (dB).
    pub magnitude_db: Vec<f64>,
    /// arg Y (°, in (−180, 180]): the angle by which the velocity leads the force.
    pub phase_deg: Vec<f64>,
}

/// A resonance peak of one output, refined between grid points.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct FrfPeak {
    pub output: Output,
    pub frequency_hz: f64,
    pub magnitude_db: f64,
}

/// A row of the paper's Table 5: a mode against the nearest FRF peak of any output.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ModalComparison {
    pub mode: usize,
    pub modal_hz: f64,
    /// Null when no output has a peak.
    pub frf_hz: Option<f64>,
    /// 100·(frf_hz − modal_hz)/modal_hz (%).
    pub diff_pct: Option<f64>,
}

/// Each mode's contribution to one output by modal superposition (Fig. 7).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Participation {
    pub output: Output,
    pub modes: Vec<ParticipationCurve>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ParticipationCurve {
    /// 1-based mode number.
    pub mode: usize,
    /// |Y_e^r| on the FRF grid (dB re 1 (m/s)/N).
    pub magnitude_db: Vec<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct FrfSection {
    /// Driving point in the engine frame (mm).
    pub point_mm: [f64; 3],
    pub frequencies_hz: Vec<f64>,
    pub outputs: Outputs<FrfOutput>,
    /// Refined peak frequencies of all outputs, ascending.
    pub peaks_hz: Vec<f64>,
    pub peaks: Vec<FrfPeak>,
    /// Table 5: every mode against the nearest FRF peak.
    pub table: Vec<ModalComparison>,
    pub participation: Participation,
    /// With `full_matrix`: the 6×6 mobility magnitudes at the centre of gravity per grid
    /// frequency (dB re 1 SI unit: (m/s)/N, (m/s)/(N·m), (rad/s)/N, (rad/s)/(N·m)).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub cog_magnitude_db: Option<Vec<[[f64; 6]; 6]>>,
}

impl FrfSection {
    pub fn new(frf: &Frf, point: Vector3<f64>, participation_output: Output) -> FrfSection {
        let mut peaks_hz: Vec<f64> = frf.peaks.iter().map(|p| p.frequency_hz).collect();
        peaks_hz.sort_by(f64::total_cmp);
        let engine_point = point / MM;
        FrfSection {
            point_mm: engine_point.into(),
            frequencies_hz: frf.frequencies_hz.clone(),
            outputs: Outputs::from_fn(|output| {
                let values = &frf.outputs[output.axis().index()].values;
                FrfOutput {
                    magnitude_db: values.iter().map(|y| db(y.norm())).collect(),
                    phase_deg: values.iter().map(|y| y.arg().to_degrees()).collect(),
                }
            }),
            peaks_hz,
            peaks: frf
                .peaks
                .iter()
                .map(|p| FrfPeak {
                    output: p.output,
                    frequency_hz: p.frequency_hz,
                    magnitude_db: db(p.magnitude),
                })
                .collect(),
            table: frf
                .table
                .iter()
                .map(|r| ModalComparison {
                    mode: r.mode,
                    modal_hz: r.modal_hz,
                    frf_hz: r.frf_hz,
                    diff_pct: r.diff_pct,
                })
                .collect(),
            participation: Participation {
                output: participation_output,
                modes: frf
                    .participation
                    .iter()
                    .map(|p| ParticipationCurve {
                        mode: p.mode,
                        magnitude_db: p.magnitude.iter().map(|&m| db(m)).collect(),
                    })
                    .collect(),
            },
            cog_magnitude_db: frf.cog.as_ref().map(|c| {
                c.magnitude
                    .iter()
                    .map(|m| m.map(|row| row.map(db)))
                    .collect()
            }),
        }
    }
}

/// A crank speed at which an excitation order meets a natural frequency.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Crossing {
    pub order: u32,
    /// 1-based mode number.
    pub mode: usize,
    /// Crank speed N with order·N/60 = f_n (rpm).
    pub rpm: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct CriticalSpeedsSection {
    /// The operating range examined (rpm).
    pub rpm_range: [f64; 2],
    pub max_order: u32,
    pub margin_pct: f64,
    /// Crossings inside the operating range, ascending.
    pub crossings: Vec<Crossing>,
    /// Sub-ranges [from, to] (rpm) where no order has order·N/60 within ±margin of any
    /// natural frequency, ascending.
    pub safe_bands_rpm: Vec<[f64; 2]>,
}

impl CriticalSpeedsSection {
    /// `settings` as the canonical document gives them (the range in rpm is resolved).
    pub fn new(c: &CriticalSpeeds, settings: &CriticalSpeedsDto) -> CriticalSpeedsSection {
        let range = settings
            .rpm_range
            .expect("the canonical document resolves rpm_range");
        // Bands lie within the operating range: edges at its ends are the document's
        // values exactly, not their round trip through rad/s.
        let rpm = |w: f64| rad_s_to_rpm(w).clamp(range[0], range[1]);
        CriticalSpeedsSection {
            rpm_range: range,
            max_order: settings.max_order,
            margin_pct: settings.margin_pct,
            crossings: c
                .crossings
                .iter()
                .map(|x| Crossing {
                    order: x.order,
                    mode: x.mode,
                    rpm: rad_s_to_rpm(x.speed),
                })
                .collect(),
            safe_bands_rpm: c.safe_bands.iter().map(|b| b.map(rpm)).collect(),
        }
    }
}

/// A local maximum of a velocity spectrum.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct SpectralPeak {
    pub output: Output,
    pub frequency_hz: f64,
    pub amplitude_mm_s: f64,
}

/// Amplitude spectra of the centre of gravity's velocities over the steady window
/// (Fig. 10), Hann-windowed: a sinusoid of amplitude a shows a peak of height ≈ a.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Spectrum {
    pub window_s: f64,
    pub frequencies_hz: Vec<f64>,
    pub amplitude_mm_s: Xyz<Vec<f64>>,
}

/// Decimated time series of one response case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ResponseTraces {
    pub time_s: Vec<f64>,
    pub velocity_mm_s: Xyz<Vec<f64>>,
    pub angular_velocity_rad_s: Xyz<Vec<f64>>,
    /// |f_i| per mount (N).
    pub mount_force_n: Vec<Vec<f64>>,
    /// With `trace_extrema`: every series decimated by its extremes, at its own times.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub extrema: Option<ResponseExtrema>,
}

/// The series of [`ResponseTraces`], each decimated by its extremes (see `extrema`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ResponseExtrema {
    pub velocity_mm_s: Xyz<Extrema>,
    pub angular_velocity_rad_s: Xyz<Extrema>,
    pub mount_force_n: Vec<Extrema>,
}

/// One excitation case of the time response.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ResponseCase {
    /// RMS of the centre of gravity's velocities over the whole response (mm/s).
    pub rms_mm_s: Xyz<f64>,
    pub peak_mm_s: Xyz<f64>,
    pub angular_rms_rad_s: Xyz<f64>,
    pub angular_peak_rad_s: Xyz<f64>,
    /// RMS of |force| each mount transmits to the ground, per mount (N).
    pub mount_force_rms_n: Vec<f64>,
    pub mount_force_peak_n: Vec<f64>,
    /// Dominant peaks of the velocity spectra over the steady window, by amplitude, one
    /// per line seen in several components.
    pub spectrum_peaks_hz: Vec<f64>,
    pub spectrum_peaks: Vec<SpectralPeak>,
    pub spectrum: Spectrum,
    pub traces: ResponseTraces,
}

/// How a case compares with the unbalanced one: (unbalanced − case)/unbalanced·100 of
/// the RMS (%), signed; null where the unbalanced value is zero within rounding.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ResponseReduction {
    pub velocity: Xyz<Option<f64>>,
    pub angular_velocity: Xyz<Option<f64>>,
    pub mount_force: Vec<Option<f64>>,
}

/// Every case against `unbalanced`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ResponseReductions {
    pub balanced: ResponseReduction,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub cs_balanced: Option<ResponseReduction>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ResponseSection {
    /// The response profile's crank speed: ramp, then hold (rpm, s).
    pub profile: VsDto,
    /// Time step of the integration (s).
    pub dt_s: f64,
    pub unbalanced: ResponseCase,
    pub balanced: ResponseCase,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub cs_balanced: Option<ResponseCase>,
    pub reduction_pct: ResponseReductions,
}

/// The largest of a group's values: the scale its reductions are judged against.
fn largest(values: impl IntoIterator<Item = f64>) -> f64 {
    values.into_iter().fold(0.0, f64::max)
}

fn reduction(before: &ResponseCase, after: &ResponseCase) -> ResponseReduction {
    let per_axis = |b: Xyz<f64>, a: Xyz<f64>| {
        let scale = largest([b.x, b.y, b.z]);
        Xyz {
            x: reduction_pct(b.x, a.x, scale),
            y: reduction_pct(b.y, a.y, scale),
            z: reduction_pct(b.z, a.z, scale),
        }
    };
    let force_scale = largest(before.mount_force_rms_n.iter().copied());
    ResponseReduction {
        velocity: per_axis(before.rms_mm_s, after.rms_mm_s),
        angular_velocity: per_axis(before.angular_rms_rad_s, after.angular_rms_rad_s),
        mount_force: before
            .mount_force_rms_n
            .iter()
            .zip(&after.mount_force_rms_n)
            .map(|(b, a)| reduction_pct(*b, *a, force_scale))
            .collect(),
    }
}

/// What the spectra and traces of the response keep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResponseOptions {
    pub steady_window_s: f64,
    pub peaks: usize,
    pub max_points: usize,
    /// Add each series decimated by its extremes.
    pub extrema: bool,
    /// Spectra up to min(200 Hz, Nyquist).
    pub spectrum_max_hz: f64,
}

impl ResponseCase {
    /// Statistics and spectra are taken over the reported series, in their reported unit,
    /// so that a reported RMS is exactly the RMS of its (full-resolution) trace.
    pub fn new(r: &CaseResponse, dt: f64, options: &ResponseOptions) -> ResponseCase {
        let velocity: [Vec<f64>; 3] =
            std::array::from_fn(|c| r.velocity[c].iter().map(|v| v * MM_S_PER_M_S).collect());
        let stats = |s: &[Vec<f64>; 3]| {
            Xyz::from_array(std::array::from_fn(|c| {
                ChannelStats::of(s[c].iter().copied())
            }))
        };
        let (v, w) = (stats(&velocity), stats(&r.angular_velocity));
        let magnitudes: Vec<Vec<f64>> = r
            .mount_forces
            .iter()
            .map(|f| f.iter().map(|v| v.norm()).collect())
            .collect();
        let forces: Vec<ChannelStats> = magnitudes
            .iter()
            .map(|m| ChannelStats::of(m.iter().copied()))
            .collect();
        let spectrum_options = SpectrumOptions {
            window_s: options.steady_window_s,
            max_hz: options.spectrum_max_hz,
            peaks: options.peaks,
        };
        let spectra = velocity
            .each_ref()
            .map(|s| vibration::amplitude_spectrum(s, dt, &spectrum_options));
        let spectrum_peaks: Vec<SpectralPeak> = Output::ALL
            .iter()
            .zip(&spectra)
            .flat_map(|(&output, s)| {
                s.peaks.iter().map(move |p| SpectralPeak {
                    output,
                    frequency_hz: p.frequency_hz,
                    amplitude_mm_s: p.amplitude,
                })
            })
            .collect();
        let window_s = spectra[0].window_s;
        let mut by_amplitude = spectrum_peaks.clone();
        by_amplitude.sort_by(|a, b| b.amplitude_mm_s.total_cmp(&a.amplitude_mm_s));
        let mut spectrum_peaks_hz: Vec<f64> = Vec::new();
        for p in &by_amplitude {
            // The same line seen in several components is one peak.
            if !spectrum_peaks_hz
                .iter()
                .any(|f| (f - p.frequency_hz).abs() < 0.5 / window_s)
            {
                spectrum_peaks_hz.push(p.frequency_hz);
            }
        }
        let step = stride(velocity[0].len(), options.max_points);
        let pick = |s: &[f64]| s.iter().step_by(step).copied().collect::<Vec<f64>>();
        let [sx, sy, sz] = spectra;
        ResponseCase {
            rms_mm_s: v.map(|s| s.rms),
            peak_mm_s: v.map(|s| s.peak),
            angular_rms_rad_s: w.map(|s| s.rms),
            angular_peak_rad_s: w.map(|s| s.peak),
            mount_force_rms_n: forces.iter().map(|s| s.rms).collect(),
            mount_force_peak_n: forces.iter().map(|s| s.peak).collect(),
            spectrum_peaks_hz,
            spectrum_peaks,
            spectrum: Spectrum {
                window_s,
                frequencies_hz: sx.frequencies_hz,
                amplitude_mm_s: Xyz {
                    x: sx.amplitude,
                    y: sy.amplitude,
                    z: sz.amplitude,
                },
            },
            traces: ResponseTraces {
                time_s: (0..velocity[0].len())
                    .step_by(step)
                    .map(|k| k as f64 * dt)
                    .collect(),
                velocity_mm_s: Xyz::from_array(velocity.each_ref().map(|s| pick(s))),
                angular_velocity_rad_s: Xyz::from_array(
                    r.angular_velocity.each_ref().map(|s| pick(s)),
                ),
                mount_force_n: magnitudes.iter().map(|m| pick(m)).collect(),
                extrema: options.extrema.then(|| {
                    let keep = |s: &[f64]| extrema(s, options.max_points, |k| k as f64 * dt);
                    ResponseExtrema {
                        velocity_mm_s: Xyz::from_array(velocity.each_ref().map(|s| keep(s))),
                        angular_velocity_rad_s: Xyz::from_array(
                            r.angular_velocity.each_ref().map(|s| keep(s)),
                        ),
                        mount_force_n: magnitudes.iter().map(|m| keep(m)).collect(),
                    }
                }),
            },
        }
    }
}

impl ResponseSection {
    pub fn new(r: &ResponseOutcome, profile: &VsDto, options: &ResponseOptions) -> Self {
        let case = |which: Case| {
            r.cases
                .iter()
                .find(|c| c.case == which)
                .map(|c| ResponseCase::new(c, r.dt, options))
        };
        let unbalanced = case(Case::Unbalanced).expect("the unbalanced case always runs");
        let balanced = case(Case::Balanced).expect("the balanced case always runs");
        let cs_balanced = case(Case::CsBalanced);
        ResponseSection {
            profile: profile.clone(),
            dt_s: r.dt,
            reduction_pct: ResponseReductions {
                balanced: reduction(&unbalanced, &balanced),
                cs_balanced: cs_balanced.as_ref().map(|c| reduction(&unbalanced, c)),
            },
            unbalanced,
            balanced,
            cs_balanced,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct VerificationSection {
    /// The constant crank speed verified (rpm).
    pub rpm: f64,
    /// The excitation verified.
    pub excitation: Case,
    pub start: crate::domain::VerificationStart,
    /// Time integrated before the window (s).
    pub settle_s: f64,
    /// The comparison window, a whole number of revolutions (s).
    pub window_s: f64,
    pub time_domain_rms_mm_s: Xyz<f64>,
    pub harmonic_rms_mm_s: Xyz<f64>,
    /// 100·(time − harmonic)/harmonic (%); 0 where both are 0.
    pub diff_pct: Xyz<f64>,
}

impl VerificationSection {
    pub fn new(v: &Verification, rpm: f64, excitation: Case) -> VerificationSection {
        let time = v.time_domain_rms.map(|x| x * MM_S_PER_M_S);
        let harmonic = v.harmonic_rms.map(|x| x * MM_S_PER_M_S);
        let diff = std::array::from_fn(|c| {
            if harmonic[c] > 0.0 {
                100.0 * (time[c] - harmonic[c]) / harmonic[c]
            } else {
                0.0
            }
        });
        VerificationSection {
            rpm,
            excitation,
            start: v.start.kind(),
            settle_s: v.settle_s,
            window_s: v.window_s,
            time_domain_rms_mm_s: Xyz::from_array(time),
            harmonic_rms_mm_s: Xyz::from_array(harmonic),
            diff_pct: Xyz::from_array(diff),
        }
    }
}

/// The vibration sections of a result, from the outcome and the canonical document's
/// analysis settings (echoed as given).
pub struct VibrationSections {
    pub modal: Option<ModalSection>,
    pub frf: Option<FrfSection>,
    pub critical_speeds: Option<CriticalSpeedsSection>,
    pub response: Option<ResponseSection>,
    pub verification: Option<VerificationSection>,
    pub verification_unbalanced: Option<VerificationSection>,
}

impl VibrationSections {
    pub fn new(
        outcome: &VibrationOutcome,
        job: &crate::domain::Job,
        document: &crate::input::JobDocument,
    ) -> VibrationSections {
        let analysis = document.analysis.settings().unwrap_or_default();
        let settings = &job.analysis;
        let verification_rpm = || {
            analysis
                .verification
                .settings()
                .and_then(|v| v.rpm)
                .expect("the canonical document resolves the verification speed")
        };
        VibrationSections {
            modal: outcome
                .modal
                .as_ref()
                .map(|m| ModalSection::new(m, job.block.mounts.iter().map(|m| m.position))),
            frf: outcome
                .frf
                .as_ref()
                .zip(settings.frf.as_ref())
                .map(|((f, p), s)| FrfSection::new(f, *p, s.participation_output)),
            critical_speeds: outcome.critical_speeds.as_ref().map(|c| {
                CriticalSpeedsSection::new(
                    c,
                    &analysis
                        .critical_speeds
                        .settings()
                        .expect("critical speeds ran, so they are on"),
                )
            }),
            response: outcome
                .response
                .as_ref()
                .zip(settings.response.as_ref())
                .map(|(r, s)| {
                    let profile = analysis
                        .response
                        .settings()
                        .expect("the response ran, so it is on")
                        .profile;
                    let options = ResponseOptions {
                        steady_window_s: s.steady_window_s,
                        peaks: s.peaks,
                        max_points: job.max_points,
                        extrema: job.trace_extrema,
                        spectrum_max_hz: 200f64.min(0.5 * job.sample_rate),
                    };
                    ResponseSection::new(r, &profile, &options)
                }),
            verification: outcome
                .verification
                .as_ref()
                .map(|v| VerificationSection::new(v, verification_rpm(), Case::Balanced)),
            verification_unbalanced: outcome
                .verification_unbalanced
                .as_ref()
                .map(|v| VerificationSection::new(v, verification_rpm(), Case::Unbalanced)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pipeline::{CaseResponse, ResponseOutcome};

    fn case(case: Case, scale: f64) -> CaseResponse {
        let wave = |f: f64, phase: f64| -> Vec<f64> {
            (0..4000)
                .map(|k| scale * (f * k as f64 * 1e-3 + phase).sin())
                .collect()
        };
        CaseResponse {
            case,
            velocity: [wave(0.7, 0.0), wave(1.3, 0.4), wave(2.1, 1.0)],
            angular_velocity: [wave(0.5, 0.2), wave(0.9, 0.3), wave(1.7, 0.1)],
            mount_forces: (0..4)
                .map(|m| {
                    (0..4000)
                        .map(|k| {
                            Vector3::new(scale * (k as f64 * 1e-3 + m as f64).cos(), scale, 0.0)
                        })
                        .collect()
                })
                .collect(),
        }
    }

    fn options(max_points: usize) -> ResponseOptions {
        ResponseOptions {
            steady_window_s: 0.5,
            peaks: 3,
            max_points,
            extrema: false,
            spectrum_max_hz: 200.0,
        }
    }

    #[test]
    fn a_fifth_of_the_excitation_reduces_every_rms_by_80_percent() {
        // The response is linear in the excitation: scaling every series by 0.2 is what a
        // balanced case of 0.2·F gives, and every reduction is 80 % to rounding.
        let outcome = ResponseOutcome {
            dt: 1e-3,
            cases: vec![case(Case::Unbalanced, 1.0), case(Case::Balanced, 0.2)],
        };
        let profile = VsDto::default();
        let section = ResponseSection::new(&outcome, &profile, &options(500));
        let r = &section.reduction_pct.balanced;
        let all = [r.velocity, r.angular_velocity]
            .into_iter()
            .flat_map(|x| [x.x, x.y, x.z])
            .chain(r.mount_force.iter().copied());
        for pct in all {
            assert!((pct.unwrap() - 80.0).abs() < 1e-9, "{pct:?}");
        }
        assert!(section.cs_balanced.is_none() && section.reduction_pct.cs_balanced.is_none());
        assert_eq!(section.unbalanced.mount_force_rms_n.len(), 4);
    }

    #[test]
    fn velocities_are_reported_in_mm_s_and_traces_decimated() {
        let c = case(Case::Unbalanced, 1.0);
        let report = ResponseCase::new(&c, 1e-3, &options(300));
        let si = ChannelStats::of(c.velocity[0].iter().copied());
        assert!((report.rms_mm_s.x / si.rms - 1e3).abs() < 1e-9);
        assert!(report.traces.time_s.len() <= 300);
        assert_eq!(
            report.traces.velocity_mm_s.x.len(),
            report.traces.time_s.len()
        );
        assert_eq!(
            report.traces.mount_force_n[0].len(),
            report.traces.time_s.len()
        );
        assert!(report.peak_mm_s.x >= report.rms_mm_s.x);
    }

    #[test]
    fn db_of_one_si_unit_is_zero_and_an_exact_zero_is_floored() {
        assert_eq!(db(1.0), 0.0);
        assert!((db(10.0) - 20.0).abs() < 1e-12);
        assert_eq!(db(0.0), -6000.0);
    }
}
