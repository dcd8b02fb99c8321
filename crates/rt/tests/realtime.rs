//! Real-time smoke tests: assert on counts, never on latency (the VM stalls).
mod common;

use std::sync::atomic::AtomicBool;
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

/// 2 kHz for 1 s with a P controller stepped inside the loop: every period accounted for,
/// every reply but the last applied, and the run paced (never faster than the grid). Only
/// counts and relations are asserted: how many periods a loaded machine skips is its own
/// business.
#[test]
fn two_khz_for_a_second_accounts_for_every_period() {
    let _ = tracing_subscriber::fmt().with_test_writer().try_init();
    let mut cfg = rt_config(5e-4, 1.0, OverrunPolicy::Skip);
    cfg.rt.mlock = true;
    cfg.rt.priority = Some(10);
    cfg.rt.cpu = Some(1);
    cfg.rt.spin_us = 20;
    let (board, mut peer) = loopback_pair(2, 1, [-10.0, 10.0], 64).unwrap();
    let mut ex = Executive::new(cfg, Msd::new(5e-4), board).unwrap();
    let mut s = [0f32; 2];
    ex.set_in_loop_controller(move || {
        if let Some(h) = peer.recv_sensor(&mut s) {
            peer.send_command(h.seq, h.sim_time, &[(2.0 * (5.0 - s[0])).clamp(-10.0, 10.0)]);
        }
    });
    let r = ex.run(&AtomicBool::new(false));
    println!("{r}");
    let s = &r.stats;
    assert_eq!(r.reason, StopReason::Completed);
    assert_eq!(s.periods_elapsed, 2000);
    assert_eq!(s.steps_done + s.periods_skipped, s.periods_elapsed);
    assert_eq!(s.periods_frozen, 0);
    assert!(s.steps_done >= 1, "the first period always runs");
    assert_eq!(s.lateness.count, s.steps_done, "one wake-up per step");
    assert_eq!(s.histogram.total(), s.steps_done);
    // The last period's deadline is t0 + 1999 T (or later, if it was skipped): paced.
    assert!(r.wall_time >= 1999.0 * 5e-4, "wall {}", r.wall_time);
    assert_eq!(
        r.link.rx_accepted,
        s.steps_done - 1,
        "the reply to every sensor frame but the last"
    );
    assert_eq!(r.watchdog_trips, 0);
    assert_eq!((r.sim_time / 5e-4).round() as u64, s.steps_done);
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
    crate::delegate_to_inner_msd!();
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
}

fn slow(every: u64) -> Slow {
    Slow {
        inner: Msd::new(1e-3),
        cost: Duration::from_millis(3),
        every,
    }
}

/// Slow steps (steps 0, 50, 100, … sleep ≥ 3 ms at a 1 ms period) on the real clock. The
/// exact numbers are proven on the fake clock (tests/bookkeeping.rs); here the real loop
/// keeps the books and every slow step is at least an overrun with two skipped periods.
#[test]
fn skip_policy_drops_missed_periods_and_keeps_the_books() {
    let (board, _p) = loopback_pair(2, 1, [-10.0, 10.0], 1024).unwrap();
    let mut ex = Executive::new(rt_config(1e-3, 0.5, OverrunPolicy::Skip), slow(50), board).unwrap();
    let r = ex.run(&AtomicBool::new(false));
    println!("{r}");
    let s = &r.stats;
    assert_eq!(s.periods_elapsed, 500);
    assert_eq!(s.steps_done + s.periods_skipped, 500);
    let slow_steps = s.steps_done.div_ceil(50);
    assert!(
        s.overruns >= slow_steps,
        "every slow step overruns: {} < {slow_steps}",
        s.overruns
    );
    assert!(
        s.periods_skipped >= 2 * slow_steps,
        "≥ 2 periods skipped per ≥ 3 ms stall: {}",
        s.periods_skipped
    );
    assert_eq!(s.lateness.count, s.steps_done);
}

#[test]
fn catch_up_policy_runs_every_step() {
    let (board, _p) = loopback_pair(2, 1, [-10.0, 10.0], 1024).unwrap();
    let mut ex = Executive::new(rt_config(1e-3, 0.5, OverrunPolicy::CatchUp), slow(50), board).unwrap();
    let r = ex.run(&AtomicBool::new(false));
    let s = &r.stats;
    assert_eq!(s.steps_done, 500);
    assert_eq!(s.periods_skipped, 0);
    assert!(s.overruns >= 10, "the 10 slow steps overrun");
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
    assert_eq!(r.stats.steps_done, 1, "step 0 is slow: the run ends there");
}
