//! RMS of the shaking wrench for any counterweight masses without re-running kinematics.
//!
//! For each component c the samples form an N×(J+1) matrix A_c = [F0_c, G_1c … G_Jc] and
//! the component at masses μ is A_c·μ̃ with μ̃ = [1, μ]. With the thin QR A_c = Q_c R_c,
//! Σ_k F_c(t_k)² = |R_c μ̃|², an O(J²) evaluation. The R factor is used rather than the
//! Gram matrix A_cᵀA_c because μ̃ᵀGμ̃ loses half the digits when the wrench nearly
//! cancels (a balanced engine): its rounding error is ε·|A|²|μ̃|², which after the square
//! root is √ε relative, while |R μ̃| keeps ε.

use super::wrench::Decomposition;
use nalgebra::{DMatrix, DVector};

/// RMS values in SI (N, N·m), indexed by [`crate::domain::Component::index`]: the six
/// components, then the norms |F| and |T|.
pub type RmsValues = [f64; 8];

/// The RMS table from the six sums of squares over `samples` samples.
pub(crate) fn rms_from_sums(ss: &[f64; 6], samples: usize) -> RmsValues {
    let n = samples.max(1) as f64;
    let mut out = [0.0; 8];
    for c in 0..6 {
        out[c] = (ss[c] / n).sqrt();
    }
    out[6] = ((ss[0] + ss[1] + ss[2]) / n).sqrt();
    out[7] = ((ss[3] + ss[4] + ss[5]) / n).sqrt();
    out
}

#[derive(Debug, Clone, PartialEq)]
pub struct RmsForms {
    samples: usize,
    /// R factor per component, min(N, J+1) × (J+1), upper triangular.
    factors: [DMatrix<f64>; 6],
}

impl RmsForms {
    pub fn new(d: &Decomposition) -> RmsForms {
        let bases = d.counterweights() + 1;
        let factors = std::array::from_fn(|c| {
            let mut columns = crate::prefaulted(d.samples() * bases);
            for b in 0..bases {
                columns.extend_from_slice(d.series(b, c));
            }
            super::qr::householder_r(d.samples(), bases, &mut columns)
        });
        RmsForms {
            samples: d.samples(),
            factors,
        }
    }

    pub fn samples(&self) -> usize {
        self.samples
    }

    pub fn counterweights(&self) -> usize {
        self.factors[0].ncols() - 1
    }

    /// R_c·μ̃: its squared norm is the sum of squares of component c over the samples.
    pub fn residual(&self, component: usize, masses: &[f64]) -> DVector<f64> {
        let r = &self.factors[component];
        DVector::from_fn(r.nrows(), |i, _| {
            let mut s = r[(i, 0)];
            for (j, mu) in masses.iter().enumerate() {
                s += r[(i, j + 1)] * mu;
            }
            s
        })
    }

    /// Σ_k F_c(t_k; μ)².
    pub fn sum_of_squares(&self, component: usize, masses: &[f64]) -> f64 {
        self.residual(component, masses).norm_squared()
    }

    /// RMS of Fx … Tz, |F| and |T| at masses μ (SI).
    pub fn table(&self, masses: &[f64]) -> RmsValues {
        let ss: [f64; 6] = std::array::from_fn(|c| self.sum_of_squares(c, masses));
        rms_from_sums(&ss, self.samples)
    }

    /// The R factors, for solvers that work on the quadratic forms directly.
    pub fn factor(&self, component: usize) -> &DMatrix<f64> {
        &self.factors[component]
    }
}
