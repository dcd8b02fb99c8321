//! Scripted faults on the real-time target: every fault type in the HIL loop agrees with
//! the offline runner (same sensed signals, same lost frames, same physics), the loop body
//! with faults allocates nothing, and the switches are kept for faults.csv.
mod common;

use hydrohil_hil::{HilPlant, ServeOptions, executive_config};
use hydrohil_rt::ControllerLink;
use hydrohil_rt::alloc_count::{CountingAllocator, count};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// One fault of every type, spread over the Figure 9 run.
const ALL_FAULTS: &str = r#"faults=[
 {type="sensor_offset", signal="theta1", start=2.5, end=3.5, value=0.02},
 {type="sensor_gain", signal="xp", start=2.0, end=3.0, value=1.05},
 {type="sensor_noise", signal="theta2", start=0.5, value=1e-3, seed=5},
 {type="sensor_drift", signal="xp", start=3.0, end=4.0, value=0.005},
 {type="sensor_delay", signal="theta1", start=6.0, end=9.0, value=0.01},
 {type="sensor_stuck", signal="theta2", start=15.0},
 {type="sensor_dropout", signal="xp", start=15.5, rail="high"},
 {type="supply_pressure", start=5.0, end=7.0, value=100e5, ramp=0.2},
 {type="valve_stuck", signal="valve2", start=9.0, end=10.0},
 {type="valve_leak", signal="valve2", start=0.0, value=5.0},
 {type="internal_leak", signal="theta1", start=1.0, value=10.0},
 {type="external_leak", signal="p3a", start=2.0, end=4.0, value=2e-6},
 {type="bulk_modulus", start=0.0, value=0.8},
 {type="load_step", signal="theta2", start=3.0, end=6.0, value=20.0},
 {type="frame_loss", start=1.0, end=3.0, value=0.2, seed=9},
 {type="link_delay", start=11.0, end=12.0, value=0.002},
]"#;

#[test]
fn every_fault_type_on_the_target_agrees_with_the_offline_run() {
    // 24-bit converters: quantisation out of the way, the two loops must agree as closely
    // as they do without faults (closed_loop.rs: 2e-5 rad, 1e-7 m)
    let c = common::closed_loop(&["io.bits=24", ALL_FAULTS], 0);
    println!("24-bit lockstep with every fault type: {c:?}");
    assert!(c.max_err[0] < 2e-5 && c.max_err[1] < 2e-5, "{c:?}");
    assert!(c.max_err[2] < 1e-7, "{c:?}");
    assert_eq!(c.mode_mismatch_steps, 0);
    // and the faults did act: the stuck θ2 sensor and the xp cable break move the axes
    let nominal = common::closed_loop(&["io.bits=24"], 0);
    assert!(
        (nominal.hil_final[2] - c.hil_final[2]).abs() > 1e-3,
        "{nominal:?}"
    );
}

#[test]
fn the_sensor_frames_carry_the_sensed_values_and_the_truth_is_recorded() {
    let exp = common::experiment(&[
        "io.bits=24",
        r#"faults=[{type="sensor_offset", signal="theta1", start=0.0, value=0.5}, {type="sensor_dropout", signal="p1a", start=0.0, rail="low"}]"#,
    ]);
    let (mut ex, mut peer, ctl) = common::build(&exp, common::fast_config(&exp));
    let mut s = vec![0f32; ctl.sensor_channels()];
    ex.step_once().unwrap();
    peer.recv_sensor(&mut s).unwrap();
    let truth = *ex.plant().model().outputs();
    let mut row = vec![0.0; hydrohil_sim::N_COLUMNS];
    hydrohil_rt::Plant::record(ex.plant(), &mut row);
    // channel 0 is theta1 over [0, 4.71] → ±10 V; channel 6 is p1a over [0, 2e7]
    let theta1 = (f64::from(s[0]) + 10.0) / 20.0 * 4.71;
    assert!(
        (theta1 - (truth.pos[0] + 0.5)).abs() < 1e-5,
        "{theta1} vs {}",
        truth.pos[0]
    );
    assert!(
        (f64::from(s[6]) + 10.0).abs() < 1e-6,
        "p1a reads the low rail: {} V",
        s[6]
    );
    // the record holds the truth of the step's start (t = 0 here)
    assert!((row[2] - truth.pos[0]).abs() < 1e-2);
    assert_eq!(ex.plant().fault_events().len(), 2);
}

#[test]
fn the_loop_body_with_every_fault_type_does_not_allocate() {
    let dir = tempfile::tempdir().unwrap();
    let exp = common::experiment(&[ALL_FAULTS]);
    let cfg = executive_config(
        &exp,
        &ServeOptions {
            fast: true,
            record: Some(dir.path().join("run.csv")),
            ..ServeOptions::default()
        },
    )
    .unwrap();
    let (mut ex, mut peer, mut ctl) = common::build(&exp, cfg);
    let mut s = vec![0f32; ctl.sensor_channels()];
    let mut cmd = vec![0f32; ctl.command_channels()];
    const N: u64 = 32_000; // 16 s: every fault switches on, and most off
    let (n, ()) = count(|| {
        for _ in 0..N {
            ex.step_once().unwrap();
            let h = peer.recv_sensor(&mut s).unwrap();
            ctl.update(h.sim_time, &s, &mut cmd);
            peer.send_command(h.seq, h.sim_time, &cmd);
        }
    });
    assert_eq!(n, 0, "allocations in {N} loop iterations with faults");
    let p: &HilPlant = ex.plant();
    // 16 faults on, 10 of them off again before 16 s
    assert_eq!(p.fault_events().iter().filter(|e| e.on).count(), 16);
    assert_eq!(p.fault_events().iter().filter(|e| !e.on).count(), 10);
    assert!(p.frames_lost() > 0);
    assert_eq!(p.fault_events_dropped(), 0);
}
