//! Hints to the processor's caches: the walk, point location and their callers ask for
//! memory they will read a few steps later (the next tets' records and nodes, a query's
//! seed), so that its misses overlap with work instead of stalling it.

/// A hint that `value` will be read soon (a no-op where the target has no prefetch).
#[inline(always)]
pub(crate) fn prefetch<T>(value: &T) {
    // SAFETY: a prefetch is a hint: it never faults, reads nothing into the program and
    // writes nothing; the pointer comes from a live reference and SSE is part of x86_64.
    #[cfg(target_arch = "x86_64")]
    unsafe {
        std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(
            (value as *const T).cast::<i8>(),
        );
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = value;
}
