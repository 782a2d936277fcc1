//! The shaking wrench on the block and its affine decomposition in the counterweight
//! masses (SPEC §2):
//!
//!   F_sh = −Σ m_i a_i,   T_sh = −Σ [ (r_i − r_cog) × m_i a_i + I_i α_i n_i ],
//!   F(t; μ) = F0(t) + Σ_j μ_j G_j(t).
//!
//! F0 is the wrench of the six links, G_j the wrench of counterweight j per kilogram.
//! Forces in N, moments in N·m (reported in N·mm at the boundary), engine frame.

use super::fourbar::FourBarState;
use super::placement::Frame;
use crate::model::{Counterweight, Link, Mechanism, SpeedProfile};
use nalgebra::{Complex, Vector3};

/// Component order of a wrench sample: Fx, Fy, Fz (N), Tx, Ty, Tz (N·m).
pub const COMPONENTS: [&str; 6] = ["Fx", "Fy", "Fz", "Tx", "Ty", "Tz"];

/// F0 and the G_j sampled at t_k = k / fs, stored column-wise: series (basis, component)
/// is contiguous, basis 0 = F0 and basis j + 1 = G_j.
#[derive(Debug, Clone, PartialEq)]
pub struct Decomposition {
    samples: usize,
    sample_rate: f64,
    bases: usize,
    data: Vec<f64>,
}

/// In-plane force and its moment about the local origin, summed over bodies in a
/// mechanism's local frame before mapping to the engine frame once.
#[derive(Debug, Clone, Copy, Default)]
struct LocalWrench {
    force: [f64; 2],
    moment: Vector3<f64>,
}

impl LocalWrench {
    /// Adds a body of mass `mass` at local point `r` in plane `z` with acceleration `acc`,
    /// plus its spin term I·α about the local normal.
    fn add(&mut self, mass: f64, r: Complex<f64>, z: f64, acc: Complex<f64>, spin: f64) {
        let (fx, fy) = (-mass * acc.re, -mass * acc.im);
        self.force[0] += fx;
        self.force[1] += fy;
        // (r_x, r_y, z) × (f_x, f_y, 0)
        self.moment += Vector3::new(-z * fy, z * fx, r.re * fy - r.im * fx - spin);
    }

    /// Engine-frame wrench about the block's centre of gravity. For orthogonal L,
    /// (L u) × (L v) = det(L)·L (u × v), so the local moment maps by det(L)·L, and the
    /// shift from the local origin to the COG adds (offset − cog) × F.
    fn to_engine(self, frame: &Frame, arm: &Vector3<f64>) -> [f64; 6] {
        let f = frame.vector(self.force);
        let t = frame.linear * self.moment * frame.handedness + arm.cross(&f);
        [f.x, f.y, f.z, t.x, t.y, t.z]
    }
}

impl Decomposition {
    /// Runs the kinematics once over `profile` and records F0 and every G_j.
    pub fn compute(
        mechanism: &Mechanism,
        counterweights: &[Counterweight],
        cog: &Vector3<f64>,
        profile: &SpeedProfile,
        sample_rate: f64,
    ) -> Decomposition {
        let samples = profile.sample_count(sample_rate);
        let bases = counterweights.len() + 1;
        let mut data = vec![0.0; bases * 6 * samples];
        let frames = mechanism.placements.map(|p| Frame::new(mechanism, &p));
        let arms = frames.map(|f| f.offset - cog);
        let linkage = &mechanism.linkage;
        for k in 0..samples {
            let crank = profile.crank_motion(k as f64 / sample_rate);
            let mut links_total = [0.0; 6];
            for (m, frame) in frames.iter().enumerate() {
                let state = FourBarState::solve(
                    linkage,
                    frame.phase + crank.angle,
                    crank.speed,
                    crank.acceleration,
                );
                let mut local = LocalWrench::default();
                for link in Link::ALL {
                    let body = mechanism.body(link);
                    let (r, a) = state.point_acceleration(linkage, link, body.cog);
                    let spin = body.inertia * state.angular_acceleration(link);
                    local.add(body.mass, r, frame.planes.of(link), a, spin);
                }
                let w = local.to_engine(frame, &arms[m]);
                for c in 0..6 {
                    links_total[c] += w[c];
                }
                for (j, cw) in counterweights.iter().enumerate() {
                    if cw.mechanism != m {
                        continue;
                    }
                    let (r, a) = state.point_acceleration(linkage, cw.link, cw.position);
                    let mut unit = LocalWrench::default();
                    unit.add(1.0, r, frame.planes.of(cw.link), a, 0.0);
                    let g = unit.to_engine(frame, &arms[m]);
                    for c in 0..6 {
                        data[((j + 1) * 6 + c) * samples + k] = g[c];
                    }
                }
            }
            for c in 0..6 {
                data[c * samples + k] = links_total[c];
            }
        }
        Decomposition {
            samples,
            sample_rate,
            bases,
            data,
        }
    }

    pub fn samples(&self) -> usize {
        self.samples
    }

    pub fn sample_rate(&self) -> f64 {
        self.sample_rate
    }

    /// Number of counterweights J.
    pub fn counterweights(&self) -> usize {
        self.bases - 1
    }

    /// One component of one basis: basis 0 = F0, basis j + 1 = G_j.
    pub fn series(&self, basis: usize, component: usize) -> &[f64] {
        let start = (basis * 6 + component) * self.samples;
        &self.data[start..start + self.samples]
    }

    /// F(t_k; μ) = F0(t_k) + Σ μ_j G_j(t_k).
    pub fn wrench(&self, masses: &[f64], k: usize) -> [f64; 6] {
        debug_assert_eq!(masses.len(), self.counterweights());
        let mut w = [0.0; 6];
        for (c, wc) in w.iter_mut().enumerate() {
            *wc = self.series(0, c)[k];
            for (j, mu) in masses.iter().enumerate() {
                *wc += mu * self.series(j + 1, c)[k];
            }
        }
        w
    }

    /// The whole time series of one component for masses μ.
    pub fn component(&self, masses: &[f64], component: usize) -> Vec<f64> {
        let mut out = self.series(0, component).to_vec();
        for (j, mu) in masses.iter().enumerate() {
            for (o, g) in out.iter_mut().zip(self.series(j + 1, component)) {
                *o += mu * g;
            }
        }
        out
    }
}
