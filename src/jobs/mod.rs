//! Durable, queued jobs: the state machine, the store and its backends, the workers.

pub mod model;
pub mod postgres;
mod row;
pub mod sqlite;
pub mod store;
pub mod worker;

pub use model::*;
pub use store::{Counts, JobStore, Signal, StoreError, StoreResult};
