//! Frequency response: receptance H(ω) = (K − ω²M + iωC)⁻¹ and mobility Y(ω) = iω·H(ω)
//!, paper eqs. 21–29, solved directly so that any damping matrix is exact.

use nalgebra::{Complex, Matrix6, SMatrix, Vector3};
use std::f64::consts::PI;

use super::matrices::point_transform;
use super::{Modal, System, VibrationError};
use crate::domain::Output;

type C64 = Complex<f64>;

/// Linear frequency grid (default 0.5–100 Hz, 2000 points).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrequencyGrid {
    pub f_min_hz: f64,
    pub f_max_hz: f64,
    pub points: usize,
}

impl Default for FrequencyGrid {
    fn default() -> Self {
        FrequencyGrid {
            f_min_hz: 0.5,
            f_max_hz: 100.0,
            points: 2000,
        }
    }
}

impl FrequencyGrid {
    /// The grid frequencies (Hz): f_min + j·(f_max − f_min)/(points − 1).
    pub fn frequencies_hz(&self) -> Result<Vec<f64>, VibrationError> {
        let invalid = |name, value, reason| VibrationError::InvalidParameter {
            name,
            value,
            reason,
        };
        if !(self.f_min_hz.is_finite() && self.f_min_hz > 0.0) {
            return Err(invalid("f_min_hz", self.f_min_hz, "must be finite and > 0"));
        }
        if !(self.f_max_hz.is_finite() && self.f_max_hz > self.f_min_hz) {
            return Err(invalid(
                "f_max_hz",
                self.f_max_hz,
                "must be finite and > f_min_hz",
            ));
        }
        if self.points < 3 {
            return Err(invalid("points", self.points as f64, "must be at least 3"));
        }
        let step = (self.f_max_hz - self.f_min_hz) / (self.points - 1) as f64;
        Ok((0..self.points)
            .map(|j| self.f_min_hz + step * j as f64)
            .collect())
    }
}

/// Z(ω) = K − ω²M + iωC (N/m), the dynamic stiffness.
pub fn dynamic_stiffness(system: &System, omega: f64) -> Matrix6<C64> {
    Matrix6::from_fn(|i, j| {
        C64::new(
            system.k[(i, j)] - omega * omega * system.m[(i, j)],
            omega * system.c[(i, j)],
        )
    })
}

/// H(ω) = Z(ω)⁻¹ at the centre of gravity (m/N, rad/(N·m) blocks); None if Z is singular.
pub fn receptance(system: &System, omega: f64) -> Option<Matrix6<C64>> {
    dynamic_stiffness(system, omega).lu().try_inverse()
}

/// Driving-point mobilities [Yx, Yy, Yz] ((m/s)/N) at `point` (m, relative to the centre
/// of gravity): the velocity of the point in direction e per unit force at the point in
/// direction e, Y_e = iω·eᵀ T H(ω) Tᵀ e with T = [I₃, −[r]×].
pub fn point_mobility(system: &System, point: &Vector3<f64>, omega: f64) -> Option<[C64; 3]> {
    let t = point_transform(point);
    let rhs: SMatrix<C64, 6, 3> = t.transpose().map(|v| C64::new(v, 0.0));
    let x = dynamic_stiffness(system, omega).lu().solve(&rhs)?;
    let tc = t.map(|v| C64::new(v, 0.0));
    let u = tc * x;
    let iw = C64::new(0.0, omega);
    Some([iw * u[(0, 0)], iw * u[(1, 1)], iw * u[(2, 2)]])
}

