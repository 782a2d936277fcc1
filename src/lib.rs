//! `dcr`: balancing and vibration analysis of double crank-rocker engines.
//!
//! Parse at the edge ([`document`]), validate into SI domain types ([`model`]), compute
//! the mechanism's shaking wrench ([`mechanism`]) once per profile ([`evaluation`]), and
//! report in the paper's units ([`report`]).

pub mod analysis;
pub mod balancing;
pub mod cli;
pub mod config;
pub mod document;
pub mod evaluation;
pub mod http;
pub mod jobs;
pub mod mechanism;
pub mod model;
pub mod plots;
pub mod presets;
pub mod report;
pub mod run;
pub mod server;
pub mod telemetry;
pub mod units;
pub mod vibration;
