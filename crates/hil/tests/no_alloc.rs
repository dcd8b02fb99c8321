//! The loop body with the manipulator model — executive + HilPlant + loopback board +
//! recorder, and the PD controller on the other end — allocates nothing after configure.
mod common;

use hydrohil_hil::{ServeOptions, executive_config};
use hydrohil_rt::ControllerLink;
use hydrohil_rt::alloc_count::{CountingAllocator, count};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn counter_works() {
    let (n, v) = count(|| vec![1u8; 10]);
    assert_eq!(n, 1);
    drop(v);
}

#[test]
fn hil_loop_body_does_not_allocate() {
    let dir = tempfile::tempdir().unwrap();
    let exp = common::experiment(&[]);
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
    const N: u64 = 12_000; // 6 s of Figure 9: moves, saturation, the right end stop
    let (n, ()) = count(|| {
        for k in 0..N {
            ex.step_once().unwrap();
            let h = peer.recv_sensor(&mut s).unwrap();
            // Silence between 2000 and 3000: the watchdog trips and recovers.
            if !(2000..3000).contains(&k) {
                ctl.update(h.sim_time, &s, &mut cmd);
                peer.send_command(h.seq, h.sim_time, &cmd);
            }
            let _ = ex.status().snapshot();
        }
    });
    assert_eq!(n, 0, "allocations in {N} loop iterations");
    assert_eq!(ex.stats().steps_done, N);
    assert_eq!(ex.watchdog().trips(), 1);
    let rep = ex.finish_recorder().unwrap().unwrap();
    assert_eq!(rep.rows_written, N / 10);
}

/// The run-time command path (ring → `HilPlant::apply_command` at a step boundary, and
/// `PdController::apply`) and the live stream ring do not allocate either.
#[test]
fn commands_and_stream_do_not_allocate() {
    use hydrohil_hil::{HilCommand, HilPlant};
    use hydrohil_model::PreparedParams;
    let exp = common::experiment(&[]);
    let cfg = executive_config(
        &exp,
        &ServeOptions {
            fast: true,
            ..ServeOptions::default()
        },
    )
    .unwrap();
    let (mut ex, mut peer, mut ctl) = common::build(&exp, cfg);
    let (mut tx, rx) = rtrb::RingBuffer::<HilCommand>::new(64);
    ex.set_commands(rx, |p: &mut HilPlant, c| p.apply_command(c));
    let mut reader = ex.attach_stream(10, 4096);
    let mut params = exp.plant;
    params.supply.pressure = 100e5;
    params.cylinder.mass = 30.0;
    let prepared = PreparedParams::new(&params).unwrap(); // off the loop, allocates
    let cmds = [
        HilCommand::SetParams(prepared),
        HilCommand::SetLoads([1.0, -1.0, 5.0]),
        HilCommand::SetReference {
            axis: 2,
            target: 0.05,
            duration: 0.5,
        },
        HilCommand::SetGains {
            axis: 0,
            gains: hydrohil_control::PdGains {
                kp: 2.0,
                kd: 0.1,
                filter: 1e-3,
                limit: 1.0,
            },
        },
        HilCommand::Reset,
    ];
    let mut s = vec![0f32; ctl.sensor_channels()];
    let mut cmd = vec![0f32; ctl.command_channels()];
    let mut rows = 0usize;
    let mut sum = 0.0;
    const N: u64 = 6_000;
    let (n, ()) = count(|| {
        for k in 0..N {
            if k % 1000 == 500 {
                let c = cmds[(k / 1000) as usize % cmds.len()];
                tx.push(c).unwrap();
                ctl.apply(c);
            }
            ex.step_once().unwrap();
            let h = peer.recv_sensor(&mut s).unwrap();
            ctl.update(h.sim_time, &s, &mut cmd);
            peer.send_command(h.seq, h.sim_time, &cmd);
            if k % 50 == 0 {
                // (the hub's side; a small closure, no allocation of its own)
                rows += reader.drain(|r| sum += r[0]);
            }
        }
    });
    assert_eq!(
        n, 0,
        "allocations in {N} loop iterations with commands and a stream"
    );
    assert_eq!(ex.commands_applied(), 6);
    assert_eq!(ex.plant().rejected_commands(), 0);
    assert!(rows >= 590, "{rows} stream rows");
    assert!(sum > 0.0);
}

