//! `PlantBatch`: every lane equals its scalar `Plant` exactly (the batch runs the same
//! generic arithmetic lane by lane in the same order, so equality is bit for bit, not
//! within a tolerance), through every end stop, with per-lane parameters, inputs, step
//! sizes and plant faults; a diverging lane is reported and frozen without touching the
//! others; partial batches and every lane width.

use hydrohil_model::{BatchIsa, Inputs, Mode, Plant, PlantBatch, PlantFaults, PlantParams};

#[path = "common/lanes.rs"]
mod lanes;
use lanes::assert_lane_is;

/// Full-stroke square waves (the stop tests' open-loop inputs), per lane with its own
/// period, phase and sign pattern, plus external loads.
/// `t` is the plant's time at the step's start.
fn input(lane: usize, t: f64) -> Inputs {
    let period = 6.0 + 0.37 * lane as f64;
    let s = if ((t + 0.3 * lane as f64) / period).fract() < 0.5 {
        1.0
    } else {
        -1.0
    };
    let signs = [
        [1.0, -1.0, 1.0],
        [-1.0, 1.0, 1.0],
        [1.0, 1.0, -1.0],
        [-1.0, -1.0, -1.0],
    ][lane % 4];
    Inputs {
        // over-range commands are clamped by the step
        u: [1.2 * s * signs[0], s * signs[1], s * signs[2]],
        tau_ext: [2.0 * lane as f64, -1.5],
        f_ext: 10.0 * lane as f64 - 20.0,
    }
}

/// Lane `i`'s plant: parameters and faults differ from lane to lane.
fn plant(i: usize) -> Plant {
    let mut p = PlantParams::default();
    p.arm.m2 *= 1.0 + 0.15 * (i % 5) as f64;
    p.supply.pressure *= 1.0 - 0.04 * (i % 3) as f64;
    p.cylinder.mass *= 1.0 + 0.2 * (i % 2) as f64;
    // one lane in four with the algebraic valve
    p.valve.spool.enabled = i % 4 != 2;
    let mut plant = Plant::new(&p, if i % 3 == 1 { 2.5e-4 } else { 5e-4 }).unwrap();
    if i % 4 == 3 {
        plant.set_faults(&PlantFaults {
            internal_leak: [3.0, 1.0, 2.0],
            valve_leak: [1.0, 4.0, 1.0],
            external_leak: [0.0, 1e-6, 0.0, 0.0, 2e-6, 0.0],
            load: [5.0, -3.0, 40.0],
            ..PlantFaults::NONE
        });
    }
    plant
}

/// Steps batches of `N` built from `cases` plants side by side with the scalar plants for
/// `steps` steps; returns, per case, the stop modes seen per axis (bit 0 left, bit 1 right).
fn run_against_scalar<const N: usize>(cases: usize, steps: u64) -> Vec<[u8; 3]> {
    let mut scalar: Vec<Plant> = (0..cases).map(plant).collect();
    let mut seen = vec![[0u8; 3]; cases];
    for first in (0..cases).step_by(N) {
        let lanes = N.min(cases - first);
        let mut b = PlantBatch::<N>::new(&scalar[first..first + lanes]);
        assert_eq!(b.len(), lanes);
        for i in 0..lanes {
            assert_lane_is(&b, i, &scalar[first + i], 0);
        }
        for k in 0..steps {
            let inputs: [Inputs; N] = core::array::from_fn(|i| input(first + i.min(lanes - 1), b.time(i)));
            let faults = *b.step(&inputs);
            for i in 0..lanes {
                let p = &mut scalar[first + i];
                p.step(&inputs[i]).expect("the scalar plant stays finite");
                assert_eq!(faults[i], None);
                assert_lane_is(&b, i, p, k);
                for a in 0..3 {
                    seen[first + i][a] |= match p.modes()[a] {
                        Mode::StopLeft => 1,
                        Mode::StopRight => 2,
                        Mode::Normal => 0,
                    };
                }
            }
        }
    }
    seen
}

