//! Whole-plant physics: convergence order, end stops, the coupled arm at a stop, and
//! robustness under random valve commands.

use hydrohil_model::{Inputs, Mode, Plant, PlantParams};
use proptest::prelude::*;

fn run_const(params: &PlantParams, h: f64, t_end: f64, inp: Inputs) -> Plant {
    let mut p = Plant::new(params, h).unwrap();
    for _ in 0..(t_end / h).round() as usize {
        p.step(&inp).unwrap();
    }
    p
}

#[test]
fn rk4_error_ratio_is_sixteen_when_h_halves_on_a_smooth_segment() {
    // Constant small commands (no input-sampling error), spool far from its limits,
    // pressures far from the floor, no stop reached: the solution is smooth, and the
    // differences between successive halvings shrink by 2⁴ = 16.
    let params = PlantParams::default();
    let inp = Inputs {
        u: [0.3, -0.25, 0.2],
        ..Inputs::default()
    };
    let t_end = 0.05;
    let hs = [2.5e-4, 1.25e-4, 0.625e-4];
    let x: Vec<_> = hs
        .iter()
        .map(|&h| *run_const(&params, h, t_end, inp).state())
        .collect();
    // (Positions accumulate round-off of ~1e-13 over the run, the size of their finest
    // difference, so the ratio is taken on velocities, pressures and spool states, whose
    // differences are ≥ 1e3 times their round-off. A first-order-in-h error, e.g. from
    // sampling or a discontinuity, would give 2; third order 8; fifth 32.)
    for (i, name) in [
        (1, "omega1"),
        (2, "p1a"),
        (8, "xp"),
        (9, "vp"),
        (10, "p3a"),
        (13, "vs1"),
    ] {
        let d1 = x[0][i] - x[1][i];
        let d2 = x[1][i] - x[2][i];
        let ratio = d1 / d2;
        assert!(
            (13.0..19.0).contains(&ratio),
            "{name}: ratio {ratio} ({d1:e} / {d2:e})"
        );
    }
}

#[test]
fn cylinder_driven_into_its_stop_stays_there_and_leaves_when_the_force_reverses() {
    let params = PlantParams::default();
    let mut p = Plant::new(&params, 5e-4).unwrap();
    let push = Inputs {
        u: [0.0, 0.0, 1.0],
        ..Inputs::default()
    };
    let mut entered = None;
    for k in 0..6000 {
        p.step(&push).unwrap();
        if entered.is_none() && p.modes()[2] == Mode::StopRight {
            entered = Some(k);
        }
        if let Some(k0) = entered {
            // from the impact on: at the limit, at rest, not accelerating
            let o = p.outputs();
            assert_eq!(o.pos[2], params.cylinder.stroke, "step {k} (entered {k0})");
            assert_eq!((o.vel[2], o.acc[2]), (0.0, 0.0));
        }
    }
    assert!(entered.is_some(), "never reached the stop");
    // while pushed, pA rises to supply and pB falls to tank
    let o = *p.outputs();
    // (less the drop of the 0.6 L/min internal leakage across the open edges, ~1.5 bar each)
    assert!(o.pa[2] > 0.97 * params.supply.pressure && o.pb[2] < 0.03 * params.supply.pressure);
    // reverse: leaves the stop within a few steps and moves down
    let pull = Inputs {
        u: [0.0, 0.0, -1.0],
        ..Inputs::default()
    };
    let mut left = None;
    for k in 0..400 {
        p.step(&pull).unwrap();
        if left.is_none() && p.modes()[2] == Mode::Normal {
            left = Some(k);
        }
    }
    assert!(left.unwrap() < 200, "left the stop after {left:?} steps");
    assert!(p.outputs().pos[2] < params.cylinder.stroke && p.outputs().vel[2] < 0.0);
}

