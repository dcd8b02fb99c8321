//! Times a sweep in this process (release build): cases, seconds, plant steps per second,
//! per thread, and the stability estimates computed.
//!   cargo run --release -p hydrohil-sweep --example mc_timing -- sweeps/fig9-mc.toml 2
use hydrohil_sweep::{Options, Sweep, run_sweep};
use std::sync::atomic::AtomicBool;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let path = args.get(1).map(String::as_str).unwrap_or("sweeps/fig9-mc.toml");
    let jobs: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(0);
    let sweep = Sweep::load(path.as_ref()).unwrap_or_else(|e| panic!("{e}"));
    let stop = AtomicBool::new(false);
    let t = Instant::now();
    let o = run_sweep(
        &sweep,
        &Options {
            jobs,
            shard: [0, 1],
            keep_runs: None,
            stop: &stop,
            progress: &|| {},
        },
    )
    .unwrap();
    let s = t.elapsed().as_secs_f64();
    let ok = o
        .rows
        .iter()
        .filter(|r| r.status == hydrohil_sweep::Status::Ok)
        .count();
    let threads = if jobs == 0 {
        rayon::current_num_threads()
    } else {
        jobs
    };
    println!(
        "{path}: {} cases ({ok} ok) in {s:.2} s on {threads} threads; {} plant steps, {:.3e} steps/s, {:.3e} steps/s per thread; {} stability estimates",
        o.rows.len(),
        o.steps,
        o.steps as f64 / s,
        o.steps as f64 / s / threads as f64,
        o.estimates
    );
}
