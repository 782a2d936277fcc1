//! The shaking wrench on the block and its affine decomposition in the counterweight
//! masses:
//!
//!   F_sh = −Σ m_i a_i,   T_sh = −Σ [ (r_i − r_cog) × m_i a_i + I_i α_i n_i ],
//!   F(t; μ) = F0(t) + Σ_j μ_j G_j(t).
//!
//! F0 is the wrench of the six links, G_j the wrench of counterweight j per kilogram.
//! Forces in N, moments in N·m (reported in N·mm at the boundary), engine frame.

use super::coordinates::{ColumnLayout, Slot};
use super::fourbar::FourBarState;
use super::placement::Frame;
use super::rms::{RmsValues, rms_from_sums};
use crate::domain::{Counterweight, Link, Linkage, Mechanism, SpeedProfile};
use nalgebra::{Complex, Vector3};
use std::mem::MaybeUninit;

/// F0 and the G_j sampled at t_k = k / fs (components in the order of
/// [`crate::domain::Component::WRENCH`]: Fx, Fy, Fz in N, Tx, Ty, Tz in N·m), stored column-wise: series (basis, component)
/// is contiguous, basis 0 = F0 and basis j + 1 = G_j.
#[derive(Debug, Clone, PartialEq)]
pub struct Decomposition {
    samples: usize,
    sample_rate: f64,
    bases: usize,
    data: Vec<f64>,
    layout: ColumnLayout,
}

/// In-plane force and its moment about the local origin, in a mechanism's local frame.
#[derive(Debug, Clone, Copy, Default)]
struct LocalWrench {
    fx: f64,
    fy: f64,
    moment: [f64; 3],
}

/// A placed mechanism's map to the engine frame, as plain numbers.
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

/// The six component series of `basis` at samples `first .. first + n`.
fn block_series(
    data: &mut [MaybeUninit<f64>],
    samples: usize,
    basis: usize,
    first: usize,
    n: usize,
) -> [&mut [MaybeUninit<f64>]; 6] {
    let mut series = data[basis * 6 * samples..(basis + 1) * 6 * samples]
        .chunks_exact_mut(samples)
        .map(|s| &mut s[first..first + n]);
    std::array::from_fn(|_| series.next().expect("six components"))
}

/// Adds `v` to a sample of a series. `FIRST` for the series' first body in a block, whose
/// samples are not written yet: they become 0 + v, the very number (−0 included) that
/// adding v to a zeroed sample gives, so the buffer is never zeroed beforehand (that
/// pass cost as much as a tenth of a balance job).
///
/// # Safety
/// Without `FIRST`, `o` must have been written (by a `FIRST` call) before.
#[inline(always)]
unsafe fn accumulate<const FIRST: bool>(o: &mut MaybeUninit<f64>, v: f64) {
    if FIRST {
        o.write(0.0 + v);
    } else {
        // SAFETY: the caller guarantees that `o` is initialised.
        unsafe { *o.assume_init_mut() += v }
    }
}

/// Samples per block of [`Decomposition::compute`]: a block's kinematics stay in L1, and
/// every loop over it is straight-line arithmetic over arrays, which the compiler turns
/// into SIMD code.
const BLOCK: usize = 64;

type Lanes = [f64; BLOCK];

/// One mechanism's kinematics over a block of samples, one array per quantity. Per link
/// (crank, coupler, rocker): e^{iθ} and u = (iα − ω²)·e^{iθ}, so that a body point p
/// has r = O + e·p and a = a_O + u·p.
struct BlockKinematics {
    e: [[Lanes; 2]; 3],
    u: [[Lanes; 2]; 3],
    alpha: [Lanes; 3],
    /// Each link's origin and its acceleration: O2 = 0, joint A, O4 = (d, 0).
    origin: [[Lanes; 2]; 3],
    accel_origin: [[Lanes; 2]; 3],
}

impl BlockKinematics {
    fn new(linkage: &Linkage) -> BlockKinematics {
        let zero = [[0.0; BLOCK]; 2];
        BlockKinematics {
            e: [zero; 3],
            u: [zero; 3],
            alpha: [[0.0; BLOCK]; 3],
            origin: [zero, zero, [[linkage.ground; BLOCK], [0.0; BLOCK]]],
            accel_origin: [zero; 3],
        }
    }