#[test]
fn every_lane_equals_its_scalar_plant_bit_for_bit_through_every_end_stop() {
    // 20 s (10 s for the lane with h = 0.25 ms) of full-stroke square waves: both stops
    // of all three axes, in every lane
    let mut seen = run_against_scalar::<4>(4, 40_000);
    // and 16 lanes (AVX-512 kernels where the CPU has them)
    seen.extend(run_against_scalar::<16>(16, 40_000));
    for (i, s) in seen.iter().enumerate() {
        assert_eq!(
            *s,
            [3, 3, 3],
            "lane {i} should reach both stops of every axis (bits: left 1, right 2)"
        );
    }
}

#[test]
fn partial_batches_and_every_lane_width_step_like_the_scalar_plant() {
    // 7 cases: batches of 2 (last one partial), of 8 (one partial batch), of 1
    run_against_scalar::<2>(7, 3000);
    run_against_scalar::<8>(7, 3000);
    run_against_scalar::<1>(3, 2000);
}

#[test]
fn a_diverging_lane_is_reported_and_frozen_and_the_others_stay_equal_to_their_plants() {
    let mut plants: Vec<Plant> = (0..4).map(plant).collect();
    // lane 2: an oil 10⁴ times stiffer than the solver step tolerates (the chamber
    // pressures blow up)
    plants[2].set_faults(&PlantFaults {
        bulk_modulus: 1e4,
        ..PlantFaults::NONE
    });
    let mut b = PlantBatch::<4>::new(&plants);
    let (mut fault, mut frozen) = (None, None);
    for k in 0..3000u64 {
        let inputs: [Inputs; 4] = core::array::from_fn(|i| input(i, b.time(i)));
        let faults = *b.step(&inputs);
        for i in 0..4 {
            let r = if i == 2 && fault.is_some() {
                // the scalar plant's state is untrustworthy after its fault: not stepped
                assert_eq!(faults[2], fault, "the fault stays reported");
                let frozen = frozen.get_or_insert(b.state(2));
                assert_eq!(
                    b.state(2).map(f64::to_bits),
                    frozen.map(f64::to_bits),
                    "a frozen lane's state stays as it was at its fault"
                );
                continue;
            } else {
                plants[i].step(&inputs[i]).map(|_| ())
            };
            match r {
                Ok(()) => {
                    assert_eq!(faults[i], None);
                    assert_lane_is(&b, i, &plants[i], k);
                }
                Err(e) => {
                    assert_eq!(i, 2, "only lane 2 diverges");
                    assert_eq!(faults[i], Some(e), "the batch reports the scalar plant's fault");
                    fault = Some(e);
                }
            }
        }
    }
    let f = fault.expect("lane 2 should diverge");
    assert_eq!(b.fault(2), Some(f));
    assert!(b.time(2) == f.t, "a frozen lane's clock stops at its fault");
    for i in [0, 1, 3] {
        assert_eq!(b.fault(i), None);
    }
    // a lane loaded anew runs again
    b.set_lane(2, &plant(2));
    assert_eq!(b.fault(2), None);
    assert!(b.state(2).iter().all(|v| v.is_finite()));
}

#[test]
fn faults_set_on_a_lane_mid_run_act_as_on_the_scalar_plant_and_the_lane_reads_back() {
    let mut plants: Vec<Plant> = (0..4).map(plant).collect();
    let mut b = PlantBatch::<4>::new(&plants);
    let stuck = PlantFaults {
        valve_stuck: [Some(0.3), None, Some(-0.5)],
        supply_pressure: Some(120e5),
        bulk_modulus: 0.7,
        ..PlantFaults::NONE
    };
    for k in 0..6000u64 {
        if k == 1500 {
            for i in [0, 2] {
                plants[i].set_faults(&stuck);
                b.set_faults(i, &stuck);
            }
        }
        if k == 4000 {
            plants[0].set_faults(&PlantFaults::NONE);
            b.set_faults(0, &PlantFaults::NONE);
        }
        let inputs: [Inputs; 4] = core::array::from_fn(|i| input(i, b.time(i)));
        b.step(&inputs);
        for i in 0..4 {
            plants[i].step(&inputs[i]).unwrap();
            assert_lane_is(&b, i, &plants[i], k);
        }
    }
    assert_eq!(*b.faults(2), stuck);
    assert_eq!(b.outputs(2).xs, [0.3, plants[2].outputs().xs[1], -0.5]);
    // a lane read back into its plant continues as the plant would have
    let mut copy = plant(1);
    b.copy_lane_to(1, &mut copy);
    assert_eq!(
        (copy.state(), copy.modes(), copy.outputs()),
        (plants[1].state(), plants[1].modes(), plants[1].outputs())
    );
    assert_eq!(copy.time(), plants[1].time());
}

