//! Faults against independent calculations: each plant fault's physics, each sensor
//! fault's reading, and that sensor faults leave the plant's truth alone.

use hydrohil_model::fault::{FaultEvent, PreparedFault, Rail, SENSOR_SIGNALS, sensor};
use hydrohil_model::{FaultKind, FaultSet, FaultSpec, FaultTarget, Inputs, Mode, Plant, PlantParams};

fn spec(kind: FaultKind, signal: Option<&str>, start: f64, value: Option<f64>) -> FaultSpec {
    FaultSpec::new(kind, FaultTarget::resolve(kind, signal).unwrap(), start, value)
}

/// Steps `plant` with the fault set for `n` steps at constant inputs, calling `each`.
fn run(plant: &mut Plant, set: &mut FaultSet, u: [f64; 3], n: usize, mut each: impl FnMut(&Plant)) {
    for _ in 0..n {
        set.update(plant.time(), plant, |_| {});
        plant
            .step(&Inputs {
                u,
                ..Inputs::default()
            })
            .unwrap();
        each(plant);
    }
}

/// Valve `j` fully blocked: spool frozen at centre and no null leakage.
fn blocked(j: &str) -> [FaultSpec; 2] {
    [
        spec(FaultKind::ValveStuck, Some(j), 0.0, Some(0.0)),
        spec(FaultKind::ValveLeak, Some(j), 0.0, Some(0.0)),
    ]
}

#[test]
fn supply_pressure_blocked_vanes_settle_to_half_the_new_supply() {
    // A centred valve is a symmetric bridge: with its ports blocked by a motionless vane
    // each chamber sits where supply→chamber and chamber→tank flows balance, pA = pB =
    // (Ps + Pt)/2, whatever the internal leakage between them.
    let params = PlantParams::default();
    let h = 5e-4;
    let mut plant = Plant::new(&params, h).unwrap();
    let ps = 70e5;
    let mut f = spec(FaultKind::SupplyPressure, None, 0.5, Some(ps));
    f.ramp = 0.5;
    let mut set = FaultSet::scripted(h, &[f], |_| [0.0, 1.0]);
    let mut seen_ramp = false;
    run(&mut plant, &mut set, [0.0; 3], 40_000, |p| {
        let ps_now = p.faults().supply_pressure.unwrap_or(params.supply.pressure);
        if (p.time() - 0.75).abs() < 0.6 * h {
            // half way through the ramp (the step just taken used the value of its start)
            let want = params.supply.pressure + (ps - params.supply.pressure) * (0.75 - h - 0.5) / 0.5;
            assert!((ps_now - want).abs() < 1.0, "ramp: {ps_now} want {want}");
            seen_ramp = true;
        }
    });
    assert!(seen_ramp);
    let x = plant.state();
    let want = 0.5 * (ps + params.supply.tank_pressure);
    for (name, i) in [("p1a", 2), ("p1b", 3), ("p2a", 6), ("p2b", 7)] {
        assert!((x[i] - want).abs() < 1e-3 * want, "{name} = {} want {want}", x[i]);
    }
    // the fault ending brings the old supply back
    let mut set2 = FaultSet::scripted(
        h,
        &[spec(FaultKind::SupplyPressure, None, 0.0, Some(ps)).until(0.1)],
        |_| [0.0, 1.0],
    );
    let mut p2 = Plant::new(&params, h).unwrap();
    run(&mut p2, &mut set2, [0.0; 3], 400, |_| {});
    assert_eq!(p2.faults().supply_pressure, None);
}

