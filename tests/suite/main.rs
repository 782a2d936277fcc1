//! The integration tests, as one test binary: each file is a module, and all share one
//! harness (`tests/support`). One binary links the library and the harness once, where
//! a binary per file linked them two dozen times (see tests/README.md).
//!
//! `tests/evaluation_cache.rs` stays a binary of its own: it sets the process-wide
//! evaluation cache, which every in-process service here sets too.

#[path = "../support/mod.rs"]
mod support;

mod analysis;
mod balancing;
mod canonical;
mod cli;
mod cluster;
mod extrema;
mod golden;
mod hardening;
mod http;
mod kinematics;
mod migrations;
mod mounts;
mod placement;
mod plots;
mod portal;
mod readme;
mod service_concurrency;
mod service_durability;
mod store_conformance;
mod store_outage;
mod tradeoff;
mod validation;
mod wrench;
