//! The global allocator of meshhaze's binary and benches: the system allocator, with large
//! blocks backed by transparent huge pages where Linux offers them (`madvise`).
//!
//! The walk and point location jump between the records of a mesh tens of MB large. With
//! 4 KiB pages almost every jump also misses the TLB (1M tets: 32 MB of tet records, 8,000
//! pages, against ~2,000 entries of a second-level TLB); 2 MiB pages cover the same records
//! with 16 entries. A block of at least [`THRESHOLD`] bytes is advised as soon as it is
//! allocated, before its pages are touched, so the kernel backs it with huge pages as it
//! faults them in. Where transparent huge pages are off (or `never`) the advice is ignored
//! and nothing changes; on other systems this is the system allocator.

use std::alloc::{GlobalAlloc, Layout, System};

/// Blocks at least this large are advised (smaller ones could not hold a whole huge page
/// once aligned, or would waste most of one).
pub const THRESHOLD: usize = 4 << 20;

/// The size of an x86-64 / aarch64 transparent huge page.
#[cfg(target_os = "linux")]
const HUGE_PAGE: usize = 2 << 20;

/// The system allocator with large blocks advised to use transparent huge pages.
pub struct HugePageAllocator;

// SAFETY: every call is forwarded to `System` unchanged; `advise` only gives the kernel a
// hint about memory the returned block owns and never reads, writes or frees it.
unsafe impl GlobalAlloc for HugePageAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's contract for `alloc` is passed on to `System`.
        let block = unsafe { System.alloc(layout) };
        advise(block, layout.size());
        block
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        // SAFETY: as for `alloc`.
        let block = unsafe { System.alloc_zeroed(layout) };
        advise(block, layout.size());
        block
    }

    unsafe fn dealloc(&self, block: *mut u8, layout: Layout) {
        // SAFETY: the block came from `System` through `alloc`, `alloc_zeroed` or `realloc`.
        unsafe { System.dealloc(block, layout) }
    }

    unsafe fn realloc(&self, block: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: as for `dealloc`, with the caller's contract for `realloc`.
        let moved = unsafe { System.realloc(block, layout, new_size) };
        advise(moved, new_size);
        moved
    }
}

/// Advises the whole huge pages inside [block, block + size) to be huge pages, if the block
/// is at least [`THRESHOLD`] bytes (a hint: failure changes nothing).
#[inline]
fn advise(block: *mut u8, size: usize) {
    #[cfg(target_os = "linux")]
    if !block.is_null() && size >= THRESHOLD {
        let start = (block as usize).next_multiple_of(HUGE_PAGE);
        let end = (block as usize + size) / HUGE_PAGE * HUGE_PAGE;
        if end > start {
            // SAFETY: [start, end) lies inside the live block just returned by `System`;
            // MADV_HUGEPAGE changes how the kernel backs those pages, never their contents.
            unsafe {
                libc::madvise(start as *mut libc::c_void, end - start, libc::MADV_HUGEPAGE);
            }
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = (block, size);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Large and small blocks, zeroed, grown across the threshold and shrunk keep their
    /// contents (the advice must never touch them).
    #[test]
    fn blocks_keep_their_contents_through_alloc_realloc_and_zeroing() {
        let allocator = HugePageAllocator;
        for size in [64, THRESHOLD - 8, THRESHOLD, 3 * THRESHOLD + 24] {
            let layout = Layout::from_size_align(size, 8).unwrap();
            // SAFETY: a non-zero size and a valid layout; each block is freed once with
            // the layout it has at that moment.
            unsafe {
                let zeroed = allocator.alloc_zeroed(layout);
                assert!(!zeroed.is_null());
                assert!((0..size).step_by(4093).all(|i| *zeroed.add(i) == 0));
                allocator.dealloc(zeroed, layout);

                let block = allocator.alloc(layout);
                assert!(!block.is_null());
                for i in (0..size).step_by(4093) {
                    *block.add(i) = (i % 251) as u8;
                }
                let grown = allocator.realloc(block, layout, 2 * size + THRESHOLD);
                assert!(!grown.is_null());
                assert!(
                    (0..size)
                        .step_by(4093)
                        .all(|i| *grown.add(i) == (i % 251) as u8)
                );
                let grown_layout = Layout::from_size_align(2 * size + THRESHOLD, 8).unwrap();
                let shrunk = allocator.realloc(grown, grown_layout, size / 2 + 1);
                assert!(
                    (0..size / 2)
                        .step_by(4093)
                        .all(|i| *shrunk.add(i) == (i % 251) as u8)
                );
                allocator.dealloc(shrunk, Layout::from_size_align(size / 2 + 1, 8).unwrap());
            }
        }
    }
}
