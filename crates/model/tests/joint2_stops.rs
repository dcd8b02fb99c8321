//! Joint 2 at its end stops, through the whole plant step (MODEL.md section 6): the
//! plastic impact of joint 2 while joint 1 moves, and the exit test of a held joint 2,
//! whose stop force `f2 = τ2 − h2 − J21·θ1''` carries joint 1's acceleration.
//!
//! The arm terms are computed here from the parameters and MODEL.md section 4, not with
//! `hydrohil_model::arm`, so the tests check the model against its equations.

use hydrohil_model::{ArmParams, Inputs, Mode, Plant, PlantParams, StateVector, axis_base, spool_base};

/// `(J11, J12, J22, b)` at vane-2 angle `theta2`, with `b = m2·L1·lc2`.
fn inertia(a: &ArmParams, theta2: f64) -> (f64, f64, f64, f64) {
    let c = (theta2 - a.theta2_offset).cos();
    let b = a.m2 * a.l1 * a.lc2;
    let d = a.m2 * a.lc2 * a.lc2 + a.i2;
    let j11 = a.m1 * a.lc1 * a.lc1 + a.i1 + a.m2 * (a.l1 * a.l1 + a.lc2 * a.lc2) + a.i2 + 2.0 * b * c;
    (j11, d + b * c, d, b)
}

/// Joint 1's torque `τ1 = D·(pA − pB) − kv·ω1` from published signals.
fn tau1(p: &PlantParams, pa: f64, pb: f64, w1: f64) -> f64 {
    p.vane1.displacement * (pa - pb) - p.vane1.viscous_friction * w1
}

#[test]
fn joint2_stops_dead_at_either_stop_and_joint1_keeps_its_generalised_momentum() {
    // Joint 1 driven by valve 1 and free; joint 2 driven at full stroke into its stop.
    // Under a plastic impact of joint 2 the impulse acts on joint 2 only, so joint 1's
    // generalised momentum p1 = J11·ω1 + J12·ω2 is the same just before and just after.
    // Over a step p1 also changes by the torque: T does not depend on θ1, so Lagrange's
    // equation is dp1/dt = τ1 exactly, and p1(end) − p1(start) = ∫τ1 dt. We compare with
    // the trapezoidal h·(τ1(start) + τ1(end))/2; for a τ1 monotone over the step its error
    // is at most h·|Δτ1|/2 (the kv·ω1 part of τ1 jumps with ω1 at the impact: counted in
    // Δτ1 by taking τ1(end) with the post-impact ω1). The step also puts θ2 back on the
    // limit from up to |ω2|·h beyond it, which moves p1 by at most
    // |∂p1/∂θ2|·|ω2|·h = b·|sin q2|·(2|ω1| + |ω2|)·|ω2|·h.
    let params = PlantParams::default();
    let h = 5e-4;
    let a = &params.arm;
    for (u2, stop, limit) in [
        (1.0, Mode::StopRight, params.vane2.stroke),
        (-1.0, Mode::StopLeft, 0.0),
    ] {
        let mut p = Plant::new(&params, h).unwrap();
        let inp = Inputs {
            u: [0.4, u2, 0.0],
            ..Inputs::default()
        };
        loop {
            let before = *p.outputs();
            let o = *p.step(&inp).unwrap();
            assert!(p.time() < 3.0, "joint 2 never reached {stop:?}");
            if o.mode[1] == Mode::Normal {
                continue;
            }
            assert_eq!(o.mode[1], stop);
            assert_eq!(o.mode[0], Mode::Normal, "joint 1 must still be free");
            let (w1b, w2b) = (before.vel[0], before.vel[1]);
            // a real impact: both joints moving, joint 2 fast, into the stop
            assert!(w2b * u2 > 1.0 && w1b.abs() > 0.1, "ω1 = {w1b}, ω2 = {w2b}");
            // joint 2 stops dead on its limit
            assert_eq!((o.pos[1], o.vel[1], o.acc[1]), (limit, 0.0, 0.0));
            let (j11b, j12b, _, b) = inertia(a, before.pos[1]);
            let (j11a, _, _, _) = inertia(a, o.pos[1]);
            let p1_before = j11b * w1b + j12b * w2b;
            let p1_after = j11a * o.vel[0];
            let tb = tau1(&params, before.pa[0], before.pb[0], w1b);
            let ta = tau1(&params, o.pa[0], o.pb[0], o.vel[0]);
            let sin_q2 = (limit - a.theta2_offset).sin().abs();
            let tol = h * (ta - tb).abs() / 2.0
                + b * sin_q2 * (2.0 * w1b.abs() + w2b.abs()) * w2b.abs() * h
                + 1e-12 * p1_before.abs();
            let err = p1_after - p1_before - h * (ta + tb) / 2.0;
            assert!(
                err.abs() <= tol,
                "{stop:?}: p1 {p1_before} → {p1_after}, torque impulse {}, error {err} > {tol}",
                h * (ta + tb) / 2.0
            );
            // the momentum joint 2 carried into the stop went to joint 1 (a test that could
            // not tell a transfer from none would pass with ω1 unchanged)
            assert!(
                (j12b * w2b).abs() > 20.0 * tol,
                "transfer {} vs tol {tol}",
                j12b * w2b
            );
            break;
        }
    }
}