/// A command that breaks the state (here NaN loads, which the API's validation never lets
/// through) freezes the plant; a Reset through the same ring clears the fault and the loop
/// steps again from t = 0.
#[test]
fn reset_command_clears_a_frozen_plant() {
    use hydrohil_hil::{HilCommand, HilPlant};
    let exp = common::experiment(&[]);
    let cfg = executive_config(
        &exp,
        &ServeOptions {
            fast: true,
            ..ServeOptions::default()
        },
    )
    .unwrap();
    let (mut ex, _peer, _ctl) = common::build(&exp, cfg);
    let (mut tx, rx) = rtrb::RingBuffer::<HilCommand>::new(8);
    ex.set_commands(rx, |p: &mut HilPlant, c| p.apply_command(c));
    for _ in 0..10 {
        assert!(ex.step_once().unwrap().stepped);
    }
    tx.push(HilCommand::SetLoads([f64::NAN, 0.0, 0.0])).unwrap();
    let out = ex.step_once().unwrap();
    assert!(!out.stepped && ex.fault().is_some(), "frozen");
    assert_eq!(ex.status().snapshot().state, hydrohil_rt::RunState::Frozen);
    assert!(!ex.step_once().unwrap().stepped, "stays frozen");
    tx.push(HilCommand::SetLoads([0.0, 0.0, 0.0])).unwrap();
    tx.push(HilCommand::Reset).unwrap();
    let out = ex.step_once().unwrap();
    assert!(out.stepped && ex.fault().is_none(), "reset cleared the fault");
    assert!(
        (ex.plant().model().time() - 5e-4).abs() < 1e-12,
        "one step after t = 0"
    );
    assert_eq!(ex.status().snapshot().state, hydrohil_rt::RunState::Running);
}

/// The PD controller stepped inside the loop (`InLoopPd`, what `hydrohil serve` does on
/// the loopback board) adds no allocation to the loop body, and closes the loop every
/// period.
#[test]
fn in_loop_controller_does_not_allocate() {
    let exp = common::experiment(&[]);
    let cfg = common::fast_config(&exp);
    let (mut ex, peer, ctl) = common::build(&exp, cfg);
    hydrohil_hil::InLoopPd::new(ctl, peer).install(&mut ex);
    const N: u64 = 6_000;
    let (n, ()) = count(|| {
        for _ in 0..N {
            ex.step_once().unwrap();
        }
    });
    assert_eq!(n, 0, "allocations in {N} loop iterations");
    assert_eq!(ex.board().counters().rx_accepted, N - 1);
    assert_eq!(ex.watchdog().trips(), 0);
}

/// Live faults (`LiveFaultPort`, what `serve --api` installs): inserting prepared faults
/// (a `sensor_delay` with its delay line among them) and removing them at step boundaries
/// allocates nothing on the loop, and the removed faults come back to the sender, so
/// nothing is freed there either.
#[test]
fn live_faults_do_not_allocate() {
    use hydrohil_hil::{HilCommand, live_fault_rings, prepare_fault};
    use hydrohil_model::{FaultKind, FaultSpec, FaultTarget};
    let exp = common::experiment(&[]);
    let cfg = common::fast_config(&exp);
    let (mut ex, peer, ctl) = common::build(&exp, cfg);
    hydrohil_hil::InLoopPd::new(ctl, peer).install(&mut ex);
    let (mut tx, rx) = rtrb::RingBuffer::<HilCommand>::new(64);
    let (mut sender, port) = live_fault_rings();
    let port = std::cell::RefCell::new(port);
    ex.set_commands(rx, move |p, c| port.borrow_mut().apply(p, c));
    let theta2 = FaultTarget::resolve(FaultKind::SensorDelay, Some("theta2")).unwrap();
    let delay = FaultSpec::new(FaultKind::SensorDelay, theta2, 0.0, Some(0.01));
    let offset = FaultSpec::new(FaultKind::SensorOffset, theta2, 0.0, Some(0.05));
    let supply = FaultSpec::new(
        FaultKind::SupplyPressure,
        FaultTarget::resolve(FaultKind::SupplyPressure, None).unwrap(),
        0.0,
        Some(7e6),
    );
    let base = ex.plant().faults().len() as u32;
    for (i, s) in [delay, offset, supply].into_iter().enumerate() {
        sender
            .tx
            .push(prepare_fault(&exp, base + 1 + i as u32, s))
            .unwrap();
        tx.push(HilCommand::InsertFault).unwrap();
    }
    let (n, ()) = count(|| {
        for k in 0..2_000u32 {
            if k == 1_000 {
                for id in base + 1..=base + 3 {
                    tx.push(HilCommand::RemoveFault { id }).unwrap();
                }
            }
            ex.step_once().unwrap();
            if k == 500 {
                assert_eq!(ex.plant().faults().len() as u32, base + 3);
                assert_eq!(ex.plant().faults().active().count(), 3);
            }
        }
    });
    assert_eq!(n, 0, "allocations with live faults inserted and removed");
    assert_eq!(ex.plant().faults().len() as u32, base);
    let mut back = Vec::new();
    while let Ok(f) = sender.back.pop() {
        back.push(f.id());
    }
    back.sort_unstable();
    assert_eq!(back, [base + 1, base + 2, base + 3], "removed faults come back");
}