#[test]
fn internal_leak_decays_the_pressure_difference_with_the_conductance_time_constant() {
    // Vane 1 held on its left stop by pB > pA, valve 1 blocked: only the cross-port leak
    // g·m moves fluid, d(pA − pB)/dt = −βe·g·m·(1/VA + 1/VB)·(pA − pB).
    let mut params = PlantParams::default();
    params.initial.theta1 = Some(0.0);
    let ps = params.supply.pressure;
    params.initial.pressures = Some([5e6, 8e6, ps / 2.0, ps / 2.0, 5e6, 7e6]);
    let h = 2e-4;
    let m = 5.0;
    let mut plant = Plant::new(&params, h).unwrap();
    let mut faults = blocked("valve1").to_vec();
    faults.push(spec(FaultKind::InternalLeak, Some("theta1"), 0.0, Some(m)));
    let mut set = FaultSet::scripted(h, &faults, |_| [0.0, 1.0]);
    let v = params.vane1;
    let (va, vb) = v.volumes(0.0);
    let tau = 1.0 / (params.fluid.bulk_modulus * v.leakage * m * (1.0 / va + 1.0 / vb));
    let dp0 = 5e6 - 8e6;
    let n = (2.0 * tau / h).round() as usize;
    let mut worst: f64 = 0.0;
    run(&mut plant, &mut set, [0.3, 0.0, 0.0], n, |p| {
        assert_eq!(p.modes()[0], Mode::StopLeft);
        let x = p.state();
        let want = dp0 * (-p.time() / tau).exp();
        worst = worst.max(((x[2] - x[3]) - want).abs() / dp0.abs());
    });
    assert!(worst < 1e-6, "worst relative deviation {worst} (tau {tau} s)");
    // without the fault the same decay is m times slower
    let mut slow = Plant::new(&params, h).unwrap();
    let mut set = FaultSet::scripted(h, &blocked("valve1"), |_| [0.0, 1.0]);
    run(&mut slow, &mut set, [0.3, 0.0, 0.0], n, |_| {});
    let x = slow.state();
    let want = dp0 * (-(n as f64 * h) / (tau * m)).exp();
    assert!(((x[2] - x[3]) - want).abs() < 1e-6 * dp0.abs());
}

#[test]
fn external_leak_passes_its_flow_at_100_bar() {
    let params = PlantParams::default();
    let plant = Plant::new(&params, 5e-4).unwrap();
    let mut x = *plant.state();
    let pt = params.supply.tank_pressure;
    x[10] = pt + 100e5; // p3a
    x[11] = pt + 20e5; // p3b
    let q = 2e-5;
    let mut faulty = plant.clone();
    let mut set = FaultSet::scripted(
        5e-4,
        &[spec(FaultKind::ExternalLeak, Some("p3a"), 0.0, Some(q))],
        |_| [0.0, 1.0],
    );
    set.update(0.0, &mut faulty, |_| {});
    let inp = Inputs::default();
    let modes = [Mode::Normal; 3];
    let d0 = plant.derivative(&x, &inp, modes);
    let d1 = faulty.derivative(&x, &inp, modes);
    let (va, _) = params.cylinder.volumes(x[8]);
    let flow = -(d1[10] - d0[10]) * va / params.fluid.bulk_modulus;
    assert!((flow - q).abs() < 1e-9 * q, "flow {flow} want {q}");
    for i in (0..18).filter(|&i| i != 10) {
        assert_eq!(d0[i], d1[i], "state {i} changed");
    }
    // at 25 bar the orifice passes half of it (√(25/100))
    x[10] = pt + 25e5;
    let flow = -(faulty.derivative(&x, &inp, modes)[10] - plant.derivative(&x, &inp, modes)[10]) * va
        / params.fluid.bulk_modulus;
    assert!((flow - q / 2.0).abs() < 1e-3 * q, "flow {flow} at 25 bar");
}

/// Period of the blocked cylinder's oscillation, by zero crossings of vp.
fn blocked_cylinder_period(beta_factor: f64) -> f64 {
    let mut params = PlantParams::default();
    params.cylinder.viscous_friction = 0.0;
    params.cylinder.leakage = 0.0;
    let h = 1e-5;
    let mut plant = Plant::new(&params, h).unwrap();
    let mut x = *plant.state();
    x[9] = 1e-4; // a small push
    plant.set_state(x, plant.modes());
    let mut faults = blocked("valve3").to_vec();
    faults.push(spec(FaultKind::BulkModulus, None, 0.0, Some(beta_factor)));
    let mut set = FaultSet::scripted(h, &faults, |_| [0.0, 1.0]);
    let mut crossings = Vec::new();
    let mut last = x[9];
    run(&mut plant, &mut set, [0.0; 3], 100_000, |p| {
        let v = p.state()[9];
        if last > 0.0 && v <= 0.0 {
            crossings.push(p.time() - h * v / (v - last));
        }
        last = v;
    });
    assert!(crossings.len() > 5, "{} crossings", crossings.len());
    (crossings.last().unwrap() - crossings[0]) / (crossings.len() - 1) as f64
}

