//! Behaviour of the executive that the rest of the crate's tests left unpinned, found by
//! mutation testing (docs/mutants.md, hydrohil-rt): the step-boundary command hook and
//! the fault it may clear, the live stream and a replaced recorder (rows only from steps
//! that ran, at their decimation), the status flags of every sensor frame, the disabled
//! watchdog and the disabled lockstep re-send, the busy-spin handed to the clock, and the
//! one-time check that the plant advances by one period per step. Every value asserted
//! follows from the documented contract and the mock plant's own law, not from a run.
mod common;

use std::io::Write;
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};

use common::{Msd, fast_config};
use hydrohil_rt::protocol::flags;
use hydrohil_rt::{
    Clock, ControllerLink, Executive, ExecutiveConfig, FakeClock, LockstepTimeoutPolicy, Pacing, Plant,
    PlantFault, Recorder, RunState, loopback_pair,
};

const DT: f64 = 1e-3;

/// A `Write` into a shared buffer (the recorder's sink, the log's writer).
#[derive(Clone, Default)]
struct Shared(Arc<Mutex<Vec<u8>>>);

impl Write for Shared {
    fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
        self.0.lock().unwrap().extend_from_slice(b);
        Ok(b.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl Shared {
    fn text(&self) -> String {
        String::from_utf8(self.0.lock().unwrap().clone()).unwrap()
    }
}

/// One semi-implicit Euler step of the mock (`m = 1`, `k = 40`, `c = 4`, `F = 10`) from
/// `(x, v)` with input `u`: the position after it.
fn msd_x_after_one_step(x: f64, v: f64, u: f64) -> f64 {
    let a = 10.0 * u - 40.0 * x - 4.0 * v;
    x + (v + a * DT) * DT
}

/// A command of the test's command ring: set the mock's position; `heal` also removes its
/// injected fault; `reset` says to the executive that the plant was re-initialised.
#[derive(Clone, Copy)]
struct SetX {
    x: f64,
    heal: bool,
    reset: bool,
}

#[test]
fn commands_apply_at_the_step_boundary_are_counted_and_only_a_reset_clears_a_fault() {
    let (board, _peer) = loopback_pair(2, 1, [-10.0, 10.0], 64).unwrap();
    let mut plant = Msd::new(DT);
    plant.fault_at = Some(2);
    let mut ex = Executive::new(fast_config(DT, 1.0), plant, board).unwrap();
    let (mut tx, rx) = rtrb::RingBuffer::<SetX>::new(8);
    ex.set_commands(rx, |p: &mut Msd, c: SetX| {
        p.x = c.x;
        p.v = 0.0;
        if c.heal {
            p.fault_at = None;
        }
        c.reset
    });
    assert_eq!(ex.commands_applied(), 0);

    // Three commands before step 0 take effect together, before it: the step starts
    // from the last one's x = 0.3 at rest, with the safe input u = 0.
    for x in [0.1, 0.2, 0.3] {
        tx.push(SetX {
            x,
            heal: false,
            reset: false,
        })
        .unwrap();
    }
    let o = ex.step_once().unwrap();
    assert!(o.stepped);
    assert_eq!(ex.commands_applied(), 3);
    assert_eq!(ex.status().snapshot().commands_applied, 3);
    let want = msd_x_after_one_step(0.3, 0.0, 0.0);
    assert!(
        (ex.plant().x - want).abs() < 1e-15,
        "x = {} ≠ {want}",
        ex.plant().x
    );

    // No command: nothing more counted. Step 2 is the injected fault.
    assert!(ex.step_once().unwrap().stepped);
    assert_eq!(ex.commands_applied(), 3);
    assert_eq!(ex.fault(), None);
    assert!(!ex.step_once().unwrap().stepped);
    assert_eq!(ex.fault().map(|f| f.reason), Some("injected fault"));
    assert_eq!(ex.status().snapshot().state, RunState::Frozen);

    // A command that is not a reset leaves the plant frozen, even one that would let it
    // step again (it is not stepped to find out), and so does none at all.
    tx.push(SetX {
        x: 0.5,
        heal: true,
        reset: false,
    })
    .unwrap();
    assert!(!ex.step_once().unwrap().stepped);
    assert!(!ex.step_once().unwrap().stepped);
    assert!(ex.fault().is_some());
    assert_eq!(ex.commands_applied(), 4);
    assert_eq!(ex.stats().periods_frozen, 3);

    // A reset clears the fault before the step, which runs from x = 0.25 at rest.
    tx.push(SetX {
        x: 0.25,
        heal: true,
        reset: true,
    })
    .unwrap();
    assert!(ex.step_once().unwrap().stepped);
    assert_eq!(ex.fault(), None);
    assert_eq!(ex.status().snapshot().state, RunState::Running);
    assert_eq!(ex.commands_applied(), 5);
    let want = msd_x_after_one_step(0.25, 0.0, 0.0);
    assert!(
        (ex.plant().x - want).abs() < 1e-15,
        "x = {} ≠ {want}",
        ex.plant().x
    );
}

#[test]
fn the_stream_gets_every_second_row_of_the_steps_that_ran_and_none_while_frozen() {
    // No recorder: the stream fills its row from the plant itself.
    let (board, _peer) = loopback_pair(2, 1, [-10.0, 10.0], 64).unwrap();
    let mut plant = Msd::new(DT);
    plant.fault_at = Some(5);
    let mut ex = Executive::new(fast_config(DT, 1.0), plant, board).unwrap();
    let mut reader = ex.attach_stream(2, 64);
    assert_eq!(reader.names(), ["t", "u", "x", "v"]);
    for _ in 0..9 {
        ex.step_once().unwrap();
    }
    assert_eq!(ex.stats().steps_done, 5);
    let mut rows = Vec::new();
    reader.drain(|r| rows.push(r.to_vec()));
    // Steps 0, 2 and 4 (1-based 1, 3, 5 ms of plant time); the frozen periods 5..8 none.
    let t: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    assert_eq!(t, [DT, 3.0 * DT, 5.0 * DT]);
    for r in &rows {
        assert_eq!(r[1], 0.0, "the safe input u = 0 (no command)");
    }
    assert_eq!(ex.plant().t, 5.0 * DT, "time stops at the fault");
    assert_eq!(ex.status().snapshot().stream_pushed, 3);
}

#[test]
fn a_replaced_recorder_gets_the_decimated_rows_and_the_run_reports_them() {
    let (board, _peer) = loopback_pair(2, 1, [-10.0, 10.0], 64).unwrap();
    let mut plant = Msd::new(DT);
    plant.fault_at = Some(5);
    let mut ex = Executive::new(fast_config(DT, 8.0 * DT), plant, board).unwrap();
    let sink = Shared::default();
    let rec = Recorder::spawn(sink.clone(), &["t", "u", "x", "v"], 2, 64, 0.05).unwrap();
    ex.set_recorder(Some(rec));
    let r = ex.run(&AtomicBool::new(false));
    assert_eq!(r.stats.periods_elapsed, 8);
    assert_eq!(r.stats.steps_done, 5);
    let rep = r.recorder.expect("the run finishes the recorder it was given");
    assert_eq!(rep.rows_written, 3, "steps 0, 2, 4; none from the frozen periods");
    assert_eq!(rep.rows_pushed, 3);
    let text = sink.text();
    let mut rd = csv::Reader::from_reader(text.as_bytes());
    assert_eq!(
        rd.headers().unwrap().iter().collect::<Vec<_>>(),
        ["t", "u", "x", "v"]
    );
    let t: Vec<f64> = rd.records().map(|r| r.unwrap()[0].parse().unwrap()).collect();
    assert_eq!(t, [DT, 3.0 * DT, 5.0 * DT]);
}

#[test]
fn every_sensor_frame_carries_the_watchdog_and_lockstep_flags_of_its_period() {
    // Free-running: one command, then silence until the watchdog (50 ms) trips.
    let (board, mut peer) = loopback_pair(2, 1, [-10.0, 10.0], 256).unwrap();
    let mut ex = Executive::new(fast_config(DT, 1.0), Msd::new(DT), board).unwrap();
    peer.send_command(0, 0.0, &[5.0]);
    let mut s = [0f32; 2];
    let (mut tripped, mut healthy) = (0, 0);
    for k in 0..80 {
        let o = ex.step_once().unwrap();
        let h = peer.recv_sensor(&mut s).expect("one sensor frame per period");
        assert_eq!(h.seq, k);
        assert_eq!(
            h.flags & flags::WATCHDOG_TRIPPED != 0,
            o.watchdog_tripped,
            "period {k}"
        );
        assert_eq!(h.flags & (flags::LOCKSTEP | flags::PLANT_FROZEN), 0, "period {k}");
        if o.watchdog_tripped {
            tripped += 1;
        } else {
            healthy += 1;
        }
    }
    assert!(tripped > 0 && healthy > 0, "{tripped} tripped, {healthy} healthy");

    // Lockstep: the reply to frame k − 1 is there before period k, so nothing waits.
    let mut cfg = fast_config(DT, 1.0);
    cfg.io.lockstep = true;
    cfg.io.on_lockstep_timeout = LockstepTimeoutPolicy::Stop;
    let (board, mut peer) = loopback_pair(2, 1, [-10.0, 10.0], 64).unwrap();
    let mut ex = Executive::new(cfg, Msd::new(DT), board).unwrap();
    for k in 0..5 {
        let o = ex.step_once().unwrap();
        let h = peer.recv_sensor(&mut s).unwrap();
        assert_eq!(h.seq, k);
        assert_eq!(h.flags, flags::LOCKSTEP, "period {k}");
        assert!(!o.watchdog_tripped);
        assert!(peer.send_command(h.seq, h.sim_time, &[0.0]));
    }
    assert_eq!(ex.stats().lockstep_timeouts, 0);
}

#[test]
fn a_zero_watchdog_timeout_never_trips_and_holds_the_last_command() {
    let mut cfg = fast_config(DT, 1.0);
    cfg.io.watchdog = 0.0;
    let (board, mut peer) = loopback_pair(2, 1, [-10.0, 10.0], 1024).unwrap();
    let mut ex = Executive::new(cfg, Msd::new(DT), board).unwrap();
    peer.send_command(0, 0.0, &[5.0]);
    for k in 0..300 {
        let o = ex.step_once().unwrap();
        assert!(!o.watchdog_tripped, "period {k}");
        assert!(
            (ex.inputs()[0] - 0.5).abs() < 1e-3,
            "zero-order hold at period {k}"
        );
    }
    assert_eq!(ex.watchdog().trips(), 0);
}

#[test]
fn a_zero_lockstep_resend_sends_each_sensor_frame_once() {
    let mut cfg = fast_config(DT, 3.0 * DT);
    cfg.io.lockstep = true;
    cfg.io.lockstep_resend = 0.0;
    cfg.io.lockstep_timeout = 0.05;
    cfg.io.on_lockstep_timeout = LockstepTimeoutPolicy::Hold;
    let (board, mut peer) = loopback_pair(2, 1, [-10.0, 10.0], 1024).unwrap();
    let mut ex = Executive::new(cfg, Msd::new(DT), board).unwrap();
    let r = ex.run(&AtomicBool::new(false));
    assert_eq!(r.stats.steps_done, 3);
    assert_eq!(r.stats.lockstep_timeouts, 2, "no reply before periods 1 and 2");
    assert_eq!(r.stats.lockstep_resends, 0);
    let mut s = [0f32; 2];
    let mut seqs = Vec::new();
    while let Some(h) = peer.recv_sensor(&mut s) {
        seqs.push(h.seq);
    }
    assert_eq!(seqs, [0, 1, 2]);
}

/// A fake clock that also logs the busy-spin asked for with every sleep.
struct SpinLog {
    clock: FakeClock,
    spins: Arc<Mutex<Vec<u64>>>,
}

impl Clock for SpinLog {
    fn now_ns(&self) -> u64 {
        self.clock.now_ns()
    }
    fn sleep_until(&mut self, deadline_ns: u64, spin_ns: u64) -> u64 {
        self.spins.lock().unwrap().push(spin_ns);
        self.clock.sleep_until(deadline_ns, spin_ns)
    }
}

#[test]
fn the_configured_busy_spin_reaches_the_clock_in_nanoseconds() {
    let mut cfg: ExecutiveConfig = fast_config(DT, 3.0 * DT);
    cfg.rt.pacing = Pacing::Realtime;
    cfg.rt.cpu_dma_latency = false;
    cfg.rt.spin_us = 20;
    cfg.io.watchdog = 0.0;
    let spins = Arc::new(Mutex::new(Vec::new()));
    let clock = SpinLog {
        clock: FakeClock::new(1_000_000_000),
        spins: spins.clone(),
    };
    let (board, _peer) = loopback_pair(2, 1, [-10.0, 10.0], 64).unwrap();
    let mut ex = Executive::with_clock(cfg, Msd::new(DT), board, clock).unwrap();
    let r = ex.run(&AtomicBool::new(false));
    assert_eq!(r.stats.periods_elapsed, 3);
    assert_eq!(*spins.lock().unwrap(), [20_000; 3]);
}

/// A plant at time `t0` that advances its time by `dt` per step (its state is the mock's).
struct Advancing {
    inner: Msd,
    t0: f64,
    dt: f64,
    n: u64,
}

impl Plant for Advancing {
    crate::delegate_to_inner_msd!();
    fn step(&mut self, i: &[f64], o: &mut [f64]) -> Result<(), PlantFault> {
        self.n += 1;
        self.inner.step(i, o)
    }
    fn time(&self) -> f64 {
        self.t0 + self.n as f64 * self.dt
    }
}

/// Steps a fast-paced executive of period `period` three times over a plant starting at
/// `t0` and advancing `dt` per step; returns the warnings logged about simulated time.
fn time_warnings(period: f64, t0: f64, dt: f64) -> Vec<String> {
    let log = Shared::default();
    let writer = log.clone();
    let subscriber = tracing_subscriber::fmt()
        .with_writer(move || writer.clone())
        .with_ansi(false)
        .finish();
    tracing::subscriber::with_default(subscriber, || {
        let (board, _peer) = loopback_pair(2, 1, [-10.0, 10.0], 64).unwrap();
        let plant = Advancing {
            inner: Msd::new(period),
            t0,
            dt,
            n: 0,
        };
        let mut ex = Executive::new(fast_config(period, 1.0), plant, board).unwrap();
        for _ in 0..3 {
            assert!(ex.step_once().unwrap().stepped);
        }
    });
    log.text()
        .lines()
        .filter(|l| l.contains("simulated time will not track wall time"))
        .map(str::to_owned)
        .collect()
}

#[test]
fn a_plant_that_does_not_advance_one_period_per_step_is_warned_about_once() {
    // On the period, from t = 1 s (the check takes the difference, not the time itself).
    assert_eq!(time_warnings(DT, 1.0, DT), Vec::<String>::new());
    // Twice the period: one warning for the first step only, naming both.
    let w = time_warnings(DT, 0.0, 2.0 * DT);
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].contains("advanced 0.002 s") && w[0].contains("period is 0.001 s"),
        "{}",
        w[0]
    );
    // The tolerance is 1e-9 s + 1e-6 of the period: half of it is accepted, 1.5 times
    // it is not.
    let tol = 1e-9 + 1e-6 * DT;
    assert!(time_warnings(DT, 0.0, DT + 0.5 * tol).is_empty());
    assert_eq!(time_warnings(DT, 0.0, DT + 1.5 * tol).len(), 1);
}

