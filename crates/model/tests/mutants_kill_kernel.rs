//! The plant's derivative (`kernel.rs`, MODEL.md sections 1–5, 7) checked against the
//! spec's equations written out here term by term, at states chosen so that every term
//! matters: written against the mutants cargo-mutants left alive in `kernel.rs` (see
//! docs/mutants.md). The reference uses only the spec's formulas and the separately tested
//! pieces that do not go through `kernel.rs`: the valve's pseudo-sections and regularised
//! root (`valve.rs`), the spool law (`spool.rs`) and the arm's inertia and constraint rows
//! (`arm.rs`). The volumes, rates, torques and forces are the spec's, not `vane.rs` or
//! `cylinder.rs` (those delegate to `kernel.rs`).

use hydrohil_model::arm::Arm;
use hydrohil_model::spool::Spool;
use hydrohil_model::valve::orifice_root;
use hydrohil_model::{Inputs, Mode, N_STATES, Plant, PlantFaults, PlantParams, StateVector};

#[path = "common/lanes.rs"]
mod lanes;

/// The external leak's rated pressure drop: "flow at 100 bar".
const RATED_DROP: f64 = 100e5;

/// Parameters where every term of the derivative is visible: a raised tank pressure (so
/// that `p − Pt` is not `p`), unequal leakages, unequal dead volumes and frictions per
/// axis, and a cylinder whose areas differ.
fn params(spool: bool) -> PlantParams {
    let mut p = PlantParams::default();
    p.supply.tank_pressure = 3e5;
    p.fluid.min_pressure = -5e4;
    p.valve.spool.enabled = spool;
    p.vane1.leakage = 2e-12;
    p.vane1.dead_volume_a = 0.8e-4;
    p.vane1.dead_volume_b = 1.3e-4;
    p.vane1.viscous_friction = 13.0;
    p.vane2.leakage = 3e-12;
    p.vane2.dead_volume_a = 1.2e-4;
    p.vane2.dead_volume_b = 0.7e-4;
    p.vane2.displacement = 2.5e-5;
    p.vane2.viscous_friction = 7.0;
    p.cylinder.leakage = 1.5e-12;
    p.cylinder.dead_volume_a = 0.9e-4;
    p.cylinder.dead_volume_b = 1.1e-4;
    p
}