#[test]
fn vane_stays_in_its_left_stop_while_pushed_into_it_and_leaves_when_reversed() {
    let params = PlantParams::default();
    let mut p = Plant::new(&params, 5e-4).unwrap();
    let inp = Inputs {
        u: [-1.0, 0.0, 0.0],
        ..Inputs::default()
    };
    for _ in 0..8000 {
        p.step(&inp).unwrap();
    }
    assert_eq!(p.modes()[0], Mode::StopLeft);
    assert_eq!((p.outputs().pos[0], p.outputs().vel[0]), (0.0, 0.0));
    let inp = Inputs {
        u: [1.0, 0.0, 0.0],
        ..Inputs::default()
    };
    for _ in 0..400 {
        p.step(&inp).unwrap();
    }
    assert_eq!(p.modes()[0], Mode::Normal);
    assert!(p.outputs().pos[0] > 0.0 && p.outputs().vel[0] > 0.0);
}

#[test]
fn joint2_moves_by_its_own_row_while_joint1_is_held() {
    // Joint 1 pinned at its right stop; joint 2 driven. With ω1 = 0 the centrifugal term
    // vanishes and J22·θ2'' = τ2 must hold at every step, τ2 from the published pressures.
    let params = PlantParams::default();
    let mut p = Plant::new(&params, 5e-4).unwrap();
    for _ in 0..4000 {
        p.step(&Inputs {
            u: [1.0, 0.0, 0.0],
            ..Inputs::default()
        })
        .unwrap();
    }
    assert_eq!(p.modes()[0], Mode::StopRight);
    let a = &params.arm;
    let j22 = a.m2 * a.lc2 * a.lc2 + a.i2;
    let v = &params.vane2;
    let mut moved = 0.0;
    let th2_0 = p.outputs().pos[1];
    for _ in 0..1500 {
        let o = *p
            .step(&Inputs {
                u: [1.0, 0.4, 0.0],
                ..Inputs::default()
            })
            .unwrap();
        assert_eq!(o.mode[0], Mode::StopRight);
        assert_eq!((o.pos[0], o.vel[0], o.acc[0]), (params.vane1.stroke, 0.0, 0.0));
        if o.mode[1] == Mode::Normal {
            let tau2 = v.displacement * (o.pa[1] - o.pb[1]) - v.viscous_friction * o.vel[1];
            assert!((j22 * o.acc[1] - tau2).abs() <= 1e-9 * tau2.abs().max(1.0));
        }
        moved = o.pos[1] - th2_0;
    }
    assert!(moved > 0.5, "joint 2 moved only {moved} rad");
}

#[test]
fn joint2_keeps_its_generalised_momentum_when_joint1_hits_its_stop() {
    // Drive joint 1 fast into its stop with joint 2 free and valve 2 centred; at the
    // impact step ω2 jumps by (J21/J22)·ω1 (generalised momentum of joint 2 conserved).
    let params = PlantParams::default();
    let mut p = Plant::new(&params, 5e-4).unwrap();
    let inp = Inputs {
        u: [1.0, 0.0, 0.0],
        ..Inputs::default()
    };
    let a = &params.arm;
    loop {
        let before = *p.outputs();
        let o = *p.step(&inp).unwrap();
        if o.mode[0] == Mode::StopRight {
            let q2 = before.pos[1] - a.theta2_offset;
            let j21 = a.m2 * a.l1 * a.lc2 * q2.cos() + a.m2 * a.lc2 * a.lc2 + a.i2;
            let j22 = a.m2 * a.lc2 * a.lc2 + a.i2;
            let p2_before = j21 * before.vel[0] + j22 * before.vel[1];
            let p2_after = j22 * o.vel[1];
            // one step of dynamics also acts between `before` and the impact: allow
            // h·|τ2 − h2| of momentum change, bounded here by 1 % of p2
            assert!(before.vel[0] > 1.0, "impact speed {}", before.vel[0]);
            assert!(
                (p2_after - p2_before).abs() < 0.01 * p2_before.abs(),
                "{p2_before} → {p2_after}"
            );
            assert!(o.vel[1].abs() > 0.3 * before.vel[0].abs() * j21.abs() / j22);
            break;
        }
        assert!(p.time() < 5.0, "never reached the stop");
    }
}

