//! `largest_stable_step_for` at the exact edges of its contract: the largest RK4 step on
//! the ray of an eigenvalue λ reaches RK4's stability boundary `|R(h·λ)| = 1` (to the
//! 1e-12 tolerance the march uses, from above, never short of it); a mode counts as
//! oscillating up to and including a real part of exactly 1e-9·|λ|; a mode of infinite
//! modulus allows no step at all, the limit of the `c/|λ|` law. And `largest_stable_step`'s
//! grid: its stroke ends lie inside the stroke, and mirror-image plants get the same step.

use hydrohil_model::rk4::stability_factor;
use hydrohil_model::stability::largest_stable_step_for;
use hydrohil_model::{Plant, PlantParams, largest_stable_step};

#[test]
fn the_step_reaches_the_stability_boundary_not_short_of_it() {
    // the step is the largest one with |R(z)| ≤ 1 + 1e-12 on the segment: |R(h·λ)| is
    // that bound to the bisection's resolution and the rounding of h·λ (≈ 1e-15), so at
    // least 1 and not above 1 + 2e-12
    for deg in [90.0f64, 100.0, 120.0, 135.0, 150.0, 165.0, 180.0] {
        for mag in [1.0, 3.6e3, 2.2e5] {
            let (re, im) = if deg == 90.0 {
                (0.0, mag)
            } else {
                (mag * deg.to_radians().cos(), mag * deg.to_radians().sin())
            };
            let h = largest_stable_step_for(re, im);
            let r = stability_factor(h * re, h * im);
            assert!(
                (1.0..=1.0 + 2e-12).contains(&r),
                "{deg}°, |λ| = {mag}: |R(h·λ)| − 1 = {:e}",
                r - 1.0
            );
        }
    }
}

#[test]
fn a_real_part_of_exactly_1e_minus_9_of_the_modulus_still_counts_as_oscillating() {
    // re = 1e-9·|λ| exactly in binary: |λ|² = 1e6 + 1e-12 rounds to 1e6, so |λ| = 1000
    // and 1e-9·|λ| is re itself. The bound is inclusive: the imaginary-axis step 2√2/|λ|.
    let im = 1000.0;
    let re = 1e-9 * 1000.0_f64;
    assert_eq!((re * re + im * im).sqrt(), 1000.0, "the premise: |λ| is exact");
    let h = largest_stable_step_for(re, im);
    assert!((h * 1000.0 - 2.0 * 2f64.sqrt()).abs() < 1e-3, "{h}");
    // and just above it, a physical instability: no step bound
    assert_eq!(largest_stable_step_for(re * (1.0 + 1e-15), im), f64::INFINITY);
}

#[test]
fn a_mode_of_infinite_modulus_allows_no_step() {
    // the step is c/|λ| (c = 2.785 on the negative real axis, 2√2 on the imaginary axis):
    // its limit for |λ| → ∞ is 0, also where |λ| overflows from finite parts
    for (re, im) in [
        (f64::NEG_INFINITY, 0.0),
        (0.0, f64::INFINITY),
        (f64::NEG_INFINITY, f64::INFINITY),
        (-1e300, 1e300),
    ] {
        assert_eq!(largest_stable_step_for(re, im), 0.0, "λ = {re} + {im}i");
    }
    // the law itself, up to where |λ|² is still finite
    let h = largest_stable_step_for(-1e150, 0.0);
    assert!((h * 1e150 - 2.785).abs() < 1e-3, "{h:e}");
}

/// The largest stable step of the default plant with `f` applied.
fn step_of(f: impl FnOnce(&mut PlantParams)) -> (f64, PlantParams, Plant) {
    let mut p = PlantParams::default();
    f(&mut p);
    let plant = Plant::new(&p, 1e-4).unwrap();
    (largest_stable_step(&plant).unwrap().largest_step, p, plant)
}

#[test]
fn the_stroke_ends_are_sampled_a_millionth_of_the_stroke_inside_the_stroke() {
    // A chamber whose dead volume (1e-9 m³) is smaller than a millionth of the stroke's
    // swept volume (D·θmax·1e-6 = 1.41e-10 m³ is 14 % of it): its mode
    // λ = βe/V·Ap(1)/√Δp_tr at the sampled end position sets the step, with
    // V = VL + D·θmax·1e-6 — at either end of the stroke (chamber B at θmax, A at 0).
    // A grid point outside the stroke would see a smaller volume and a stiffer chamber.
    for side in ["a", "b"] {
        let vl = 1e-9;
        let (h, p, plant) = step_of(|p| {
            if side == "a" {
                p.vane1.dead_volume_a = vl;
            } else {
                p.vane1.dead_volume_b = vl;
            }
        });
        let v = vl + p.vane1.displacement * p.vane1.stroke * 1e-6;
        let lambda =
            p.fluid.bulk_modulus / v * plant.pseudo_sections().ap(1.0) / p.valve.transition_pressure.sqrt();
        let want = 2.785 / lambda;
        assert!(
            (h / want - 1.0).abs() < 1e-2,
            "chamber {side}: {h:e} s vs {want:e} s at V = {v:e} m³"
        );
    }
}

#[test]
fn mirror_image_plants_have_the_same_largest_stable_step() {
    // Vane 2's chamber A small, or its chamber B: the two plants are mirror images
    // (θ2 → θmax − θ2, so q2 → −q2 and the arm's inertia is unchanged; xs → −xs and
    // pA ↔ pB, An(x) = Ap(−x)), and the grid is symmetric (positions at a millionth inside
    // both ends, spools at ±, pressures in both orders): the estimates must agree to the
    // accuracy of the Jacobian, which is far better than 1e-9 — also in the columns of a
    // chamber at tank pressure 0, where a relative increment would be 0.
    let (ha, _, _) = step_of(|p| p.vane2.dead_volume_a = 1e-5);
    let (hb, _, _) = step_of(|p| p.vane2.dead_volume_b = 1e-5);
    assert!((ha / hb - 1.0).abs() < 1e-9, "{ha:e} vs {hb:e}");
}