/// The spec's derivative, with the spec's per-term magnitudes (for the tolerance).
fn reference(
    p: &PlantParams,
    f: &PlantFaults,
    x: &StateVector,
    inp: &Inputs,
    modes: [Mode; 3],
) -> (StateVector, StateVector) {
    let ps = f.supply_pressure.unwrap_or(p.supply.pressure);
    let pt = p.supply.tank_pressure;
    let beta = p.fluid.bulk_modulus * f.bulk_modulus;
    let pmin = p.fluid.min_pressure;
    let k = p.valve.sections().unwrap();
    let tr2 = p.valve.transition_pressure * p.valve.transition_pressure;
    let root = |dp: f64| orifice_root(dp, tr2);
    let spool = Spool::new(&p.valve.spool);
    let held = modes.map(|m| m != Mode::Normal);
    let mut dx = [0.0; N_STATES];
    let mut scale = [0.0; N_STATES];
    // spools: a stuck spool stays where it is; an algebraic valve follows its command
    let mut xs = [0.0; 3];
    for j in 0..3 {
        let u = inp.u[j].clamp(-1.0, 1.0);
        let b = 12 + 2 * j;
        if let Some(s) = f.valve_stuck[j] {
            xs[j] = s;
        } else if p.valve.spool.enabled {
            xs[j] = x[b];
            dx[b] = x[b + 1];
            dx[b + 1] = spool.acceleration(u, x[b], x[b + 1]);
            scale[b] = x[b + 1].abs();
            scale[b + 1] = dx[b + 1].abs();
        } else {
            xs[j] = u;
        }
    }
    // chambers: (VLA, VLB, A1, A2, stroke, g_lk)
    let (v1, v2, c) = (p.vane1, p.vane2, p.cylinder);
    let ch = [
        (
            v1.dead_volume_a,
            v1.dead_volume_b,
            v1.displacement,
            v1.displacement,
            v1.stroke,
            v1.leakage,
        ),
        (
            v2.dead_volume_a,
            v2.dead_volume_b,
            v2.displacement,
            v2.displacement,
            v2.stroke,
            v2.leakage,
        ),
        (
            c.dead_volume_a,
            c.dead_volume_b,
            c.area_a,
            c.area_b,
            c.stroke,
            c.leakage,
        ),
    ];
    // the null leakage Ap(0) = An(0) = k2 + √k5, multiplied by the valve_leak factor
    let a0 = k.k2 + k.k5.sqrt();
    for i in 0..3 {
        let b = 4 * i;
        let (pos, vel, pa, pb) = (x[b], x[b + 1], x[b + 2], x[b + 3]);
        let (vla, vlb, a1, a2, stroke, leak) = ch[i];
        let leak = leak * f.internal_leak[i];
        let extra = (f.valve_leak[i] - 1.0) * a0;
        let (ap, an) = (k.ap(xs[i]) + extra, k.an(xs[i]) + extra);
        let ext = [2 * i, 2 * i + 1].map(|c| f.external_leak[c] / root(RATED_DROP));
        // QA: supply → A through Ap, A → tank through An and the external leak
        let qa = [ap * root(ps - pa), -an * root(pa - pt), -ext[0] * root(pa - pt)];
        let qb = [an * root(ps - pb), -ap * root(pb - pt), -ext[1] * root(pb - pt)];
        let (va, vb) = (vla + a1 * pos, vlb + a2 * (stroke - pos));
        let q_lk = leak * (pa - pb);
        let ra = beta / va * (qa.iter().sum::<f64>() - a1 * vel - q_lk);
        let rb = beta / vb * (qb.iter().sum::<f64>() + a2 * vel + q_lk);
        let mag = |q: [f64; 3]| q.iter().map(|v| v.abs()).sum::<f64>() + (a1 * vel).abs() + q_lk.abs();
        scale[b + 2] = beta / va * mag(qa);
        scale[b + 3] = beta / vb * mag(qb);
        // cavitation floor: at or below p_min a pressure does not fall further
        dx[b + 2] = if pa <= pmin && ra < 0.0 { 0.0 } else { ra };
        dx[b + 3] = if pb <= pmin && rb < 0.0 { 0.0 } else { rb };
        dx[b] = if held[i] { 0.0 } else { vel };
        scale[b] = vel.abs();
    }
    // mechanics: vane torques D·(pA − pB) − kv·ω + τ_ext (+ load), the arm's rows
    let arm = Arm::new(&p.arm);
    let t = arm.terms(x[4], x[1], x[5]);
    let vanes = [p.vane1, p.vane2];
    let tau = [0, 1].map(|i| {
        let v = vanes[i];
        let b = 4 * i;
        v.displacement * (x[b + 2] - x[b + 3]) - v.viscous_friction * x[b + 1] + inp.tau_ext[i] + f.load[i]
    });
    let acc = arm.accelerations(&t, tau, [held[0], held[1]]);
    let tau_mag = [0, 1].map(|i| {
        let v = vanes[i];
        let b = 4 * i;
        v.displacement * (x[b + 2].abs() + x[b + 3].abs())
            + (v.viscous_friction * x[b + 1]).abs()
            + inp.tau_ext[i].abs()
            + f.load[i].abs()
    });
    (dx[1], dx[5]) = (acc[0], acc[1]);
    // a generous scale: the torques over the smaller inertia
    let j = arm.inertia(x[4]);
    let jmin = j.2.min(j.0 - j.1 * j.1 / j.2);
    scale[1] = (tau_mag[0] + tau_mag[1] + t.h1.abs() + t.h2.abs()) / jmin;
    scale[5] = scale[1];
    // piston force pA·A1 − pB·A2 − kv·vp + M·g_x + F_ext (+ load), over M
    let force = [
        x[10] * c.area_a,
        -x[11] * c.area_b,
        -c.viscous_friction * x[9],
        c.mass * c.gravity,
        inp.f_ext,
        f.load[2],
    ];
    dx[9] = if held[2] {
        0.0
    } else {
        force.iter().sum::<f64>() / c.mass
    };
    scale[9] = force.iter().map(|v| v.abs()).sum::<f64>() / c.mass;
    (dx, scale)
}

/// Asserts that the plant's derivative is the reference's, component by component, to
/// 1e-11 of each component's term magnitudes (the two differ by evaluation order only).
fn check(what: &str, got: &StateVector, want: &(StateVector, StateVector)) {
    for i in 0..N_STATES {
        let (w, s) = (want.0[i], want.1[i]);
        assert!(
            (got[i] - w).abs() <= 1e-11 * s,
            "{what}: state {} ({}): plant {} vs spec {} (scale {s:e})",
            i,
            hydrohil_model::STATE_NAMES[i],
            got[i],
            w
        );
    }
}

/// Mid-stroke states, every velocity non-zero, the chambers at different pressures
/// (each above and below the other), the spools off centre in both directions.
fn states() -> Vec<StateVector> {
    vec![
        [
            1.9, 0.6, 9.0e6, 3.5e6, 2.7, -0.4, 2.5e6, 11.0e6, 0.07, 0.12, 7.5e6, 4.0e6, 0.35, 4.0, -0.6,
            -7.0, 0.8, 2.5,
        ],
        [
            3.1, -0.9, 1.5e6, 12.0e6, 1.2, 0.7, 10.5e6, 2.0e6, 0.14, -0.2, 3.0e6, 9.5e6, -0.45, -3.0, 0.25,
            6.0, -0.9, -1.5,
        ],
    ]
}

