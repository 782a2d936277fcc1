//! Vibration of the engine block on its elastic mounts (SPEC §4, paper §2.1 and §2.3).
//!
//! The block is a rigid body with six degrees of freedom at its centre of gravity,
//! x = [δx, δy, δz, θx, θy, θz] (m, rad), obeying M ẍ + C ẋ + K x = F(t) (paper eq. 1),
//! with F = [Fx, Fy, Fz, Tx, Ty, Tz] (N, N·m) the shaking wrench about the centre of
//! gravity (eq. 8). Everything here is SI; conversion to mm, mm/s and dB happens only where
//! a result field says so in its name.
//!
//! - [`matrices`]: M, K, C from the block and its mounts, with validation.
//! - [`modal`]: the generalised eigenproblem K φ = ω² M φ.
//! - [`frf`]: receptance and mobility (eqs. 21–29), peaks, Table 5, modal participation.
//! - [`critical`]: critical speeds of the excitation orders and the safe speed bands.
//! - [`response`]: exact first-order-hold discretisation of the 12-state system.
//! - [`summary`]: RMS, peaks, spectra, mount forces and decimated traces of a response.
//! - [`verification`]: time integration against the harmonic solution at constant speed.

pub mod critical;
pub mod error;
pub mod frf;
pub mod matrices;
pub mod modal;
pub mod response;
pub mod summary;
pub mod verification;

#[cfg(test)]
mod tests;

pub use critical::{CriticalSpeeds, Crossing, critical_speeds};
pub use error::VibrationError;
pub use frf::{
    CogMobility, Direction, FrequencyGrid, Frf, FrfCurve, FrfPeak, ModalComparison,
    ModeParticipation, dynamic_stiffness, frf, point_mobility, receptance, refine_maximum,
};
pub use matrices::{MountMatrices, System, point_transform};
pub use modal::{Modal, Mode, modal};
pub use response::{Discretised, simulate};
pub use summary::{
    CaseSummary, ChannelStats, MountForceStats, Reduction, ResponseSummary, SpectralPeak, Spectrum,
    SummaryOptions, Traces, reduction, reduction_pct, response_cases, response_summary,
};
pub use verification::{Start, Verification, settling_time_s, verification};

/// Names of the six degrees of freedom, in the order of the state vector x.
pub const DOF_NAMES: [&str; 6] = ["x", "y", "z", "rx", "ry", "rz"];
