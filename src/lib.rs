//! `dcr`: balancing and vibration analysis of double crank-rocker engines.
//!
//! Data flows one way, and the folders show it:
//!
//! - [`input`]: the job document as it travels (wire types, presets, the merge), its
//!   validation into SI [`domain`] types, and the canonical document that is stored;
//! - [`domain`]: validated SI types and the closed sets every layer shares;
//! - the SI kernels, with no serde, unit conversion or decimation: [`mechanism`]
//!   (kinematics and the shaking wrench), [`balancing`] (objective, solvers,
//!   certificate), [`vibration`] (the block on its mounts), [`mounts`] (mount design
//!   and identification);
//! - [`pipeline`]: runs the computations of a job and returns typed SI outcomes;
//! - [`report`]: the result document, declared once, and the one place that converts
//!   units, names and decimates;
//! - [`kinds`]: the job kinds as handlers (`balance`, `analyze`, `mounts`), registered in one place;
//! - [`plots`]: SVG drawings read from the result document;
//! - [`queue`]: the durable job store, its backends and the workers, generic over kinds;
//! - [`service`]: HTTP, the server and its configuration.

pub mod balancing;
pub mod cli;
pub mod domain;
pub mod input;
pub mod kinds;
pub mod mechanism;
pub mod mounts;
pub mod pipeline;
pub mod plots;
pub mod queue;
pub mod report;
pub mod service;
pub mod units;
pub mod vibration;
