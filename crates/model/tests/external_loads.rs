//! External loads enter the equations of motion as MODEL.md writes them: `τ_ext,i` adds
//! to the joint torques of section 3, `F_ext` to the piston force of section 5.

use hydrohil_model::{Inputs, Mode, Plant, PlantParams};

#[test]
fn external_torques_and_force_accelerate_the_axes_by_the_inverse_inertia() {
    // At the initial state the arm is at rest with equal vane pressures and the piston
    // is in balance, so the accelerations are those of the external loads alone:
    // θ'' = J⁻¹·τ_ext (h = 0 at rest) and xp'' = F_ext/M.
    let params = PlantParams::default();
    let p = Plant::new(&params, 5e-4).unwrap();
    let a = &params.arm;
    let q2 = p.state()[4] - a.theta2_offset;
    let b = a.m2 * a.l1 * a.lc2;
    let d = a.m2 * a.lc2 * a.lc2 + a.i2;
    let j11 = a.m1 * a.lc1 * a.lc1 + a.i1 + a.m2 * (a.l1 * a.l1 + a.lc2 * a.lc2) + a.i2 + 2.0 * b * q2.cos();
    let j12 = d + b * q2.cos();
    let det = j11 * d - j12 * j12;
    let x = *p.state();
    let modes = [Mode::Normal; 3];
    let zero = p.derivative(&x, &Inputs::default(), modes);
    for (tau, f) in [
        ([30.0, 0.0], 0.0),
        ([0.0, -12.0], 0.0),
        ([5.0, 7.0], 40.0),
        ([0.0, 0.0], -150.0),
    ] {
        let dx = p.derivative(
            &x,
            &Inputs {
                tau_ext: tau,
                f_ext: f,
                ..Inputs::default()
            },
            modes,
        );
        let a1 = (d * tau[0] - j12 * tau[1]) / det;
        let a2 = (-j12 * tau[0] + j11 * tau[1]) / det;
        let ap = f / params.cylinder.mass;
        for (got, base, expect, name) in [
            (dx[1], zero[1], a1, "α1"),
            (dx[5], zero[5], a2, "α2"),
            (dx[9], zero[9], ap, "ap"),
        ] {
            assert!(
                (got - base - expect).abs() <= 1e-9 * expect.abs().max(1e-6),
                "τ = {tau:?}, F = {f}: {name} {} vs {expect}",
                got - base
            );
        }
    }
    // and the step takes them as inputs like u: over one step of 0.5 ms, short against
    // the piston's hydraulic period (~10 ms), the piston gains about F/M·h
    let h = 5e-4;
    let mut p = Plant::new(&params, h).unwrap();
    let o = *p
        .step(&Inputs {
            f_ext: -150.0,
            ..Inputs::default()
        })
        .unwrap();
    let dv = -150.0 / params.cylinder.mass * h;
    assert!((o.vel[2] - dv).abs() < 0.2 * dv.abs(), "{} vs {dv}", o.vel[2]);
}