/// Maximises a function on [a, b] by golden-section search, `max_iter` bounded; the
/// caller brackets a single maximum (here: the grid neighbours of a grid maximum).
pub fn refine_maximum(f: impl Fn(f64) -> f64, a: f64, b: f64, max_iter: usize) -> (f64, f64) {
    let inv_phi = (5f64.sqrt() - 1.0) / 2.0;
    let (mut a, mut b) = (a, b);
    let mut c = b - inv_phi * (b - a);
    let mut d = a + inv_phi * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..max_iter {
        if (b - a).abs() <= 1e-12 * b.abs().max(1.0) {
            break;
        }
        if fc > fd {
            b = d;
            d = c;
            fd = fc;
            c = b - inv_phi * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + inv_phi * (b - a);
            fd = f(d);
        }
    }
    let x = 0.5 * (a + b);
    (x, f(x))
}

/// One output's mobility over the grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Mobility {
    pub output: Output,
    /// Y(ω) ((m/s)/N) at each grid frequency; arg Y is the angle by which the velocity
    /// leads the force.
    pub values: Vec<Complex<f64>>,
}

/// A resonance peak of one output, refined between grid points.
#[derive(Debug, Clone, PartialEq)]
pub struct FrfPeak {
    pub output: Output,
    pub frequency_hz: f64,
    /// |Y| at the peak ((m/s)/N).
    pub magnitude: f64,
}

/// A row of the paper's Table 5.
#[derive(Debug, Clone, PartialEq)]
pub struct ModalComparison {
    /// 1-based mode number.
    pub mode: usize,
    pub modal_hz: f64,
    /// The nearest FRF peak of any output; None when no output has a peak.
    pub frf_hz: Option<f64>,
    /// 100·(frf_hz − modal_hz)/modal_hz (%).
    pub diff_pct: Option<f64>,
}

/// Contribution of one mode to one output by modal superposition (paper Fig. 7):
/// Y_e^r(ω) = iω (eᵀTφ_r)² / (ω_r² − ω² + 2iζ_rω_rω).
#[derive(Debug, Clone, PartialEq)]
pub struct ModeParticipation {
    pub mode: usize,
    pub output: Output,
    /// |Y_e^r| ((m/s)/N) at each grid frequency.
    pub magnitude: Vec<f64>,
}

/// Full 6×6 mobility magnitudes |iω H(ω)| at the centre of gravity, one matrix per grid
/// frequency, in SI ((m/s)/N, (m/s)/(N·m), (rad/s)/N, (rad/s)/(N·m)).
#[derive(Debug, Clone, PartialEq)]
pub struct CogMobility {
    pub magnitude: Vec<[[f64; 6]; 6]>,
}

/// FRF result.
#[derive(Debug, Clone, PartialEq)]
pub struct Frf {
    /// The driving point (m, relative to the centre of gravity).
    pub point: [f64; 3],
    pub frequencies_hz: Vec<f64>,
    /// Yx, Yy, Yz.
    pub outputs: Vec<Mobility>,
    pub cog: Option<CogMobility>,
    /// Peaks of all outputs, ascending in frequency.
    pub peaks: Vec<FrfPeak>,
    pub table: Vec<ModalComparison>,
    pub participation: Vec<ModeParticipation>,
}

/// Golden-section iterations for a peak: the bracket shrinks by 0.618 per step, 80 steps
/// take a 0.1 Hz bracket below 1e-12 Hz.
const PEAK_REFINE_ITER: usize = 80;

