//! The Figure 9 loop closed through the executive and the loopback board, against the
//! offline runner: separates the converters' quantisation from the transport delay.
mod common;

use common::{closed_loop, experiment};

/// Lockstep semantics at 24 bits: sensor frame k holds the state after step k, i.e. at the
/// start of step k + 1, so a reply applied at step k + 1 is what the offline runner does
/// (command from the state at t, applied over [t, t + h]). The only difference is step 0,
/// which runs on the held safe inputs (u = 0) where the offline PD commands
/// Kp·(ref − θ) = 3·(2.35619 − 2.355) ≈ 3.6e-3: a few µrad.
#[test]
fn lockstep_at_24_bits_reproduces_the_offline_run() {
    let c = closed_loop(&["io.bits=24"], 0);
    println!("24-bit lockstep: {c:?}");
    assert!(c.max_err[0] < 2e-5 && c.max_err[1] < 2e-5, "{c:?}");
    assert!(c.max_err[2] < 1e-7, "{c:?}");
    assert_eq!(c.mode_mismatch_steps, 0);
}

/// 12-bit boards: the position channels quantise θ to 4.71/4095 = 1.15 mrad and xp to
/// 0.2/4095 = 48.8 µm (±half of that), and the valve channel u to 2/4095 = 4.9e-4. A
/// measurement error of LSB/2 is a command error of Kp·LSB/2 = 1.7e-3 (vanes) and
/// 3.7e-3 (cylinder) plus the derivative's response to one LSB step,
/// Kd·LSB/(Tf + h) = 0.077 (vanes), 0.016 (cylinder), decaying with Tf = 1 ms. The axes
/// integrate that: the measured tracking difference stays around one to two position LSBs.
#[test]
fn twelve_bit_quantisation_costs_about_one_lsb() {
    let c = closed_loop(&[], 0);
    println!("12-bit lockstep: {c:?}");
    let lsbs = [4.71 / 4095.0, 4.71 / 4095.0, 0.2 / 4095.0];
    for (a, &lsb) in lsbs.iter().enumerate() {
        assert!(
            c.max_err[a] < 4.0 * lsb,
            "axis {a}: {:e} vs LSB {:e}",
            c.max_err[a],
            lsb
        );
        assert!((c.hil_final[a] - c.off_final[a]).abs() < 2.0 * lsb, "{c:?}");
    }
    assert_eq!(c.hil_modes, c.off_modes);
}

/// Free-running real time: the reply to sensor frame k arrives during period k + 1, after
/// the target has read its inputs, so it is applied at step k + 2 — one step of transport
/// delay (0.5 ms) on top of lockstep. Measured at 24 bits so quantisation is out.
#[test]
fn one_step_transport_delay() {
    let c = closed_loop(&["io.bits=24"], 1);
    println!("24-bit, one step of delay: {c:?}");
    // A 0.5 ms delay on a 90° move at up to ~3 rad/s: of the order of ω·h ≈ 1.5 mrad at
    // most during moves, and nothing at rest.
    assert!(c.max_err[0] < 5e-3 && c.max_err[1] < 5e-3, "{c:?}");
    assert!(c.max_err[2] < 2e-4, "{c:?}");
    for a in 0..3 {
        assert!((c.hil_final[a] - c.off_final[a]).abs() < 1e-3, "{c:?}");
    }
    assert_eq!(c.hil_modes, c.off_modes);
}

#[test]
fn a_numerical_fault_freezes_the_plant_and_is_reported() {
    use hydrohil_rt::Plant as _;
    // A step far beyond the stability limit (forced): the model diverges.
    let o: Vec<_> = [
        "solver.step=0.01",
        "fluid.bulk_modulus=9e10",
        "io.backend=loopback",
    ]
    .iter()
    .map(|s| hydrohil_config::Override::parse(s).unwrap())
    .collect();
    let exp = hydrohil_config::load_experiment(&common::scenario(), &o, true).unwrap();
    let mut p = hydrohil_hil::HilPlant::new(&exp).unwrap();
    let mut out = [0.0; 21];
    let mut fault = None;
    for _ in 0..10_000 {
        if let Err(f) = p.step(&[1.0, -1.0, 1.0, 0.0, 0.0, 0.0], &mut out) {
            fault = Some(f);
            break;
        }
    }
    let f = fault.expect("the model diverged");
    assert!(f.reason.starts_with("non-finite state"), "{f}");
    assert!(f.time > 0.0);
    // Through the executive: the loop keeps running with the plant frozen.
    let cfg = common::fast_config(&exp);
    let (mut ex, _peer, _ctl) = common::build(&exp, cfg);
    for _ in 0..10_000 {
        ex.step_once().unwrap();
    }
    let f = ex.fault().expect("frozen");
    assert!(f.reason.starts_with("non-finite state"), "{f}");
    assert!(ex.stats().periods_frozen > 0);
    assert_eq!(ex.stats().steps_done + ex.stats().periods_frozen, 10_000);
    let _ = experiment(&[]);
}

/// `InLoopPd` (the in-process controller of `hydrohil serve`, stepped inside the loop)
/// has exactly the lockstep timing: the same trajectory, bit for bit, as the loop closed
/// by hand with a zero-delay reply (`closed_loop(…, 0)`), and as lockstep over the board.
#[test]
fn in_loop_controller_is_lockstep_without_delay() {
    use hydrohil_rt::ControllerLink;
    let exp = experiment(&[]);
    let n = 4000;
    // By hand: reply to sensor frame k before step k + 1.
    let (mut a, mut peer, mut ctl) = common::build(&exp, common::fast_config(&exp));
    let mut s = vec![0f32; ctl.sensor_channels()];
    let mut cmd = vec![0f32; ctl.command_channels()];
    // In the loop.
    let (mut b, peer_b, ctl_b) = common::build(&exp, common::fast_config(&exp));
    hydrohil_hil::InLoopPd::new(ctl_b, peer_b).install(&mut b);
    for k in 0..n {
        a.step_once().unwrap();
        let h = peer.recv_sensor(&mut s).unwrap();
        ctl.update(h.sim_time, &s, &mut cmd);
        peer.send_command(h.seq, h.sim_time, &cmd);
        b.step_once().unwrap();
        assert_eq!(a.inputs(), b.inputs(), "inputs of step {k}");
        let (x, y) = (a.plant().model().outputs(), b.plant().model().outputs());
        assert_eq!(x.pos.map(f64::to_bits), y.pos.map(f64::to_bits), "step {k}");
    }
    assert_eq!(b.board().counters().rx_accepted, n - 1);
}
