//! Result-document sections of the vibration analyses (SPEC §5 table: `modal`, `frf`,
//! `critical_speeds`, `response`, `verification`). Velocities in mm/s, frequencies in Hz,
//! mobility in dB re 1 (m/s)/N, points in mm.

use crate::vibration::{
    self, CaseSummary, ChannelStats, FrfPeak, ModalComparison, Mode, SpectralPeak,
};
use serde::Serialize;
use std::collections::BTreeMap;

/// A value per axis.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct Xyz<T> {
    pub x: T,
    pub y: T,
    pub z: T,
}

impl<T: Clone> Xyz<T> {
    pub fn from_array(a: [T; 3]) -> Xyz<T> {
        let [x, y, z] = a;
        Xyz { x, y, z }
    }
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ModalSection {
    pub modes: Vec<Mode>,
    /// Every mount's position relative to the centre of gravity (mm): the outline the
    /// mode-shape plot displaces.
    pub mount_positions_mm: Vec<[f64; 3]>,
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct FrfOutput {
    pub magnitude_db: Vec<f64>,
    pub phase_deg: Vec<f64>,
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Participation {
    pub output: &'static str,
    /// Per mode (1-based), |Y_e^r| in dB on the FRF grid.
    pub modes: Vec<ParticipationCurve>,
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ParticipationCurve {
    pub mode: usize,
    pub magnitude_db: Vec<f64>,
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct FrfSection {
    /// Driving point in the engine frame (mm).
    pub point_mm: [f64; 3],
    pub frequencies_hz: Vec<f64>,
    pub outputs: BTreeMap<&'static str, FrfOutput>,
    /// Refined peak frequencies of all outputs, ascending.
    pub peaks_hz: Vec<f64>,
    pub peaks: Vec<FrfPeak>,
    /// Table 5: every mode against the nearest FRF peak.
    pub table: Vec<ModalComparison>,
    pub participation: Participation,
    /// With `full_matrix`: 6×6 COG mobility magnitudes (dB) per grid frequency.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cog_magnitude_db: Option<Vec<[[f64; 6]; 6]>>,
}

impl FrfSection {
    pub fn new(frf: vibration::Frf, point_mm: [f64; 3]) -> FrfSection {
        let mut peaks_hz: Vec<f64> = frf.peaks.iter().map(|p| p.frequency_hz).collect();
        peaks_hz.sort_by(f64::total_cmp);
        let output = frf.participation.first().map_or("Yx", |p| p.output);
        FrfSection {
            point_mm,
            frequencies_hz: frf.frequencies_hz,
            outputs: frf
                .outputs
                .into_iter()
                .map(|c| {
                    (
                        c.output,
                        FrfOutput {
                            magnitude_db: c.magnitude_db,
                            phase_deg: c.phase_deg,
                        },
                    )
                })
                .collect(),
            peaks_hz,
            peaks: frf.peaks,
            table: frf.table,
            participation: Participation {
                output,
                modes: frf
                    .participation
                    .into_iter()
                    .map(|p| ParticipationCurve {
                        mode: p.mode,
                        magnitude_db: p.magnitude_db,
                    })
                    .collect(),
            },
            cog_magnitude_db: frf.cog.map(|c| c.magnitude_db),
        }
    }
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct CriticalSpeedsSection {
    pub rpm_range: [f64; 2],
    pub max_order: u32,
    pub margin_pct: f64,
    pub crossings: Vec<vibration::Crossing>,
    pub safe_bands_rpm: Vec<[f64; 2]>,
}

/// One excitation case of the time response.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ResponseCase {
    pub rms_mm_s: Xyz<f64>,
    pub peak_mm_s: Xyz<f64>,
    pub angular_rms_rad_s: Xyz<f64>,
    pub angular_peak_rad_s: Xyz<f64>,
    /// RMS of |force| each mount transmits to the ground, per mount (N).
    pub mount_force_rms_n: Vec<f64>,
    pub mount_force_peak_n: Vec<f64>,
    /// Dominant peaks of the velocity spectra over the steady window, by amplitude.
    pub spectrum_peaks_hz: Vec<f64>,
    pub spectrum_peaks: Vec<SpectralPeak>,
    /// Amplitude spectra of the COG velocities over the steady window (Fig. 10).
    pub spectrum: Spectrum,
    pub traces: ResponseTraces,
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Spectrum {
    pub window_s: f64,
    pub frequencies_hz: Vec<f64>,
    pub amplitude_mm_s: Xyz<Vec<f64>>,
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ResponseTraces {
    pub time_s: Vec<f64>,
    pub velocity_mm_s: Xyz<Vec<f64>>,
    pub angular_velocity_rad_s: Xyz<Vec<f64>>,
    pub mount_force_n: Vec<Vec<f64>>,
}

fn stats(s: &[ChannelStats; 3], f: impl Fn(&ChannelStats) -> f64) -> Xyz<f64> {
    Xyz::from_array([f(&s[0]), f(&s[1]), f(&s[2])])
}

impl ResponseCase {
    pub fn new(case: CaseSummary) -> ResponseCase {
        let s = case.summary;
        let mut by_amplitude = s.spectrum.peaks.clone();
        by_amplitude.sort_by(|a, b| b.amplitude_mm_s.total_cmp(&a.amplitude_mm_s));
        let mut spectrum_peaks_hz: Vec<f64> = Vec::new();
        for p in &by_amplitude {
            // The same line seen in several components is one peak.
            if !spectrum_peaks_hz
                .iter()
                .any(|f| (f - p.frequency_hz).abs() < 0.5 / s.spectrum.window_s)
            {
                spectrum_peaks_hz.push(p.frequency_hz);
            }
        }
        let [ax, ay, az] = s.spectrum.amplitude_mm_s;
        let [vx, vy, vz] = s.traces.velocity_mm_s;
        let [wx, wy, wz] = s.traces.angular_velocity_rad_s;
        ResponseCase {
            rms_mm_s: stats(&s.velocity_mm_s, |c| c.rms),
            peak_mm_s: stats(&s.velocity_mm_s, |c| c.peak),
            angular_rms_rad_s: stats(&s.angular_velocity_rad_s, |c| c.rms),
            angular_peak_rad_s: stats(&s.angular_velocity_rad_s, |c| c.peak),
            mount_force_rms_n: s.mount_forces.iter().map(|m| m.magnitude_n.rms).collect(),
            mount_force_peak_n: s.mount_forces.iter().map(|m| m.magnitude_n.peak).collect(),
            spectrum_peaks_hz,
            spectrum_peaks: s.spectrum.peaks,
            spectrum: Spectrum {
                window_s: s.spectrum.window_s,
                frequencies_hz: s.spectrum.frequencies_hz,
                amplitude_mm_s: Xyz {
                    x: ax,
                    y: ay,
                    z: az,
                },
            },
            traces: ResponseTraces {
                time_s: s.traces.time_s,
                velocity_mm_s: Xyz {
                    x: vx,
                    y: vy,
                    z: vz,
                },
                angular_velocity_rad_s: Xyz {
                    x: wx,
                    y: wy,
                    z: wz,
                },
                mount_force_n: s.traces.mount_force_n,
            },
        }
    }
}

/// Reductions of one case against the unbalanced one (%).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ResponseReduction {
    pub velocity: Xyz<Option<f64>>,
    pub angular_velocity: Xyz<Option<f64>>,
    pub mount_force: Vec<Option<f64>>,
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ResponseSection {
    /// The response profile's crank speed: ramp, then hold (rpm, s).
    pub profile: crate::model::VsDto,
    pub dt_s: f64,
    pub unbalanced: ResponseCase,
    pub balanced: ResponseCase,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cs_balanced: Option<ResponseCase>,
    /// Per case against `unbalanced`: (unbalanced − case)/unbalanced·100 of the RMS.
    pub reduction_pct: BTreeMap<&'static str, ResponseReduction>,
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct VerificationSection {
    pub rpm: f64,
    /// The excitation verified: the balanced masses of the result.
    pub excitation: &'static str,
    pub start: vibration::Start,
    pub settle_s: f64,
    pub window_s: f64,
    pub time_domain_rms_mm_s: Xyz<f64>,
    pub harmonic_rms_mm_s: Xyz<f64>,
    pub diff_pct: Xyz<f64>,
}

impl VerificationSection {
    pub fn new(v: vibration::Verification) -> VerificationSection {
        VerificationSection {
            rpm: v.rpm,
            excitation: "balanced",
            start: v.start,
            settle_s: v.settle_s,
            window_s: v.window_s,
            time_domain_rms_mm_s: Xyz::from_array(v.time_domain_rms_mm_s),
            harmonic_rms_mm_s: Xyz::from_array(v.harmonic_rms_mm_s),
            diff_pct: Xyz::from_array(v.diff_pct),
        }
    }
}

/// All vibration sections; each is absent when switched off in `analysis`.
#[derive(Debug, Clone, Default, Serialize, PartialEq)]
pub struct VibrationSections {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub modal: Option<ModalSection>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frf: Option<FrfSection>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub critical_speeds: Option<CriticalSpeedsSection>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub response: Option<ResponseSection>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub verification: Option<VerificationSection>,
}