/// Upper bound on any chamber pressure: a chamber rises above Ps only by being compressed
/// by the moving axis, so its excess pressure is bounded by the kinetic energy E it can
/// absorb: V·Δp²/(2βe) ≤ E → Δp ≤ sqrt(2·βe·E/V_min). The axis speeds are bounded by the
/// valve's full-stroke flow with the whole supply across one edge, Ap(1)·sqrt(Ps − p_min),
/// divided by the displacement (vane) or the smaller area (cylinder); twice that allows for
/// overshoot. E is the sum over axes with the largest arm inertia.
fn pressure_bound(p: &PlantParams) -> f64 {
    let k = p.valve.sections().unwrap();
    let q = k.ap(1.0) * (p.supply.pressure - p.fluid.min_pressure).sqrt();
    let w = 2.0 * q / p.vane1.displacement.min(p.vane2.displacement);
    let v = 2.0 * q / p.cylinder.area_b.min(p.cylinder.area_a);
    let a = &p.arm;
    let j_max = a.m1 * a.lc1 * a.lc1
        + a.i1
        + a.m2 * (a.l1 + a.lc2).powi(2)
        + a.i2
        + 2.0 * (a.m2 * a.lc2 * a.lc2 + a.i2);
    let e = 0.5 * j_max * 2.0 * w * w + 0.5 * p.cylinder.mass * v * v;
    let v_min = p
        .vane1
        .dead_volume_a
        .min(p.vane1.dead_volume_b)
        .min(p.cylinder.dead_volume_a)
        .min(p.cylinder.dead_volume_b);
    p.supply.pressure + (2.0 * p.fluid.bulk_modulus * e / v_min).sqrt()
}

proptest! {
    // (a failing case is 40 000 steps: shrink it a bounded number of times, so that a
    // failure is reported in seconds, not minutes)
    #![proptest_config(ProptestConfig { cases: 12, max_shrink_iters: 64, ..ProptestConfig::default() })]

    /// 20 s of random piecewise-constant valve commands in [−1, 1] at h = 0.5 ms.
    ///
    /// Checked at every step, none of it guaranteed by a clamp of the step: a held axis
    /// sits on the limit of its stop with zero velocity and zero published acceleration
    /// (the constraint); a free axis is strictly inside its stroke (reaching a limit
    /// enters the stop); no pressure exceeds the energy bound; each spool moves at most
    /// Lv·h + La·h²/2 (the velocity limit, with what RK4's stages add within one step).
    /// The run must reach a stop, so the held checks are exercised.
    #[test]
    fn random_valve_commands_keep_stops_pressures_and_spools_physical(
        levels in prop::collection::vec(prop::array::uniform3(-1.0f64..=1.0), 40),
        holds in prop::collection::vec(0.05f64..1.0, 40),
    ) {
        let params = PlantParams::default();
        let h = 5e-4;
        let bound = pressure_bound(&params);
        let sp = &params.valve.spool;
        let max_travel = sp.velocity_limit * h + 0.5 * sp.acceleration_limit * h * h;
        let mut p = Plant::new(&params, h).unwrap();
        let limits = [params.vane1.stroke, params.vane2.stroke, params.cylinder.stroke];
        let mut seg = 0;
        let mut seg_end = holds[0];
        let mut max_p: f64 = 0.0;
        let mut xs = p.outputs().xs;
        let mut held_steps = 0u64;
        for _ in 0..40_000 {
            if p.time() >= seg_end && seg + 1 < levels.len() {
                seg += 1;
                seg_end += holds[seg];
            }
            let o = p.step(&Inputs { u: levels[seg], ..Inputs::default() }).unwrap();
            for a in 0..3 {
                match o.mode[a] {
                    Mode::Normal => prop_assert!(
                        o.pos[a] > 0.0 && o.pos[a] < limits[a],
                        "axis {a} free at {} (limits 0, {})", o.pos[a], limits[a]
                    ),
                    m => {
                        let limit = if m == Mode::StopLeft { 0.0 } else { limits[a] };
                        prop_assert_eq!(
                            (o.pos[a], o.vel[a], o.acc[a]), (limit, 0.0, 0.0),
                            "axis {} held in {:?}", a, m
                        );
                        held_steps += 1;
                    }
                }
                prop_assert!(o.pa[a] < bound && o.pb[a] < bound, "p = {} / {} ≥ bound {bound}", o.pa[a], o.pb[a]);
                let d = (o.xs[a] - xs[a]).abs();
                prop_assert!(d <= max_travel, "valve {a}: Δxs = {d} > {max_travel}");
                max_p = max_p.max(o.pa[a]).max(o.pb[a]);
            }
            xs = o.xs;
            prop_assert!(p.state().iter().all(|v| v.is_finite()));
        }
        prop_assert!(max_p > 0.9 * params.supply.pressure);
        prop_assert!(held_steps > 0, "no axis ever reached a stop");
    }
}