    /// Solves the four-bar at every lane: crank direction (`cos`, `sin`), speed, acceleration.
    #[inline(always)]
    fn solve(&mut self, linkage: &Linkage, crank: &BlockCrank, phase: Complex<f64>) {
        for i in 0..BLOCK {
            let e2 = Complex::new(crank.cos[i], crank.sin[i]) * phase;
            let s = FourBarState::solve_direction(linkage, e2, crank.speed[i], crank.accel[i]);
            for k in 0..3 {
                let (e, w, al) = (s.direction[k], s.omega[k], s.alpha[k]);
                let u = Complex::new(-w * w, al) * e;
                self.e[k][0][i] = e.re;
                self.e[k][1][i] = e.im;
                self.u[k][0][i] = u.re;
                self.u[k][1][i] = u.im;
                self.alpha[k][i] = al;
            }
            self.origin[1][0][i] = s.a.re;
            self.origin[1][1][i] = s.a.im;
            self.accel_origin[1][0][i] = s.accel_a.re;
            self.accel_origin[1][1][i] = s.accel_a.im;
        }
    }

    /// Adds the engine-frame wrench of `body` at the first `n` lanes to the six
    /// component series `out` (see [`accumulate`] for `FIRST`).
    ///
    /// # Safety
    /// Without `FIRST`, the first `n` samples of `out` must have been written.
    #[inline(always)]
    unsafe fn add_body<const FIRST: bool>(
        &self,
        body: &PlacedBody,
        n: usize,
        out: [&mut [MaybeUninit<f64>]; 6],
    ) {
        let n = n.min(BLOCK);
        let k = FourBarState::index(body.link);
        let (e, u, alpha) = (&self.e[k], &self.u[k], &self.alpha[k]);
        let (origin, accel_origin) = (&self.origin[k], &self.accel_origin[k]);
        let (p, m, inertia, map) = (body.point, body.mass, body.inertia, &body.map);
        let [o0, o1, o2, o3, o4, o5] = out.map(|o| &mut o[..n]);
        for i in 0..n {
            let rx = origin[0][i] + e[0][i] * p.re - e[1][i] * p.im;
            let ry = origin[1][i] + e[0][i] * p.im + e[1][i] * p.re;
            let ax = accel_origin[0][i] + u[0][i] * p.re - u[1][i] * p.im;
            let ay = accel_origin[1][i] + u[0][i] * p.im + u[1][i] * p.re;
            let (fx, fy) = (-m * ax, -m * ay);
            let mz = rx * fy - ry * fx - inertia * alpha[i];
            for (c, o) in [
                &mut o0[i], &mut o1[i], &mut o2[i], &mut o3[i], &mut o4[i], &mut o5[i],
            ]
            .into_iter()
            .enumerate()
            {
                let v = map[c][0] * fx + map[c][1] * fy + map[c][2] * mz;
                // SAFETY: passed on from the caller.
                unsafe { accumulate::<FIRST>(o, v) }
            }
        }
    }
}

impl BlockKinematics {
    /// Adds the part of a unit point mass's wrench that is linear in its body position,
    /// along the body direction `body.point` (the m·ρ columns of
    /// [`super::coordinates`]): force −u·d, moment O × (−u·d) + (e·d) × (−a_O).
    ///
    /// # Safety
    /// As [`BlockKinematics::add_body`].
    #[inline(always)]
    unsafe fn add_arm<const FIRST: bool>(
        &self,
        body: &PlacedBody,
        n: usize,
        out: [&mut [MaybeUninit<f64>]; 6],
    ) {
        let n = n.min(BLOCK);
        let k = FourBarState::index(body.link);
        let (e, u) = (&self.e[k], &self.u[k]);
        let (origin, accel_origin) = (&self.origin[k], &self.accel_origin[k]);
        let (d, map) = (body.point, &body.map);
        let [o0, o1, o2, o3, o4, o5] = out.map(|o| &mut o[..n]);
        for i in 0..n {
            let fx = -(u[0][i] * d.re - u[1][i] * d.im);
            let fy = -(u[0][i] * d.im + u[1][i] * d.re);
            let edx = e[0][i] * d.re - e[1][i] * d.im;
            let edy = e[0][i] * d.im + e[1][i] * d.re;
            let mz = origin[0][i] * fy - origin[1][i] * fx - edx * accel_origin[1][i]
                + edy * accel_origin[0][i];
            for (c, o) in [
                &mut o0[i], &mut o1[i], &mut o2[i], &mut o3[i], &mut o4[i], &mut o5[i],
            ]
            .into_iter()
            .enumerate()
            {
                let v = map[c][0] * fx + map[c][1] * fy + map[c][2] * mz;
                // SAFETY: passed on from the caller.
                unsafe { accumulate::<FIRST>(o, v) }
            }
        }
    }
}

