//! The job document: wire types (serde), their validation, and the SI domain types.

pub mod domain;

pub use domain::*;
