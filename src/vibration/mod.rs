//! Vibration of the engine block on its elastic mounts, paper §2.1 and §2.3.
//!
//! The block is a rigid body with six degrees of freedom at its centre of gravity,
//! x = [δx, δy, δz, θx, θy, θz] (m, rad), obeying M ẍ + C ẋ + K x = F(t) (paper eq. 1),
//! with F = [Fx, Fy, Fz, Tx, Ty, Tz] (N, N·m) the shaking wrench about the centre of
//! gravity (eq. 8). Everything here is SI: mm, mm/s and dB are the report's.
//!
//! - [`matrices`]: M, K, C from the block and its mounts, with validation.
//! - [`modal`]: the generalised eigenproblem K φ = ω² M φ.
//! - [`frf`]: receptance and mobility (eqs. 21–29), peaks, Table 5, modal participation.
//! - [`critical`]: critical speeds of the excitation orders and the safe speed bands.
//! - [`response`]: exact first-order-hold discretisation of the 12-state system, and the
//!   forces the mounts transmit.
//! - [`signal`]: RMS, peaks and amplitude spectra of sampled signals.
//! - [`verification`]: time integration against the harmonic solution at constant speed.

pub mod critical;
pub mod error;
pub mod frf;
pub mod matrices;
pub mod modal;
pub mod response;
pub mod signal;
pub mod verification;

#[cfg(test)]
mod tests;

pub use critical::{CriticalSpeeds, Crossing, critical_speeds};
pub use error::VibrationError;
pub use frf::{
    CogMobility, FrequencyGrid, Frf, FrfPeak, Mobility, ModalComparison, ModeParticipation,
    dynamic_stiffness, frf, point_mobility, receptance, refine_maximum,
};
pub use matrices::{MountMatrices, System, point_transform};
pub use modal::{Modal, Mode, modal};
pub use response::{Discretised, mount_forces, simulate};
pub use signal::{
    ChannelStats, SpectralPeak, Spectrum, SpectrumOptions, amplitude_spectrum, forward_fft,
};
pub use verification::{Start, Verification, settling_time_s, verification};
