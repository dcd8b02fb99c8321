//! The plant's life outside the physics of one step: its initial state (MODEL.md
//! section 9), reset, clock, published outputs, parameters, the cavitation floor of
//! section 7 as the step applies it, fluid masses, and the messages of its errors.

use hydrohil_model::{
    Inputs, Mode, N_STATES, NumericalFault, Plant, PlantError, PlantParams, PreparedParams, axis_base,
    spool_base,
};

#[test]
fn a_default_plant_starts_mid_stroke_at_half_supply_with_the_load_balanced() {
    let params = PlantParams::default();
    let p = Plant::new(&params, 5e-4).unwrap();
    let x = p.state();
    let ps = params.supply.pressure;
    let cy = &params.cylinder;
    let half = [
        params.vane1.stroke / 2.0,
        params.vane2.stroke / 2.0,
        cy.stroke / 2.0,
    ];
    for a in 0..3 {
        assert_eq!(x[axis_base(a)], half[a], "axis {a}");
        assert_eq!(x[axis_base(a) + 1], 0.0);
        assert_eq!(x[spool_base(a)], 0.0);
        assert_eq!(x[spool_base(a) + 1], 0.0);
    }
    // vanes at Ps/2 on both sides: no torque
    assert_eq!(&x[2..4], &[ps / 2.0, ps / 2.0]);
    assert_eq!(&x[6..8], &[ps / 2.0, ps / 2.0]);
    // cylinder: pB = Ps/2 and pA holds the load, pA·A1 = pB·A2 − M·g_x
    assert_eq!(x[11], ps / 2.0);
    let force = x[10] * cy.area_a - x[11] * cy.area_b + cy.mass * cy.gravity;
    assert!(force.abs() < 1e-9 * x[11] * cy.area_b, "net force {force} N");
    // so nothing accelerates at t = 0, and the published outputs say so
    let o = p.outputs();
    assert_eq!(o.t, 0.0);
    assert_eq!(o.pos, half);
    assert_eq!(o.pa, [x[2], x[6], x[10]]);
    assert_eq!(o.pb, [x[3], x[7], x[11]]);
    assert!(o.acc.iter().all(|a| a.abs() < 1e-9), "{:?}", o.acc);
    assert_eq!(o.mode, [Mode::Normal; 3]);
    assert_eq!(p.modes(), [Mode::Normal; 3]);
}

#[test]
fn given_initial_values_are_used_and_an_axis_on_a_limit_starts_in_its_stop() {
    let mut params = PlantParams::default();
    params.initial.theta1 = Some(0.0);
    params.initial.theta2 = Some(params.vane2.stroke);
    params.initial.xp = Some(0.05);
    let pr = [1e6, 2e6, 3e6, 4e6, 5e6, 6e6];
    params.initial.pressures = Some(pr);
    let p = Plant::new(&params, 5e-4).unwrap();
    let x = p.state();
    assert_eq!([x[0], x[4], x[8]], [0.0, params.vane2.stroke, 0.05]);
    for a in 0..3 {
        assert_eq!(
            [x[axis_base(a) + 2], x[axis_base(a) + 3]],
            [pr[2 * a], pr[2 * a + 1]]
        );
    }
    assert_eq!(p.modes(), [Mode::StopLeft, Mode::StopRight, Mode::Normal]);
    // held from the start: the published accelerations of the held joints are 0
    let o = p.outputs();
    assert_eq!(o.mode, p.modes());
    assert_eq!((o.acc[0], o.acc[1]), (0.0, 0.0));
    // and the free cylinder, with pA·A1 < pB·A2 − M·g, accelerates down: F/M
    let cy = &params.cylinder;
    let f = pr[4] * cy.area_a - pr[5] * cy.area_b + cy.mass * cy.gravity;
    assert!((o.acc[2] - f / cy.mass).abs() <= 1e-12 * (f / cy.mass).abs());
}

#[test]
fn reset_returns_to_the_initial_state_at_time_zero() {
    let params = PlantParams::default();
    let mut p = Plant::new(&params, 5e-4).unwrap();
    let x0 = *p.state();
    let o0 = *p.outputs();
    for _ in 0..3000 {
        p.step(&Inputs {
            u: [1.0, -1.0, 1.0],
            ..Inputs::default()
        })
        .unwrap();
    }
    assert_ne!(*p.state(), x0);
    assert!(p.modes().iter().any(|m| m.is_held()));
    p.reset();
    assert_eq!(*p.state(), x0);
    assert_eq!(p.time(), 0.0);
    assert_eq!(p.modes(), [Mode::Normal; 3]);
    assert_eq!(*p.outputs(), o0);
}