fn inputs() -> Inputs {
    Inputs {
        u: [0.7, -0.3, 1.4],
        tau_ext: [35.0, -22.0],
        f_ext: 180.0,
    }
}

#[test]
fn the_derivative_of_a_free_plant_is_the_spec_term_by_term_with_and_without_spool_dynamics() {
    // Every axis free: pA' = βe/VA·(QA − A1·v − g·(pA − pB)), pB' = βe/VB·(QB + A2·v +
    // g·(pA − pB)), the positions' rates are the velocities, the joints' accelerations
    // the arm's rows for the vane torques, the piston's its force over its mass; the spools
    // follow the spool law (or the clamped command, the third command 1.4 → 1).
    for spool in [true, false] {
        let p = params(spool);
        let plant = Plant::new(&p, 5e-4).unwrap();
        for (n, x) in states().iter().enumerate() {
            let modes = [Mode::Normal; 3];
            let got = plant.derivative(x, &inputs(), modes);
            let want = reference(&p, &PlantFaults::NONE, x, &inputs(), modes);
            check(&format!("spool {spool}, state {n}"), &got, &want);
        }
    }
}

#[test]
fn a_held_axis_does_not_move_and_the_free_ones_obey_their_own_rows() {
    // A held axis has zero position and velocity rate; its chambers still compress by the
    // valve flows and the leakage (and the piston's or vane's velocity term as given).
    let p = params(true);
    let plant = Plant::new(&p, 5e-4).unwrap();
    for modes in [
        [Mode::StopLeft, Mode::Normal, Mode::StopRight],
        [Mode::Normal, Mode::StopRight, Mode::Normal],
        [Mode::StopRight, Mode::StopLeft, Mode::StopLeft],
    ] {
        for (n, x) in states().iter().enumerate() {
            let got = plant.derivative(x, &inputs(), modes);
            for (i, m) in modes.iter().enumerate() {
                if *m != Mode::Normal {
                    assert_eq!(got[4 * i], 0.0, "{modes:?}: held axis {i} position rate");
                    assert_eq!(got[4 * i + 1], 0.0, "{modes:?}: held axis {i} acceleration");
                }
            }
            let want = reference(&p, &PlantFaults::NONE, x, &inputs(), modes);
            check(&format!("{modes:?}, state {n}"), &got, &want);
        }
    }
}

#[test]
fn leaks_loads_stuck_spools_and_a_new_supply_enter_the_derivative_as_the_faults_say() {
    // valve_leak multiplies the null leakage by adding (m − 1)·Ap(0) to all four edges;
    // an external leak passes its rated flow at 100 bar from the chamber to tank; a load
    // adds to the axis's external torque or force; a stuck spool neither moves nor follows
    // its command; the other factors scale βe and the leakage conductances.
    let faults = [
        PlantFaults {
            supply_pressure: Some(120e5),
            bulk_modulus: 0.8,
            internal_leak: [3.0, 0.5, 2.0],
            valve_leak: [4.0, 2.5, 6.0],
            valve_stuck: [None, Some(-0.3), None],
            external_leak: [2e-5, 1e-5, 3e-5, 0.5e-5, 1.5e-5, 2.5e-5],
            load: [40.0, -25.0, 300.0],
        },
        PlantFaults {
            valve_stuck: [Some(0.55), None, Some(-0.8)],
            external_leak: [0.0, 3e-5, 1e-5, 0.0, 4e-5, 0.7e-5],
            load: [-15.0, 60.0, -450.0],
            ..PlantFaults::NONE
        },
    ];
    for spool in [true, false] {
        let p = params(spool);
        let mut plant = Plant::new(&p, 5e-4).unwrap();
        for (m, f) in faults.iter().enumerate() {
            plant.set_faults(f);
            for (n, x) in states().iter().enumerate() {
                for modes in [[Mode::Normal; 3], [Mode::StopLeft, Mode::Normal, Mode::StopRight]] {
                    let got = plant.derivative(x, &inputs(), modes);
                    let want = reference(&p, f, x, &inputs(), modes);
                    check(
                        &format!("spool {spool}, faults {m}, state {n}, {modes:?}"),
                        &got,
                        &want,
                    );
                }
            }
        }
    }
}

