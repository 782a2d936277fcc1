//! A validated job in SI: the engine model every kind shares ([`Job`]), and the settings
//! of each section of the document (balancing, the analyses). Built only by
//! [`crate::input`]; read by the pipeline and the kinds.

use super::model::{Block, Counterweight, CounterweightPlacement, Mechanism, SpeedProfile};
use super::{Metric, Normalize, Output, Profile, Solver};
use nalgebra::Vector3;

/// Hard caps that keep one job bounded in memory and time. The server may lower them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Kinematic samples per job, summed over the evaluation profiles.
    pub max_samples: usize,
    /// Solver iterations.
    pub max_iters: u64,
    /// Particle-swarm population.
    pub max_swarm: usize,
    /// Points per trace series.
    pub max_points: usize,
    /// Counterweights per job.
    pub max_counterweights: usize,
    /// FRF grid points.
    pub max_frequency_points: usize,
    /// Objective evaluations of one optimisation (a job's default budget, and its cap).
    pub max_evaluations: u64,
    /// Estimated size of a job's result document (bytes).
    pub max_result_bytes: u64,
    /// Memory the running jobs of one node may take together (bytes, estimated): a job
    /// whose estimate exceeds it alone is refused.
    pub memory_budget_bytes: u64,
}

/// Counterweights a job may have (solvers keep masses in fixed buffers of this size).
pub const MAX_COUNTERWEIGHTS: usize = 8;

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_samples: 2_000_000,
            max_iters: 1_000_000,
            max_swarm: 1_000,
            max_points: 100_000,
            max_counterweights: MAX_COUNTERWEIGHTS,
            max_frequency_points: 100_000,
            max_evaluations: 100_000_000,
            max_result_bytes: 64 << 20,
            memory_budget_bytes: 4096 << 20,
        }
    }
}

/// The engine every kind works on: the block on its mounts, the two mechanisms, their
/// counterweights, the evaluation profiles and the analyses to run.
#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    pub block: Block,
    pub mechanism: Mechanism,
    pub counterweights: Vec<Counterweight>,
    /// Samples per second of every evaluation profile (Hz).
    pub sample_rate: f64,
    pub vs: SpeedProfile,
    pub cs: SpeedProfile,
    pub analysis: AnalysisSettings,
    /// Every trace series in the result is decimated to at most this many points.
    pub max_points: usize,
    /// The shaking-wrench traces (Figs. 3–4) are in the result.
    pub traces: bool,
    /// Traces also carry each series decimated by its extremes.
    pub trace_extrema: bool,
}

impl Job {
    pub fn profile(&self, profile: Profile) -> SpeedProfile {
        match profile {
            Profile::Vs => self.vs,
            Profile::Cs => self.cs,
        }
    }

    /// The masses of `counterweights[].mass_kg` (an `analyze` job's).
    pub fn given_masses(&self) -> Vec<f64> {
        self.counterweights.iter().map(|c| c.mass).collect()
    }

    /// Whether any counterweight's radius or angle is a design variable.
    pub fn has_free_placement(&self) -> bool {
        self.counterweights.iter().any(|c| c.placement.is_free())
    }

    /// This job with every counterweight fixed at a design: mass `masses[j]` (kg) at
    /// radius `radii[j]` (m) and angle `angles[j]` (rad); no placement variables left.
    pub fn placed(&self, masses: &[f64], radii: &[f64], angles: &[f64]) -> Job {
        let mut job = self.clone();
        for (((c, m), r), phi) in job
            .counterweights
            .iter_mut()
            .zip(masses)
            .zip(radii)
            .zip(angles)
        {
            if c.placement.is_free() {
                c.position = Counterweight::position_at(*r, *phi);
                c.placement = CounterweightPlacement {
                    radius: *r,
                    angle: *phi,
                    radius_bounds: None,
                    angle_bounds: None,
                };
            }
            c.mass = *m;
        }
        job
    }
}

/// The balancing optimisation.
#[derive(Debug, Clone, PartialEq)]
pub struct BalanceSettings {
    pub mode: Profile,
    pub solver: Solver,
    pub objective: ObjectiveSettings,
    /// Also optimise over the other profile (Table 3).
    pub compare: bool,
    pub budget: SolverBudget,
}

/// The force–moment front of a `tradeoff` job.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TradeoffSettings {
    /// The profile F̄ and T̄ are evaluated over.
    pub mode: Profile,
    pub metric: Metric,
    /// Points of the front, 2 ≤ points ≤ 201, the ends included.
    pub points: usize,
}

impl Default for TradeoffSettings {
    fn default() -> Self {
        TradeoffSettings {
            mode: Profile::Vs,
            metric: Metric::Rms,
            points: DEFAULT_TRADEOFF_POINTS,
        }
    }
}

