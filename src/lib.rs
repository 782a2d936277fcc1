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

/// Asks the kernel to map the pages of a buffer about to be written, in one call, instead
/// of one page fault per 4 KiB page on the first touch (a balance job's decomposition is
/// 760 pages; `dcr run` made 1 060 faults, now 209). Memory the allocator reuses, as in the
/// service and the benches, is mapped already: there the call would only walk the pages
/// (118 µs for 3 MB here), so a buffer whose last page is resident is left alone (one
/// `mincore`, about 1.5 µs). MADV_POPULATE_WRITE only maps, it does not touch the content.
/// On other systems, or a kernel before 5.14 (the call fails), the pages fault in as they
/// are touched, as before.
fn prefault<T>(buffer: &mut [std::mem::MaybeUninit<T>]) {
    #[cfg(target_os = "linux")]
    {
        const PAGE: usize = 4096;
        let start = buffer.as_mut_ptr() as usize;
        let end = start + std::mem::size_of_val(buffer);
        let first = start.next_multiple_of(PAGE);
        if end <= first + PAGE {
            return;
        }
        let len = (end - first) / PAGE * PAGE;
        let mut resident = 0u8;
        // SAFETY: the whole pages named lie inside `buffer`, which is borrowed exclusively
        // here; mincore writes one byte for the one page it is asked about, and madvise
        // neither reads nor writes the pages' content.
        unsafe {
            let last = (first + len - PAGE) as *mut libc::c_void;
            if libc::mincore(last, PAGE, &mut resident) == 0 && resident & 1 == 1 {
                return;
            }
            libc::madvise(first as *mut libc::c_void, len, libc::MADV_POPULATE_WRITE);
        }
    }
}

/// An empty vector with room for `capacity` values whose pages are mapped already, in one
/// `madvise(MADV_POPULATE_WRITE)` unless they were mapped before: for the megabytes of
/// samples and states a job writes once, front to back.
pub fn prefaulted<T>(capacity: usize) -> Vec<T> {
    let mut v = Vec::with_capacity(capacity);
    prefault(v.spare_capacity_mut());
    v
}

#[cfg(test)]
mod tests {
    /// Minor page faults of this thread so far.
    #[cfg(target_os = "linux")]
    fn minor_faults() -> i64 {
        // SAFETY: getrusage writes the struct it is given; RUSAGE_THREAD is valid on Linux.
        unsafe {
            let mut usage: libc::rusage = std::mem::zeroed();
            assert_eq!(libc::getrusage(libc::RUSAGE_THREAD, &mut usage), 0);
            usage.ru_minflt
        }
    }

    #[test]
    fn a_prefaulted_vector_is_empty_with_its_capacity_and_holds_what_is_written() {
        for n in [0, 1, 511, 4096, 100_000] {
            let mut v: Vec<f64> = super::prefaulted(n);
            assert!(v.is_empty() && v.capacity() >= n, "{n}");
            v.extend((0..n).map(|i| i as f64));
            assert!(v.iter().enumerate().all(|(i, &x)| x == i as f64), "{n}");
        }
    }

    /// 64 MiB written into a prefaulted vector fault no page in (16 384 pages otherwise),
    /// where the kernel has MADV_POPULATE_WRITE (5.14 and later); skipped before. Above
    /// glibc's largest mmap threshold (32 MiB), both vectors are fresh mappings, never
    /// memory another test freed.
    #[cfg(target_os = "linux")]
    #[test]
    fn writing_a_prefaulted_vector_takes_no_page_faults() {
        let n = 8 << 20;
        let mut control: Vec<f64> = Vec::with_capacity(n);
        let before = minor_faults();
        control.extend((0..n).map(|i| i as f64));
        let unprepared = minor_faults() - before;
        let mut v: Vec<f64> = super::prefaulted(n);
        let before = minor_faults();
        v.extend((0..n).map(|i| i as f64));
        let prepared = minor_faults() - before;
        assert_eq!(v, control);
        if unprepared < 1000 {
            eprintln!("skipped: the allocator reused mapped memory ({unprepared} faults)");
            return;
        }
        // SAFETY: probing the advice on the vector's own (mapped) pages changes nothing.
        let supported = unsafe {
            let page = (v.as_mut_ptr() as usize).next_multiple_of(4096);
            libc::madvise(page as *mut libc::c_void, 4096, libc::MADV_POPULATE_WRITE) == 0
        };
        if !supported {
            eprintln!("skipped: this kernel has no MADV_POPULATE_WRITE");
            return;
        }
        assert!(
            prepared <= 2,
            "{prepared} faults writing a prefaulted 64 MiB vector ({unprepared} without)"
        );
    }
}
