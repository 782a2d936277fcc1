//! `dcr`: balancing and vibration analysis of double crank-rocker engines.

pub mod model;
pub mod units;
pub mod vibration;
