//! A counting global allocator, to prove with a test that a real-time path allocates
//! nothing. Install it in a test binary and count what one thread allocates in a closure:
//!
//! ```ignore
//! #[global_allocator]
//! static GLOBAL: hydrohil_rt::alloc_count::CountingAllocator = hydrohil_rt::alloc_count::CountingAllocator;
//! let (allocations, _) = hydrohil_rt::alloc_count::count(|| executive.step_once());
//! assert_eq!(allocations, 0);
//! ```
//!
//! Only allocations (alloc, alloc_zeroed, realloc) made by the calling thread inside
//! [`count`] are counted, so other test threads do not disturb the figure. Without the
//! allocator installed, [`count`] always reports 0 — check it with a known allocation.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// The system allocator, counting allocations of threads inside [`count`].
pub struct CountingAllocator;

// Both the switch and the tally are per thread: two tests counting at once in one test
// binary never see each other's allocations.
thread_local! {
    static COUNT_HERE: Cell<bool> = const { Cell::new(false) };
    static ALLOCS: Cell<u64> = const { Cell::new(0) };
}

fn note() {
    // `try_with`: an allocation during thread teardown, after the locals are gone, is not
    // counted (and must not panic inside the allocator).
    if COUNT_HERE.try_with(|c| c.get()).unwrap_or(false) {
        let _ = ALLOCS.try_with(|n| n.set(n.get() + 1));
    }
}

// SAFETY: forwards every call to the system allocator unchanged.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc(l) }
    }
    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc_zeroed(l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        note();
        unsafe { System.realloc(p, l, n) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
}

/// Runs `f` and returns the number of allocations this thread made in it, with its result.
pub fn count<R>(f: impl FnOnce() -> R) -> (u64, R) {
    let before = ALLOCS.with(|n| n.get());
    COUNT_HERE.with(|c| c.set(true));
    let r = f();
    COUNT_HERE.with(|c| c.set(false));
    (ALLOCS.with(|n| n.get()) - before, r)
}
