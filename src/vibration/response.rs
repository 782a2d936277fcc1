//! Time response of the 12-state system z = [x, ẋ], discretised exactly for an
//! excitation that is linear between samples (first-order hold).
//!
//! ż = A z + B F, A = [[0, I], [−M⁻¹K, −M⁻¹C]], B = [[0], [M⁻¹]]. With F linear on
//! [t_k, t_k+1], exp([[A h, B h, 0], [0, 0, I], [0, 0, 0]]) = [[Φ, Γ₁, Γ₂], [0, I, I], [0, 0, I]]
//! and z_{k+1} = Φ z_k + (Γ₁ − Γ₂) F_k + Γ₂ F_{k+1}, exact up to rounding.

use nalgebra::{Cholesky, Matrix6, SMatrix, SVector, Vector3, Vector6};

use super::matrices::point_transform;
use super::{System, VibrationError};

pub type State = SVector<f64, 12>;

/// The exact discretisation at step `dt` (s).
#[derive(Debug, Clone, PartialEq)]
pub struct Discretised {
    pub dt: f64,
    /// Φ = e^{A dt}.
    pub phi: SMatrix<f64, 12, 12>,
    /// Γ₁ − Γ₂: weight of the excitation at the start of the step.
    pub gamma_start: SMatrix<f64, 12, 6>,
    /// Γ₂: weight of the excitation at the end of the step.
    pub gamma_end: SMatrix<f64, 12, 6>,
}

impl Discretised {
    pub fn new(system: &System, dt: f64) -> Result<Discretised, VibrationError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(VibrationError::InvalidParameter {
                name: "dt",
                value: dt,
                reason: "must be finite and > 0",
            });
        }
        let chol = Cholesky::new(system.m).ok_or(VibrationError::MassNotPositiveDefinite {
            min_eigenvalue: f64::NAN,
            dof: crate::domain::Dof::X,
        })?;
        let minv = chol.inverse();
        let minv_k = minv * system.k;
        let minv_c = minv * system.c;
        // Displacements are scaled by s = √‖M⁻¹K‖ so that both halves of the state have
        // the same magnitude (x·s ~ ẋ); the exponential's scaling-and-squaring then works
        // on a balanced matrix. The scaling is undone exactly below.
        let s = minv_k.norm().sqrt().max(1e-12);
        let mut aug = SMatrix::<f64, 24, 24>::zeros();
        aug.fixed_view_mut::<6, 6>(0, 6)
            .copy_from(&(Matrix6::identity() * (s * dt)));
        aug.fixed_view_mut::<6, 6>(6, 0)
            .copy_from(&(-minv_k * (dt / s)));
        aug.fixed_view_mut::<6, 6>(6, 6).copy_from(&(-minv_c * dt));
        aug.fixed_view_mut::<6, 6>(6, 12).copy_from(&(minv * dt));
        aug.fixed_view_mut::<6, 6>(12, 18)
            .copy_from(&Matrix6::identity());
        let e = aug.exp();
        if !e.iter().all(|v| v.is_finite()) {
            return Err(VibrationError::InvalidParameter {
                name: "dt",
                value: dt,
                reason: "the matrix exponential overflowed",
            });
        }
        let mut phi: SMatrix<f64, 12, 12> = e.fixed_view::<12, 12>(0, 0).into_owned();
        let mut g1: SMatrix<f64, 12, 6> = e.fixed_view::<12, 6>(0, 12).into_owned();
        let mut g2: SMatrix<f64, 12, 6> = e.fixed_view::<12, 6>(0, 18).into_owned();
        // Undo z̃ = D z, D = diag(s I, I): Φ = D⁻¹ Φ̃ D, Γ = D⁻¹ Γ̃.
        for i in 0..6 {
            for j in 0..12 {
                phi[(i, j)] /= s;
            }
            for j in 0..6 {
                g1[(i, j)] /= s;
                g2[(i, j)] /= s;
            }
        }
        for i in 0..12 {
            for j in 0..6 {
                phi[(i, j)] *= s;
            }
        }
        Ok(Discretised {
            dt,
            phi,
            gamma_start: g1 - g2,
            gamma_end: g2,
        })
    }

    /// z_{k+1} from z_k and the excitation F_k, F_{k+1} (N, N·m at the centre of gravity).
    #[inline]
    pub fn step(&self, z: &State, f_start: &Vector6<f64>, f_end: &Vector6<f64>) -> State {
        self.phi * z + self.gamma_start * f_start + self.gamma_end * f_end
    }
}

/// Integrates from rest (z₀ = 0) under `excitation` (one wrench [Fx, Fy, Fz, Tx, Ty, Tz]
/// in N and N·m per sample t_k = k·dt). Returns z_k = [x, ẋ] (m, rad, m/s, rad/s) for each
/// sample, the same count as the excitation.
pub fn simulate(
    discretised: &Discretised,
    excitation: &[[f64; 6]],
) -> Result<Vec<[f64; 12]>, VibrationError> {
    if let Some(index) = excitation
        .iter()
        .position(|f| !f.iter().all(|v| v.is_finite()))
    {
        return Err(VibrationError::NonFiniteExcitation { index });
    }
    let mut out = crate::prefaulted(excitation.len());
    if excitation.is_empty() {
        return Ok(out);
    }
    let mut z = State::zeros();
    out.push([0.0; 12]);
    for pair in excitation.windows(2) {
        z = discretised.step(&z, &Vector6::from(pair[0]), &Vector6::from(pair[1]));
        out.push(z.into());
    }
    Ok(out)
}

/// The force each mount transmits to the ground at each state, f_i = k_i u_i + c_i u̇_i in
/// the engine frame with u_i = δ + θ × r_i (N), per mount.
pub fn mount_forces(system: &System, states: &[[f64; 12]]) -> Vec<Vec<Vector3<f64>>> {
    system
        .mounts
        .iter()
        .map(|mount| {
            let t = point_transform(&mount.position);
            let mut forces = crate::prefaulted(states.len());
            forces.extend(states.iter().map(|z| {
                let x = Vector6::from_column_slice(&z[..6]);
                let v = Vector6::from_column_slice(&z[6..]);
                mount.stiffness * (t * x) + mount.damping * (t * v)
            }));
            forces
        })
        .collect()
}