#[test]
fn a_step_off_the_period_by_exactly_the_tolerance_is_accepted() {
    // A period for which `period + tol` is exact in binary (found by search), so the
    // plant's first step differs from the period by exactly `tol` = 1e-9 + 1e-6·period:
    // the bound is inclusive ("more than the tolerance" warns).
    let period = 0.004890707162510556;
    let tol = 1e-9 + 1e-6 * period;
    let dt = period + tol;
    assert_eq!(
        dt - period,
        tol,
        "the premise: the difference is exactly the tolerance"
    );
    assert!(time_warnings(period, 0.0, dt).is_empty());
    assert_eq!(time_warnings(period, 0.0, dt + 1e-15).len(), 1);
}

#[test]
fn an_in_loop_controller_answers_each_sensor_frame_within_its_period() {
    use std::sync::atomic::{AtomicU64, Ordering};
    let mut cfg = fast_config(DT, 10.0 * DT);
    cfg.io.lockstep = true;
    cfg.io.lockstep_timeout = 0.05;
    cfg.io.on_lockstep_timeout = LockstepTimeoutPolicy::Stop;
    let (board, mut peer) = loopback_pair(2, 1, [-10.0, 10.0], 64).unwrap();
    let mut ex = Executive::new(cfg, Msd::new(DT), board).unwrap();
    let calls = Arc::new(AtomicU64::new(0));
    let seen = calls.clone();
    let mut s = [0f32; 2];
    ex.set_in_loop_controller(move || {
        let k = seen.fetch_add(1, Ordering::Relaxed);
        // Called right after period k's sensor frame was sent: it is there.
        let h = peer.recv_sensor(&mut s).expect("the frame of this period");
        assert_eq!(h.seq, k);
        assert!(peer.send_command(h.seq, h.sim_time, &[5.0]));
    });
    let r = ex.run(&AtomicBool::new(false));
    assert_eq!(r.reason, hydrohil_rt::StopReason::Completed);
    assert_eq!(calls.load(Ordering::Relaxed), 10);
    assert_eq!(r.stats.lockstep_timeouts, 0);
    assert_eq!(
        r.link.rx_accepted, 9,
        "the reply to every frame but the last is used"
    );
    assert!((ex.inputs()[0] - 0.5).abs() < 1e-3, "the controller's 5 V");
}

