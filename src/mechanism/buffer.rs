//! A zeroed `f64` buffer for the wrench decomposition's samples (megabytes per job) that
//! asks the kernel for transparent huge pages.
//!
//! The decomposition is written once, sample block by sample block, right after it is
//! allocated. From `calloc` every 4 KiB page of it faulted twice on that first pass (a
//! read of the shared zero page, then a copy on write): for a balance job that was a
//! fifth of the whole process's time. Here a buffer of at least 2 MiB is aligned to
//! 2 MiB, marked `MADV_HUGEPAGE` and then zeroed, so that it faults in one 2 MiB page at
//! a time where the kernel's THP mode is `always` or `madvise`, and one 4 KiB page at a
//! time (each once) where it is `never`. Smaller buffers come from the allocator as any
//! other.

use std::alloc::{Layout, alloc, alloc_zeroed, dealloc, handle_alloc_error};
use std::ops::{Deref, DerefMut};
use std::ptr::NonNull;

/// The size and alignment of a transparent huge page on x86-64 and aarch64 (4 KiB base).
const HUGE_PAGE: usize = 2 << 20;

/// An owned, zero-initialised `[f64]` of fixed length.
pub struct SampleBuffer {
    ptr: NonNull<f64>,
    len: usize,
}

// SAFETY: the buffer owns its allocation exclusively, as a `Vec<f64>` does.
unsafe impl Send for SampleBuffer {}
// SAFETY: shared access only reads through `&[f64]`.
unsafe impl Sync for SampleBuffer {}

impl SampleBuffer {
    /// `len` zeros.
    pub fn zeroed(len: usize) -> SampleBuffer {
        let Some(layout) = Self::layout(len) else {
            return SampleBuffer {
                ptr: NonNull::dangling(),
                len: 0,
            };
        };
        let huge = layout.align() == HUGE_PAGE;
        // SAFETY: `layout` has a non-zero size (checked by `layout`).
        let raw = unsafe {
            if huge {
                alloc(layout)
            } else {
                alloc_zeroed(layout)
            }
        };
        let Some(bytes) = NonNull::new(raw) else {
            handle_alloc_error(layout)
        };
        if huge {
            // SAFETY: the range is the allocation just made, its start 2 MiB aligned.
            // madvise only advises: an error (THP unsupported) leaves ordinary pages.
            unsafe {
                libc::madvise(raw.cast(), layout.size(), libc::MADV_HUGEPAGE);
                std::ptr::write_bytes(raw, 0, layout.size());
            }
        }
        SampleBuffer {
            ptr: bytes.cast(),
            len,
        }
    }

    /// The allocation's layout for `len` values; None for an empty buffer.
    fn layout(len: usize) -> Option<Layout> {
        let size = len.checked_mul(size_of::<f64>()).expect("buffer size overflows");
        if size == 0 {
            return None;
        }
        let align = if size >= HUGE_PAGE {
            HUGE_PAGE
        } else {
            align_of::<f64>()
        };
        Some(Layout::from_size_align(size, align).expect("a valid buffer layout"))
    }
}

impl Drop for SampleBuffer {
    fn drop(&mut self) {
        if let Some(layout) = Self::layout(self.len) {
            // SAFETY: allocated in `zeroed` with this same layout.
            unsafe { dealloc(self.ptr.as_ptr().cast(), layout) }
        }
    }
}

impl Deref for SampleBuffer {
    type Target = [f64];

    fn deref(&self) -> &[f64] {
        // SAFETY: `ptr` points to `len` initialised f64 (or is dangling with len 0).
        unsafe { std::slice::from_raw_parts(self.ptr.as_ptr(), self.len) }
    }
}

impl DerefMut for SampleBuffer {
    fn deref_mut(&mut self) -> &mut [f64] {
        // SAFETY: as in `deref`, and `&mut self` makes the access exclusive.
        unsafe { std::slice::from_raw_parts_mut(self.ptr.as_ptr(), self.len) }
    }
}

impl Clone for SampleBuffer {
    fn clone(&self) -> SampleBuffer {
        let mut copy = SampleBuffer::zeroed(self.len);
        copy.copy_from_slice(self);
        copy
    }
}

impl PartialEq for SampleBuffer {
    fn eq(&self, other: &SampleBuffer) -> bool {
        **self == **other
    }
}

impl std::fmt::Debug for SampleBuffer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SampleBuffer")
            .field("len", &self.len)
            .finish_non_exhaustive()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn buffers_of_every_size_start_zeroed_and_hold_what_is_written() {
        for len in [0, 1, 1000, HUGE_PAGE / 8, HUGE_PAGE / 8 + 1, 3 * HUGE_PAGE / 8 + 5] {
            let mut b = SampleBuffer::zeroed(len);
            assert_eq!(b.len(), len);
            assert!(b.iter().all(|&v| v == 0.0), "{len}");
            for (i, v) in b.iter_mut().enumerate() {
                *v = i as f64;
            }
            let c = b.clone();
            assert_eq!(c, b);
            assert!(c.iter().enumerate().all(|(i, &v)| v == i as f64), "{len}");
            if len >= HUGE_PAGE / 8 {
                assert_eq!(b.as_ptr() as usize % HUGE_PAGE, 0, "{len}");
            }
        }
    }
}
