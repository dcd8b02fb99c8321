//! Exact real-time bookkeeping on a fake clock: the deadline grid, the overrun policies,
//! the watchdog boundary and the inputs before the first command. Time moves only when
//! the test plant's step says so (its execution time) or when the executive sleeps.
mod common;

use std::collections::HashMap;
use std::sync::atomic::AtomicBool;

use common::{Msd, fast_config};
use hydrohil_rt::{
    ControllerLink, Executive, ExecutiveConfig, FakeClock, OverrunPolicy, Pacing, Plant, PlantFault,
    StopReason, loopback_pair,
};

const T: u64 = 1_000_000; // period [ns]
const T0: u64 = 5_000_000_000; // the fake clock's start [ns]

/// The mock plant whose step `k` (0-based count of steps) takes `cost[k]` ns of fake time
/// (`base` otherwise).
struct Timed {
    inner: Msd,
    clock: FakeClock,
    base: u64,
    cost: HashMap<u64, u64>,
    /// The input of every step.
    inputs: Vec<f64>,
}

impl Plant for Timed {
    crate::delegate_to_inner_msd!();
    fn step(&mut self, i: &[f64], o: &mut [f64]) -> Result<(), PlantFault> {
        let c = self.cost.get(&self.inner.steps).copied().unwrap_or(self.base);
        self.clock.advance(c);
        self.inputs.push(i[0]);
        self.inner.step(i, o)
    }
    fn time(&self) -> f64 {
        self.inner.time()
    }
}

fn rt_config(periods: u64, overrun: OverrunPolicy) -> ExecutiveConfig {
    let mut c = fast_config(T as f64 * 1e-9, periods as f64 * T as f64 * 1e-9);
    c.rt.pacing = Pacing::Realtime;
    c.rt.overrun = overrun;
    c.rt.cpu_dma_latency = false;
    c.io.watchdog = 0.0;
    c
}

type Exec = Executive<Timed, hydrohil_rt::LoopbackBoard, FakeClock>;

fn executive(
    cfg: ExecutiveConfig,
    base: u64,
    cost: &[(u64, u64)],
) -> (Exec, FakeClock, hydrohil_rt::LoopbackPeer) {
    let clock = FakeClock::new(T0);
    let plant = Timed {
        inner: Msd::new(T as f64 * 1e-9),
        clock: clock.clone(),
        base,
        cost: cost.iter().copied().collect(),
        inputs: Vec::new(),
    };
    let (board, peer) = loopback_pair(2, 1, [-10.0, 10.0], 4096).unwrap();
    let ex = Executive::with_clock(cfg, plant, board, clock.clone()).unwrap();
    (ex, clock, peer)
}

/// Skip: a period whose work ends in (t0 + (n + k)·T, t0 + (n + k + 1)·T] skips exactly k
/// periods, and the next period's deadline is the next period boundary, met on time.
#[test]
fn a_stall_of_k_periods_skips_exactly_k_and_the_next_period_is_on_time() {
    // (k, work time of the stalled step): both ends of each interval.
    let cases: &[(u64, u64)] = &[
        (0, T),     // ends exactly at the next deadline: on time, not an overrun
        (1, T + 1), // 1 ns past it
        (1, 2 * T), // exactly at the deadline after
        (2, 2 * T + 1),
        (3, 3 * T + T / 2),
        (32, 32 * T + 1),
        (32, 33 * T),
    ];
    for &(k, c) in cases {
        let stall_step = 10;
        let (mut ex, clock, _peer) =
            executive(rt_config(100, OverrunPolicy::Skip), T / 10, &[(stall_step, c)]);
        let r = ex.run(&AtomicBool::new(false));
        let s = &r.stats;
        assert_eq!(r.reason, StopReason::Completed);
        assert_eq!(s.periods_skipped, k, "work of {c} ns: {k} periods skipped");
        assert_eq!(s.overruns, u64::from(k > 0), "work of {c} ns");
        assert_eq!(s.periods_elapsed, 100);
        assert_eq!(s.steps_done + s.periods_skipped, s.periods_elapsed);
        assert_eq!(s.steps_done, 100 - k);
        // Deadlines slept to: 0 … 10, then (no sleep for the skipped ones) 11 + k, ….
        let d = clock.deadlines();
        let expect: Vec<u64> = (0..=stall_step)
            .chain(stall_step + 1 + k..100)
            .map(|n| T0 + n * T)
            .collect();
        assert_eq!(d, expect, "deadline grid after a {k}-period stall");
        // Every wake-up was on time, including the one right after the stall.
        assert_eq!(s.lateness.max, 0);
        assert_eq!(s.lateness.count, s.steps_done);
        assert_eq!(r.wall_time, (99 * T + T / 10) as f64 * 1e-9);
    }
}

