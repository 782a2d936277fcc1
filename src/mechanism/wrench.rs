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
    fx: f64,
    fy: f64,
    moment: [f64; 3],
}

impl LocalWrench {
    /// Adds a body of mass `mass` at local point `r` in plane `z` with acceleration `acc`,
    /// plus its spin term I·α about the local normal.
    #[inline]
    fn add(&mut self, mass: f64, r: Complex<f64>, z: f64, acc: Complex<f64>, spin: f64) {
        let (fx, fy) = (-mass * acc.re, -mass * acc.im);
        self.fx += fx;
        self.fy += fy;
        // (r_x, r_y, z) × (f_x, f_y, 0)
        self.moment[0] -= z * fy;
        self.moment[1] += z * fx;
        self.moment[2] += r.re * fy - r.im * fx - spin;
    }
}

/// A placed mechanism's map to the engine frame, as plain numbers for the hot loop.
#[derive(Debug, Clone, Copy)]
struct EngineMap {
    /// A_m · blockdiag(R·S, 1), row-major.
    l: [[f64; 3]; 3],
    handedness: f64,
    /// Local origin relative to the block's COG (m).
    arm: [f64; 3],
}

impl EngineMap {
    fn new(frame: &Frame, cog: &Vector3<f64>) -> EngineMap {
        let arm = frame.offset - cog;
        EngineMap {
            l: std::array::from_fn(|i| std::array::from_fn(|j| frame.linear[(i, j)])),
            handedness: frame.handedness,
            arm: [arm.x, arm.y, arm.z],
        }
    }

    /// Engine-frame wrench about the block's centre of gravity. For orthogonal L,
    /// (L u) × (L v) = det(L)·L (u × v), so the local moment maps by det(L)·L, and the
    /// shift from the local origin to the COG adds (offset − cog) × F.
    #[inline]
    fn wrench(&self, w: &LocalWrench) -> [f64; 6] {
        let l = &self.l;
        let f = [
            l[0][0] * w.fx + l[0][1] * w.fy,
            l[1][0] * w.fx + l[1][1] * w.fy,
            l[2][0] * w.fx + l[2][1] * w.fy,
        ];
        let m = &w.moment;
        let h = self.handedness;
        let a = &self.arm;
        [
            f[0],
            f[1],
            f[2],
            h * (l[0][0] * m[0] + l[0][1] * m[1] + l[0][2] * m[2]) + a[1] * f[2] - a[2] * f[1],
            h * (l[1][0] * m[0] + l[1][1] * m[1] + l[1][2] * m[2]) + a[2] * f[0] - a[0] * f[2],
            h * (l[2][0] * m[0] + l[2][1] * m[1] + l[2][2] * m[2]) + a[0] * f[1] - a[1] * f[0],
        ]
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
        let maps = frames.map(|f| EngineMap::new(&f, cog));
        let linkage = &mechanism.linkage;
        let bodies = Link::ALL.map(|link| (link, *mechanism.body(link)));
        // Per mechanism: (series index, link, body-frame position) of its counterweights.
        let attached: [Vec<(usize, Link, [f64; 2])>; 2] = std::array::from_fn(|m| {
            counterweights
                .iter()
                .enumerate()
                .filter(|(_, cw)| cw.mechanism == m)
                .map(|(j, cw)| (j + 1, cw.link, cw.position))
                .collect()
        });
        // e^{i(θ + phase)} = e^{iθ}·e^{i·phase}: one sin/cos per sample for both mechanisms,
        // and a 180° phase is an exact sign flip.
        let phases = frames.map(|f| {
            let (s, c) = super::placement::snap_quarter(f.phase.sin(), f.phase.cos());
            Complex::new(c, s)
        });
        for k in 0..samples {
            let crank = profile.crank_motion(k as f64 / sample_rate);
            let turn = Complex::from_polar(1.0, crank.angle);
            let mut links_total = [0.0; 6];
            for m in 0..2 {
                let (frame, map) = (&frames[m], &maps[m]);
                let state = FourBarState::solve_direction(
                    linkage,
                    turn * phases[m],
                    crank.speed,
                    crank.acceleration,
                );
                let mut local = LocalWrench::default();
                for (link, body) in &bodies {
                    let (r, a) = state.point_acceleration(linkage, *link, body.cog);
                    let spin = body.inertia * state.angular_acceleration(*link);
                    local.add(body.mass, r, frame.planes.of(*link), a, spin);
                }
                let w = map.wrench(&local);
                for c in 0..6 {
                    links_total[c] += w[c];
                }
                for &(basis, link, position) in &attached[m] {
                    let (r, a) = state.point_acceleration(linkage, link, position);
                    let mut unit = LocalWrench::default();
                    unit.add(1.0, r, frame.planes.of(link), a, 0.0);
                    let g = map.wrench(&unit);
                    let base = basis * 6 * samples + k;
                    for (c, v) in g.into_iter().enumerate() {
                        data[base + c * samples] = v;
                    }
                }
            }
            for (c, v) in links_total.into_iter().enumerate() {
                data[c * samples + k] = v;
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
