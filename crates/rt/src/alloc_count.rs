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
use std::sync::atomic::{AtomicU64, Ordering};

/// The system allocator, counting allocations of threads inside [`count`].
pub struct CountingAllocator;

static ALLOCS: AtomicU64 = AtomicU64::new(0);
thread_local! {
    static COUNT_HERE: Cell<bool> = const { Cell::new(false) };
}

fn note() {
    if COUNT_HERE.with(|c| c.get()) {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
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
    let before = ALLOCS.load(Ordering::Relaxed);
    COUNT_HERE.with(|c| c.set(true));
    let r = f();
    COUNT_HERE.with(|c| c.set(false));
    (ALLOCS.load(Ordering::Relaxed) - before, r)
}
