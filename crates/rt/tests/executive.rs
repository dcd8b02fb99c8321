mod common;

use std::sync::atomic::AtomicBool;
use std::thread;
use std::time::Duration;

use common::{Msd, fast_config, p_control};
use hydrohil_rt::{
    AnalogChannel, ControllerLink, Converter, ExecError, Executive, ExecutiveConfig, LockstepTimeoutPolicy,
    RecorderConfig, RunState, StopReason, loopback_pair,
};

const DT: f64 = 1e-3;
const REF_V: f32 = 5.0;

/// Runs the mock in lockstep (fast pacing) against a P controller thread; returns the CSV.
fn lockstep_run(steps: usize, dir: &std::path::Path, name: &str) -> (hydrohil_rt::RunReport, String, u64) {
    let mut cfg = fast_config(DT, steps as f64 * DT);
    cfg.io.lockstep = true;
    cfg.io.lockstep_timeout = 5.0;
    cfg.io.on_lockstep_timeout = LockstepTimeoutPolicy::Stop;
    let path = dir.join(name);
    cfg.rt.record = Some(RecorderConfig::new(&path));
    let (board, mut peer) = loopback_pair(2, 1, [-10.0, 10.0], 8).unwrap();
    let ctl = thread::spawn(move || {
        let mut s = [0f32; 2];
        let mut n = 0u64;
        while let Some(h) = peer.recv_sensor_timeout(&mut s, Duration::from_secs(2)) {
            assert_eq!(h.seq, n, "sensor frames arrive in order");
            n += 1;
            assert!(peer.send_command(h.seq, h.sim_time, &[p_control(&s, REF_V)]));
        }
        n
    });
    let mut ex = Executive::new(cfg, Msd::new(DT), board).unwrap();
    let report = ex.run(&AtomicBool::new(false));
    drop(ex); // closes the link; the controller times out and ends
    let n = ctl.join().unwrap();
    (report, std::fs::read_to_string(&path).unwrap(), n)
}

fn parse(csv_text: &str) -> Vec<Vec<f64>> {
    let mut rd = csv::Reader::from_reader(csv_text.as_bytes());
    assert_eq!(
        rd.headers().unwrap().iter().collect::<Vec<_>>(),
        ["t", "u", "x", "v"]
    );
    rd.records()
        .map(|r| r.unwrap().iter().map(|f| f.parse::<f64>().unwrap()).collect())
        .collect()
}

#[test]
fn lockstep_closes_the_loop_with_a_one_step_hold_and_is_deterministic() {
    let dir = tempfile::tempdir().unwrap();
    let steps = 3000;
    let (r1, csv1, n1) = lockstep_run(steps, dir.path(), "a.csv");
    let (_r2, csv2, n2) = lockstep_run(steps, dir.path(), "b.csv");
    println!("{r1}");
    assert_eq!(r1.reason, StopReason::Completed);
    assert_eq!(r1.stats.steps_done, steps as u64);
    assert_eq!(r1.stats.lockstep_timeouts, 0);
    assert_eq!(n1, steps as u64);
    assert_eq!(n2, steps as u64);
    assert_eq!(
        r1.link.rx_accepted,
        steps as u64 - 1,
        "every reply but the last is applied"
    );
    assert_eq!(r1.link.rejected.total(), 0);
    assert_eq!(csv1, csv2, "two lockstep runs give identical records");

    let rows = parse(&csv1);
    assert_eq!(rows.len(), steps);
    assert_eq!(r1.recorder.as_ref().unwrap().rows_written, steps as u64);
    // u of step 0 is the safe value; u of step k+1 is the controller's reply to x after step k,
    // through the 12-bit channels on both sides.
    let conv = Converter::new(12, -10.0, 10.0).unwrap();
    let x_ch = AnalogChannel::new("x", 0, [-1.0, 1.0], conv).unwrap();
    let u_ch = AnalogChannel::new("u", 0, [-1.0, 1.0], conv).unwrap();
    assert_eq!(
        rows[0][1].to_bits(),
        0.0f64.to_bits(),
        "step 0: exactly the safe value"
    );
    for k in 0..steps - 1 {
        let volts = [x_ch.to_volts(rows[k][2]), 0.0];
        let expect_u = u_ch.to_value(p_control(&volts, REF_V));
        assert_eq!(rows[k + 1][1], expect_u, "step {}", k + 1);
    }
    // The closed loop settles at x = 1/6 (quantisation aside).
    let x_end = rows[steps - 1][2];
    assert!((x_end - 1.0 / 6.0).abs() < 0.01, "x_end = {x_end}");
}