#[test]
fn time_and_the_published_t_are_steps_times_h_and_u_is_published_as_given() {
    let params = PlantParams::default();
    let h = 2.5e-4;
    let mut p = Plant::new(&params, h).unwrap();
    assert_eq!(p.step_size(), h);
    for n in 1..=400u32 {
        // out-of-range commands are clamped for the physics but published as given
        let u = [1.7, -0.3, -2.0];
        let o = *p
            .step(&Inputs {
                u,
                ..Inputs::default()
            })
            .unwrap();
        assert_eq!(p.time(), n as f64 * h);
        assert_eq!(o.t, n as f64 * h);
        assert_eq!(o.u, u);
    }
    // a step of 1.7 and of 1 drive the plant identically
    let mut a = Plant::new(&params, h).unwrap();
    let mut b = Plant::new(&params, h).unwrap();
    for _ in 0..100 {
        a.step(&Inputs {
            u: [1.7, -5.0, 3.0],
            ..Inputs::default()
        })
        .unwrap();
        b.step(&Inputs {
            u: [1.0, -1.0, 1.0],
            ..Inputs::default()
        })
        .unwrap();
    }
    assert_eq!(a.state(), b.state());
    let modes = [Mode::Normal; 3];
    let x = *a.state();
    let big = Inputs {
        u: [1.7, -5.0, 3.0],
        ..Inputs::default()
    };
    let unit = Inputs {
        u: [1.0, -1.0, 1.0],
        ..Inputs::default()
    };
    assert_eq!(a.derivative(&x, &big, modes), a.derivative(&x, &unit, modes));
}

#[test]
fn the_plant_reports_its_parameters_and_valve() {
    let mut params = PlantParams::default();
    params.arm.m2 = 40.0;
    let p = Plant::new(&params, 5e-4).unwrap();
    assert_eq!(*p.params(), params);
    assert_eq!(p.pseudo_sections(), params.valve.sections().unwrap());
    let prepared = PreparedParams::new(&params).unwrap();
    assert_eq!(*prepared.params(), params);
}

#[test]
fn a_chamber_at_the_cavitation_floor_does_not_fall_further() {
    // MODEL.md section 7, inside a step: a pressure at or below p_min with a negative rate
    // has rate 0; just above p_min it keeps its negative rate.
    let params = PlantParams::default();
    let p = Plant::new(&params, 5e-4).unwrap();
    let pmin = params.fluid.min_pressure;
    let modes = [Mode::Normal; 3];
    // joint 1 moving fast towards positive θ: chamber B is compressed, A expands (its
    // rate is −βe/VA·D·ω, negative whatever the closed valve's small flows)
    let mut x = *p.state();
    x[1] = 3.0;
    for (pa, expect_zero) in [(pmin, true), (pmin - 1.0, true), (pmin + 1e3, false)] {
        x[2] = pa;
        let d = p.derivative(&x, &Inputs::default(), modes);
        if expect_zero {
            assert_eq!(d[2], 0.0, "pA = {pa}");
        } else {
            assert!(d[2] < 0.0, "pA = {pa}: {}", d[2]);
        }
        // chamber B is not at the floor and rises
        assert!(d[3] > 0.0);
    }
    // through the step: a pressure below p_min after a step is raised to p_min. Joint 1
    // coasting at 5 rad/s against closed valves expands chamber A by D·ω: at
    // βe·D·ω/VA ≈ 9e8 Pa/s it reaches the floor within 10 ms, and stays there while
    // the joint keeps moving.
    let mut p = Plant::new(&params, 5e-4).unwrap();
    let mut x = *p.state();
    x[1] = 5.0;
    p.set_state(x, modes);
    let mut at_floor = 0;
    for _ in 0..100 {
        let o = *p.step(&Inputs::default()).unwrap();
        for a in 0..3 {
            assert!(o.pa[a] >= pmin && o.pb[a] >= pmin, "{o:?}");
            at_floor += (o.pa[a] == pmin) as u32 + (o.pb[a] == pmin) as u32;
        }
    }
    assert!(at_floor > 0, "no chamber reached the floor");
}

