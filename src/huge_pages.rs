//! Vectors for the arrays the walk and point location jump around in (tet records, node
//! positions, node values), backed by transparent huge pages where Linux offers them.
//!
//! With 4 KiB pages almost every jump between the records of a large mesh also misses the
//! TLB (1M tets: 32 MB of tet records, 8,000 pages, against ~2,000 entries of a second-level
//! TLB); 2 MiB pages cover them with 16 entries. A vector of at least [`THRESHOLD`] bytes is
//! advised (`madvise(MADV_HUGEPAGE)`) as soon as it is allocated, before it is filled, so the
//! kernel backs it with huge pages as the filling faults them in; the allocator may hand out
//! memory touched before, so once filled it is also collapsed (`MADV_COLLAPSE`, Linux 6.1).
//! Only these long-lived arrays are advised: for every large block (a global allocator doing
//! the same) the file buffers and the BVH builders' temporaries also became huge pages, and
//! loading 1M tets took 0.3–0.6 s longer. Nothing is advised where transparent huge pages
//! are off (`never`: `MADV_COLLAPSE` would ignore that setting) or missing, nor on other
//! systems: there these are plain vectors.

/// Vectors at least this large are advised (smaller ones could not hold a whole huge page
/// once aligned, or would waste most of one).
pub const THRESHOLD: usize = 4 << 20;

/// The items of `items` in a vector advised to live on huge pages (see the module doc).
pub fn collect<T>(items: impl ExactSizeIterator<Item = T>) -> Vec<T> {
    let mut vector: Vec<T> = Vec::with_capacity(items.len());
    let bytes = vector.capacity() * size_of::<T>();
    advise(vector.as_mut_ptr().cast(), bytes, Advice::FutureFaults);
    vector.extend(items);
    advise(vector.as_mut_ptr().cast(), bytes, Advice::CollapseNow);
    vector
}

/// What to ask of the kernel.
#[derive(Clone, Copy)]
enum Advice {
    /// Back the pages faulted from now on by huge pages (`MADV_HUGEPAGE`: a fresh block).
    FutureFaults,
    /// Put the pages already faulted in on huge pages now (`MADV_COLLAPSE`: a block the
    /// allocator reused, whose pages were touched before).
    CollapseNow,
}

/// Gives `advice` for the whole huge pages inside [block, block + size), if the block is at
/// least [`THRESHOLD`] bytes and the system has transparent huge pages switched on (a hint:
/// a refusal, e.g. by an older kernel, changes nothing).
fn advise(block: *mut u8, size: usize, advice: Advice) {
    #[cfg(target_os = "linux")]
    if size >= THRESHOLD {
        let Some(huge_page) = huge_page_size() else {
            return;
        };
        let start = (block as usize).next_multiple_of(huge_page);
        let end = (block as usize + size) / huge_page * huge_page;
        let code = match advice {
            Advice::FutureFaults => libc::MADV_HUGEPAGE,
            Advice::CollapseNow => MADV_COLLAPSE,
        };
        if end > start {
            // SAFETY: [start, end) lies inside the live allocation of `size` bytes at
            // `block`; both advices change how the kernel backs those pages, never what
            // they hold, and their result (a hint refused) needs no handling.
            unsafe {
                libc::madvise(start as *mut libc::c_void, end - start, code);
            }
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = (block, size, advice);
}

/// The size of a transparent huge page (`hpage_pmd_size`: 2 MiB on x86-64, more on some
/// aarch64 kernels), or None where they are missing or switched off (`never`).
#[cfg(target_os = "linux")]
fn huge_page_size() -> Option<usize> {
    static SIZE: std::sync::OnceLock<Option<usize>> = std::sync::OnceLock::new();
    *SIZE.get_or_init(|| {
        let sysfs = std::path::Path::new("/sys/kernel/mm/transparent_hugepage");
        let enabled = std::fs::read_to_string(sysfs.join("enabled")).ok()?;
        if enabled.contains("[never]") {
            return None;
        }
        let size = std::fs::read_to_string(sysfs.join("hpage_pmd_size")).ok()?;
        size.trim()
            .parse::<usize>()
            .ok()
            .filter(|s| s.is_power_of_two())
    })
}

/// `MADV_COLLAPSE` of linux/mman.h (the libc crate has it for glibc targets only).
#[cfg(target_os = "linux")]
const MADV_COLLAPSE: libc::c_int = 25;

#[cfg(test)]
mod tests {
    use super::*;

    /// Small and large vectors hold exactly their items, in order, with no spare capacity.
    #[test]
    fn collected_vectors_hold_their_items() {
        for len in [0, 1, 1000, THRESHOLD / 8 - 1, 3 * THRESHOLD / 8 + 5] {
            let vector = collect((0..len).map(|i| i as u64 * 7 + 1));
            assert_eq!(vector.len(), len);
            assert_eq!(vector.capacity(), len);
            assert!(
                vector
                    .iter()
                    .enumerate()
                    .all(|(i, &v)| v == i as u64 * 7 + 1)
            );
        }
    }
}
