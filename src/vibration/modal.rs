//! Modal analysis: K φ = ω² M φ (SDOF view of each mode, paper eqs. 19–20).

use nalgebra::{Matrix6, Vector6};
use std::f64::consts::PI;

use super::matrices::generalised_eigen;
use super::{System, VibrationError};
use crate::domain::Dof;

/// One natural mode of the block on its mounts.
#[derive(Debug, Clone, PartialEq)]
pub struct Mode {
    /// 1-based mode number, in ascending frequency.
    pub number: usize,
    /// f_r = ω_r / 2π (Hz).
    pub frequency_hz: f64,
    /// ω_r (rad/s), eq. (19) of the mode's SDOF: ω_r² = φ_rᵀKφ_r with φ_rᵀMφ_r = 1.
    pub omega_rad_s: f64,
    /// ζ_r = φ_rᵀCφ_r / (2ω_r), eq. (20) of the mode's SDOF (off-diagonal modal damping
    /// terms are ignored here; the FRF uses the full C).
    pub damping_ratio: f64,
    /// Mass-normalised shape φ_r in SI (m and rad per √kg): φ_rᵀ M φ_r = 1.
    pub shape: [f64; 6],
    /// Kinetic energy share of each DOF, 100·φ_j (Mφ)_j / (φᵀMφ) (%); sums to 100.
    pub energy_pct: [f64; 6],
    /// The DOF with the largest energy share.
    pub dominant: Dof,
}

/// The six modes, sorted by frequency.
#[derive(Debug, Clone, PartialEq)]
pub struct Modal {
    pub modes: Vec<Mode>,
}

impl Modal {
    /// Φ with the mass-normalised shapes as columns.
    pub fn shapes(&self) -> Matrix6<f64> {
        let mut phi = Matrix6::zeros();
        for (j, mode) in self.modes.iter().enumerate() {
            phi.set_column(j, &Vector6::from(mode.shape));
        }
        phi
    }

    pub fn frequencies_hz(&self) -> Vec<f64> {
        self.modes.iter().map(|m| m.frequency_hz).collect()
    }
}

/// Solves the generalised symmetric eigenproblem by Cholesky reduction with a bounded
/// symmetric eigen solver. Repeated frequencies (the preset's three translations coincide)
/// get an M-orthonormal basis of their eigenspace.
pub fn modal(system: &System) -> Result<Modal, VibrationError> {
    let (omega_sq, shapes) = generalised_eigen(&system.m, &system.k)?;
    let modes = (0..6)
        .map(|r| {
            let phi: Vector6<f64> = shapes.column(r).into_owned();
            let omega = omega_sq[r].max(0.0).sqrt();
            let mphi = system.m * phi;
            let norm = phi.dot(&mphi);
            let mut energy_pct = [0.0; 6];
            for (j, e) in energy_pct.iter_mut().enumerate() {
                *e = 100.0 * phi[j] * mphi[j] / norm;
            }
            let dominant = (0..6)
                .max_by(|&a, &b| energy_pct[a].total_cmp(&energy_pct[b]))
                .map_or(Dof::X, |j| Dof::ALL[j]);
            let damping_ratio = if omega > 0.0 {
                phi.dot(&(system.c * phi)) / (2.0 * omega)
            } else {
                0.0
            };
            Mode {
                number: r + 1,
                frequency_hz: omega / (2.0 * PI),
                omega_rad_s: omega,
                damping_ratio,
                shape: phi.into(),
                energy_pct,
                dominant,
            }
        })
        .collect();
    Ok(Modal { modes })
}