#[test]
fn a_controller_that_falls_silent_is_timed_out_at_its_first_unanswered_frame() {
    let mut cfg = fast_config(DT, 10.0 * DT);
    cfg.io.lockstep = true;
    cfg.io.lockstep_timeout = 0.02;
    cfg.io.on_lockstep_timeout = LockstepTimeoutPolicy::Stop;
    let (board, mut peer) = loopback_pair(2, 1, [-10.0, 10.0], 64).unwrap();
    let mut ex = Executive::new(cfg, Msd::new(DT), board).unwrap();
    let mut s = [0f32; 2];
    // Answers sensor frames 0 and 1, then nothing.
    ex.set_in_loop_controller(move || {
        if let Some(h) = peer.recv_sensor(&mut s)
            && h.seq < 2
        {
            assert!(peer.send_command(h.seq, h.sim_time, &[1.0]));
        }
    });
    let r = ex.run(&AtomicBool::new(false));
    assert_eq!(r.reason, hydrohil_rt::StopReason::LockstepTimeout { seq: 2 });
    assert_eq!(
        r.stats.steps_done, 3,
        "steps 0, 1, 2; step 3 waits for the reply to 2"
    );
    assert_eq!(r.stats.lockstep_timeouts, 1);
}

#[test]
fn each_step_once_is_one_elapsed_period_in_the_stats_and_the_status() {
    let (board, _peer) = loopback_pair(2, 1, [-10.0, 10.0], 64).unwrap();
    let mut ex = Executive::new(fast_config(DT, 1.0), Msd::new(DT), board).unwrap();
    for k in 1..=4u64 {
        ex.step_once().unwrap();
        assert_eq!(ex.stats().periods_elapsed, k);
        assert_eq!(ex.stats().steps_done, k);
        assert_eq!(ex.status().snapshot().periods_elapsed, k);
    }
}