#[test]
fn two_plants_fed_the_same_inputs_agree_bit_for_bit() {
    // Stepping is deterministic (no hidden state, no time, no randomness). That the step
    // allocates nothing is proven by the counting allocator of tests/no_alloc.rs.
    let params = PlantParams::default();
    let mut a = Plant::new(&params, 5e-4).unwrap();
    let mut b = Plant::new(&params, 5e-4).unwrap();
    for k in 0..20_000 {
        let t = k as f64 * 5e-4;
        let inp = Inputs {
            u: [(t * 1.3).sin(), (t * 0.7).cos(), (t * 2.1).sin()],
            ..Inputs::default()
        };
        a.step(&inp).unwrap();
        b.step(&inp).unwrap();
    }
    assert_eq!(a.state(), b.state());
}

#[test]
fn parameters_swap_in_between_steps_without_touching_the_state() {
    use hydrohil_model::PreparedParams;
    let params = PlantParams::default();
    let mut a = Plant::new(&params, 5e-4).unwrap();
    let inp = Inputs {
        u: [0.3, 0.0, 0.2],
        ..Inputs::default()
    };
    for _ in 0..1000 {
        a.step(&inp).unwrap();
    }
    let mut b = a.clone();
    // a heavier load on the linear axis, tuned at run time
    let mut heavy = params;
    heavy.cylinder.mass = 30.0;
    let prepared = PreparedParams::new(&heavy).unwrap();
    b.apply(&prepared).unwrap();
    assert_eq!(a.state(), b.state());
    assert_eq!(b.time(), a.time());
    for _ in 0..200 {
        a.step(&inp).unwrap();
        b.step(&inp).unwrap();
    }
    // twice the weight to lift: a higher pressure under the piston (the speed is set by
    // the valve's flow), and the vanes, decoupled from the cylinder, unchanged
    let dp = b.outputs().pa[2] - a.outputs().pa[2];
    let extra_weight = 15.0 * 9.81 / params.cylinder.area_a;
    assert!(
        (0.5 * extra_weight..1.5 * extra_weight).contains(&dp),
        "{dp} vs {extra_weight}"
    );
    assert_eq!(a.outputs().pos[0], b.outputs().pos[0]);
    // a changed stroke is refused and nothing changes
    let mut short = params;
    short.cylinder.stroke = 0.1;
    let before = *b.state();
    assert!(b.apply(&PreparedParams::new(&short).unwrap()).is_err());
    assert_eq!(*b.state(), before);
    assert_eq!(b.params().cylinder.mass, 30.0);
    // and invalid values never get that far
    let mut bad = params;
    bad.supply.pressure = -1.0;
    assert!(PreparedParams::new(&bad).is_err());
}
