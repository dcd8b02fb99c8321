//! The model step allocates nothing: a counting global allocator sees zero allocations
//! over thousands of steps that cross stops, floors and spool limits.

use hydrohil_model::{Inputs, Plant, PlantParams};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// The system allocator, counting the allocations of the thread inside [`count`]: the
/// test harness's threads, and other tests running in parallel, allocate at any time
/// and must not count, so both the switch and the count are per thread. (The model core
/// cannot use `hydrohil_rt::alloc_count`: dependencies point inward.)
struct Counting;

thread_local! {
    static COUNT_HERE: Cell<bool> = const { Cell::new(false) };
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

fn note() {
    if COUNT_HERE.with(|c| c.get()) {
        ALLOCS.with(|n| n.set(n.get() + 1));
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations this thread makes in `f`.
fn count(f: impl FnOnce()) -> usize {
    let before = ALLOCS.with(Cell::get);
    COUNT_HERE.with(|c| c.set(true));
    f();
    COUNT_HERE.with(|c| c.set(false));
    ALLOCS.with(Cell::get) - before
}

#[test]
fn the_counter_sees_an_allocation() {
    assert_eq!(count(|| drop(std::hint::black_box(vec![1u8; 10]))), 1);
}

#[test]
fn model_step_allocates_nothing() {
    for spool in [true, false] {
        let mut params = PlantParams::default();
        params.valve.spool.enabled = spool;
        let mut plant = Plant::new(&params, 5e-4).unwrap();
        let mut modes_seen = 0u32;
        let n = count(|| {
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
        });
        assert_eq!(n, 0, "the step allocated {n} times");
        assert_eq!(
            modes_seen, 0b111,
            "the run should visit both stops and normal motion"
        );
    }
}

#[test]
fn batch_step_allocates_nothing() {
    // four lanes (AVX2 where the CPU has it) and sixteen (AVX-512 kernels where it has
    // them), one lane in four with the algebraic valve, through stops, floors and spool
    // limits
    batch_allocates_nothing::<4>();
    batch_allocates_nothing::<16>();
}

fn batch_allocates_nothing<const N: usize>() {
    let plants: Vec<Plant> = (0..N)
        .map(|i| {
            let mut params = PlantParams::default();
            params.valve.spool.enabled = i % 4 != 2;
            params.arm.m2 *= 1.0 + 0.1 * i as f64;
            Plant::new(&params, 5e-4).unwrap()
        })
        .collect();
    let mut batch = hydrohil_model::PlantBatch::<N>::new(&plants);
    let mut modes_seen = 0u32;
    let n = count(|| {
        for k in 0..20_000 {
            let t = k as f64 * 5e-4;
            let s = if (t * 0.4).fract() < 0.5 { 1.0 } else { -1.0 };
            let inputs = [Inputs {
                u: [s, -s, s],
                ..Inputs::default()
            }; N];
            assert!(batch.step(&inputs).iter().all(Option::is_none));
            for i in 0..N {
                modes_seen |= batch
                    .outputs(i)
                    .mode
                    .iter()
                    .map(|m| 1u32 << (m.as_f64() as i32 + 1))
                    .fold(0, |a, b| a | b);
            }
        }
    });
    assert_eq!(n, 0, "the batch step of {N} lanes allocated {n} times");
    assert_eq!(
        modes_seen, 0b111,
        "the run should visit both stops and normal motion"
    );
}
