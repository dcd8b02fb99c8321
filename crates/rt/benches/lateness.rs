//! Loop-lateness measurement: runs the executive in real time with a trivial plant on the
//! loopback board and prints the final timing report (TET, wake-up lateness min/mean/max,
//! p99/p99.9 and the log-binned histogram).
//!
//! Run: `cargo bench -p hydrohil-rt --bench lateness`
//! Environment knobs: `HHIL_PERIOD_US` (default 500), `HHIL_PERIODS` (default 6000),
//! `HHIL_PRIO` (SCHED_FIFO priority, default 80; 0 = normal scheduler), `HHIL_CPU`
//! (pin to a CPU), `HHIL_SPIN_US` (final busy-spin, default 0).
//!
//! # Comparing with `cyclictest`
//!
//! `cyclictest` (Debian package `rt-tests`) measures the same quantity — the wake-up
//! lateness of a thread sleeping on absolute `CLOCK_MONOTONIC` deadlines with
//! `clock_nanosleep(TIMER_ABSTIME)` — without any work in the loop. `scripts/lateness.sh`
//! runs cyclictest and the full target (`hydrohil serve`, model + in-loop PD) with the
//! same settings in one invocation and prints both means and p99 and their ratio (figures
//! in docs/hil.md). This benchmark is the executive alone, with a trivial plant:
//!
//! ```sh
//! apt-get install rt-tests
//! cyclictest -m -p 80 -i 500 -l 20000 -h 1000 -q      # 500 µs interval, 20000 loops
//! HHIL_PERIOD_US=500 HHIL_PERIODS=20000 HHIL_PRIO=80 cargo bench -p hydrohil-rt --bench lateness
//! ```
//!
//! Compare cyclictest's `# Min/Avg/Max Latencies` with the `lateness min/mean/max` line
//! here (the log bins: `[15.85 µs, 19.95 µs)` is cyclictest's rows 16–19). Like
//! cyclictest, the executive holds `/dev/cpu_dma_latency` at 0 (`rt.cpu_dma_latency`) and
//! runs with a 1 ns timer slack during the run. The maxima on a shared VM are dominated by
//! hypervisor stalls (multi-millisecond) and vary run to run in both tools.

use std::sync::atomic::AtomicBool;

use hydrohil_rt::{
    ChannelSpec, Executive, ExecutiveConfig, IoConfig, OverrunPolicy, Pacing, Plant, PlantFault, RtConfig,
    loopback_pair,
};

struct Integrator {
    dt: f64,
    t: f64,
    x: f64,
}

impl Plant for Integrator {
    fn input_names(&self) -> &[&'static str] {
        &["u"]
    }
    fn output_names(&self) -> &[&'static str] {
        &["x"]
    }
    fn safe_inputs(&self, out: &mut [f64]) {
        out[0] = 0.0;
    }
    fn step(&mut self, i: &[f64], o: &mut [f64]) -> Result<(), PlantFault> {
        self.x += i[0] * self.dt;
        self.t += self.dt;
        o[0] = self.x;
        Ok(())
    }
    fn time(&self) -> f64 {
        self.t
    }
    fn record_names(&self) -> &[&'static str] {
        &["t", "x"]
    }
    fn record(&self, row: &mut [f64]) {
        row[0] = self.t;
        row[1] = self.x;
    }
}

fn env<T: std::str::FromStr>(k: &str, d: T) -> T {
    std::env::var(k).ok().and_then(|v| v.parse().ok()).unwrap_or(d)
}

fn main() {
    let period_us: u64 = env("HHIL_PERIOD_US", 500);
    let periods: u64 = env("HHIL_PERIODS", 6000);
    let prio: i32 = env("HHIL_PRIO", 80);
    let spin: u32 = env("HHIL_SPIN_US", 0);
    let cpu: Option<usize> = std::env::var("HHIL_CPU").ok().and_then(|v| v.parse().ok());
    let period = period_us as f64 * 1e-6;
    let cfg = ExecutiveConfig {
        rt: RtConfig {
            period,
            duration: Some(periods as f64 * period),
            pacing: Pacing::Realtime,
            overrun: OverrunPolicy::Skip,
            spin_us: spin,
            mlock: true,
            priority: (prio > 0).then_some(prio),
            cpu,
            cpu_dma_latency: true,
            record: None,
        },
        io: IoConfig {
            outputs: vec![ChannelSpec {
                signal: "x".into(),
                range: [-1.0, 1.0],
                comedi: None,
            }],
            inputs: vec![ChannelSpec {
                signal: "u".into(),
                range: [-1.0, 1.0],
                comedi: None,
            }],
            watchdog: 0.0,
            ..IoConfig::default()
        },
    };
    let (board, _peer) = loopback_pair(1, 1, [-10.0, 10.0], 1 << 14).unwrap();
    let plant = Integrator {
        dt: period,
        t: 0.0,
        x: 0.0,
    };
    let mut ex = Executive::new(cfg, plant, board).unwrap();
    println!("loop lateness: {periods} periods of {period_us} µs, SCHED_FIFO {prio}, spin {spin} µs");
    let report = ex.run(&AtomicBool::new(false));
    println!("{report}");
}
