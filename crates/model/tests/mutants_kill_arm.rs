//! The outputs a plant publishes when it is built (or reset) are those of its initial
//! state: the accelerations are the state derivative's velocity rates there, which for a
//! torque on joint 1 at a bent elbow depend on the arm's inertia at `q2 = θ2 − θ2_offset`.
//! (Kills `Arm::offset` → 0, 1, −1: the reset then evaluates the inertia at the wrong
//! elbow angle.)

use hydrohil_model::{Inputs, Plant, PlantParams};

#[test]
fn the_outputs_at_reset_are_the_derivative_of_the_initial_state() {
    let mut p = PlantParams::default();
    let ps = p.supply.pressure;
    // a torque on vane 1 (pA − pB = 0.4·Ps), none on vane 2, the elbow bent by 0.7 rad,
    // the cylinder in its own force balance
    let offset = p.arm.theta2_offset;
    p.initial.theta2 = Some(offset + 0.7);
    let cyl = p.cylinder;
    let p3b = ps / 2.0;
    let p3a = (p3b * cyl.area_b - cyl.mass * cyl.gravity) / cyl.area_a;
    p.initial.pressures = Some([0.7 * ps, 0.3 * ps, ps / 2.0, ps / 2.0, p3a, p3b]);
    let mut plant = Plant::new(&p, 1e-4).unwrap();
    for when in ["built", "reset"] {
        let d = plant.derivative(plant.state(), &Inputs::default(), plant.modes());
        let acc = plant.outputs().acc;
        let want = [d[1], d[5], d[9]];
        for k in 0..3 {
            assert!(
                (acc[k] - want[k]).abs() <= 1e-9 * want[k].abs().max(1.0),
                "{when}: acc[{k}] = {} but the derivative says {}",
                acc[k],
                want[k]
            );
        }
        // the premise: joint 1 accelerates, and joint 2 through the coupling J12
        assert!(want[0].abs() > 1.0 && want[1].abs() > 1.0, "{want:?}");
        plant.reset();
    }
}

#[test]
fn sin_cos_near_zero_is_the_sine_and_cosine_of_the_offset_to_two_ulps() {
    // From q0 = 0 (s0 = 0, c0 = 1) the result is (sin δ, 1 − (1 − cos δ)) of the series
    // itself, so the sine is seen to its own relative precision: the series (truncated
    // below 1e-19 relative) must give sin δ to two ulps of it, cos δ to two ulps of 1,
    // over the whole range |δ| ≤ 0.02 where the series is used.
    use hydrohil_model::arm::sin_cos_near;
    for i in -2000..=2000 {
        let d = 0.02 * f64::from(i) / 2000.0;
        let (s, c) = sin_cos_near(d, 0.0, 0.0, 1.0);
        let (ws, wc) = d.sin_cos();
        assert!(
            (s - ws).abs() <= 2.0 * f64::EPSILON * ws.abs(),
            "δ = {d}: sin {s} vs {ws}"
        );
        assert!((c - wc).abs() <= 2.0 * f64::EPSILON, "δ = {d}: cos {c} vs {wc}");
    }
}
