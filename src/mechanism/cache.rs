//! Decompositions shared between the jobs of one process that sample the same engine the
//! same way.
//!
//! A designer's jobs on one engine (balance runs with other bounds, weights or solvers,
//! a trade-off, a mount design, an analyze job at the optimum) all start from the same
//! wrench decomposition and, when they optimise, the same QR forms: a pure function of
//! the mechanism, the counterweights' geometry, the block's centre of gravity, the speed
//! profile and the sample rate. The cache keeps the most recently used of them, so such
//! a job skips the kinematics, the wrench fill and the QR, and its result is the same
//! number for number (the same arrays are read).
//!
//! Off (capacity 0) until [`set_capacity`]: `dcr serve` sets it from
//! `--evaluation-cache-mb`; a one-job process such as `dcr run` would only pay for the
//! key.

use super::{Decomposition, RmsForms};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, OnceLock};

/// The QR forms of a decomposition, built on first use by whichever job needs them.
pub type Forms = OnceLock<RmsForms>;

struct Entry {
    key: String,
    decomposition: Arc<Decomposition>,
    forms: Arc<Forms>,
    bytes: usize,
}

struct Cache {
    capacity: usize,
    /// Most recently used last.
    entries: Vec<Entry>,
}

static CACHE: Mutex<Cache> = Mutex::new(Cache {
    capacity: 0,
    entries: Vec::new(),
});

fn cache() -> std::sync::MutexGuard<'static, Cache> {
    // The cache holds no invariant a panicking holder could break halfway.
    CACHE.lock().unwrap_or_else(|e| e.into_inner())
}

/// Bytes the cache may hold (0: off, and empties it). An entry larger than a quarter of
/// it is not kept, so one large job cannot evict every engine in use.
pub fn set_capacity(bytes: usize) {
    let mut c = cache();
    c.capacity = bytes;
    c.evict(0);
}

/// What the cache holds and how its lookups went, since the process started.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Usage {
    pub bytes: usize,
    pub entries: usize,
    pub hits: u64,
    pub misses: u64,
}

static HITS: AtomicU64 = AtomicU64::new(0);
static MISSES: AtomicU64 = AtomicU64::new(0);

pub fn usage() -> Usage {
    let c = cache();
    Usage {
        bytes: c.entries.iter().map(|e| e.bytes).sum(),
        entries: c.entries.len(),
        hits: HITS.load(Ordering::Relaxed),
        misses: MISSES.load(Ordering::Relaxed),
    }
}

impl Cache {
    /// Drops least recently used entries until `incoming` more bytes fit.
    fn evict(&mut self, incoming: usize) {
        let mut held: usize = self.entries.iter().map(|e| e.bytes).sum();
        while !self.entries.is_empty() && held + incoming > self.capacity {
            held -= self.entries.remove(0).bytes;
        }
    }
}

/// The decomposition for `key` (see [`Decomposition::key`]), from the cache or built by
/// `compute` and kept when it fits.
pub fn get_or_compute(
    key: impl FnOnce() -> String,
    compute: impl FnOnce() -> Decomposition,
) -> (Arc<Decomposition>, Arc<Forms>) {
    if cache().capacity == 0 {
        return (Arc::new(compute()), Arc::default());
    }
    let key = key();
    {
        let mut c = cache();
        if let Some(i) = c.entries.iter().position(|e| e.key == key) {
            let entry = c.entries.remove(i);
            let found = (entry.decomposition.clone(), entry.forms.clone());
            c.entries.push(entry);
            HITS.fetch_add(1, Ordering::Relaxed);
            return found;
        }
    }
    MISSES.fetch_add(1, Ordering::Relaxed);
    // Built outside the lock: another worker's lookups do not wait for it. Two workers
    // missing on one key both build it; the second keeps the first's entry.
    let decomposition = Arc::new(compute());
    let forms = Arc::<Forms>::default();
    let bytes = decomposition.bytes() + key.len();
    let mut c = cache();
    if let Some(entry) = c.entries.iter().find(|e| e.key == key) {
        return (entry.decomposition.clone(), entry.forms.clone());
    }
    if bytes <= c.capacity / 4 {
        c.evict(bytes);
        c.entries.push(Entry {
            key,
            decomposition: decomposition.clone(),
            forms: forms.clone(),
            bytes,
        });
    }
    (decomposition, forms)
}
