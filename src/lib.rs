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

/// Fixes glibc malloc's thresholds for this process: blocks below 32 MiB come from the heap
/// and freed memory stays there for the next job (up to 64 MiB free at its top).
///
/// glibc adapts its mmap threshold at run time: it rises only when a block it had mapped
/// is freed, so whether a job's few-MB buffers (the wrench decomposition, the response's
/// states) are mapped and faulted in afresh every time depends on what the process freed
/// before. An analyze job in a loop took 25 ms with 2 000 page faults a run, or 17 ms with
/// none, depending on that history. The service still hands memory back after large jobs
/// (`malloc_trim`). `dcr` calls this first; the benches too, to measure what it runs.
pub fn tune_allocator() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt sets the allocator's parameters under its own lock; it has no
    // preconditions beyond valid parameter numbers, which these are.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 32 << 20);
        libc::mallopt(libc::M_TRIM_THRESHOLD, 64 << 20);
    }
}
