//! The job document: wire types (serde), their validation, and the SI domain types.

pub mod analysis;
pub mod domain;
pub mod error;
pub mod validate;
pub mod wire;

pub use analysis::AnalysisSettings;
pub use domain::*;
pub use error::{ValidationError, Violation};
pub use validate::{BalanceSettings, Job, Limits, MAX_COUNTERWEIGHTS};
pub use wire::*;
