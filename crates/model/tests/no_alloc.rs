//! The model step allocates nothing: a counting global allocator sees zero allocations
//! over thousands of steps that cross stops, floors and spool limits.

use hydrohil_model::{Inputs, Plant, PlantParams};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn model_step_allocates_nothing() {
    for spool in [true, false] {
        let mut params = PlantParams::default();
        params.valve.spool.enabled = spool;
        let mut plant = Plant::new(&params, 5e-4).unwrap();
        let before = ALLOCS.load(Ordering::SeqCst);
        let mut modes_seen = 0u32;
        for k in 0..20_000 {
            let t = k as f64 * 5e-4;
            // full-stroke square waves: stops, cavitation floor and spool limits all engage
            let s = if (t * 0.4).fract() < 0.5 { 1.0 } else { -1.0 };
            let o = plant
                .step(&Inputs {
                    u: [s, -s, s],
                    ..Inputs::default()
                })
                .unwrap();
            modes_seen |= o
                .mode
                .iter()
                .map(|m| 1u32 << (m.as_f64() as i32 + 1))
                .fold(0, |a, b| a | b);
        }
        let after = ALLOCS.load(Ordering::SeqCst);
        assert_eq!(after - before, 0, "the step allocated {} times", after - before);
        assert_eq!(
            modes_seen, 0b111,
            "the run should visit both stops and normal motion"
        );
    }
}
