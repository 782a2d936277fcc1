//! The service: the HTTP API ([`http`]), the server that starts the store, the workers
//! and the listener ([`server`]), its configuration ([`config`]) and logging.

pub mod config;
pub mod http;
pub mod listen;
pub mod server;
pub mod telemetry;