#[test]
fn bulk_modulus_scales_the_blocked_natural_frequency_with_its_square_root() {
    let t1 = blocked_cylinder_period(1.0);
    for m in [0.25, 0.1] {
        let tm = blocked_cylinder_period(m);
        let ratio = t1 / tm; // = ωm/ω1
        assert!(
            (ratio - f64::sqrt(m)).abs() < 2e-3 * f64::sqrt(m),
            "factor {m}: ratio {ratio}"
        );
    }
}

#[test]
fn valve_stuck_keeps_the_spool_while_u_changes() {
    for spool in [true, false] {
        let mut params = PlantParams::default();
        params.valve.spool.enabled = spool;
        let h = 5e-4;
        let mut plant = Plant::new(&params, h).unwrap();
        let faults = [
            spec(FaultKind::ValveStuck, Some("valve1"), 0.1, None),
            spec(FaultKind::ValveStuck, Some("valve2"), 0.0, Some(0.4)).until(0.3),
        ];
        let mut set = FaultSet::scripted(h, &faults, |_| [0.0, 1.0]);
        let mut frozen = f64::NAN;
        for k in 0..1000 {
            let t = plant.time();
            set.update(t, &mut plant, |_| {});
            if (t - 0.1).abs() < 0.5 * h {
                frozen = plant.state()[12];
            }
            let u = (7.0 * t).sin();
            let o = plant
                .step(&Inputs {
                    u: [u, u, u],
                    ..Inputs::default()
                })
                .unwrap();
            let t_end = o.t;
            if t >= 0.1 {
                assert_eq!(o.xs[0], frozen, "spool {spool} k {k}");
            }
            if t_end <= 0.3 {
                assert_eq!(o.xs[1], 0.4);
            }
        }
        assert!(
            frozen.abs() > 0.1,
            "the spool had moved before it stuck: {frozen}"
        );
        // valve 2 freed at 0.3 s follows u again, valve 3 never stuck
        let o = plant.outputs();
        assert!((o.xs[1] - o.xs[2]).abs() < 1e-12);
    }
}

#[test]
fn valve_leak_multiplies_the_null_leakage() {
    // Centred spool, port A at supply and port B at tank, actuator still and sealed:
    // the only flows are the null-leakage paths A→tank and supply→B.
    let mut params = PlantParams::default();
    params.vane1.leakage = 0.0;
    let plant = Plant::new(&params, 5e-4).unwrap();
    let mut x = *plant.state();
    x[2] = params.supply.pressure;
    x[3] = params.supply.tank_pressure;
    x[1] = 0.0;
    let m = 3.5;
    let mut faulty = plant.clone();
    let mut set = FaultSet::scripted(
        5e-4,
        &[spec(FaultKind::ValveLeak, Some("valve1"), 0.0, Some(m))],
        |_| [0.0, 1.0],
    );
    set.update(0.0, &mut faulty, |_| {});
    let modes = [Mode::Normal; 3];
    let d0 = plant.derivative(&x, &Inputs::default(), modes);
    let d1 = faulty.derivative(&x, &Inputs::default(), modes);
    for i in [2, 3] {
        assert!(d0[i].abs() > 1.0);
        assert!(
            (d1[i] / d0[i] - m).abs() < 1e-9,
            "state {i}: {} vs {}",
            d1[i],
            d0[i]
        );
    }
}

#[test]
fn load_step_adds_an_external_load() {
    let params = PlantParams::default();
    let plant = Plant::new(&params, 5e-4).unwrap();
    let mut faulty = plant.clone();
    let mut set = FaultSet::scripted(
        5e-4,
        &[spec(FaultKind::LoadStep, Some("xp"), 0.0, Some(500.0))],
        |_| [0.0, 1.0],
    );
    set.update(0.0, &mut faulty, |_| {});
    let x = *plant.state();
    let modes = [Mode::Normal; 3];
    let d0 = plant.derivative(&x, &Inputs::default(), modes);
    let d1 = faulty.derivative(&x, &Inputs::default(), modes);
    let with_input = plant.derivative(
        &x,
        &Inputs {
            f_ext: 500.0,
            ..Inputs::default()
        },
        modes,
    );
    assert_eq!(d1, with_input);
    assert!((d1[9] - d0[9] - 500.0 / params.cylinder.mass).abs() < 1e-9);
}