#[test]
#[should_panic(expected = "takes 1 to 4 plants, not 5")]
fn a_batch_refuses_more_plants_than_lanes() {
    let plants: Vec<Plant> = (0..5).map(plant).collect();
    PlantBatch::<4>::new(&plants);
}

/// Steps two batches of `N` of the first `N` plants, one with `step`, one with
/// `step_baseline`, and asserts the same bits every step.
fn run_time_choice_against_baseline<const N: usize>(steps: u64) {
    let plants: Vec<Plant> = (0..N).map(plant).collect();
    let (mut a, mut b) = (PlantBatch::<N>::new(&plants), PlantBatch::<N>::new(&plants));
    for k in 0..steps {
        let inputs: [Inputs; N] = core::array::from_fn(|i| input(i, a.time(i)));
        let (fa, fb) = (*a.step(&inputs), *b.step_baseline(&inputs));
        assert_eq!(fa, fb);
        for i in 0..N {
            let (xa, xb) = (a.state(i), b.state(i));
            assert!(
                xa.iter().zip(&xb).all(|(p, q)| p.to_bits() == q.to_bits()),
                "{N} lanes, lane {i} step {k}: {xa:?} vs {xb:?}"
            );
            assert_eq!((a.modes(i), a.outputs(i)), (b.modes(i), b.outputs(i)));
        }
    }
}

#[test]
fn the_run_time_chosen_instructions_compute_the_baseline_codes_bits() {
    // `step` runs AVX2 code where the CPU has it (and, from 8 lanes, AVX-512 kernels where
    // it has AVX-512F); `step_baseline` the SSE2 code: the same operations in the same
    // order, so the same bits, through every end stop (the inputs of the first test above)
    #[cfg(target_arch = "x86_64")]
    {
        if !std::arch::is_x86_feature_detected!("avx2") {
            eprintln!("note: this CPU has no AVX2: step and step_baseline run the same code");
        }
        if !std::arch::is_x86_feature_detected!("avx512f") {
            eprintln!("note: this CPU has no AVX-512F: the 8- and 16-lane batches run AVX2 code");
        }
    }
    run_time_choice_against_baseline::<4>(40_000);
    run_time_choice_against_baseline::<8>(40_000);
    run_time_choice_against_baseline::<16>(40_000);
}

#[test]
fn the_batch_takes_avx512_kernels_from_eight_lanes_where_the_cpu_has_them() {
    // the documented choice (PlantBatch::step): it changes the speed, not the bits (the
    // test above), so it is checked by name
    #[cfg(target_arch = "x86_64")]
    {
        let (avx512, avx2) = (
            std::arch::is_x86_feature_detected!("avx512f"),
            std::arch::is_x86_feature_detected!("avx2"),
        );
        let narrow = if avx2 { BatchIsa::Avx2 } else { BatchIsa::Baseline };
        let wide = if avx512 { BatchIsa::Avx512 } else { narrow };
        assert_eq!(PlantBatch::<1>::instruction_set(), narrow);
        assert_eq!(PlantBatch::<4>::instruction_set(), narrow);
        assert_eq!(PlantBatch::<7>::instruction_set(), narrow);
        assert_eq!(PlantBatch::<8>::instruction_set(), wide);
        assert_eq!(PlantBatch::<16>::instruction_set(), wide);
    }
    #[cfg(not(target_arch = "x86_64"))]
    assert_eq!(PlantBatch::<16>::instruction_set(), BatchIsa::Baseline);
}

