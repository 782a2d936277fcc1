//! Verification (paper §3.3, Fig. 9): the steady-state COG velocity at constant speed from
//! time integration against the harmonic solution through the FRF.
//!
//! Harmonic solution: the periodic excitation F(t) = Σ_h c_h e^{iω_h t}, ω_h = 2πh/T, has
//! the steady-state velocity v(t) = Σ_h iω_h H(ω_h) c_h e^{iω_h t} (eqs. 21–23, 29), so by
//! Parseval RMS(v_j)² = Σ_{h≠0} |iω_h (H(ω_h) c_h)_j|².

use nalgebra::{Complex, Vector6};
use std::f64::consts::PI;

use super::frf::dynamic_stiffness;
use super::response::State;
use super::signal::forward_fft;
use super::{Discretised, Modal, System, VibrationError};
use crate::domain::VerificationStart;

/// Where the time integration starts: from rest after `settle_s` (s) of integration, or
/// from the periodic steady state (see [`VerificationStart`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Start {
    Rest { settle_s: f64 },
    PeriodicSteadyState,
}

impl Start {
    pub fn kind(self) -> VerificationStart {
        match self {
            Start::Rest { .. } => VerificationStart::Rest,
            Start::PeriodicSteadyState => VerificationStart::PeriodicSteadyState,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Verification {
    pub start: Start,
    /// Time integrated from the start before the comparison window (s).
    pub settle_s: f64,
    /// The comparison window, a whole number of excitation periods (s).
    pub window_s: f64,
    /// RMS of the centre of gravity's velocities over the window (m/s).
    pub time_domain_rms: [f64; 3],
    pub harmonic_rms: [f64; 3],
}

/// Time for every mode's free vibration to decay by `ratio`: ln(1/ratio) / min_r ζ_r ω_r (s).
/// Infinite for an undamped mode.
pub fn settling_time_s(modal: &Modal, ratio: f64) -> f64 {
    let slowest = modal
        .modes
        .iter()
        .map(|m| m.damping_ratio * m.omega_rad_s)
        .fold(f64::INFINITY, f64::min);
    (1.0 / ratio).ln() / slowest
}

/// `period` holds one period T of the excitation at a constant crank speed of one
/// revolution per `revolution_s` (s), sampled at the discretisation's dt: T =
/// period.len()·dt must be a whole number of revolutions (within dt/2). The system is integrated from rest for
/// `settle_s` plus a window of round(window_s/T) ≥ 1 periods, and the RMS over that window
/// is compared with the harmonic solution.
pub fn verification(
    system: &System,
    discretised: &Discretised,
    period: &[[f64; 6]],
    revolution_s: f64,
    start: Start,
    window_s: f64,
) -> Result<Verification, VibrationError> {
    let settle_s = match start {
        Start::Rest { settle_s } => settle_s,
        Start::PeriodicSteadyState => 0.0,
    };
    let invalid = |name, value, reason| VibrationError::InvalidParameter {
        name,
        value,
        reason,
    };
    let dt = discretised.dt;
    if !(revolution_s.is_finite() && revolution_s > 0.0) {
        return Err(invalid(
            "revolution_s",
            revolution_s,
            "must be finite and > 0",
        ));
    }
    if !(settle_s.is_finite() && settle_s >= 0.0) {
        return Err(invalid("settle_s", settle_s, "must be finite and ≥ 0"));
    }
    if !(window_s.is_finite() && window_s > 0.0) {
        return Err(invalid("window_s", window_s, "must be finite and > 0"));
    }
    let np = period.len();
    if np < 4 {
        return Err(invalid("period samples", np as f64, "need at least 4"));
    }
    if let Some(index) = period.iter().position(|f| !f.iter().all(|v| v.is_finite())) {
        return Err(VibrationError::NonFiniteExcitation { index });
    }
    let t_period = np as f64 * dt;
    let revolutions = (t_period / revolution_s).round();
    if revolutions < 1.0 || (t_period - revolutions * revolution_s).abs() > 0.5 * dt {
        return Err(invalid(
            "period samples",
            np as f64,
            "period.len()·dt must be a whole number of revolutions",
        ));
    }
    let harmonic = harmonic_rms(system, period, t_period)?;

    let periods = (window_s / t_period).round().max(1.0) as usize;
    let window_steps = periods * np;
    let settle_steps = (settle_s / t_period).ceil() as usize * np;
    let total = settle_steps + window_steps;
    let mut z = match start {
        Start::Rest { .. } => State::zeros(),
        Start::PeriodicSteadyState => periodic_state(discretised, period)?,
    };
    let mut sum_sq = [0.0; 3];
    for k in 0..total {
        if k >= settle_steps {
            for (c, s) in sum_sq.iter_mut().enumerate() {
                *s += z[6 + c] * z[6 + c];
            }
        }
        let f0 = Vector6::from(period[k % np]);
        let f1 = Vector6::from(period[(k + 1) % np]);
        z = discretised.step(&z, &f0, &f1);
    }
    Ok(Verification {
        start,
        settle_s: settle_steps as f64 * dt,
        window_s: window_steps as f64 * dt,
        time_domain_rms: sum_sq.map(|s| (s / window_steps as f64).sqrt()),
        harmonic_rms: harmonic,
    })
}

/// z₀ with z(T) = z₀ under the periodic excitation: z(T) = Φᴾ z₀ + d, so
/// z₀ = (I − Φᴾ)⁻¹ d. Φᴾ by repeated squaring (⌈log₂ P⌉ products of 12×12 matrices).
fn periodic_state(discretised: &Discretised, period: &[[f64; 6]]) -> Result<State, VibrationError> {
    let np = period.len();
    let mut d = State::zeros();
    for k in 0..np {
        let f0 = Vector6::from(period[k]);
        let f1 = Vector6::from(period[(k + 1) % np]);
        d = discretised.step(&d, &f0, &f1);
    }
    let (mut power, mut base, mut e) = (
        nalgebra::SMatrix::<f64, 12, 12>::identity(),
        discretised.phi,
        np,
    );
    while e > 0 {
        if e & 1 == 1 {
            power *= base;
        }
        base *= base;
        e >>= 1;
    }
    (nalgebra::SMatrix::<f64, 12, 12>::identity() - power)
        .lu()
        .solve(&d)
        .ok_or(VibrationError::InvalidParameter {
            name: "period",
            value: np as f64,
            reason: "an undamped mode makes the periodic steady state undefined",
        })
}

/// RMS (m/s) of the steady-state COG velocity under the periodic excitation `period`
/// of duration `t_period`, summed over its DFT harmonics 1…N/2.
fn harmonic_rms(
    system: &System,
    period: &[[f64; 6]],
    t_period: f64,
) -> Result<[f64; 3], VibrationError> {
    let np = period.len();
    let fft = forward_fft(np);
    let spectra: Vec<Vec<Complex<f64>>> = (0..6)
        .map(|j| {
            let mut buf: Vec<Complex<f64>> =
                period.iter().map(|f| Complex::new(f[j], 0.0)).collect();
            fft.process(&mut buf);
            buf
        })
        .collect();
    // c_h: the complex Fourier coefficient of harmonic h of each wrench component.
    let harmonics: Vec<Vector6<Complex<f64>>> = (0..=np / 2)
        .map(|h| Vector6::from_fn(|j, _| spectra[j][h] / np as f64))
        .collect();
    let mut sum_sq = [0.0; 3];
    for (h, rhs) in harmonics.iter().enumerate().skip(1) {
        // Harmonics h and N − h are conjugates and carry equal power; the Nyquist bin
        // (h = N/2 for even N) is its own conjugate and counts once.
        let weight = if 2 * h == np { 1.0 } else { 2.0 };
        let omega = 2.0 * PI * h as f64 / t_period;
        let x = dynamic_stiffness(system, omega)
            .lu()
            .solve(rhs)
            .ok_or(VibrationError::SingularDynamicStiffness { omega })?;
        for (c, s) in sum_sq.iter_mut().enumerate() {
            *s += weight * (omega * x[c].norm()).powi(2);
        }
    }
    Ok(sum_sq.map(f64::sqrt))
}
