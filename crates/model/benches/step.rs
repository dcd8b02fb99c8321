//! Cost of one plant step (RK4, four derivative evaluations, stops, floors, published
//! accelerations).
//!
//! Targets on the CI machine class (2 cores of a shared VM):
//! - issue 2: **≤ 400 ns per step** for the full 18-state model, i.e. ≥ 1250× real time at
//!   h = 0.5 ms (a straightforward implementation lands near 800 ns);
//! - issue 14 item 5: **≤ 200 ns per step, aiming at 160 ns**;
//! - issue 14: the single step ≤ 0.25× a straightforward implementation of the same model;
//!   `step/18 states` ÷ `step/straightforward reference (18 states)` (`common::straightforward`,
//!   written naively from MODEL.md) is that target's machine-independent form (≤ 0.25);
//! - issue 13: the `step+faults` variant with nine faults active **≤ 5 %** slower than with
//!   an empty fault set;
//! - issue 14 item 4 (`PlantBatch`): ns per plant-step ≤ 1/3 of the single step; the
//!   `batch/N lanes` benches time one batch step, so ns per plant-step = time / N (16 lanes,
//!   with AVX-512 kernels where the CPU has AVX-512F, is the best width on a Zen 5 class VM).
//!
//! The valve commands come from a precomputed table (`common::commands`), so the figures
//! are the step's alone. Wall time on a loaded VM is noisy: for before/after comparisons use the
//! instruction count of `examples/step_cost.rs` under callgrind (docs/model.md, "Numerics
//! and speed"). `hydrohil bench` measures the step on any machine.
//!
//! Run: `cargo bench -p hydrohil-model --bench step`.

use criterion::{Criterion, criterion_group, criterion_main};
use hydrohil_model::{Inputs, Plant, PlantParams};
use std::hint::black_box;

mod common;

fn bench(c: &mut Criterion) {
    let table = common::commands();
    for (name, spool) in [
        ("step/18 states (spool dynamics on)", true),
        ("step/12 states (algebraic valve)", false),
    ] {
        let mut params = PlantParams::default();
        params.valve.spool.enabled = spool;
        let h = 5e-4;
        let mut plant = Plant::new(&params, h).unwrap();
        let mut k = 0usize;
        c.bench_function(name, |b| {
            b.iter(|| {
                // slow sweeps through the whole valve range: motion, stops, floors
                let inp = table[k % common::PERIOD];
                k += 1;
                black_box(plant.step(black_box(&inp)).unwrap().pos[0])
            })
        });
    }
    // The straightforward reference step (issue 14: the plant's step ≤ 0.25× this one),
    // with the same command table.
    {
        let mut naive = common::straightforward::Straightforward::new(5e-4);
        let mut k = 0usize;
        c.bench_function("step/straightforward reference (18 states)", |b| {
            b.iter(|| {
                let u = table[k % common::PERIOD].u;
                k += 1;
                black_box(naive.step(black_box(u))[0])
            })
        });
    }
    // The same step with a fault set stepped alongside (issue 13: ≤ 5 % extra).
    {
        use hydrohil_model::FaultSet;
        let h = 5e-4;
        let faults = common::nine_faults();
        for (name, faults) in [
            ("step+faults/18 states, no faults", &faults[..0]),
            ("step+faults/18 states, 9 faults active", &faults[..]),
        ] {
            let mut plant = Plant::new(&PlantParams::default(), h).unwrap();
            let mut set = FaultSet::scripted(h, faults, |_| [0.0, 1.0]);
            let mut k = 0usize;
            c.bench_function(name, |b| {
                b.iter(|| {
                    let mut inp = table[k % common::PERIOD];
                    k += 1;
                    set.update(plant.time(), &mut plant, |_| {});
                    let sensed = set.sense(plant.outputs());
                    inp.u[2] += 0.0 * sensed.pos[0];
                    black_box(plant.step(black_box(&inp)).unwrap().pos[0])
                })
            });
        }
    }
    batch::<1>(c);
    batch::<2>(c);
    batch::<4>(c);
    batch::<8>(c);
    batch::<16>(c);
    let plant = Plant::new(&PlantParams::default(), 5e-4).unwrap();
    c.bench_function("stability estimate (225 operating points)", |b| {
        b.iter(|| black_box(hydrohil_model::largest_stable_step(&plant).unwrap().largest_step))
    });
}

/// One step of a `PlantBatch` of `N` lanes, each with its own arm mass and commands (the
/// single step's sweeps, phase-shifted per lane): divide by `N` for ns per plant-step.
fn batch<const N: usize>(c: &mut Criterion) {
    let h = 5e-4;
    let mut b = common::batch_plants::<N>(h);
    let table = common::commands();
    let mut k = 0usize;
    c.bench_function(&format!("batch/{N} lanes (one batch step)"), |bch| {
        bch.iter(|| {
            k += 1;
            let inputs: [Inputs; N] = std::array::from_fn(|i| table[(k + 1000 * i) % common::PERIOD]);
            black_box(b.step(black_box(&inputs))[0].is_none())
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