#[test]
fn chamber_masses_are_exp_p_over_beta_times_the_chamber_volumes() {
    let params = PlantParams::default();
    let p = Plant::new(&params, 5e-4).unwrap();
    let mut x = *p.state();
    x[0] = 1.0;
    x[4] = 3.5;
    x[8] = 0.12;
    let pr = [1e6, 9e6, 14e6, -5e4, 3e6, 7e6];
    for a in 0..3 {
        x[axis_base(a) + 2] = pr[2 * a];
        x[axis_base(a) + 3] = pr[2 * a + 1];
    }
    let (v1, v2, cy) = (&params.vane1, &params.vane2, &params.cylinder);
    let vols = [
        v1.dead_volume_a + v1.displacement * 1.0,
        v1.dead_volume_b + v1.displacement * (v1.stroke - 1.0),
        v2.dead_volume_a + v2.displacement * 3.5,
        v2.dead_volume_b + v2.displacement * (v2.stroke - 3.5),
        cy.dead_volume_a + cy.area_a * 0.12,
        cy.dead_volume_b + cy.area_b * (cy.stroke - 0.12),
    ];
    let m = p.chamber_masses(&x);
    for i in 0..6 {
        let expect = (pr[i] / params.fluid.bulk_modulus).exp() * vols[i];
        assert!(
            (m[i] - expect).abs() <= 1e-14 * expect,
            "chamber {i}: {} vs {expect}",
            m[i]
        );
    }
}

#[test]
fn a_non_finite_state_is_a_fault_naming_the_first_bad_state_and_the_time() {
    let params = PlantParams::default();
    let mut p = Plant::new(&params, 5e-4).unwrap();
    for _ in 0..10 {
        p.step(&Inputs::default()).unwrap();
    }
    let mut x = *p.state();
    x[10] = f64::NAN; // p3a
    p.set_state(x, p.modes());
    let e = p.step(&Inputs::default()).unwrap_err();
    assert_eq!(e.t, 11.0 * 5e-4);
    let x = p.state();
    assert!(!x[e.state].is_finite());
    assert!(x[..e.state].iter().all(|v| v.is_finite()), "not the first: {e:?}");
    assert!(e.state < N_STATES);
    let msg = NumericalFault { state: 5, t: 0.25 }.to_string();
    assert!(
        msg.starts_with("state omega2 became non-finite at t = 0.25 s"),
        "{msg}"
    );
}

#[test]
fn plant_errors_say_what_is_wrong() {
    assert_eq!(
        Plant::new(&PlantParams::default(), 0.0).unwrap_err().to_string(),
        "solver step 0 must be a finite number > 0 s"
    );
    assert!(matches!(
        Plant::new(&PlantParams::default(), f64::NAN),
        Err(PlantError::Step(h)) if h.is_nan()
    ));
    let mut bad = PlantParams::default();
    bad.arm.m2 = -3.0;
    bad.supply.pressure = -1.0;
    let e = Plant::new(&bad, 5e-4).unwrap_err();
    let PlantError::Params(v) = &e else {
        panic!("{e:?}")
    };
    // one violation per line, in order
    let text = e.to_string();
    let lines: Vec<_> = text.lines().collect();
    assert_eq!(lines.len(), v.len());
    assert!(v.len() >= 2);
    for (line, viol) in lines.iter().zip(v) {
        assert_eq!(*line, viol.to_string());
    }
    assert!(
        lines[0].contains("supply.pressure") && text.contains("arm.m2"),
        "{text}"
    );
    assert!(PlantError::StrokeChange.to_string().contains("strokes"));
}

#[test]
fn the_algebraic_valve_publishes_the_clamped_command_as_its_spool_position() {
    // MODEL.md section 2: with the spool dynamics off, xs = clamp(u, −1, 1), which is
    // also the published xs (and the state holds it, at rest)
    let mut params = PlantParams::default();
    params.valve.spool.enabled = false;
    let mut p = Plant::new(&params, 5e-4).unwrap();
    for u in [[0.3, -0.7, 1.0], [1.5, -2.0, 0.0], [-0.25, 0.5, -1.0]] {
        let o = *p
            .step(&Inputs {
                u,
                ..Inputs::default()
            })
            .unwrap();
        assert_eq!(o.xs, u.map(|v| v.clamp(-1.0, 1.0)));
        for j in 0..3 {
            assert_eq!(p.state()[spool_base(j)], o.xs[j]);
            assert_eq!(p.state()[spool_base(j) + 1], 0.0);
        }
    }
}
