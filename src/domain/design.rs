//! A validated mount design (`kind: "mounts"`) in SI: the design variables, each a numeric
//! field of one mount with its bounds and ties, and the weighted terms of the objective.

use super::{Dof, Solver, SolverBudget};

/// Which numeric field of a mount a design variable sets, with its SI unit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MountQuantity {
    /// Engine-frame coordinate of the mount (m); the block stores it relative to the
    /// centre of gravity.
    Position,
    /// Diagonal local stiffness (N/m).
    Stiffness,
    /// Diagonal local damping (N·s/m).
    Damping,
    /// Euler angle of A = Rz·Ry·Rx (rad).
    Orientation,
}

impl MountQuantity {
    pub const ALL: [MountQuantity; 4] = [
        MountQuantity::Position,
        MountQuantity::Stiffness,
        MountQuantity::Damping,
        MountQuantity::Orientation,
    ];
}

/// One numeric field: mount `mount` (0-based), `quantity`, component `axis` (0, 1, 2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct MountField {
    pub mount: usize,
    pub quantity: MountQuantity,
    pub axis: usize,
}

/// A field that takes a variable's value times `scale` (−1 mirrors a position).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tie {
    pub field: MountField,
    pub scale: f64,
}

/// A design variable in SI: its own field, its box and initial value, and its ties.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignVariable {
    pub field: MountField,
    pub min: f64,
    pub initial: f64,
    pub max: f64,
    pub ties: Vec<Tie>,
}

/// A decoupling target: the mode with the largest kinetic-energy share in `dof` should
/// hold at least `min_energy_pct` of its energy there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DecouplingTarget {
    pub dof: Dof,
    pub min_energy_pct: f64,
}

/// Which mode a frequency window constrains.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WindowTarget {
    /// The mode with the largest energy share in this DOF (as for decoupling).
    Dof(Dof),
    /// The mode of this 1-based rank in ascending frequency.
    Mode(usize),
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrequencyWindow {
    pub target: WindowTarget,
    pub min_hz: f64,
    pub max_hz: f64,
}

/// No natural frequency within ±margin of k·n for any order k and crank speed n in range.
#[derive(Debug, Clone, PartialEq)]
pub struct OrderMargin {
    pub orders: Vec<u32>,
    /// Crank speed range (rad/s).
    pub speed_range: (f64, f64),
    /// Relative margin m = margin_pct/100 around each excitation frequency.
    pub margin: f64,
}

/// The force transmitted to the ground in the periodic steady state at a constant speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TransmittedForce {
    /// Crank speed (rad/s).
    pub omega: f64,
}

/// The mounts' static deflection under the block's weight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StaticDeflection {
    /// Largest admissible deflection magnitude of any mount (m).
    pub max: f64,
    /// Gravity in the engine frame (m/s²).
    pub gravity: [f64; 3],
}

/// The objective's terms, each with its weight; None when absent.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DesignTerms {
    pub decoupling: Option<(f64, Vec<DecouplingTarget>)>,
    pub frequency_windows: Option<(f64, Vec<FrequencyWindow>)>,
    pub order_margin: Option<(f64, OrderMargin)>,
    pub transmitted_force: Option<(f64, TransmittedForce)>,
    /// Measured natural frequencies (Hz), six, ascending.
    pub match_frequencies: Option<(f64, [f64; 6])>,
    pub static_deflection: Option<(f64, StaticDeflection)>,
}

/// A validated `mounts_design` section.
#[derive(Debug, Clone, PartialEq)]
pub struct MountDesign {
    pub variables: Vec<DesignVariable>,
    pub terms: DesignTerms,
    pub solver: Solver,
    pub budget: SolverBudget,
    /// The crank speed (rad/s) and gravity (m/s²) at which every design's transmitted
    /// forces and static deflections are reported: the terms', or without such a term
    /// the CS speed and standard gravity along −y.
    pub report_omega: f64,
    pub report_gravity: [f64; 3],
    /// Every mount's Euler angles [rx, ry, rz] (rad) as the document gives them.
    pub orientations: Vec<[f64; 3]>,
}

/// Standard gravity along −y of the engine frame (m/s²).
pub const DEFAULT_GRAVITY: [f64; 3] = [0.0, -9.81, 0.0];
