//! The generalised coordinates of the counterweights: what the wrench is linear in.
//!
//! A point mass m at body position ρ = r·(cos φ, sin φ) on link L has acceleration
//! a_O + R(θ)(−ω²ρ + α·Jρ) (J the quarter turn), so its force −m·a is linear in m and in
//! m·ρ, and its moment about the block's centre of gravity, (p − c) × (−m·a), adds to
//! those one quadratic term, −m·|ρ|²·α·n. The wrench is therefore linear in
//!
//!   q = (m, m·r·cos φ, m·r·sin φ, m·r²),
//!
//! one column per coordinate. On the crank and the rocker the link's origin is a fixed
//! pivot (a_O = 0), so the m column vanishes and is left out. A counterweight whose
//! placement is fixed keeps one column, its wrench per kilogram at that place (q = m).

use crate::domain::{Counterweight, Link};

/// Where one counterweight's coordinates sit among the columns (basis j + 1 = column j).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Slot {
    /// Fixed placement: one column, the wrench per kilogram at the fixed position.
    Fixed { column: usize },
    /// Free placement: the m column (coupler only), m·ρ_x, m·ρ_y and m·|ρ|².
    Free {
        mass: Option<usize>,
        arm_x: usize,
        arm_y: usize,
        square: usize,
    },
}

/// The columns of every counterweight, in the order of the job's counterweights.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ColumnLayout {
    pub slots: Vec<Slot>,
    pub columns: usize,
}

impl ColumnLayout {
    pub fn new(counterweights: &[Counterweight]) -> ColumnLayout {
        let mut next = 0;
        let mut take = || {
            next += 1;
            next - 1
        };
        let slots = counterweights
            .iter()
            .map(|c| {
                if c.placement.is_free() {
                    Slot::Free {
                        mass: (c.link == Link::Coupler).then(&mut take),
                        arm_x: take(),
                        arm_y: take(),
                        square: take(),
                    }
                } else {
                    Slot::Fixed { column: take() }
                }
            })
            .collect();
        ColumnLayout {
            slots,
            columns: next,
        }
    }

    /// Whether any counterweight has a free placement.
    pub fn has_free_placement(&self) -> bool {
        self.slots.iter().any(|s| matches!(s, Slot::Free { .. }))
    }

    /// The column coefficients q of masses m_j (kg) at body positions ρ_j (m). A fixed
    /// slot ignores its position (its column is the wrench at the fixed one).
    pub fn coefficients(&self, masses: &[f64], positions: &[[f64; 2]]) -> Vec<f64> {
        let mut q = vec![0.0; self.columns];
        self.fill(masses, positions, &mut q);
        q
    }

    /// [`ColumnLayout::coefficients`] into `q` (length `columns`), for hot loops.
    pub fn fill(&self, masses: &[f64], positions: &[[f64; 2]], q: &mut [f64]) {
        for ((slot, m), p) in self.slots.iter().zip(masses).zip(positions) {
            match *slot {
                Slot::Fixed { column } => q[column] = *m,
                Slot::Free {
                    mass,
                    arm_x,
                    arm_y,
                    square,
                } => {
                    if let Some(c) = mass {
                        q[c] = *m;
                    }
                    q[arm_x] = m * p[0];
                    q[arm_y] = m * p[1];
                    q[square] = m * (p[0] * p[0] + p[1] * p[1]);
                }
            }
        }
    }
}
