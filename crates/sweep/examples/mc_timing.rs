//! Times a sweep in this process (release build): cases, seconds, plant steps per second,
//! per thread, and the stability estimates computed; and the process's CPU time (user +
//! system, all threads, from `/proc/self/stat` on Linux), the CPUs it was given on average
//! (CPU time / wall time) and plant steps per CPU-second. On a shared machine the wall time
//! says what the other processes left; the CPU time says what the sweep costs.
//!   cargo run --release -p hydrohil-sweep --example mc_timing -- sweeps/fig9-mc.toml 2
use hydrohil_sweep::{Options, Sweep, run_sweep};
use std::sync::atomic::AtomicBool;
use std::time::Instant;

/// This process's CPU time [s], user + system, all threads (0 where `/proc` is missing).
/// `/proc/self/stat` counts in USER_HZ = 100 ticks per second on Linux.
fn cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return 0.0;
    };
    // after the command name in parentheses: state is field 3, utime 14, stime 15
    let rest = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<f64> = rest
        .split_whitespace()
        .skip(11)
        .take(2)
        .filter_map(|x| x.parse().ok())
        .collect();
    f.iter().sum::<f64>() / 100.0
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let path = args.get(1).map(String::as_str).unwrap_or("sweeps/fig9-mc.toml");
    let jobs: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(0);
    let sweep = Sweep::load(path.as_ref()).unwrap_or_else(|e| panic!("{e}"));
    let stop = AtomicBool::new(false);
    let t = Instant::now();
    let c0 = cpu_seconds();
    let o = run_sweep(&sweep, &Options::new(jobs, &stop)).unwrap();
    let s = t.elapsed().as_secs_f64();
    let cpu = cpu_seconds() - c0;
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
    println!(
        "CPU time {cpu:.2} s ({:.2} CPUs on average), {:.3e} plant steps per CPU-second",
        cpu / s,
        o.steps as f64 / cpu
    );
}