fn outputs_at(t: f64, k: f64) -> hydrohil_model::Outputs {
    let mut o = hydrohil_model::Outputs {
        t,
        ..Default::default()
    };
    o.pos = [1.0 + k, 2.0 + k, 0.1 + 1e-3 * k];
    o.vel = [0.5, -0.5, 0.01];
    o.pa = [7e6 + k, 6e6, 5e6];
    o.pb = [7e6 + 3.0 * k, 6e6 - k, 5e6];
    o
}

#[test]
fn sensor_faults_read_as_specified() {
    let h = 1e-3;
    let theta1 = Some("theta1");
    let mut dropout_hi = spec(FaultKind::SensorDropout, Some("xp"), 0.0, None);
    dropout_hi.rail = Rail::High;
    let faults = [
        spec(FaultKind::SensorOffset, theta1, 0.0, Some(0.25)),
        spec(FaultKind::SensorGain, Some("theta2"), 0.0, Some(1.5)),
        spec(FaultKind::SensorStuck, Some("p1a"), 0.0105, None),
        spec(FaultKind::SensorStuck, Some("p2b"), 0.0, Some(1e6)),
        spec(FaultKind::SensorDrift, Some("omega1"), 0.005, Some(2.0)),
        spec(FaultKind::SensorDropout, Some("p3a"), 0.0, None),
        dropout_hi,
        spec(FaultKind::SensorDelay, Some("p1b"), 0.0, Some(0.007)),
    ];
    let ranges = |t: FaultTarget| match t.name() {
        "xp" => [0.0, 0.2],
        _ => [0.0, 2e7],
    };
    let mut set = FaultSet::scripted(h, &faults, ranges);
    let mut plant = Plant::new(&PlantParams::default(), h).unwrap();
    let mut stuck_at = f64::NAN;
    for k in 0..50 {
        let t = k as f64 * h;
        set.update(t, &mut plant, |_| {});
        let truth = outputs_at(t, k as f64);
        let s = set.sense(&truth);
        assert_eq!(s.pos[0], truth.pos[0] + 0.25);
        assert_eq!(s.pos[1], truth.pos[1] * 1.5);
        if k < 11 {
            assert_eq!(s.pa[0], truth.pa[0]);
        } else {
            if k == 11 {
                stuck_at = truth.pa[0];
            }
            assert_eq!(s.pa[0], stuck_at);
        }
        assert_eq!(s.pb[1], 1e6);
        let drift = if k >= 5 { 2.0 * (t - 0.005) } else { 0.0 };
        assert!((s.vel[0] - (truth.vel[0] + drift)).abs() < 1e-12);
        assert_eq!(s.pa[2], 1e7);
        assert_eq!(s.pos[2], 0.2);
        // the reading of 7 steps ago; before that, the first reading
        let ago = outputs_at(t, (k as f64 - 7.0).max(0.0));
        assert_eq!(s.pb[0], ago.pb[0], "k {k}");
        // untouched signals
        assert_eq!(s.vel[1], truth.vel[1]);
        assert_eq!(s.pa[1], truth.pa[1]);
    }
}