#[test]
fn lockstep_timeout_stop_and_hold() {
    // No controller at all: the first wait (before step 1) times out.
    let mut cfg = fast_config(DT, 0.01);
    cfg.io.lockstep = true;
    cfg.io.lockstep_timeout = 0.02;
    cfg.io.on_lockstep_timeout = LockstepTimeoutPolicy::Stop;
    let (board, _peer) = loopback_pair(2, 1, [-10.0, 10.0], 64).unwrap();
    let mut ex = Executive::new(cfg.clone(), Msd::new(DT), board).unwrap();
    let r = ex.run(&AtomicBool::new(false));
    assert_eq!(r.reason, StopReason::LockstepTimeout { seq: 0 });
    assert_eq!(r.stats.steps_done, 1);
    assert_eq!(r.stats.lockstep_timeouts, 1);

    cfg.io.on_lockstep_timeout = LockstepTimeoutPolicy::Hold;
    let (board, _peer) = loopback_pair(2, 1, [-10.0, 10.0], 64).unwrap();
    let mut ex = Executive::new(cfg, Msd::new(DT), board).unwrap();
    let r = ex.run(&AtomicBool::new(false));
    assert_eq!(r.reason, StopReason::Completed);
    assert_eq!(r.stats.steps_done, 10);
    assert_eq!(r.stats.lockstep_timeouts, 9);
}

#[test]
fn fast_runs_without_controller_are_identical_and_watchdog_trips_on_sim_time() {
    let run = || {
        let cfg = fast_config(DT, 0.2);
        let (board, mut peer) = loopback_pair(2, 1, [-10.0, 10.0], 1024).unwrap();
        // One command queued before the start: applied at step 0, then silence.
        peer.send_command(0, 0.0, &[5.0]);
        let mut ex = Executive::new(cfg, Msd::new(DT), board).unwrap();
        let r = ex.run(&AtomicBool::new(false));
        (r, ex.plant().x)
    };
    let (r1, x1) = run();
    let (r2, x2) = run();
    assert_eq!(x1.to_bits(), x2.to_bits());
    assert_eq!(r1.stats.steps_done, 200);
    assert_eq!(r1.watchdog_trips, 1, "tripped once 50 ms after the only frame");
    assert!(r1.watchdog_tripped);
    assert_eq!(r2.watchdog_trips, 1);
}