pub const DEFAULT_TRADEOFF_POINTS: usize = 21;
pub const MIN_TRADEOFF_POINTS: usize = 2;
pub const MAX_TRADEOFF_POINTS: usize = 201;

/// f(μ) = σ1·F̄/F_ref + σ2·T̄/T_ref (paper eq. 30).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjectiveSettings {
    pub metric: Metric,
    pub normalize: Normalize,
    /// σ1, σ2 (dimensionless, ≥ 0, not both 0).
    pub force_weight: f64,
    pub moment_weight: f64,
}

/// What a solver may spend, and when it stops.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverBudget {
    pub max_iters: u64,
    /// Relative improvement below which a solver counts as converged; 0 disables the tests.
    pub tolerance: f64,
    pub swarm_size: usize,
    pub seed: u64,
    /// Polish a particle swarm's best point with Nelder–Mead.
    pub polish: bool,
    /// Objective evaluations after which the optimisation stops with what it has.
    pub max_evaluations: u64,
}

pub const DEFAULT_NELDER_MEAD_ITERS: u64 = 2_000;
pub const DEFAULT_SWARM_ITERS: u64 = 200;
pub const DEFAULT_SWARM_SIZE: usize = 40;
pub const DEFAULT_TOLERANCE: f64 = 1e-12;

impl SolverBudget {
    pub fn default_iters(solver: Solver) -> u64 {
        match solver {
            Solver::NelderMead => DEFAULT_NELDER_MEAD_ITERS,
            Solver::ParticleSwarm => DEFAULT_SWARM_ITERS,
        }
    }
}

/// The vibration analyses of the block; each is off when None (or false).
#[derive(Debug, Clone, PartialEq)]
pub struct AnalysisSettings {
    pub modal: bool,
    pub frf: Option<FrfSettings>,
    pub critical_speeds: Option<CriticalSettings>,
    pub response: Option<ResponseSettings>,
    pub verification: Option<VerificationSettings>,
}

impl AnalysisSettings {
    pub fn none() -> AnalysisSettings {
        AnalysisSettings {
            modal: false,
            frf: None,
            critical_speeds: None,
            response: None,
            verification: None,
        }
    }

    /// Whether anything needs the block's mass, stiffness and damping matrices.
    pub fn needs_block(&self) -> bool {
        self.modal
            || self.frf.is_some()
            || self.critical_speeds.is_some()
            || self.response.is_some()
            || self.verification.is_some()
    }

    /// Time steps the response and verification integrate at `sample_rate`.
    pub fn time_steps(&self, sample_rate: f64) -> usize {
        let response = self
            .response
            .as_ref()
            .map_or(0, |r| r.profile.sample_count(sample_rate));
        // `as` saturates: a duration beyond any count of samples reads as usize::MAX.
        let verification = self.verification.as_ref().map_or(0, |v| {
            ((v.settle_s.unwrap_or(0.0) + v.window_s) * sample_rate).round() as usize
        });
        response.saturating_add(verification)
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct FrfSettings {
    pub f_min_hz: f64,
    pub f_max_hz: f64,
    pub points: usize,
    /// Driving point in the engine frame (m); None: the crank bearing of mechanism 1.
    pub point: Option<Vector3<f64>>,
    pub full_matrix: bool,
    pub participation_output: Output,
}

#[derive(Debug, Clone, PartialEq)]
pub struct CriticalSettings {
    pub max_order: u32,
    pub margin_pct: f64,
    /// Operating range of the crank speed (rad/s).
    pub speed_range: (f64, f64),
}

#[derive(Debug, Clone, PartialEq)]
pub struct ResponseSettings {
    pub profile: SpeedProfile,
    pub steady_window_s: f64,
    pub peaks: usize,
}

#[derive(Debug, Clone, PartialEq)]
pub struct VerificationSettings {
    /// Constant crank speed ω (rad/s).
    pub omega: f64,
    /// One crank revolution 2π/ω (s), as computed from the speed the document gives.
    pub revolution_s: f64,
    pub window_s: f64,
    /// None: start from the periodic steady state.
    pub settle_s: Option<f64>,
}

impl SpeedProfile {
    pub fn duration(&self) -> f64 {
        match *self {
            SpeedProfile::Constant { duration, .. } => duration,
            SpeedProfile::Ramp { ramp, hold, .. } => ramp + hold,
        }
    }

    /// N = round(duration · fs) samples at t_k = k / fs; usize::MAX for a
    /// duration beyond any count (`as` saturates), 0 for none.
    pub fn sample_count(&self, sample_rate: f64) -> usize {
        let n = (self.duration() * sample_rate).round();
        if n > 0.0 { n as usize } else { 0 }
    }
}