/// Several stalls in one run add up, and a stall near the end does not overshoot the
/// configured number of periods.
#[test]
fn skips_add_up_and_stop_at_the_duration() {
    let (mut ex, _clock, _peer) = executive(
        rt_config(50, OverrunPolicy::Skip),
        0,
        &[(3, 5 * T + 7), (20, 2 * T), (40, 30 * T)],
    );
    let r = ex.run(&AtomicBool::new(false));
    let s = &r.stats;
    // Step 3 = period 3 skips 5 (4 … 8); step 20 = period 25 skips 1 (26); step 40 =
    // period 46 would skip 29 but only 3 periods are left.
    assert_eq!(s.overruns, 3);
    assert_eq!(s.periods_skipped, 5 + 1 + 3);
    assert_eq!(s.periods_elapsed, 50);
    assert_eq!(s.steps_done, 41);
    assert_eq!(r.sim_time, 41.0 * T as f64 * 1e-9);
}

/// Catch-up: nothing is dropped; after a stall the missed periods run back to back (their
/// lateness shrinking by one period each), every one still ending after its next deadline
/// is an overrun, and the grid is met again afterwards.
#[test]
fn catch_up_runs_every_missed_step_back_to_back() {
    let k = 4;
    let stall = 10;
    let (mut ex, clock, _peer) = executive(
        rt_config(100, OverrunPolicy::CatchUp),
        0,
        &[(stall, k * T + T / 2)],
    );
    let r = ex.run(&AtomicBool::new(false));
    let s = &r.stats;
    assert_eq!(s.periods_skipped, 0);
    assert_eq!(s.steps_done, 100);
    assert_eq!(s.periods_elapsed, 100);
    // The stalled period ends at t0 + (10 + 4.5)·T; periods 11 … 14 start there, and 11 …
    // 13 end after their next deadline.
    assert_eq!(s.overruns, k);
    assert_eq!(s.lateness.max, (k - 1) * T + T / 2, "period 11 woke 3.5 T late");
    let sum: u64 = (1..=k).map(|j| (k - j) * T + T / 2).sum();
    assert_eq!(
        s.lateness.sum,
        u128::from(sum),
        "periods 11 … 14 late, all others on time"
    );
    // Every deadline was asked for, in order: nothing skipped.
    let d = clock.deadlines();
    assert_eq!(d, (0..100).map(|n| T0 + n * T).collect::<Vec<_>>());
    assert_eq!(r.sim_time, 100.0 * T as f64 * 1e-9);
}

/// Stop: the run ends at the first overrun, naming the period and how late it ended.
#[test]
fn stop_ends_the_run_at_the_first_overrun() {
    let (mut ex, _clock, _peer) = executive(
        rt_config(100, OverrunPolicy::Stop),
        T / 10,
        &[(7, T), (12, T + 250)],
    );
    let r = ex.run(&AtomicBool::new(false));
    assert_eq!(
        r.reason,
        StopReason::Overrun {
            period: 12,
            late_ns: 250
        },
        "step 7 ended exactly at the deadline: not an overrun"
    );
    assert_eq!(r.stats.overruns, 1);
    assert_eq!(r.stats.steps_done, 13);
    assert_eq!(r.stats.periods_elapsed, 13);
}