/// The crank's motion over a block of samples.
struct BlockCrank {
    cos: Lanes,
    sin: Lanes,
    speed: Lanes,
    accel: Lanes,
}

impl BlockCrank {
    fn new() -> BlockCrank {
        BlockCrank {
            cos: [0.0; BLOCK],
            sin: [0.0; BLOCK],
            speed: [0.0; BLOCK],
            accel: [0.0; BLOCK],
        }
    }

    /// The motion at samples `first .. first + BLOCK`.
    fn fill(&mut self, profile: &SpeedProfile, sample_rate: f64, first: usize) {
        for i in 0..BLOCK {
            let crank = profile.crank_motion((first + i) as f64 / sample_rate);
            (self.sin[i], self.cos[i]) = crank.angle.sin_cos();
            self.speed[i] = crank.speed;
            self.accel[i] = crank.acceleration;
        }
    }
}

/// A body of a placed mechanism: a link or a counterweight per kilogram, with the map
/// from its local (f_x, f_y, m_z) to the engine-frame wrench about the block's COG (the
/// z × f moment of its plane folded in).
struct PlacedBody {
    link: Link,
    point: Complex<f64>,
    mass: f64,
    inertia: f64,
    map: [[f64; 3]; 6],
}

impl PlacedBody {
    fn new(
        map: &EngineMap,
        frame: &Frame,
        link: Link,
        point: [f64; 2],
        mass: f64,
        inertia: f64,
    ) -> PlacedBody {
        let z = frame.planes.of(link);
        // Unit local wrenches of f_x, f_y and m_z, each with the moment z × f of its plane.
        let columns = [
            LocalWrench {
                fx: 1.0,
                fy: 0.0,
                moment: [0.0, z, 0.0],
            },
            LocalWrench {
                fx: 0.0,
                fy: 1.0,
                moment: [-z, 0.0, 0.0],
            },
            LocalWrench {
                fx: 0.0,
                fy: 0.0,
                moment: [0.0, 0.0, 1.0],
            },
        ]
        .map(|w| map.wrench(&w));
        PlacedBody {
            link,
            point: Complex::new(point[0], point[1]),
            mass,
            inertia,
            map: std::array::from_fn(|c| std::array::from_fn(|j| columns[j][c])),
        }
    }
}

/// What the wrench kernel needs of both placed mechanisms.
struct MechanismBodies<'a> {
    linkage: &'a Linkage,
    links: &'a [Vec<PlacedBody>; 2],
    attached: &'a [Vec<(usize, PlacedBody)>; 2],
    /// The m·ρ columns of free placements: (series index, body along a unit direction).
    arms: &'a [Vec<(usize, PlacedBody)>; 2],
    phases: [Complex<f64>; 2],
}

