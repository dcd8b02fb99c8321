//! The loop body with the manipulator model — executive + HilPlant + loopback board +
//! recorder, and the PD controller on the other end — allocates nothing after configure.
mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering};

use hydrohil_hil::{ServeOptions, executive_config};
use hydrohil_rt::ControllerLink;

struct Counting;

static ALLOCS: AtomicU64 = AtomicU64::new(0);
thread_local! {
    static COUNT_HERE: Cell<bool> = const { Cell::new(false) };
}

fn note() {
    if COUNT_HERE.with(|c| c.get()) {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
    }
}

unsafe impl GlobalAlloc for Counting {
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

#[global_allocator]
static GLOBAL: Counting = Counting;

fn count<R>(f: impl FnOnce() -> R) -> (u64, R) {
    let before = ALLOCS.load(Ordering::Relaxed);
    COUNT_HERE.with(|c| c.set(true));
    let r = f();
    COUNT_HERE.with(|c| c.set(false));
    (ALLOCS.load(Ordering::Relaxed) - before, r)
}

#[test]
fn counter_works() {
    let (n, v) = count(|| vec![1u8; 10]);
    assert_eq!(n, 1);
    drop(v);
}

#[test]
fn hil_loop_body_does_not_allocate() {
    let dir = tempfile::tempdir().unwrap();
    let exp = common::experiment(&[]);
    let cfg = executive_config(
        &exp,
        &ServeOptions {
            fast: true,
            record: Some(dir.path().join("run.csv")),
            ..ServeOptions::default()
        },
    )
    .unwrap();
    let (mut ex, mut peer, mut ctl) = common::build(&exp, cfg);
    let mut s = vec![0f32; ctl.sensor_channels()];
    let mut cmd = vec![0f32; ctl.command_channels()];
    const N: u64 = 12_000; // 6 s of Figure 9: moves, saturation, the right end stop
    let (n, ()) = count(|| {
        for k in 0..N {
            ex.step_once().unwrap();
            let h = peer.recv_sensor(&mut s).unwrap();
            // Silence between 2000 and 3000: the watchdog trips and recovers.
            if !(2000..3000).contains(&k) {
                ctl.update(h.sim_time, &s, &mut cmd);
                peer.send_command(h.seq, h.sim_time, &cmd);
            }
            let _ = ex.status().snapshot();
        }
    });
    assert_eq!(n, 0, "allocations in {N} loop iterations");
    assert_eq!(ex.stats().steps_done, N);
    assert_eq!(ex.watchdog().trips(), 1);
    let rep = ex.finish_recorder().unwrap().unwrap();
    assert_eq!(rep.rows_written, N / 10);
}
