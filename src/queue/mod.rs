//! Durable, queued jobs: the state machine, the store and its backends, the workers.
//! Nothing here knows what a job computes: workers run any kind through
//! [`crate::kinds`].

pub mod bounded;
mod group;
mod migrations;
pub mod model;
pub mod postgres;
mod row;
pub mod sqlite;
pub mod store;
pub mod worker;

pub use model::*;
pub use store::{Counts, JobStore, Release, Signal, StoreError, StoreResult, StoredResult};