/// Driving-point FRF at `point` on `grid`, its refined peaks, Table 5 against `modal`, the
/// modal participation in `participation_output`, and optionally the full COG matrix.
pub fn frf(
    system: &System,
    point: Vector3<f64>,
    grid: &FrequencyGrid,
    full_matrix: bool,
    modal: &Modal,
    participation_output: Output,
) -> Result<Frf, VibrationError> {
    if !point.iter().all(|v| v.is_finite()) {
        return Err(VibrationError::NonFinite {
            name: "frf.point".into(),
        });
    }
    let frequencies_hz = grid.frequencies_hz()?;
    let n = frequencies_hz.len();
    let mut mags = vec![vec![0.0; n]; 3];
    let mut outputs: Vec<Mobility> = Output::ALL
        .iter()
        .map(|&output| Mobility {
            output,
            values: Vec::with_capacity(n),
        })
        .collect();
    let mut cog = full_matrix.then(|| CogMobility {
        magnitude: Vec::with_capacity(n),
    });
    for (j, &f) in frequencies_hz.iter().enumerate() {
        let omega = 2.0 * PI * f;
        let y = point_mobility(system, &point, omega)
            .ok_or(VibrationError::SingularDynamicStiffness { omega })?;
        for d in 0..3 {
            mags[d][j] = y[d].norm();
            outputs[d].values.push(y[d]);
        }
        if let Some(cog) = cog.as_mut() {
            let h = receptance(system, omega)
                .ok_or(VibrationError::SingularDynamicStiffness { omega })?;
            let mut m = [[0.0; 6]; 6];
            for (r, row) in m.iter_mut().enumerate() {
                for (c, v) in row.iter_mut().enumerate() {
                    *v = omega * h[(r, c)].norm();
                }
            }
            cog.magnitude.push(m);
        }
    }
    let mut peaks = Vec::new();
    for output in Output::ALL {
        let d = output.axis().index();
        let mag = &mags[d];
        for j in 1..n - 1 {
            if mag[j] > mag[j - 1] && mag[j] >= mag[j + 1] {
                let value = |f: f64| {
                    point_mobility(system, &point, 2.0 * PI * f).map_or(0.0, |y| y[d].norm())
                };
                let (f, m) = refine_maximum(
                    value,
                    frequencies_hz[j - 1],
                    frequencies_hz[j + 1],
                    PEAK_REFINE_ITER,
                );
                peaks.push(FrfPeak {
                    output,
                    frequency_hz: f,
                    magnitude: m,
                });
            }
        }
    }
    peaks.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
    let table = modal
        .modes
        .iter()
        .map(|mode| {
            let nearest = peaks.iter().map(|p| p.frequency_hz).min_by(|a, b| {
                (a - mode.frequency_hz)
                    .abs()
                    .total_cmp(&(b - mode.frequency_hz).abs())
            });
            ModalComparison {
                mode: mode.number,
                modal_hz: mode.frequency_hz,
                frf_hz: nearest,
                diff_pct: nearest.map(|f| 100.0 * (f - mode.frequency_hz) / mode.frequency_hz),
            }
        })
        .collect();
    let participation = participation(&point, &frequencies_hz, modal, participation_output);
    Ok(Frf {
        point: point.into(),
        frequencies_hz,
        outputs,
        cog,
        peaks,
        table,
        participation,
    })
}

/// Modal superposition terms of each mode in one driving-point output (SI, complex).
pub(crate) fn modal_terms(
    point: &Vector3<f64>,
    modal: &Modal,
    output: Output,
    omega: f64,
) -> Vec<C64> {
    let t = point_transform(point);
    let row = t.row(output.axis().index());
    modal
        .modes
        .iter()
        .map(|mode| {
            let psi: f64 = (0..6).map(|k| row[k] * mode.shape[k]).sum();
            let wr = mode.omega_rad_s;
            let den = C64::new(
                wr * wr - omega * omega,
                2.0 * mode.damping_ratio * wr * omega,
            );
            C64::new(0.0, omega) * psi * psi / den
        })
        .collect()
}

fn participation(
    point: &Vector3<f64>,
    frequencies_hz: &[f64],
    modal: &Modal,
    output: Output,
) -> Vec<ModeParticipation> {
    let mut out: Vec<ModeParticipation> = modal
        .modes
        .iter()
        .map(|m| ModeParticipation {
            mode: m.number,
            output,
            magnitude: Vec::with_capacity(frequencies_hz.len()),
        })
        .collect();
    for &f in frequencies_hz {
        for (p, term) in out
            .iter_mut()
            .zip(modal_terms(point, modal, output, 2.0 * PI * f))
        {
            p.magnitude.push(term.norm());
        }
    }
    out
}
