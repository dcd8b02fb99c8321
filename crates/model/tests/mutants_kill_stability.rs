//! `largest_stable_step_for` at the exact edges of its contract: the largest RK4 step on
//! the ray of an eigenvalue λ reaches RK4's stability boundary `|R(h·λ)| = 1` (to the
//! 1e-12 tolerance the march uses, from above, never short of it); a mode counts as
//! oscillating up to and including a real part of exactly 1e-9·|λ|; a mode of infinite
//! modulus allows no step at all, the limit of the `c/|λ|` law. And `largest_stable_step`'s
//! grid: its stroke ends lie inside the stroke, mirror-image plants get the same step, and
//! a half-open spool on the side the cylinder's asymmetry picks can set the step.

use hydrohil_model::rk4::stability_factor;
use hydrohil_model::stability::largest_stable_step_for;
use hydrohil_model::{Plant, PlantParams, PseudoSections, largest_stable_step};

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

#[test]
fn a_half_open_spool_can_set_the_step_and_the_grid_samples_it_on_either_side() {
    // RK4's stability boundary is nearest the origin for a partly damped mode, not on
    // either axis: |z| ≈ 2.62 at 120–125° against 2√2 on the imaginary axis and 2.785 on
    // the real one. A hydraulic mode whose damping, set by the valve's conductance, puts it
    // near that angle at a spool position between closed and open therefore sets the step
    // there. Here: the cylinder at full extension with a 10 mm³ dead volume in chamber B
    // (ω² ≈ βe·A2²/(VB·M), |λ| ≈ 1.55e5 1/s), a small valve, a nearly laminar orifice
    // (Δp_tr = 5 bar) and a soft fluid. The mode is at 115° at xs = −0.5 with chamber A
    // at tank and B at supply. The cylinder is not mirror-symmetric (A2 = A1/2), so the
    // +0.5 points do not stand in for the −0.5 ones: without xs = −0.5 the grid's
    // smallest step is 0.5 % larger (at xs = 0.5, pA = pB = Pt; the point with the same
    // conductances, xs = 0.5 with the pressures swapped, differs in the sign of the flows,
    // which enter the Jacobian through ∂ṗ/∂x = −βe·Q·(dV/dx)/V², and allows no less).
    let with_bulk = |bulk: f64| {
        let mut p = PlantParams::default();
        let k = p.valve.sections().unwrap();
        let s = 0.3;
        p.valve.datasheet = None;
        p.valve.pseudo_sections = Some(PseudoSections {
            k1: k.k1 * s,
            k2: k.k2 * s,
            k3: k.k3 * s * s,
            k4: k.k4 * s * s,
            k5: k.k5 * s * s,
        });
        p.valve.transition_pressure = 5e5;
        p.fluid.bulk_modulus = bulk;
        let cy = &mut p.cylinder;
        cy.mass = 0.1;
        cy.area_b = 0.5 * cy.area_a;
        cy.dead_volume_a = 1e-5;
        cy.dead_volume_b = 1e-8;
        cy.viscous_friction = 200.0;
        let plant = Plant::new(&p, 1e-6).unwrap();
        (largest_stable_step(&plant).unwrap(), p)
    };
    let (est, p) = with_bulk(1.5e8);
    assert!(
        est.at.ends_with("xp = 0.2000, xs = -0.5, pA = Pt, pB = Ps"),
        "{est}"
    );
    let (re, im) = est.eigenvalue;
    let (modulus, angle) = (re.hypot(im), im.atan2(re).to_degrees());
    let cy = p.cylinder;
    let omega = (p.fluid.bulk_modulus * cy.area_b * cy.area_b / (cy.dead_volume_b * cy.mass)).sqrt();
    assert!(
        (modulus / omega - 1.0).abs() < 0.05,
        "|λ| = {modulus:e}, ω = {omega:e}"
    );
    assert!((110.0..120.0).contains(&angle), "{angle}°");
    // the step is the boundary's radius on that ray, below both axes' limits
    let radius = est.largest_step * modulus;
    assert!(radius < 2.7, "{radius}");
    assert_eq!(radius, largest_stable_step_for(re, im) * modulus);
    // not a rounding accident: a slightly stiffer or softer fluid moves the mode smoothly
    for bulk in [1.5e8 * (1.0 - 1e-3), 1.5e8 * (1.0 + 1e-3)] {
        let (near, _) = with_bulk(bulk);
        assert!(near.at.ends_with("xs = -0.5, pA = Pt, pB = Ps"), "{near}");
        assert!(
            (near.largest_step / est.largest_step - 1.0).abs() < 1e-3,
            "{near}"
        );
    }
}