/// A plant with joint 2 held at `mode` (θ2 on that limit, ω2 = 0), joint 1 free at
/// θ1 = 2 rad with rate `w1`, and chamber pressures giving `r1 = τ1 − h1`, `r2 = τ2 − h2`.
/// Valves centred, so only the stop logic decides the first step's mode.
fn held_joint2(params: &PlantParams, mode: Mode, w1: f64, r1: f64, r2: f64) -> Plant {
    let mut p = Plant::new(params, 5e-4).unwrap();
    let a = &params.arm;
    let theta2 = if mode == Mode::StopLeft {
        0.0
    } else {
        params.vane2.stroke
    };
    let (_, _, _, b) = inertia(a, theta2);
    let q2 = theta2 - a.theta2_offset;
    // with ω2 = 0: h1 = 0, h2 = b·sin q2·ω1²
    let tau1 = r1;
    let tau2 = r2 + b * q2.sin() * w1 * w1;
    let ps = params.supply.pressure;
    let d1 = (tau1 + params.vane1.viscous_friction * w1) / params.vane1.displacement;
    let d2 = tau2 / params.vane2.displacement;
    assert!(
        d1.abs() < ps && d2.abs() < ps,
        "pressures out of range: {d1} {d2}"
    );
    let mut x: StateVector = *p.state();
    x[axis_base(0)] = 2.0;
    x[axis_base(0) + 1] = w1;
    x[axis_base(0) + 2] = ps / 2.0 + d1 / 2.0;
    x[axis_base(0) + 3] = ps / 2.0 - d1 / 2.0;
    x[axis_base(1)] = theta2;
    x[axis_base(1) + 1] = 0.0;
    x[axis_base(1) + 2] = ps / 2.0 + d2 / 2.0;
    x[axis_base(1) + 3] = ps / 2.0 - d2 / 2.0;
    for j in 0..3 {
        x[spool_base(j)] = 0.0;
        x[spool_base(j) + 1] = 0.0;
    }
    p.set_state(x, [Mode::Normal, mode, p.modes()[2]]);
    p
}

#[test]
fn held_joint2_exit_is_decided_by_tau2_minus_h2_minus_j21_times_joint1_acceleration() {
    // With joint 2 held, θ1'' = r1/J11 and f2 = r2 − J21·θ1''. We choose J21·θ1'' = 3·r2,
    // so f2 = −2·r2 has the opposite sign of r2 = τ2 − h2: the exit then happens exactly
    // when the joint-1 term says so, against what τ2 − h2 alone would decide.
    //   StopRight: leaves when f2 < 0 ⇔ r2 > 0;   StopLeft: leaves when f2 > 0 ⇔ r2 < 0.
    let params = PlantParams::default();
    let a = &params.arm;
    let r2_size = 0.05 * params.vane2.displacement * params.supply.pressure;
    let w1 = 0.5;
    for (mode, r2, leaves) in [
        (Mode::StopRight, r2_size, true),
        (Mode::StopRight, -r2_size, false),
        (Mode::StopLeft, -r2_size, true),
        (Mode::StopLeft, r2_size, false),
    ] {
        let theta2 = if mode == Mode::StopLeft {
            0.0
        } else {
            params.vane2.stroke
        };
        let (j11, j12, _, _) = inertia(a, theta2);
        let r1 = 3.0 * r2 * j11 / j12;
        let f2 = r2 - j12 * r1 / j11;
        assert!((f2 + 2.0 * r2).abs() < 1e-9 * r2.abs());
        let mut p = held_joint2(&params, mode, w1, r1, r2);
        let o = *p.step(&Inputs::default()).unwrap();
        let case = format!("{mode:?}, τ2 − h2 = {r2:.2} N m, f2 = {f2:.2} N m");
        if leaves {
            assert_eq!(o.mode[1], Mode::Normal, "{case}: should have left");
            // and moves away from the stop, as f2 says
            assert!(
                (o.pos[1] - theta2).abs() > 0.0 && (o.vel[1] * f2) > 0.0,
                "{case}: {o:?}"
            );
        } else {
            assert_eq!(o.mode[1], mode, "{case}: should have stayed");
            assert_eq!((o.pos[1], o.vel[1], o.acc[1]), (theta2, 0.0, 0.0), "{case}");
        }
        // joint 1 obeys its own row while joint 2 is held (or nearly so, just after exit)
        assert_eq!(o.mode[0], Mode::Normal);
    }
}

#[test]
fn a_stop_is_kept_when_the_force_on_it_is_exactly_zero() {
    // MODEL.md section 6: StopLeft → Normal when f > 0, StopRight → Normal when f < 0
    assert_eq!(Mode::StopLeft.after_exit_test(0.0), Mode::StopLeft);
    assert_eq!(Mode::StopRight.after_exit_test(0.0), Mode::StopRight);
    assert_eq!(Mode::StopRight.after_exit_test(-1e-300), Mode::Normal);
    assert_eq!(Mode::StopLeft.after_exit_test(1e-300), Mode::Normal);
}
