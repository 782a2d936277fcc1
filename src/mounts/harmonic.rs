//! The forces the mounts transmit in the periodic steady state, by harmonics through the
//! frequency response (no time stepping).
//!
//! One period of the shaking wrench, F(t) = Σ_h c_h e^{iω_h t} (ω_h = 2πh/T, c_h its DFT
//! coefficients), drives the block to x_h = Z(ω_h)⁻¹ c_h with Z = K − ω²M + iωC
//! (paper eqs. 21–23). Mount i at r_i moves by u = T_i x and puts f_i = k_i u + c_i u̇ on
//! the ground, so f_i,h = (k_i + iω_h c_i) T_i x_h, and by Parseval
//! RMS|f_i|² = Σ_h w_h |f_i,h|² (w = 1 for the mean and the Nyquist bin, 2 for the
//! other harmonics, which stand for their conjugates too).

use super::space::mount_matrices;
use crate::domain::Mount;
use crate::vibration::{forward_fft, point_transform};
use nalgebra::{Complex, Matrix6, SMatrix, Vector6};
use std::f64::consts::PI;

type C64 = Complex<f64>;

/// A harmonic whose largest coefficient is below this fraction of the largest of its
/// group (forces or moments) is left out: its power is below 1e-20 of the largest, and a
/// smooth wrench's harmonics fall off geometrically.
const NEGLIGIBLE: f64 = 1e-10;

/// The excitation's harmonics that matter.
#[derive(Debug, Clone, PartialEq)]
pub struct Harmonics {
    /// (ω_h (rad/s), Parseval weight w_h, c_h (N, N·m)).
    pub terms: Vec<(f64, f64, Vector6<C64>)>,
    /// DFT bins of the period (N/2 + 1), for the record.
    pub bins: usize,
}

impl Harmonics {
    /// The harmonics of one period `period` (samples of [Fx, Fy, Fz, Tx, Ty, Tz] at a
    /// constant step) lasting `t_period` (s).
    pub fn new(period: &[[f64; 6]], t_period: f64) -> Harmonics {
        let np = period.len();
        let fft = forward_fft(np);
        let spectra: Vec<Vec<C64>> = (0..6)
            .map(|j| {
                let mut buf: Vec<C64> = period.iter().map(|f| C64::new(f[j], 0.0)).collect();
                fft.process(&mut buf);
                buf
            })
            .collect();
        let bins = np / 2 + 1;
        let coefficient = |h: usize| Vector6::from_fn(|j, _| spectra[j][h] / np as f64);
        let group_max = |h: usize, range: std::ops::Range<usize>| {
            range
                .map(|j| spectra[j][h].norm() / np as f64)
                .fold(0.0, f64::max)
        };
        let force_max = (0..bins).map(|h| group_max(h, 0..3)).fold(0.0, f64::max);
        let moment_max = (0..bins).map(|h| group_max(h, 3..6)).fold(0.0, f64::max);
        let terms = (0..bins)
            .filter(|&h| {
                group_max(h, 0..3) > NEGLIGIBLE * force_max
                    || group_max(h, 3..6) > NEGLIGIBLE * moment_max
            })
            .map(|h| {
                let weight = if h == 0 || 2 * h == np { 1.0 } else { 2.0 };
                (2.0 * PI * h as f64 / t_period, weight, coefficient(h))
            })
            .collect();
        Harmonics { terms, bins }
    }

    /// Each mount's RMS transmitted-force magnitude (N) for the design with mass matrix
    /// `m`, stiffness `k` and damping `c`; None when a dynamic stiffness is singular.
    pub fn mount_force_rms(
        &self,
        m: &Matrix6<f64>,
        k: &Matrix6<f64>,
        c: &Matrix6<f64>,
        mounts: &[Mount],
    ) -> Option<Vec<f64>> {
        let locals: Vec<_> = mounts
            .iter()
            .map(|mt| {
                let (kg, cg) = mount_matrices(mt);
                (kg, cg, point_transform(&mt.position))
            })
            .collect();
        let mut sum_sq = vec![0.0; mounts.len()];
        for (omega, weight, rhs) in &self.terms {
            let z = Matrix6::from_fn(|i, j| {
                C64::new(k[(i, j)] - omega * omega * m[(i, j)], omega * c[(i, j)])
            });
            let x = z.lu().solve(rhs)?;
            for ((kg, cg, t), s) in locals.iter().zip(sum_sq.iter_mut()) {
                let u: SMatrix<C64, 3, 1> = t.map(|v| C64::new(v, 0.0)) * x;
                let f = kg.map(|v| C64::new(v, 0.0)) * u + cg.map(|v| C64::new(0.0, omega * v)) * u;
                *s += weight * f.norm_squared();
            }
        }
        sum_sq
            .iter()
            .all(|s| s.is_finite())
            .then(|| sum_sq.iter().map(|s| s.sqrt()).collect())
    }
}
