//! Mutation-testing kills for `batch.rs` (docs/mutants.md): what `tests/batch.rs` does not
//! reach — a fault set driving a batch lane through [`hydrohil_model::BatchLane`],
//! `PlantBatch::is_empty`, a lane whose only non-finite state is infinite, and the
//! non-finite check both engines share (`first_non_finite`: an even number of non-finite
//! states, none of the states exactly 0, or none finite).

use hydrohil_model::{
    FaultKind, FaultSet, FaultSpec, FaultTarget, Inputs, Mode, NumericalFault, Plant, PlantBatch, PlantParams,
};

/// Lane `i`'s plant: its own supply pressure (so that a supply ramp has a lane-specific
/// start) and its own valve speed.
fn plant(i: usize) -> Plant {
    let mut p = PlantParams::default();
    p.supply.pressure *= 1.0 - 0.05 * i as f64;
    p.arm.m2 *= 1.0 + 0.1 * i as f64;
    Plant::new(&p, 5e-4).unwrap()
}

/// Smooth commands that keep every spool moving, away from 0 and from ±1.
fn input(i: usize, t: f64) -> Inputs {
    let w = 7.0 + i as f64;
    Inputs {
        u: [
            0.6 * (w * t).sin(),
            0.5 * (w * t + 1.0).cos(),
            -0.4 * (1.3 * w * t).sin(),
        ],
        ..Inputs::default()
    }
}

#[test]
fn a_fault_set_drives_a_batch_lane_exactly_as_it_drives_the_scalar_plant() {
    // A `supply_pressure` ramp starts from the plant's own supply pressure (each lane has
    // another), and a `valve_stuck` without a value freezes the spool where it is when the
    // fault switches on (each lane's spool is elsewhere): through `PlantBatch::lane` the
    // batch lane must get the same plant faults, and so the same bits, as its scalar plant
    // driven by its own fault set.
    let h = 5e-4;
    let mut ramp = FaultSpec::new(FaultKind::SupplyPressure, FaultTarget::None, 0.05, Some(90e5));
    ramp.ramp = 0.1;
    let specs = [
        ramp,
        FaultSpec::new(FaultKind::ValveStuck, FaultTarget::Valve(1), 0.08, None),
        FaultSpec::new(FaultKind::ValveStuck, FaultTarget::Valve(2), 0.11, None).until(0.2),
    ];
    let mut plants: Vec<Plant> = (0..4).map(plant).collect();
    let mut b = PlantBatch::<4>::new(&plants);
    let mut sets_p: Vec<FaultSet> = (0..4)
        .map(|_| FaultSet::scripted(h, &specs, |_| [0.0, 1.0]))
        .collect();
    let mut sets_b: Vec<FaultSet> = (0..4)
        .map(|_| FaultSet::scripted(h, &specs, |_| [0.0, 1.0]))
        .collect();
    let mut stuck_seen = [None; 4];
    for k in 0..600u64 {
        for i in 0..4 {
            sets_p[i].update(plants[i].time(), &mut plants[i], |_| {});
            let t = b.time(i);
            sets_b[i].update(t, &mut b.lane(i), |_| {});
            assert_eq!(
                b.faults(i),
                plants[i].faults(),
                "lane {i} step {k}: the plant faults"
            );
        }
        let inputs: [Inputs; 4] = core::array::from_fn(|i| input(i, b.time(i)));
        b.step(&inputs);
        for i in 0..4 {
            plants[i].step(&inputs[i]).unwrap();
            let (xb, xp) = (b.state(i), *plants[i].state());
            assert!(
                xb.iter().zip(&xp).all(|(p, q)| p.to_bits() == q.to_bits()),
                "lane {i} step {k}: {xb:?} vs {xp:?}"
            );
            if let Some(s) = b.faults(i).valve_stuck[1] {
                stuck_seen[i] = Some(s);
            }
        }
    }
    // the cases are what the comment says: each lane ramped from its own pressure to the
    // fault's, and each lane's spool 2 froze at a position of its own, inside the stroke
    let params: Vec<f64> = (0..4).map(|i| plant(i).params().supply.pressure).collect();
    for i in 0..4 {
        assert_eq!(b.faults(i).supply_pressure, Some(90e5));
        assert!(params[i] != 90e5 && (i == 0 || params[i] != params[i - 1]));
        let s = stuck_seen[i].expect("valve 2 stuck");
        assert!(s.abs() > 0.01 && s.abs() < 0.99, "lane {i}: stuck at {s}");
        assert!((0..i).all(|j| stuck_seen[j] != Some(s)));
    }
}