#[test]
fn watchdog_gives_safe_inputs_and_returns_control() {
    let cfg = fast_config(DT, 1.0);
    let (board, mut peer) = loopback_pair(2, 1, [-10.0, 10.0], 64).unwrap();
    let mut ex = Executive::new(cfg, Msd::new(DT), board).unwrap();
    let mut s = [0f32; 2];
    let mut seq = 0;
    // 20 steps with u = +0.5 (5 V).
    for _ in 0..20 {
        peer.send_command(seq, 0.0, &[5.0]);
        seq += 1;
        let o = ex.step_once().unwrap();
        assert!(!o.watchdog_tripped);
        assert!((ex.inputs()[0] - 0.5).abs() < 1e-3);
        while peer.recv_sensor(&mut s).is_some() {}
    }
    // Silence: held for 50 ms of sim time, then safe (0).
    let mut tripped_after = None;
    for i in 0..100 {
        let o = ex.step_once().unwrap();
        if o.watchdog_tripped {
            tripped_after.get_or_insert(i);
            assert_eq!(ex.inputs()[0], 0.0);
        } else {
            assert!((ex.inputs()[0] - 0.5).abs() < 1e-3, "zero-order hold");
        }
    }
    // The last frame was accepted at period 19 (t = 19 ms of period time); silent period
    // i is at (20 + i) ms: tripped when (1 + i) ms ≥ 50 ms.
    let i = tripped_after.expect("watchdog tripped");
    assert_eq!(i, 49, "tripped after {i} silent periods");
    assert!(ex.status().snapshot().watchdog_tripped);
    peer.send_command(seq, 0.0, &[-5.0]);
    let o = ex.step_once().unwrap();
    assert!(!o.watchdog_tripped);
    assert!((ex.inputs()[0] + 0.5).abs() < 1e-3);
    assert_eq!(ex.watchdog().trips(), 1);
    assert_eq!(ex.watchdog().recoveries(), 1);
}

#[test]
fn plant_fault_freezes_the_plant_but_keeps_the_loop_alive() {
    let cfg = fast_config(DT, 0.3);
    let (board, mut peer) = loopback_pair(2, 1, [-10.0, 10.0], 1024).unwrap();
    let mut plant = Msd::new(DT);
    plant.fault_at = Some(100);
    let mut ex = Executive::new(cfg, plant, board).unwrap();
    peer.send_command(0, 0.0, &[5.0]);
    let r = ex.run(&AtomicBool::new(false));
    println!("{r}");
    assert_eq!(r.reason, StopReason::Completed);
    assert_eq!(r.stats.steps_done, 100);
    assert_eq!(r.stats.periods_frozen, 200);
    assert_eq!(r.stats.periods_elapsed, 300);
    assert_eq!(r.fault.unwrap().reason, "injected fault");
    assert!((r.sim_time - 0.1).abs() < 1e-12, "time frozen at the fault");
    assert_eq!(r.link.tx_frames, 300, "I/O stays alive");
    assert!(r.to_string().contains("FROZEN"));
    // Outputs held at their last good values, never NaN.
    let mut s = [0f32; 2];
    let mut last = None;
    let mut n = 0;
    while let Some(h) = peer.recv_sensor(&mut s) {
        n += 1;
        if h.seq >= 100 {
            assert_ne!(h.flags & hydrohil_rt::protocol::flags::PLANT_FROZEN, 0);
            if let Some(l) = last {
                assert_eq!(l, s);
            }
            last = Some(s);
        }
    }
    assert_eq!(n, 300);
    assert!(ex.outputs().iter().all(|v| v.is_finite()));
    assert_eq!(ex.status().snapshot().state, RunState::Finished);
}

#[test]
fn stop_flag_ends_an_endless_run() {
    let mut cfg = fast_config(DT, 1.0);
    cfg.rt.duration = None;
    let (board, _peer) = loopback_pair(2, 1, [-10.0, 10.0], 64).unwrap();
    let mut ex = Executive::new(cfg, Msd::new(DT), board).unwrap();
    let status = ex.status();
    let stop = std::sync::Arc::new(AtomicBool::new(false));
    let s2 = stop.clone();
    let watcher = thread::spawn(move || {
        while status.snapshot().steps_done < 1000 {
            thread::yield_now();
        }
        s2.store(true, std::sync::atomic::Ordering::Relaxed);
    });
    let r = ex.run(&stop);
    watcher.join().unwrap();
    assert_eq!(r.reason, StopReason::StopRequested);
    assert!(r.stats.steps_done >= 1000);
}