#[test]
fn a_joint_leaves_its_stop_by_the_sign_of_its_force_at_q2_equal_theta2_less_the_offset() {
    // Joint 2 held in its right stop (θ2 = θmax, ω = 0), joint 1 free: the stop force is
    // f2 = τ2 − J21(q2)·θ1'' with θ1'' = τ1/J11(q2), q2 = θ2 − θ2_offset (the default
    // offset θmax/2: cos q2 = −cos(θ2 + offset)). With τ2 5 % of |f2| (2.2 N m) on either
    // side of the balance, the joint leaves the stop (f2 < 0) or stays (f2 > 0) by that
    // sign: the torques drift by less than 0.2 N m over the step, and an angle whose
    // cosine is off by 0.3 or more moves the balance by 9 N m or more. A joint that stays
    // is held for the whole step: the step is RK4 of the derivative with joint 2 held (a
    // joint let go by mistake would come back into the stop, but through an impact, with
    // joint 1 at another velocity).
    let p = PlantParams::default();
    let h = 5e-4;
    let arm = Arm::new(&p.arm);
    let theta2 = p.vane2.stroke;
    let mut x = [0.0; N_STATES];
    (x[0], x[2], x[3]) = (1.5, 8e6, 3e6);
    (x[4], x[6], x[7]) = (theta2, 5e6, 5e6);
    (x[8], x[10], x[11]) = (0.1, 5e6, 5e6 * p.cylinder.area_a / p.cylinder.area_b);
    let tau1 = p.vane1.displacement * (x[2] - x[3]);
    let f0 = arm.constraint_forces(&arm.terms(theta2, 0.0, 0.0), [tau1, 0.0], [false, true])[1];
    assert!(f0.abs() > 10.0, "a balance far from zero: {f0}");
    let held = [Mode::Normal, Mode::StopRight, Mode::Normal];
    for side in [-1.0, 1.0] {
        let mut plant = Plant::new(&p, h).unwrap();
        plant.set_state(x, held);
        let inp = Inputs {
            tau_ext: [0.0, -f0 + side * 0.05 * f0.abs()],
            ..Inputs::default()
        };
        plant.step(&inp).unwrap();
        if side < 0.0 {
            assert_eq!(plant.modes()[1], Mode::Normal, "f2 < 0 leaves the right stop");
            assert!(plant.state()[4] < theta2, "and moves away from it");
            continue;
        }
        assert_eq!(plant.modes(), held, "f2 > 0 keeps the right stop");
        let mut want = x;
        let reference = Plant::new(&p, h).unwrap();
        hydrohil_model::rk4::rk4_step(&mut want, h, |x, dx| *dx = reference.derivative(x, &inp, held));
        for s in 0..N_STATES {
            let tol = 1e-9 * want[s].abs().max(if s % 4 == 1 { 1e-3 } else { 1.0 });
            assert!(
                (plant.state()[s] - want[s]).abs() <= tol,
                "state {s}: {} vs held RK4 {}",
                plant.state()[s],
                want[s]
            );
        }
    }
}

#[test]
fn every_lane_of_a_batch_computes_its_own_plant_with_its_own_faults() {
    // A batch of two plants with different parameters, valves and faults: each lane steps
    // like its scalar plant, bit for bit (the batch's documented contract), so each lane
    // carries all of its plant's coefficients.
    let faults = [
        PlantFaults {
            internal_leak: [3.0, 0.5, 2.0],
            valve_leak: [4.0, 2.5, 6.0],
            valve_stuck: [None, Some(-0.3), None],
            external_leak: [2e-5, 1e-5, 3e-5, 0.5e-5, 1.5e-5, 2.5e-5],
            load: [40.0, -25.0, 300.0],
            ..PlantFaults::NONE
        },
        PlantFaults {
            valve_stuck: [Some(0.55), None, Some(-0.8)],
            load: [-15.0, 60.0, -450.0],
            ..PlantFaults::NONE
        },
    ];
    let mut plants: Vec<Plant> = (0..2)
        .map(|i| {
            let mut p = params(i == 0);
            p.arm.m2 *= 1.0 + 0.3 * i as f64;
            p.cylinder.mass *= 1.0 + 0.5 * i as f64;
            p.arm.theta2_offset += 0.2 * i as f64;
            let mut plant = Plant::new(&p, 5e-4).unwrap();
            plant.set_faults(&faults[i]);
            plant.set_state(states()[i], [Mode::Normal; 3]);
            plant
        })
        .collect();
    let mut batch = hydrohil_model::PlantBatch::<2>::new(&plants);
    let inputs = [
        inputs(),
        Inputs {
            u: [-0.4, 0.9, -0.2],
            tau_ext: [-12.0, 8.0],
            f_ext: -90.0,
        },
    ];
    for k in 0..5 {
        let faults = *batch.step(&inputs);
        for i in 0..2 {
            plants[i].step(&inputs[i]).unwrap();
            assert_eq!(faults[i], None);
            lanes::assert_lane_is(&batch, i, &plants[i], k);
        }
    }
}