/// The sample loop of [`Decomposition::compute`], block by block. Compiled also for
/// AVX2 with FMA and chosen at run time, so the same binary vectorises four samples wide
/// where the CPU can (the results differ from the SSE2 build only in the last bits).
#[multiversion::multiversion(targets("x86_64+avx2+fma"))]
fn fill(
    data: &mut [MaybeUninit<f64>],
    bases: usize,
    samples: usize,
    profile: &SpeedProfile,
    sample_rate: f64,
    bodies: &MechanismBodies,
) {
    let mut kin = BlockKinematics::new(bodies.linkage);
    let mut crank = BlockCrank::new();
    // Per basis, whether the current block's samples of its series are written yet.
    let mut written = vec![false; bases];
    for first in (0..samples).step_by(BLOCK) {
        let n = BLOCK.min(samples - first);
        crank.fill(profile, sample_rate, first);
        written.fill(false);
        // F0 sums the links of both mechanisms, each G_j is one body.
        for m in 0..2 {
            kin.solve(bodies.linkage, &crank, bodies.phases[m]);
            let links = bodies.links[m].iter().map(|body| (0, body, false));
            let attached = bodies.attached[m].iter().map(|(b, body)| (*b, body, false));
            let arms = bodies.arms[m].iter().map(|(b, body)| (*b, body, true));
            for (basis, body, arm) in links.chain(attached).chain(arms) {
                let out = block_series(data, samples, basis, first, n);
                // SAFETY: a basis's block is added to (FIRST = false) only after its first
                // body in this block wrote it, which `written` records.
                unsafe {
                    match (arm, written[basis]) {
                        (false, false) => kin.add_body::<true>(body, n, out),
                        (false, true) => kin.add_body::<false>(body, n, out),
                        (true, false) => kin.add_arm::<true>(body, n, out),
                        (true, true) => kin.add_arm::<false>(body, n, out),
                    }
                }
                written[basis] = true;
            }
        }
        // A basis no body touches (none today) stays zero.
        for basis in (0..bases).filter(|&b| !written[b]) {
            for s in block_series(data, samples, basis, first, n) {
                s.fill(MaybeUninit::new(0.0));
            }
        }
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
        let layout = ColumnLayout::new(counterweights);
        let bases = layout.columns + 1;
        let len = bases * 6 * samples;
        let mut data: Vec<f64> = crate::prefaulted(len);
        let frames = mechanism.placements.map(|p| Frame::new(mechanism, &p));
        let maps = frames.map(|f| EngineMap::new(&f, cog));
        let linkage = &mechanism.linkage;
        // Per mechanism: its three links, and (series index, body) of its counterweights.
        let links: [Vec<PlacedBody>; 2] = std::array::from_fn(|m| {
            Link::ALL
                .iter()
                .map(|&link| {
                    let body = mechanism.body(link);
                    PlacedBody::new(
                        &maps[m],
                        &frames[m],
                        link,
                        body.cog,
                        body.mass,
                        body.inertia,
                    )
                })
                .collect()
        });
        // Per mechanism: (series index, body) of each column of its counterweights: a
        // unit mass at the fixed position, at the link's origin (the m column of a free
        // placement), a unit inertia (m·|ρ|²), and the unit directions of m·ρ.
        let mut attached: [Vec<(usize, PlacedBody)>; 2] = [Vec::new(), Vec::new()];
        let mut arms: [Vec<(usize, PlacedBody)>; 2] = [Vec::new(), Vec::new()];
        for (cw, slot) in counterweights.iter().zip(&layout.slots) {
            let m = cw.mechanism;
            let body = |point, mass, inertia| {
                PlacedBody::new(&maps[m], &frames[m], cw.link, point, mass, inertia)
            };
            match *slot {
                Slot::Fixed { column } => {
                    attached[m].push((column + 1, body(cw.position, 1.0, 0.0)));
                }
                Slot::Free {
                    mass,
                    arm_x,
                    arm_y,
                    square,
                } => {
                    if let Some(c) = mass {
                        attached[m].push((c + 1, body([0.0, 0.0], 1.0, 0.0)));
                    }
                    attached[m].push((square + 1, body([0.0, 0.0], 0.0, 1.0)));
                    arms[m].push((arm_x + 1, body([1.0, 0.0], 1.0, 0.0)));
                    arms[m].push((arm_y + 1, body([0.0, 1.0], 1.0, 0.0)));
                }
            }
        }
        // e^{i(θ + phase)} = e^{iθ}·e^{i·phase}: one sin/cos per sample for both mechanisms,
        // and a 180° phase is an exact sign flip.
        let phases = frames.map(|f| {
            let (s, c) = super::placement::snap_quarter(f.phase.sin(), f.phase.cos());
            Complex::new(c, s)
        });
        let bodies = MechanismBodies {
            linkage,
            links: &links,
            attached: &attached,
            arms: &arms,
            phases,
        };
        fill(
            &mut data.spare_capacity_mut()[..len],
            bases,
            samples,
            profile,
            sample_rate,
            &bodies,
        );
        // SAFETY: `fill` wrote every sample of every series (each block of each basis
        // either by its bodies or as zeros).
        unsafe { data.set_len(len) };
        Decomposition {
            samples,
            sample_rate,
            bases,
            data,
            layout,
        }
    }

    /// What [`Decomposition::compute`] reads of its inputs, as text that differs whenever
    /// they differ: the whole mechanism, each counterweight's mechanism, link, whether its
    /// placement is free and, when it is fixed, its body-frame position (a free placement's
    /// columns are a unit mass at the link's origin and unit arms, whatever its initial
    /// position; nor are names, masses or bounds read), the centre of gravity, the profile
    /// and the sample rate. `{:?}` prints every field of the derived `Debug` impls, and
    /// each `f64` as the shortest text that reads back to it, so two inputs share a key
    /// only when `compute` would read the same numbers.
    pub fn key(
        mechanism: &Mechanism,
        counterweights: &[Counterweight],
        cog: &Vector3<f64>,
        profile: &SpeedProfile,
        sample_rate: f64,
    ) -> String {
        let geometry: Vec<_> = counterweights
            .iter()
            .map(|c| {
                let free = c.placement.is_free();
                (c.mechanism, c.link, free, (!free).then_some(c.position))
            })
            .collect();
        format!("{mechanism:?}|{geometry:?}|{cog:?}|{profile:?}|{sample_rate:?}")
    }

    /// Bytes of the samples.
    pub fn bytes(&self) -> usize {
        self.data.len() * std::mem::size_of::<f64>()
    }

    pub fn samples(&self) -> usize {
        self.samples
    }

    pub fn sample_rate(&self) -> f64 {
        self.sample_rate
    }

    /// Number of columns J beside F0: one per counterweight when every placement is
    /// fixed (then the coefficients are the masses), more with free placements.
    pub fn counterweights(&self) -> usize {
        self.bases - 1
    }

    /// Which columns belong to which counterweight.
    pub fn layout(&self) -> &ColumnLayout {
        &self.layout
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

    /// The six components of [`Decomposition::wrench`] at the samples `picks`, summed in
    /// the same order (so the same numbers), one series at a time: the picks of a series
    /// are read in order instead of six times `bases` series per sample.
    pub fn wrench_at(&self, masses: &[f64], picks: &[usize]) -> [Vec<f64>; 6] {
        debug_assert_eq!(masses.len(), self.counterweights());
        std::array::from_fn(|c| {
            let f0 = self.series(0, c);
            let mut row: Vec<f64> = picks.iter().map(|&k| f0[k]).collect();
            for (j, mu) in masses.iter().enumerate() {
                let g = self.series(j + 1, c);
                for (v, &k) in row.iter_mut().zip(picks) {
                    *v += mu * g[k];
                }
            }
            row
        })
    }

    /// [`Decomposition::wrench`] at every sample, summed in the same order (so the same
    /// numbers), one series at a time: each series is read once, front to back, instead of
    /// six times `bases` series per sample.
    pub fn wrench_samples(&self, masses: &[f64]) -> Vec<[f64; 6]> {
        debug_assert_eq!(masses.len(), self.counterweights());
        let mut out = crate::prefaulted(self.samples());
        out.resize(self.samples(), [0.0; 6]);
        for c in 0..6 {
            for (w, &f) in out.iter_mut().zip(self.series(0, c)) {
                w[c] = f;
            }
            for (j, mu) in masses.iter().enumerate() {
                for (w, &g) in out.iter_mut().zip(self.series(j + 1, c)) {
                    w[c] += mu * g;
                }
            }
        }
        out
    }

    /// Σ_k F_c(t_k; μ)² by direct summation over the samples, eight partial sums wide.
    pub fn sum_of_squares(&self, masses: &[f64], component: usize) -> f64 {
        debug_assert_eq!(masses.len(), self.counterweights());
        let series: Vec<&[f64]> = (0..self.bases).map(|b| self.series(b, component)).collect();
        sum_of_squares(&series, masses)
    }

    /// RMS of Fx … Tz, |F| and |T| at masses μ (SI), summed directly over the samples.
    pub fn rms(&self, masses: &[f64]) -> RmsValues {
        let ss: [f64; 6] = std::array::from_fn(|c| self.sum_of_squares(masses, c));
        rms_from_sums(&ss, self.samples)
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

/// Σ_k (s_0[k] + Σ_j μ_j s_{j+1}[k])²: blocks of eight samples summed lane-wise, so that
/// the loop vectorises (the rounding differs from a sequential sum only in the last bits).
#[multiversion::multiversion(targets("x86_64+avx2+fma"))]
fn sum_of_squares(series: &[&[f64]], masses: &[f64]) -> f64 {
    const W: usize = 8;
    let n = series[0].len();
    let full = n - n % W;
    let mut lanes = [0.0; W];
    for start in (0..full).step_by(W) {
        let mut v: [f64; W] = series[0][start..start + W]
            .try_into()
            .expect("eight samples");
        for (s, mu) in series[1..].iter().zip(masses) {
            for (x, g) in v.iter_mut().zip(&s[start..start + W]) {
                *x += mu * g;
            }
        }
        for (l, x) in lanes.iter_mut().zip(v) {
            *l += x * x;
        }
    }
    let mut total: f64 = lanes.iter().sum();
    for k in full..n {
        let x = series[0][k]
            + series[1..]
                .iter()
                .zip(masses)
                .map(|(s, mu)| mu * s[k])
                .sum::<f64>();
        total += x * x;
    }
    total
}