#[test]
fn configuration_errors_name_the_bad_value() {
    let (board, _p) = loopback_pair(2, 1, [-10.0, 10.0], 64).unwrap();
    let mut cfg = fast_config(DT, 1.0);
    cfg.io.outputs[1].signal = "omega".into();
    let err = Executive::new(cfg, Msd::new(DT), board).err().unwrap();
    let msg = err.to_string();
    assert!(msg.contains("\"omega\"") && msg.contains("x, v"), "{msg}");

    let (board, _p) = loopback_pair(3, 1, [-10.0, 10.0], 64).unwrap();
    let err = Executive::new(fast_config(DT, 1.0), Msd::new(DT), board)
        .err()
        .unwrap();
    assert!(matches!(err, ExecError::ChannelCount { .. }), "{err}");

    let (board, _p) = loopback_pair(2, 1, [-10.0, 10.0], 64).unwrap();
    let mut cfg = fast_config(DT, 1.0);
    cfg.rt.pacing = hydrohil_rt::Pacing::Realtime;
    cfg.rt.period = 10e-6;
    let err = Executive::new(cfg, Msd::new(DT), board).err().unwrap();
    assert!(err.to_string().contains("rt.period = 0.00001"), "{err}");
}

#[test]
fn toml_tables_parse_and_reject_unknown_keys() {
    let text = r#"
[rt]
period = 0.0005
duration = 2.0
pacing = "realtime"
overrun = "catch-up"
priority = 80
cpu = 1
mlock = true
record = { path = "run.csv", decimation = 10 }

[io]
backend = "udp"
bind = "127.0.0.1:5600"
peer = "127.0.0.1:5601"
bits = 12
volts = [-10.0, 10.0]
outputs = [ { signal = "theta1", range = [0.0, 4.71] } ]
inputs  = [ { signal = "u1", range = [-1.0, 1.0] } ]
watchdog = 0.05
lockstep = false
lockstep_timeout = 1.0
on_lockstep_timeout = "stop"
"#;
    let cfg: ExecutiveConfig = toml::from_str(text).unwrap();
    cfg.validate().unwrap();
    assert_eq!(cfg.rt.overrun, hydrohil_rt::OverrunPolicy::CatchUp);
    assert_eq!(cfg.io.backend, hydrohil_rt::Backend::Udp);
    assert_eq!(cfg.io.outputs[0].range, [0.0, 4.71]);
    assert_eq!(cfg.rt.record.as_ref().unwrap().decimation, 10);
    assert_eq!(cfg.io.on_lockstep_timeout, LockstepTimeoutPolicy::Stop);

    let bad = "[io]\nwatchdgo = 0.1\n";
    let e = toml::from_str::<ExecutiveConfig>(bad).unwrap_err().to_string();
    assert!(e.contains("watchdgo"), "{e}");
    let bad = "[io]\noutputs = [ { signal = \"x\", range = [0, 1], gain = 2 } ]\n";
    assert!(toml::from_str::<ExecutiveConfig>(bad).is_err());
    // Defaults: an empty document is a valid configuration.
    let d: ExecutiveConfig = toml::from_str("").unwrap();
    d.validate().unwrap();
}

#[test]
fn decimated_recording_writes_a_complete_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("dec.csv");
    let mut cfg = fast_config(DT, 1.0);
    cfg.rt.record = Some(RecorderConfig {
        decimation: 10,
        ..RecorderConfig::new(&path)
    });
    let (board, _p) = loopback_pair(2, 1, [-10.0, 10.0], 2048).unwrap();
    let mut ex = Executive::new(cfg, Msd::new(DT), board).unwrap();
    let r = ex.run(&AtomicBool::new(false));
    let rows = parse(&std::fs::read_to_string(&path).unwrap());
    assert_eq!(rows.len(), 100);
    assert_eq!(r.recorder.unwrap().rows_written, 100);
    assert_eq!(rows[0][0], DT);
    assert_eq!(rows[1][0], 11.0 * DT);
}

