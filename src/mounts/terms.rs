//! The objective's terms on one design, each dimensionless and zero when satisfied.
//!
//! - decoupling: Σ over targets (max(0, target − share)/100)², the share being the
//!   kinetic-energy % in the target's DOF of the mode with the largest share there;
//! - frequency windows: Σ (distance of the mode's frequency outside [min, max] / centre)²;
//! - order margin: Σ over modes and orders (depth of f_n inside the forbidden band /
//!   f_n)², the band of order k being [(1 − m)·k·n_lo, (1 + m)·k·n_hi] (Hz, n in rev/s):
//!   every f_n within ±m of k·n for some speed n of the range;
//! - transmitted force: Σ over mounts of the steady-state RMS force magnitude, divided
//!   by the same sum for the initial design;
//! - match: Σ ((f_r − f*_r)/f*_r)² over the modes in ascending frequency;
//! - static deflection: Σ over mounts (max(0, |u_i| − max)/max)², u_i the deflection of
//!   mount i under the block's weight.
//!
//! Ties between modes (two with the same largest share) go to the lower mode.

use super::harmonic::Harmonics;
use super::space::{DesignSpace, mass_matrix, mount_displacements, stiffness_damping};
use crate::domain::{
    DecouplingTarget, DesignTerms, Dof, FrequencyWindow, Mount, OrderMargin, WindowTarget,
};
use crate::vibration::matrices::generalised_eigen;
use nalgebra::{Matrix6, Vector6};
use std::f64::consts::PI;

/// A generalised eigenvalue below this fraction of the largest is a free rigid-body mode,
/// as the validated assembly judges it.
const RIGID_BODY_REL_TOL: f64 = 1e-10;

/// One mode of a design: its frequency and kinetic-energy table row.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignMode {
    pub frequency_hz: f64,
    /// 100·φ_j (Mφ)_j / (φᵀMφ) (%), j over x, y, z, rx, ry, rz; sums to 100.
    pub energy_pct: [f64; 6],
    pub dominant: Dof,
}

/// The six modes of K φ = ω² M φ, ascending; None when a rigid-body mode is free (the
/// mounts do not hold the block) or the eigen solver fails.
pub fn design_modes(m: &Matrix6<f64>, k: &Matrix6<f64>) -> Option<Vec<DesignMode>> {
    let (omega_sq, shapes) = generalised_eigen(m, k).ok()?;
    let largest = omega_sq.max();
    if largest.is_nan() || largest <= 0.0 || omega_sq[0] <= RIGID_BODY_REL_TOL * largest {
        return None;
    }
    Some(
        (0..6)
            .map(|r| {
                let phi: Vector6<f64> = shapes.column(r).into_owned();
                let mphi = m * phi;
                let norm = phi.dot(&mphi);
                let energy_pct: [f64; 6] = std::array::from_fn(|j| 100.0 * phi[j] * mphi[j] / norm);
                DesignMode {
                    frequency_hz: omega_sq[r].sqrt() / (2.0 * PI),
                    energy_pct,
                    dominant: Dof::ALL[largest_index(&energy_pct)],
                }
            })
            .collect(),
    )
}

/// The index of the largest value, the first of equal ones.
fn largest_index(values: &[f64]) -> usize {
    let mut best = 0;
    for (i, v) in values.iter().enumerate() {
        if *v > values[best] {
            best = i;
        }
    }
    best
}

/// The mode (0-based) with the largest energy share in `dof`, the lowest of equal ones.
pub fn mode_of(modes: &[DesignMode], dof: Dof) -> usize {
    let shares: Vec<f64> = modes.iter().map(|m| m.energy_pct[dof.index()]).collect();
    largest_index(&shares)
}

/// How a decoupling target fares: its mode (0-based), the share there (%) and the
/// shortfall below the target (%, 0 when met).
pub fn decoupling_status(modes: &[DesignMode], t: &DecouplingTarget) -> (usize, f64, f64) {
    let r = mode_of(modes, t.dof);
    let share = modes[r].energy_pct[t.dof.index()];
    (r, share, (t.min_energy_pct - share).max(0.0))
}

pub fn decoupling(modes: &[DesignMode], targets: &[DecouplingTarget]) -> f64 {
    targets
        .iter()
        .map(|t| (decoupling_status(modes, t).2 / 100.0).powi(2))
        .sum()
}

/// The mode (0-based) a window constrains.
pub fn window_mode(modes: &[DesignMode], target: WindowTarget) -> usize {
    match target {
        WindowTarget::Dof(dof) => mode_of(modes, dof),
        WindowTarget::Mode(rank) => rank - 1,
    }
}

pub fn frequency_windows(modes: &[DesignMode], windows: &[FrequencyWindow]) -> f64 {
    windows
        .iter()
        .map(|w| {
            let f = modes[window_mode(modes, w.target)].frequency_hz;
            let outside = (w.min_hz - f).max(f - w.max_hz).max(0.0);
            (outside / (0.5 * (w.min_hz + w.max_hz))).powi(2)
        })
        .sum()
}

/// The forbidden band (Hz) of order k: every frequency within ±m of k·n for a crank
/// speed n (rev/s) of the range.
pub fn forbidden_band(margin: &OrderMargin, order: u32) -> (f64, f64) {
    let k = f64::from(order);
    let (lo, hi) = margin.speed_range;
    (
        (1.0 - margin.margin) * k * lo / (2.0 * PI),
        (1.0 + margin.margin) * k * hi / (2.0 * PI),
    )
}

/// How deep f lies inside (lo, hi): its distance to the nearer end, 0 outside.
pub fn depth_inside(f: f64, (lo, hi): (f64, f64)) -> f64 {
    if f > lo && f < hi {
        (f - lo).min(hi - f)
    } else {
        0.0
    }
}

