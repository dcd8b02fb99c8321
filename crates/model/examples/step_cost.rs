//! Runs the model step N times for an instruction count under callgrind (load-independent,
//! unlike wall time): `valgrind --tool=callgrind target/release/examples/step_cost VARIANT N`
//! twice with two N, instructions per step = ΔIr / ΔN. VARIANT: `plain` (the plant alone),
//! `straightforward` (the naive reference step of `common::straightforward`, written
//! directly from MODEL.md: issue 14's target is `plain` ≤ 0.25× it),
//! `faults-none` (an empty fault set stepped alongside), `faults` (the nine faults of the
//! criterion bench `step+faults`), `batch1`, `batch2`, `batch4`, `batch8` (a `PlantBatch`
//! of that many lanes, each with its own arm mass and phase-shifted commands; N counts
//! batch steps, so instructions per plant-step = ΔIr / (ΔN · lanes)); `batch4-sse2` and
//! `batch8-sse2` run `PlantBatch::step_baseline` (the baseline SSE2 copy, on any CPU).
//! The commands come from a precomputed table (`common::commands`), so the figures are
//! the step's alone.
//!
//! It also prints the thread's CPU time per step (from `/proc/thread-self/schedstat`, Linux):
//! on a shared machine that excludes the time other processes hold the core, unlike
//! criterion's wall time, though not their effect on caches.
//!
//! Build: `cargo build --release -p hydrohil-model --example step_cost`.

/// This thread's CPU time [ns] (0 where `/proc/thread-self/schedstat` is missing).
fn cpu_ns() -> u64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse().ok())
        .unwrap_or(0)
}

/// The least wall time [ns] of one period of the command table (`common::PERIOD` steps,
/// the same work each time) over a run: on a shared machine the periods no other process
/// disturbed, a steadier figure than the mean CPU time when the host is busy.
struct Periods {
    start: std::time::Instant,
    best: u64,
}

impl Periods {
    fn new() -> Periods {
        Periods {
            start: std::time::Instant::now(),
            best: u64::MAX,
        }
    }

    /// Called after step `k` (0-based).
    fn tick(&mut self, k: u64) {
        if (k + 1).is_multiple_of(common::PERIOD as u64) {
            let now = std::time::Instant::now();
            self.best = self.best.min((now - self.start).as_nanos() as u64);
            self.start = now;
        }
    }

    /// Per step (per plant-step for `lanes` plants), or "-" when no period completed.
    fn report(&self, lanes: u64) -> String {
        if self.best == u64::MAX {
            return "-".into();
        }
        format!("{:.1}", self.best as f64 / (common::PERIOD as u64 * lanes) as f64)
    }
}

use hydrohil_model::{FaultSet, Inputs, Plant, PlantParams};

#[path = "../benches/common/mod.rs"]
mod common;
use std::hint::black_box;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let variant = args.get(1).map(String::as_str).unwrap_or("plain");
    let n: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(10_000);
    let h = 5e-4;
    let faults = common::nine_faults();
    match variant {
        "batch1" => return batch::<1>(n, h, false),
        "batch2" => return batch::<2>(n, h, false),
        "batch4" => return batch::<4>(n, h, false),
        "batch8" => return batch::<8>(n, h, false),
        "batch16" => return batch::<16>(n, h, false),
        "batch32" => return batch::<32>(n, h, false),
        "batch4-sse2" => return batch::<4>(n, h, true),
        "batch8-sse2" => return batch::<8>(n, h, true),
        "straightforward" => return straightforward(n, h),
        _ => {}
    }
    let mut set = match variant {
        "plain" => None,
        "faults-none" => Some(FaultSet::scripted(h, &[], |_| [0.0, 1.0])),
        "faults" => Some(FaultSet::scripted(h, &faults, |_| [0.0, 1.0])),
        v => {
            eprintln!(
                "unknown variant {v:?}: plain, straightforward, faults-none, faults, batch1, batch2, batch4, batch8, batch16, batch4-sse2 or batch8-sse2"
            );
            std::process::exit(2)
        }
    };
    let mut plant = Plant::new(&PlantParams::default(), h).unwrap();
    let mut acc = 0.0;
    let t0 = cpu_ns();
    let mut periods = Periods::new();
    let table = common::commands();
    for k in 0..n {
        let mut u = table[k as usize % common::PERIOD].u;
        if let Some(set) = set.as_mut() {
            set.update(plant.time(), &mut plant, |_| {});
            let sensed = set.sense(plant.outputs());
            u[2] += 0.0 * sensed.pos[0];
        }
        acc += plant
            .step(black_box(&Inputs {
                u,
                ..Inputs::default()
            }))
            .unwrap()
            .pos[0];
        periods.tick(k);
    }
    let ns = (cpu_ns() - t0) as f64 / n as f64;
    let best = periods.report(1);
    println!("{variant}: {ns:.1} ns/step CPU time, best period {best} ns/step (checksum {acc})");
}

/// `n` steps of the straightforward reference step, with the loop and commands of `plain`.
fn straightforward(n: u64, h: f64) {
    let mut naive = common::straightforward::Straightforward::new(h);
    let mut acc = 0.0;
    let t0 = cpu_ns();
    let mut periods = Periods::new();
    let table = common::commands();
    for k in 0..n {
        let u = table[k as usize % common::PERIOD].u;
        acc += naive.step(black_box(u))[0];
        periods.tick(k);
    }
    let ns = (cpu_ns() - t0) as f64 / n as f64;
    let best = periods.report(1);
    println!("straightforward: {ns:.1} ns/step CPU time, best period {best} ns/step (checksum {acc})");
}

/// `n` steps of a batch of `N` plants; prints CPU time per plant-step.
fn batch<const N: usize>(n: u64, h: f64, baseline: bool) {
    let mut b = common::batch_plants::<N>(h);
    let table = common::commands();
    let mut acc = 0.0;
    let t0 = cpu_ns();
    let mut periods = Periods::new();
    for k in 0..n as usize {
        let inputs: [Inputs; N] = std::array::from_fn(|i| table[(k + 1000 * i) % common::PERIOD]);
        let faults = if baseline {
            b.step_baseline(black_box(&inputs))
        } else {
            b.step(black_box(&inputs))
        };
        assert!(faults.iter().all(Option::is_none));
        acc += b.outputs(0).pos[0];
        periods.tick(k as u64);
    }
    let ns = (cpu_ns() - t0) as f64 / (n * N as u64) as f64;
    let best = periods.report(N as u64);
    let isa = if baseline { "-sse2" } else { "" };
    println!(
        "batch{N}{isa}: {ns:.1} ns/plant-step CPU time, best period {best} ns/plant-step (checksum {acc})"
    );
}