#[test]
fn stop_reasons_and_the_link_line_read_as_documented() {
    assert_eq!(StopReason::Completed.to_string(), "completed (duration reached)");
    assert_eq!(StopReason::StopRequested.to_string(), "stopped on request");
    assert_eq!(
        StopReason::Overrun {
            period: 12,
            late_ns: 1500
        }
        .to_string(),
        "stopped by overrun policy: period 12 ended 1.50 µs after the next deadline"
    );
    assert_eq!(
        StopReason::LockstepTimeout { seq: 7 }.to_string(),
        "stopped: no lockstep reply to sensor frame 7 within the timeout"
    );
    assert_eq!(
        StopReason::BoardError("gone".into()).to_string(),
        "stopped by a board error: gone"
    );
    // Rejects by reason and clamped values in the report's link line.
    let (board, mut peer) = loopback_pair(2, 1, [-10.0, 10.0], 64).unwrap();
    let mut ex = Executive::new(fast_config(DT, 0.002), Msd::new(DT), board).unwrap();
    let mut bad = vec![0u8; 40];
    bad[..4].copy_from_slice(b"XXXX");
    assert!(peer.send_raw(&bad));
    assert!(peer.send_raw(&bad[..3]));
    assert!(peer.send_command(1, 0.0, &[25.0]));
    let r = ex.run(&AtomicBool::new(false));
    let text = r.to_string();
    assert!(
        text.contains("link: rx 3 frames, 1 accepted, 2 rejected (bad_magic 1, truncated 1), 1 values clamped, 0 rx errors; tx 2 frames, 0 dropped"),
        "{text}"
    );
    assert!(text.contains("ended: completed (duration reached)"), "{text}");
    assert!(
        text.contains("watchdog: 0 trips, not tripped at the end"),
        "{text}"
    );
    assert!(text.contains("plant: ok"), "{text}");
    // A clean link lists no reasons.
    let (board, _peer) = loopback_pair(2, 1, [-10.0, 10.0], 64).unwrap();
    let mut clean = Executive::new(fast_config(DT, 0.002), Msd::new(DT), board).unwrap();
    let t = clean.run(&AtomicBool::new(false)).to_string();
    assert!(
        t.contains("link: rx 0 frames, 0 accepted, 0 rejected, 0 values clamped"),
        "{t}"
    );
    let st = ex.status().snapshot();
    assert_eq!(st.clamped, 1);
    assert_eq!(st.rejected.total(), 2);
    assert_eq!(st.rx_frames, 3);
}

/// While a lockstep reply is missing, the sensor frame is re-sent every `lockstep_resend`
/// and each re-send is counted: the peer receives the frame once plus once per counted
/// re-send. Bounds, not rates: each wait slice lasts at least `lockstep_resend`, so at
/// most 0.5/0.02 slices fit the timeout, and at least two unless one stall eats 480 ms.
#[test]
fn an_unanswered_sensor_frame_is_re_sent_and_each_re_send_is_counted() {
    let mut cfg = fast_config(DT, 0.01);
    cfg.io.lockstep = true;
    cfg.io.lockstep_timeout = 0.5;
    cfg.io.lockstep_resend = 0.02;
    cfg.io.on_lockstep_timeout = LockstepTimeoutPolicy::Stop;
    let (board, mut peer) = loopback_pair(2, 1, [-10.0, 10.0], 64).unwrap();
    let mut ex = Executive::new(cfg, Msd::new(DT), board).unwrap();
    let r = ex.run(&AtomicBool::new(false));
    assert_eq!(r.reason, StopReason::LockstepTimeout { seq: 0 });
    let resends = r.stats.lockstep_resends;
    assert!((1..=25).contains(&resends), "{resends} re-sends");
    let mut volts = [0f32; 2];
    while peer.recv_sensor(&mut volts).is_some() {}
    assert_eq!(
        peer.counters().rx_frames,
        1 + resends,
        "the frame and every re-send reach the peer"
    );
}