#[test]
fn sensor_noise_is_gaussian_seeded_and_repeatable() {
    let h = 1e-3;
    let sigma = 0.02;
    let mut f = spec(FaultKind::SensorNoise, Some("theta1"), 0.0, Some(sigma));
    f.seed = 42;
    let draw = |f: FaultSpec| {
        let mut set = FaultSet::scripted(h, &[f], |_| [0.0, 1.0]);
        let mut plant = Plant::new(&PlantParams::default(), h).unwrap();
        let mut v = Vec::new();
        for k in 0..20_000 {
            set.update(k as f64 * h, &mut plant, |_| {});
            let truth = outputs_at(k as f64 * h, 0.0);
            v.push(set.sense(&truth).pos[0] - truth.pos[0]);
        }
        v
    };
    let a = draw(f);
    assert_eq!(a, draw(f));
    let mut g = f;
    g.seed = 43;
    assert_ne!(a, draw(g));
    let n = a.len() as f64;
    let mean = a.iter().sum::<f64>() / n;
    let sd = (a.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    // sampling error of the mean σ/√n ≈ 1.4e-4, of the s.d. σ/√(2n) ≈ 1e-4 (5σ bounds)
    assert!(mean.abs() < 5.0 * sigma / n.sqrt(), "mean {mean}");
    assert!((sd - sigma).abs() < 5.0 * sigma / (2.0 * n).sqrt(), "sd {sd}");
}

#[test]
fn sensor_faults_leave_the_plant_alone_and_events_are_reported() {
    let h = 5e-4;
    let faults: Vec<FaultSpec> = SENSOR_SIGNALS
        .iter()
        .map(|s| spec(FaultKind::SensorOffset, Some(s), 0.01, Some(1.0)).until(0.02))
        .collect();
    let mut a = Plant::new(&PlantParams::default(), h).unwrap();
    let mut b = a.clone();
    let mut set = FaultSet::scripted(h, &faults, |_| [0.0, 1.0]);
    let mut events: Vec<FaultEvent> = Vec::new();
    for _ in 0..100 {
        set.update(a.time(), &mut a, |e| events.push(e));
        let s = set.sense(a.outputs());
        for i in 0..SENSOR_SIGNALS.len() {
            let d = sensor(&s, i) - sensor(a.outputs(), i);
            let on = a.time() >= 0.01 - 1e-12 && a.time() < 0.02 - 1e-12;
            let want = if on { 1.0 } else { 0.0 };
            assert!(
                (d - want).abs() < 1e-6,
                "{} at {}: {d}",
                SENSOR_SIGNALS[i],
                a.time()
            );
        }
        let inp = Inputs {
            u: [0.5, -0.5, 0.2],
            ..Inputs::default()
        };
        a.step(&inp).unwrap();
        b.step(&inp).unwrap();
    }
    assert_eq!(a.state(), b.state());
    assert_eq!(events.len(), 2 * SENSOR_SIGNALS.len());
    assert!(events[..15].iter().all(|e| e.on && (e.t - 0.01).abs() < 1e-12));
    assert!(events[15..].iter().all(|e| !e.on && (e.t - 0.02).abs() < 1e-12));
    assert_eq!(events[0].label.to_string(), "sensor_offset:theta1");
}

#[test]
fn faults_are_inserted_and_removed_by_id() {
    let h = 5e-4;
    let mut plant = Plant::new(&PlantParams::default(), h).unwrap();
    let mut set = FaultSet::new(h);
    let f = spec(FaultKind::BulkModulus, None, 0.0, Some(0.5));
    set.insert(PreparedFault::new(7, f, h, [0.0, 1.0])).unwrap();
    assert!(set.insert(PreparedFault::new(7, f, h, [0.0, 1.0])).is_err());
    set.update(0.0, &mut plant, |_| {});
    assert_eq!(plant.faults().bulk_modulus, 0.5);
    assert_eq!(set.remove(7).unwrap().id(), 7);
    set.update(h, &mut plant, |_| {});
    assert_eq!(plant.faults().bulk_modulus, 1.0);
    assert!(set.remove(7).is_none());
}

#[test]
fn command_link_delays_and_loses_frames() {
    use hydrohil_model::fault::CommandLink;
    let h = 1e-3;
    let mut plant = Plant::new(&PlantParams::default(), h).unwrap();
    // 5 ms delay from 10 ms on
    let mut set = FaultSet::scripted(h, &[spec(FaultKind::LinkDelay, None, 0.010, Some(0.005))], |_| {
        [0.0, 1.0]
    });
    let mut link = CommandLink::new(h, 0.005, [0.0; 3]);
    for k in 0..40 {
        set.update(k as f64 * h, &mut plant, |_| {});
        let got = link.pass(&mut set, [k as f64; 3]);
        // frames sent from 10 ms on arrive 5 ms late: the plant holds frame 9 meanwhile
        let want = match k {
            0..10 => k as f64,
            10..15 => 9.0,
            _ => (k - 5) as f64,
        };
        assert_eq!(got[0], want, "k {k}");
    }
    // every frame lost: the last command before the loss is held
    let mut f = spec(FaultKind::FrameLoss, None, 0.010, Some(1.0));
    f.seed = 3;
    let mut set = FaultSet::scripted(h, &[f], |_| [0.0, 1.0]);
    let mut link = CommandLink::new(h, 0.0, [0.0; 3]);
    for k in 0..40 {
        set.update(k as f64 * h, &mut plant, |_| {});
        let got = link.pass(&mut set, [k as f64; 3]);
        assert_eq!(got[0], if k < 10 { k as f64 } else { 9.0 });
    }
    assert_eq!(link.lost(), 30);
    // probability 0.3: about 30 % lost, the same frames for the same seed
    let mut losses = |seed: u64| {
        let mut f = spec(FaultKind::FrameLoss, None, 0.0, Some(0.3));
        f.seed = seed;
        let mut set = FaultSet::scripted(h, &[f], |_| [0.0, 1.0]);
        let mut link = CommandLink::new(h, 0.0, [0.0; 3]);
        let mut lost = Vec::new();
        for k in 0..10_000 {
            set.update(k as f64 * h, &mut plant, |_| {});
            let before = link.lost();
            link.pass(&mut set, [k as f64; 3]);
            lost.push(link.lost() > before);
        }
        lost
    };
    let a = losses(1);
    assert_eq!(a, losses(1));
    let frac = a.iter().filter(|&&l| l).count() as f64 / a.len() as f64;
    // binomial: σ = √(0.3·0.7/10⁴) ≈ 0.0046
    assert!((frac - 0.3).abs() < 0.025, "lost fraction {frac}");
}

#[test]
fn update_between_switch_times_skips_nothing_that_switches() {
    // `update` skips its pass over the faults until the next start or end; a jump back in
    // time, an insert or a removal must still be seen at once.
    let params = PlantParams::default();
    let h = 5e-4;
    let mut plant = Plant::new(&params, h).unwrap();
    let load = |start: f64| spec(FaultKind::LoadStep, Some("xp"), start, Some(7.0)).until(start + 1.0);
    let mut set = FaultSet::scripted(h, &[load(1.0)], |_| [0.0, 1.0]);
    let active = |set: &FaultSet| set.iter().filter(|f| f.2).count();
    set.update(0.5, &mut plant, |_| {});
    assert_eq!(active(&set), 0);
    set.update(1.0, &mut plant, |_| {});
    assert_eq!((active(&set), plant.faults().load[2]), (1, 7.0));
    set.update(1.5, &mut plant, |_| {});
    assert_eq!(active(&set), 1);
    set.update(2.0, &mut plant, |_| {});
    assert_eq!(
        (active(&set), plant.faults().load[2]),
        (0, 0.0),
        "switched off at its end"
    );
    set.update(1.2, &mut plant, |_| {});
    assert_eq!(active(&set), 1, "a jump back in time is seen");
    set.insert(PreparedFault::new(9, load(1.1), h, [0.0, 1.0]))
        .unwrap();
    set.update(1.2, &mut plant, |_| {});
    assert_eq!(
        (active(&set), plant.faults().load[2]),
        (2, 14.0),
        "an insert is seen"
    );
    set.remove(1).unwrap();
    set.update(1.2, &mut plant, |_| {});
    assert_eq!(plant.faults().load[2], 7.0, "a removal is seen");
}

#[test]
fn three_stuck_spools_act_as_the_algebraic_valve_at_the_stuck_positions() {
    // With every spool frozen the sections are the same in all four RK4 stages (computed
    // once per step); they must be those of the frozen positions, not of the commands: the
    // run equals the algebraic valve commanded to those positions, bit for bit.
    let h = 5e-4;
    let stuck = [0.3, -0.6, 0.45];
    let mut on = Plant::new(&PlantParams::default(), h).unwrap();
    let specs: Vec<FaultSpec> = ["valve1", "valve2", "valve3"]
        .iter()
        .zip(stuck)
        .map(|(v, x)| spec(FaultKind::ValveStuck, Some(v), 0.0, Some(x)))
        .collect();
    let mut set = FaultSet::scripted(h, &specs, |_| [0.0, 1.0]);
    let mut params = PlantParams::default();
    params.valve.spool.enabled = false;
    let mut off = Plant::new(&params, h).unwrap();
    for k in 0..4000 {
        set.update(on.time(), &mut on, |_| {});
        let t = k as f64 * h;
        on.step(&Inputs {
            u: [(3.0 * t).sin(), -1.0, 0.2],
            ..Inputs::default()
        })
        .unwrap();
        off.step(&Inputs {
            u: stuck,
            ..Inputs::default()
        })
        .unwrap();
        assert_eq!(on.state(), off.state(), "step {k}");
    }
    assert!(
        on.modes().iter().any(|m| *m != Mode::Normal),
        "the run reaches a stop"
    );
}
