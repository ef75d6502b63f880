//! The extension's allocator for its Rust code (Python's own memory is untouched): the
//! system's, with every block of [`ADVISE_FROM`] or more advised as transparent huge pages
//! (`madvise(MADV_HUGEPAGE)`, Linux).
//!
//! Why: a long path's plan allocates and frees its arrays stage by stage (10⁶ points: about
//! 1.1 GB in blocks of 4 MB and more, against a peak of 0.59 GB), and glibc returns each
//! large block to the kernel on free, so every stage touches fresh 4 KiB pages: 204,000 page
//! faults and 0.57 s of system time in a fresh process's 10⁶-point plan. With the advice,
//! which the kernel follows where transparent huge pages are `madvise` or `always`, the
//! same plan faults 54,000 times. jemalloc measured slower, mimalloc as fast with a higher peak
//! (`benches/results/certify.md`, "Large blocks on huge pages"). Small blocks, all of a short
//! path's, are the system's as they were. The price, where memory is fragmented: with the
//! kernel's `defrag` at `madvise` (the usual default) a fault in an advised block may wait for
//! the kernel to compact a huge page, so a long plan's time can vary more there.

use std::alloc::{GlobalAlloc, Layout, System};

/// The system allocator with large blocks advised as huge pages.
pub struct Allocator;

/// A transparent huge page on x86-64 and most aarch64 kernels (bytes).
const HUGE_PAGE: usize = 2 << 20;

/// Blocks of at least this many bytes (four huge pages) are advised: a smaller block holds
/// at most a few whole huge pages, and a short path's plan allocates none this large.
pub const ADVISE_FROM: usize = 4 * HUGE_PAGE;

/// Advise the whole huge pages inside `[p, p + len)`. Advice only: a kernel without
/// transparent huge pages, or one that refuses, leaves the block as it is.
#[inline]
fn advise(p: *mut u8, len: usize) {
    if p.is_null() || len < ADVISE_FROM {
        return;
    }
    let start = (p as usize).next_multiple_of(HUGE_PAGE);
    let end = (p as usize + len) / HUGE_PAGE * HUGE_PAGE;
    if end > start {
        // SAFETY: [start, end) lies inside the block just allocated; MADV_HUGEPAGE changes
        // neither its contents nor its mapping, only how the kernel backs untouched pages.
        unsafe { libc::madvise(start as *mut libc::c_void, end - start, libc::MADV_HUGEPAGE) };
    }
}

// SAFETY: every call is forwarded to `System` with the same arguments; `advise` only adds
// advice on memory the returned block owns.
unsafe impl GlobalAlloc for Allocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = System.alloc(layout);
        advise(p, layout.size());
        p
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        // A large calloc is a fresh mapping that glibc leaves untouched: advised before the
        // first write, it is backed by huge pages from the start.
        let p = System.alloc_zeroed(layout);
        advise(p, layout.size());
        p
    }

    unsafe fn realloc(&self, p: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let q = System.realloc(p, layout, new_size);
        advise(q, new_size);
        q
    }

    unsafe fn dealloc(&self, p: *mut u8, layout: Layout) {
        System.dealloc(p, layout)
    }
}