#[test]
fn axes_that_reach_their_stops_in_the_same_step_all_enter_them() {
    // Each axis that ends a step at or beyond a limit enters that stop, whatever the other
    // axes do in the same step: lanes with both vanes reaching their left stops together,
    // vane 1 the right and vane 2 the left one, all three axes the left ones, and vane 2
    // alone. Positions 1e-6 inside the stroke moving out at 1 rad/s (0.1 m/s) are beyond
    // it after one step of 0.5 ms.
    let (s1, s2, s3) = {
        let p = PlantParams::default();
        (p.vane1.stroke, p.vane2.stroke, p.cylinder.stroke)
    };
    let cases: [[Option<bool>; 3]; 4] = [
        // per axis: Some(false) towards the left stop, Some(true) the right one, None free
        [Some(false), Some(false), None],
        [Some(true), Some(false), None],
        [Some(false), Some(false), Some(false)],
        [None, Some(false), None],
    ];
    let mut plants: Vec<Plant> = (0..4).map(plant).collect();
    for (i, case) in cases.iter().enumerate() {
        let mut x = *plants[i].state();
        for (a, (stroke, v)) in [(s1, 1.0), (s2, 1.0), (s3, 0.1)].into_iter().enumerate() {
            match case[a] {
                Some(false) => (x[4 * a], x[4 * a + 1]) = (1e-6, -v),
                Some(true) => (x[4 * a], x[4 * a + 1]) = (stroke - 1e-6, v),
                None => {}
            }
        }
        plants[i].set_state(x, [Mode::Normal; 3]);
    }
    let mut b = PlantBatch::<4>::new(&plants);
    let inputs = [Inputs::default(); 4];
    b.step(&inputs);
    for (i, case) in cases.iter().enumerate() {
        plants[i].step(&inputs[i]).unwrap();
        let want: [Mode; 3] = case.map(|d| match d {
            Some(false) => Mode::StopLeft,
            Some(true) => Mode::StopRight,
            None => Mode::Normal,
        });
        assert_eq!(plants[i].modes(), want, "lane {i}: the scalar plant");
        assert_eq!(b.modes(i), want, "lane {i}");
        assert_eq!(
            b.state(i).map(f64::to_bits),
            plants[i].state().map(f64::to_bits),
            "lane {i}"
        );
    }
}

#[test]
fn a_frozen_lane_keeps_its_stop_whatever_force_its_inputs_put_on_it() {
    // A lane frozen by a numerical fault is no longer advanced: neither its state nor its
    // end-stop modes change. Lane 0 starts with a NaN chamber pressure of vane 1 (only the
    // arm's states become NaN in the step) and its piston held in the left stop by a load
    // pushing into it; after the fault the load pulls the piston out of the stop with
    // 10⁵ N, which on a live lane ends the stop at the next exit test (as on lane 1).
    let mut plants: Vec<Plant> = (0..2).map(plant).collect();
    for (i, p) in plants.iter_mut().enumerate() {
        let mut x = *p.state();
        (x[8], x[9]) = (0.0, 0.0);
        if i == 0 {
            x[2] = f64::NAN;
        }
        p.set_state(x, [Mode::Normal, Mode::Normal, Mode::StopLeft]);
    }
    let mut b = PlantBatch::<2>::new(&plants);
    let push = |f_ext| Inputs {
        f_ext,
        ..Inputs::default()
    };
    b.step(&[push(-1e5); 2]);
    let fault = b.fault(0).expect("lane 0 faults");
    assert_eq!(
        (b.fault(1), b.modes(0), b.modes(1)),
        (None, plants[0].modes(), plants[1].modes())
    );
    let frozen = b.state(0).map(f64::to_bits);
    for _ in 0..3 {
        b.step(&[push(1e5); 2]);
        assert_eq!(b.fault(0), Some(fault));
        assert_eq!(
            b.modes(0),
            [Mode::Normal, Mode::Normal, Mode::StopLeft],
            "the frozen lane's modes"
        );
        assert_eq!(b.state(0).map(f64::to_bits), frozen);
    }
    assert_eq!(b.modes(1)[2], Mode::Normal, "the live lane has left its stop");
}

#[test]
fn a_batch_is_never_empty() {
    // `PlantBatch::new` takes 1 to N plants: a batch always has at least one
    let one = PlantBatch::<4>::new(&[plant(0)]);
    assert!(!one.is_empty() && one.len() == 1);
    let full = PlantBatch::<2>::new(&[plant(0), plant(1)]);
    assert!(!full.is_empty() && full.len() == 2);
}