/// In real time the watchdog runs on the clock: with the only command accepted at period
/// 0 (t0) and a 5-period timeout, periods 1 … 4 hold the command and period 5 (elapsed =
/// timeout) is the first on safe inputs; 1 ns more timeout and period 5 still holds.
#[test]
fn the_watchdog_trips_exactly_at_its_timeout_on_the_clock() {
    for (timeout_ns, first_tripped) in [(5 * T, 5), (5 * T + 1, 6), (5 * T - 1, 5), (T, 1)] {
        let mut cfg = rt_config(10, OverrunPolicy::Skip);
        cfg.io.watchdog = timeout_ns as f64 * 1e-9;
        let (mut ex, _clock, mut peer) = executive(cfg, 0, &[]);
        assert!(peer.send_command(0, 0.0, &[5.0]));
        let r = ex.run(&AtomicBool::new(false));
        assert_eq!(r.watchdog_trips, 1);
        assert!(r.watchdog_tripped);
        let u = &ex.plant().inputs;
        assert_eq!(u.len(), 10);
        for (n, &v) in u.iter().enumerate() {
            if (n as u64) < first_tripped {
                assert!(
                    (v - 0.5).abs() < 1e-3,
                    "timeout {timeout_ns} ns: command held at period {n}"
                );
            } else {
                assert_eq!(
                    v.to_bits(),
                    0.0f64.to_bits(),
                    "timeout {timeout_ns} ns: safe at period {n}"
                );
            }
        }
    }
}

/// Before the first valid command the plant runs on exactly its safe inputs (not on the
/// converter's reading of them), so its outputs are the safe-input trajectory bit for bit;
/// the first command then takes over.
#[test]
fn outputs_before_any_command_are_exactly_the_safe_trajectory() {
    for pacing in [Pacing::Fast, Pacing::Realtime] {
        let mut cfg = fast_config(1e-3, 1.0);
        cfg.rt.pacing = pacing;
        cfg.rt.cpu_dma_latency = false;
        cfg.io.watchdog = 0.5; // longer than the silent stretch below
        let clock = FakeClock::new(T0);
        let mut start = Msd::new(1e-3);
        start.x = 0.3; // off equilibrium, so the safe trajectory moves
        let mut twin = Msd::new(1e-3);
        twin.x = 0.3;
        let (board, mut peer) = loopback_pair(2, 1, [-10.0, 10.0], 64).unwrap();
        let mut ex = Executive::with_clock(cfg, start, board, clock.clone()).unwrap();
        let mut out = [0.0; 2];
        let mut s = [0f32; 2];
        for k in 0..20 {
            clock.advance(T);
            let o = ex.step_once().unwrap();
            assert!(!o.watchdog_tripped && !o.command);
            twin.step(&[0.0], &mut out).unwrap();
            assert_eq!(
                ex.inputs()[0].to_bits(),
                0.0f64.to_bits(),
                "{pacing:?} period {k}"
            );
            assert_eq!(ex.outputs()[0].to_bits(), out[0].to_bits(), "{pacing:?} x at {k}");
            assert_eq!(ex.outputs()[1].to_bits(), out[1].to_bits(), "{pacing:?} v at {k}");
        }
        // The sensor frames carried the safe trajectory; now a command of 0 V arrives: the
        // converter's reading of 0 V is applied (a 12-bit ±10 V ADC has no code at 0 V).
        while peer.recv_sensor(&mut s).is_some() {}
        assert!(peer.send_command(19, 0.0, &[0.0]));
        clock.advance(T);
        let o = ex.step_once().unwrap();
        assert!(o.command);
        let u = ex.inputs()[0];
        assert!(u != 0.0 && u.abs() < 1e-3, "the ADC's 0 V code: {u}");
    }
}