pub fn order_margin(modes: &[DesignMode], margin: &OrderMargin) -> f64 {
    modes
        .iter()
        .flat_map(|m| {
            margin.orders.iter().map(move |&k| {
                (depth_inside(m.frequency_hz, forbidden_band(margin, k)) / m.frequency_hz).powi(2)
            })
        })
        .sum()
}

pub fn match_frequencies(modes: &[DesignMode], measured: &[f64; 6]) -> f64 {
    modes
        .iter()
        .zip(measured)
        .map(|(m, f)| ((m.frequency_hz - f) / f).powi(2))
        .sum()
}

/// Each mount's deflection (m, engine frame) under the block's weight m·g acting at the
/// centre of gravity: x = K⁻¹ [m g; 0], u_i = T_i x. None when K is singular.
pub fn static_deflections(
    k: &Matrix6<f64>,
    mass: f64,
    gravity: [f64; 3],
    mounts: &[Mount],
) -> Option<Vec<nalgebra::Vector3<f64>>> {
    let load = Vector6::new(
        mass * gravity[0],
        mass * gravity[1],
        mass * gravity[2],
        0.0,
        0.0,
        0.0,
    );
    let x = k.cholesky()?.solve(&load);
    x.iter()
        .all(|v| v.is_finite())
        .then(|| mount_displacements(mounts, &x))
}

pub fn static_deflection(deflections: &[nalgebra::Vector3<f64>], max: f64) -> f64 {
    deflections
        .iter()
        .map(|u| ((u.norm() - max).max(0.0) / max).powi(2))
        .sum()
}

/// Every term of one design, None where the objective has no such term.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TermValues {
    pub decoupling: Option<f64>,
    pub frequency_windows: Option<f64>,
    pub order_margin: Option<f64>,
    pub transmitted_force: Option<f64>,
    pub match_frequencies: Option<f64>,
    pub static_deflection: Option<f64>,
}

impl TermValues {
    /// Σ weight·term.
    pub fn total(&self, terms: &DesignTerms) -> f64 {
        let weighted = |w: Option<f64>, v: Option<f64>| w.zip(v).map_or(0.0, |(w, v)| w * v);
        weighted(terms.decoupling.as_ref().map(|t| t.0), self.decoupling)
            + weighted(
                terms.frequency_windows.as_ref().map(|t| t.0),
                self.frequency_windows,
            )
            + weighted(terms.order_margin.as_ref().map(|t| t.0), self.order_margin)
            + weighted(
                terms.transmitted_force.as_ref().map(|t| t.0),
                self.transmitted_force,
            )
            + weighted(
                terms.match_frequencies.as_ref().map(|t| t.0),
                self.match_frequencies,
            )
            + weighted(
                terms.static_deflection.as_ref().map(|t| t.0),
                self.static_deflection,
            )
    }
}

/// The terms' evaluator: the space, the terms and, with a transmitted-force term, the
/// excitation harmonics at its speed and the initial design's force sum it divides by.
pub struct Evaluator<'a> {
    pub space: &'a DesignSpace,
    pub terms: &'a DesignTerms,
    pub m: Matrix6<f64>,
    pub harmonics: Option<&'a Harmonics>,
    /// Σ_i RMS_i of the initial design (N), with a transmitted-force term.
    pub force_reference: f64,
}

impl<'a> Evaluator<'a> {
    pub fn new(
        space: &'a DesignSpace,
        terms: &'a DesignTerms,
        harmonics: Option<&'a Harmonics>,
    ) -> Evaluator<'a> {
        let mut e = Evaluator {
            space,
            terms,
            m: mass_matrix(&space.block),
            harmonics: harmonics.filter(|_| terms.transmitted_force.is_some()),
            force_reference: 1.0,
        };
        if let Some(h) = e.harmonics {
            let mounts = space.mounts(&space.initial());
            let (k, c) = stiffness_damping(&mounts);
            e.force_reference = h
                .mount_force_rms(&e.m, &k, &c, &mounts)
                .map_or(f64::MIN_POSITIVE, |f| f.iter().sum::<f64>())
                .max(f64::MIN_POSITIVE);
        }
        e
    }

    /// The terms at `point`; None when the design does not hold the block.
    pub fn terms_at(&self, point: &[f64]) -> Option<TermValues> {
        let mounts = self.space.mounts(point);
        let (k, c) = stiffness_damping(&mounts);
        let t = self.terms;
        let modal = t.decoupling.is_some()
            || t.frequency_windows.is_some()
            || t.order_margin.is_some()
            || t.match_frequencies.is_some();
        let modes = design_modes(&self.m, &k)?;
        let mut v = TermValues::default();
        if modal {
            v.decoupling = t.decoupling.as_ref().map(|(_, x)| decoupling(&modes, x));
            v.frequency_windows = t
                .frequency_windows
                .as_ref()
                .map(|(_, x)| frequency_windows(&modes, x));
            v.order_margin = t
                .order_margin
                .as_ref()
                .map(|(_, x)| order_margin(&modes, x));
            v.match_frequencies = t
                .match_frequencies
                .as_ref()
                .map(|(_, x)| match_frequencies(&modes, x));
        }
        if let Some((_, s)) = &t.static_deflection {
            let u = static_deflections(&k, self.space.block.mass, s.gravity, &mounts)?;
            v.static_deflection = Some(static_deflection(&u, s.max));
        }
        if let Some(h) = self.harmonics {
            let forces = h.mount_force_rms(&self.m, &k, &c, &mounts)?;
            v.transmitted_force = Some(forces.iter().sum::<f64>() / self.force_reference);
        }
        Some(v)
    }
}