#[test]
fn a_lane_whose_one_non_finite_state_is_an_infinite_held_angle_faults_as_its_scalar_plant() {
    // The batch looks for a non-finite lane with the packed sum Σ 0·x over the states
    // (0·x is 0 for finite x and NaN for ±∞ and NaN), and only then state by state. A NaN
    // state is not the only case it must see: an axis held in a stop does not integrate
    // its position, so an infinite angle (or piston position) set there stays infinite
    // through the step and nothing else becomes non-finite. Such a lane must fault at that
    // state exactly as its scalar plant does, and the other lane must not.
    use Mode::{StopLeft, StopRight};
    let h = 5e-4;
    for (s, stop) in [
        (0, StopLeft),
        (0, StopRight),
        (4, StopLeft),
        (4, StopRight),
        (8, StopRight),
    ] {
        for v in [f64::INFINITY, f64::NEG_INFINITY] {
            let mut p = plant(0);
            let mut x = *p.state();
            x[s] = v;
            p.set_state(x, [stop; 3]);
            let mut b = PlantBatch::<2>::new(&[p.clone(), plant(1)]);
            let inp = [input(0, 0.0), input(1, 0.0)];
            let scalar = p.step(&inp[0]).err();
            b.step(&inp);
            let what = format!("state {s} = {v} held in {stop:?}");
            assert_eq!(scalar, Some(NumericalFault { state: s, t: h }), "{what}");
            assert_eq!((b.fault(0), b.fault(1)), (scalar, None), "{what}");
            // the case the packed check exists for: one state infinite, none NaN
            let after = b.state(0);
            assert_eq!(after.iter().filter(|v| !v.is_finite()).count(), 1, "{what}");
            assert_eq!(after[s], v, "{what}");
        }
    }
}

#[test]
fn two_infinite_held_angles_fault_at_the_first_of_them() {
    // `first_non_finite` (shared by the scalar step and the batch) first ORs one flag per
    // state over the whole vector, without an early exit, then looks for the position. An
    // even number of non-finite states must still be seen (an XOR of the flags would not):
    // both joint angles infinite, both held in a stop, stay the only two non-finite states.
    let h = 5e-4;
    for v in [f64::INFINITY, f64::NEG_INFINITY] {
        let mut p = plant(0);
        let mut x = *p.state();
        x[0] = v;
        x[4] = v;
        p.set_state(x, [Mode::StopLeft, Mode::StopLeft, Mode::Normal]);
        let mut b = PlantBatch::<2>::new(&[p.clone(), plant(1)]);
        let inp = [input(0, 0.0), input(1, 0.0)];
        let scalar = p.step(&inp[0]).err();
        b.step(&inp);
        assert_eq!(scalar, Some(NumericalFault { state: 0, t: h }), "{v}");
        assert_eq!((b.fault(0), b.fault(1)), (scalar, None), "{v}");
        let after = b.state(0);
        assert_eq!(after.iter().filter(|v| !v.is_finite()).count(), 2, "{v}");
    }
}

#[test]
fn a_nan_pressure_in_free_motion_faults_when_no_state_is_zero() {
    // The per-state flag is "all exponent bits set": a state that is exactly +0 must not
    // stand in for it. In free motion with every spool moving no state is 0, so a NaN
    // chamber pressure must be found by the flag itself — at the first state it reaches.
    let h = 5e-4;
    let mut p = plant(0);
    for k in 0..400 {
        p.step(&input(0, k as f64 * h)).unwrap();
    }
    let mut x = *p.state();
    assert!(x.iter().all(|&v| v != 0.0), "a state is exactly 0: {x:?}");
    assert!(p.modes().iter().all(|&m| m == Mode::Normal));
    x[2] = f64::NAN;
    p.set_state(x, p.modes());
    let t = 401.0 * h;
    let first = {
        let mut q = p.clone();
        let _ = q.step(&input(0, 400.0 * h));
        q.state()
            .iter()
            .position(|v| !v.is_finite())
            .expect("the NaN spreads")
    };
    let mut b = PlantBatch::<1>::new(&[p.clone()]);
    let inp = input(0, 400.0 * h);
    assert_eq!(p.step(&inp).err(), Some(NumericalFault { state: first, t }));
    b.step(&[inp]);
    assert_eq!(b.fault(0), Some(NumericalFault { state: first, t }));
}

#[test]
fn a_state_non_finite_everywhere_faults_at_its_first_state() {
    // The flag of a state is "all exponent bits set"; a flag that were raised by the finite
    // states instead would still send the search after any mix, but would miss a state
    // vector with no finite entry at all.
    let mut p = plant(0);
    p.set_state([f64::NAN; 18], [Mode::Normal; 3]);
    let mut b = PlantBatch::<2>::new(&[p.clone(), plant(1)]);
    let inp = [input(0, 0.0), input(1, 0.0)];
    assert_eq!(p.step(&inp[0]).err(), Some(NumericalFault { state: 0, t: 5e-4 }));
    assert!(p.state().iter().all(|v| v.is_nan()), "{:?}", p.state());
    b.step(&inp);
    assert_eq!(
        (b.fault(0), b.fault(1)),
        (Some(NumericalFault { state: 0, t: 5e-4 }), None)
    );
}