/// Sets lanes in stops with nonzero rates on their held axes (a state `set_state` allows,
/// not one the step produces) and steps them beside their scalar plants.
fn held_axes_with_rates<const N: usize>() -> (usize, usize) {
    let mut plants: Vec<Plant> = (0..N).map(plant).collect();
    let modes = [
        [Mode::StopLeft, Mode::StopRight, Mode::StopLeft],
        [Mode::StopRight, Mode::StopLeft, Mode::Normal],
        [Mode::Normal, Mode::Normal, Mode::StopRight],
        [Mode::StopLeft, Mode::Normal, Mode::StopLeft],
    ];
    for (i, p) in plants.iter_mut().enumerate() {
        let m = modes[i % 4];
        let mut x = *p.state();
        let strokes = [
            p.params().vane1.stroke,
            p.params().vane2.stroke,
            p.params().cylinder.stroke,
        ];
        for a in 0..3 {
            match m[a] {
                Mode::StopLeft => x[4 * a] = 0.0,
                Mode::StopRight => x[4 * a] = strokes[a],
                Mode::Normal => {}
            }
            x[4 * a + 1] = [0.3, -0.2, 0.05][a] * (1.0 + 0.1 * i as f64);
        }
        p.set_state(x, m);
    }
    let mut b = PlantBatch::<N>::new(&plants);
    let (mut arm_held, mut piston_held) = (0, 0);
    for k in 0..200u64 {
        let before: Vec<_> = (0..N).map(|i| (b.modes(i), b.state(i))).collect();
        let inputs: [Inputs; N] = core::array::from_fn(|i| input(i, b.time(i)));
        b.step(&inputs);
        for i in 0..N {
            plants[i].step(&inputs[i]).unwrap();
            assert_lane_is(&b, i, &plants[i], k);
            // the step held an axis whose rate was not 0, and the scalar rule zeroed it
            let (m, x) = (b.modes(i), before[i].1);
            let held = |a: usize| before[i].0[a].is_held() && m[a].is_held();
            arm_held += (held(0) && held(1) && x[1] != 0.0) as usize;
            piston_held += (held(2) && x[9] != 0.0) as usize;
        }
    }
    (arm_held, piston_held)
}

#[test]
fn rates_set_on_held_axes_are_zeroed_as_the_scalar_plant_zeroes_them() {
    // a lane that only sits in its stops skips the scalar after-integration rule and zeroes
    // the rates of its held axes itself (`PlantBatch::after_integration`)
    let (arm4, piston4) = held_axes_with_rates::<4>();
    let (arm16, piston16) = held_axes_with_rates::<16>();
    assert!(
        arm4 > 0 && piston4 > 0 && arm16 > 0 && piston16 > 0,
        "{arm4} {piston4} {arm16} {piston16}"
    );
}

#[test]
fn the_lanes_that_skip_the_scalar_rule_follow_their_valves_as_faults_come_and_go() {
    // which lanes skip the scalar after-integration rule changes the speed, not the bits
    // (the tests above), so it is checked by name: lanes 2 and 6 have the algebraic
    // valve, 3 and 7 a valve leak (`plant`)
    let plants: Vec<Plant> = (0..8).map(plant).collect();
    let mut b = PlantBatch::<8>::new(&plants);
    assert_eq!(b.packed_valve_lanes(), 0b0011_0011);
    let stuck = PlantFaults {
        valve_stuck: [None, Some(0.2), None],
        ..PlantFaults::NONE
    };
    b.set_faults(1, &stuck);
    assert_eq!(b.packed_valve_lanes(), 0b0011_0001);
    b.set_faults(1, &PlantFaults::NONE);
    b.set_faults(3, &PlantFaults::NONE);
    assert_eq!(b.packed_valve_lanes(), 0b0011_1011);
    b.set_lane(6, &plant(0));
    assert_eq!(b.packed_valve_lanes(), 0b0111_1011);
    b.set_lane(0, &plant(2));
    assert_eq!(b.packed_valve_lanes(), 0b0111_1010);
}

#[test]
fn the_scalar_step_computes_the_baseline_codes_bits() {
    // `Plant::step` runs AVX2 code where the CPU has it, `step_baseline` the SSE2 code:
    // the same bits through every end stop, in every lane's configuration (algebraic
    // valve, faults, other step sizes)
    for i in 0..4 {
        let (mut a, mut b) = (plant(i), plant(i));
        for k in 0..20_000u64 {
            let inp = input(i, a.time());
            let (oa, ob) = (*a.step(&inp).unwrap(), *b.step_baseline(&inp).unwrap());
            assert_eq!(oa, ob, "plant {i} step {k}");
            assert!(
                a.state()
                    .iter()
                    .zip(b.state())
                    .all(|(p, q)| p.to_bits() == q.to_bits()),
                "plant {i} step {k}"
            );
        }
    }
}
