//! Real-time smoke tests: assert on counts, never on latency (the VM stalls).
mod common;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread;
use std::time::Duration;

use common::{Msd, fast_config};
use hydrohil_rt::{
    ControllerLink, Executive, ExecutiveConfig, OverrunPolicy, Pacing, Plant, PlantFault, StopReason,
    loopback_pair,
};

fn rt_config(period: f64, duration: f64, overrun: OverrunPolicy) -> ExecutiveConfig {
    let mut c = fast_config(period, duration);
    c.rt.pacing = Pacing::Realtime;
    c.rt.overrun = overrun;
    c
}

#[test]
fn two_khz_for_two_and_a_half_seconds_accounts_for_every_period() {
    let _ = tracing_subscriber::fmt().with_test_writer().try_init();
    let mut cfg = rt_config(5e-4, 2.5, OverrunPolicy::Skip);
    cfg.rt.mlock = true;
    cfg.rt.priority = Some(10);
    cfg.rt.cpu = Some(1);
    cfg.rt.spin_us = 20;
    let (board, mut peer) = loopback_pair(2, 1, [-10.0, 10.0], 64).unwrap();
    let done = Arc::new(AtomicBool::new(false));
    let d2 = done.clone();
    // A free-running controller at roughly 1 kHz.
    let ctl = thread::spawn(move || {
        let mut s = [0f32; 2];
        let mut last = None;
        while !d2.load(Ordering::Relaxed) {
            while let Some(h) = peer.recv_sensor(&mut s) {
                last = Some(h.seq);
            }
            if let Some(seq) = last.take() {
                peer.send_command(seq, 0.0, &[(2.0 * (5.0 - s[0])).clamp(-10.0, 10.0)]);
            }
            thread::sleep(Duration::from_millis(1));
        }
    });
    let mut ex = Executive::new(cfg, Msd::new(5e-4), board).unwrap();
    let r = ex.run(&AtomicBool::new(false));
    done.store(true, Ordering::Relaxed);
    ctl.join().unwrap();
    println!("{r}");
    let s = &r.stats;
    assert_eq!(r.reason, StopReason::Completed);
    assert_eq!(s.periods_elapsed, 5000);
    assert_eq!(s.steps_done + s.periods_skipped, s.periods_elapsed);
    assert_eq!(s.periods_frozen, 0);
    assert_eq!(s.lateness.count, s.steps_done, "one wake-up per step");
    assert_eq!(s.histogram.total(), s.steps_done);
    assert!(s.steps_done > 2500, "most periods ran: {}", s.steps_done);
    // Wall time: 5000 periods of 0.5 ms, paced (not as fast as possible).
    assert!(r.wall_time > 2.49 && r.wall_time < 3.5, "wall {}", r.wall_time);
    assert!(
        r.link.rx_accepted > 100,
        "controller closed the loop: {:?}",
        r.link
    );
    let text = r.to_string();
    assert!(text.contains("wake-up lateness histogram"), "{text}");
}

/// A plant whose step takes `cost` of wall time.
struct Slow {
    inner: Msd,
    cost: Duration,
    every: u64,
}

impl Plant for Slow {
    fn input_names(&self) -> &[&'static str] {
        self.inner.input_names()
    }
    fn output_names(&self) -> &[&'static str] {
        self.inner.output_names()
    }
    fn safe_inputs(&self, out: &mut [f64]) {
        self.inner.safe_inputs(out)
    }
    #[allow(clippy::manual_is_multiple_of)] // u64::is_multiple_of is newer than rust-version
    fn step(&mut self, i: &[f64], o: &mut [f64]) -> Result<(), PlantFault> {
        if self.inner.steps % self.every == 0 {
            thread::sleep(self.cost);
        }
        self.inner.step(i, o)
    }
    fn time(&self) -> f64 {
        self.inner.time()
    }
    fn record_names(&self) -> &[&'static str] {
        self.inner.record_names()
    }
    fn record(&self, row: &mut [f64]) {
        self.inner.record(row)
    }
}

fn slow(every: u64) -> Slow {
    Slow {
        inner: Msd::new(1e-3),
        cost: Duration::from_millis(3),
        every,
    }
}

#[test]
fn skip_policy_drops_missed_periods_and_keeps_the_books() {
    let (board, _p) = loopback_pair(2, 1, [-10.0, 10.0], 1024).unwrap();
    let mut ex = Executive::new(rt_config(1e-3, 0.5, OverrunPolicy::Skip), slow(50), board).unwrap();
    let r = ex.run(&AtomicBool::new(false));
    println!("{r}");
    let s = &r.stats;
    assert_eq!(s.periods_elapsed, 500);
    assert_eq!(s.steps_done + s.periods_skipped, 500);
    assert!(s.overruns >= 10, "every 50th step overruns: {}", s.overruns);
    assert!(
        s.periods_skipped >= 2 * 10,
        "≥ 2 periods skipped per 3 ms stall: {}",
        s.periods_skipped
    );
    assert!(r.wall_time < 0.75, "grid locked to wall time: {}", r.wall_time);
}

#[test]
fn catch_up_policy_runs_every_step() {
    let (board, _p) = loopback_pair(2, 1, [-10.0, 10.0], 1024).unwrap();
    let mut ex = Executive::new(rt_config(1e-3, 0.5, OverrunPolicy::CatchUp), slow(50), board).unwrap();
    let r = ex.run(&AtomicBool::new(false));
    let s = &r.stats;
    assert_eq!(s.steps_done, 500);
    assert_eq!(s.periods_skipped, 0);
    assert!(s.overruns >= 10);
    assert!((r.sim_time - 0.5).abs() < 1e-9);
}

#[test]
fn stop_policy_ends_the_run_at_the_first_overrun() {
    let (board, _p) = loopback_pair(2, 1, [-10.0, 10.0], 1024).unwrap();
    let mut ex = Executive::new(rt_config(1e-3, 0.5, OverrunPolicy::Stop), slow(50), board).unwrap();
    let r = ex.run(&AtomicBool::new(false));
    println!("{}", r.reason);
    assert!(matches!(r.reason, StopReason::Overrun { .. }), "{}", r.reason);
    assert_eq!(r.stats.overruns, 1);
    assert!(r.stats.steps_done <= 51);
}
