//! Sweep throughput in plant steps per second on 1 and 2 threads: 8 cases of 1 s of the
//! Figure 9 experiment (crates/sweep/tests/data/tiny.toml), the stability estimates
//! already cached (they are paid once per plant, not per case: docs/scaling.md).
//!
//! Target (issue 14): 2 threads ≥ 1.8× the plant steps/s of 1 thread. Measure it on free
//! cores: under Linux's `sched_autogroup` a busy neighbour session caps this process's
//! share whatever its thread count (docs/scaling.md, "Where a case's time goes"), so on a
//! shared machine compare CPU time (`examples/mc_timing.rs` prints it) instead.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use hydrohil_sweep::{Engine, Sweep, run_on, shard_indices};
use std::path::Path;
use std::sync::atomic::AtomicBool;

fn throughput(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/tiny.toml");
    let sweep = Sweep::load(&path).unwrap();
    let engine = Engine::new(&sweep, None).unwrap();
    let indices = shard_indices(sweep.n_cases(), [0, 1]);
    let stop = AtomicBool::new(false);
    // warm the stability cache and count the steps of one pass
    run_on(&engine, &indices, 1, &stop, &|| {});
    let steps = engine.steps();
    let mut g = c.benchmark_group("sweep");
    g.throughput(Throughput::Elements(steps));
    g.sample_size(10);
    for jobs in [1, 2] {
        g.bench_function(format!("tiny_8_cases_{jobs}_threads"), |b| {
            b.iter(|| run_on(&engine, &indices, jobs, &stop, &|| {}))
        });
    }
    g.finish();
}

criterion_group!(benches, throughput);
criterion_main!(benches);
