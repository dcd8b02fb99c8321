//! The stability estimate against an analytic eigenvalue where the Jacobian is badly scaled.

use hydrohil_model::{Plant, PlantParams, PseudoSections, largest_stable_step};

/// A cylinder with a small dead volume on A, no friction, no leakage, behind a valve so
/// small that it neither damps nor stiffens anything: its hydraulic mode is the undamped
/// `±iω`, `ω² = βe·(A1²/VA + A2²/VB)/M`, largest at the stroke end on the A side, where
/// the grid puts the piston a millionth of the stroke from it. RK4 is stable on the
/// imaginary axis up to |hλ| = 2√2, so the estimate must be 2√2/ω there. The Jacobian's
/// entries span from `A/M ≈ 1e-2` to `βe·A/V ≈ 1e16`.
fn stiff_cylinder(area_b: f64) -> (Plant, f64) {
    let mut p = PlantParams::default();
    let s = 1e-16;
    p.valve.datasheet = None;
    p.valve.pseudo_sections = Some(PseudoSections {
        k1: 0.5 * s,
        k2: 0.0,
        k3: s * s,
        k4: 0.0,
        k5: s * s,
    });
    let c = &mut p.cylinder;
    c.mass = 0.14;
    c.dead_volume_a = 2.9e-7;
    c.dead_volume_b = 1.6e-6;
    c.area_a = 2.2e-3;
    c.area_b = area_b;
    c.viscous_friction = 0.0;
    c.leakage = 0.0;
    let pos = 1e-6 * c.stroke;
    let va = c.dead_volume_a + c.area_a * pos;
    let vb = c.dead_volume_b + c.area_b * (c.stroke - pos);
    let beta = p.fluid.bulk_modulus;
    let w = (beta * (c.area_a * c.area_a / va + c.area_b * c.area_b / vb) / c.mass).sqrt();
    (Plant::new(&p, 1e-7).unwrap(), 2.0 * 2f64.sqrt() / w)
}

#[test]
fn a_badly_scaled_cylinder_mode_is_found_at_its_analytic_frequency() {
    for area_b in [9.5e-4, f64::next_up(9.5e-4), 5e-4] {
        let (plant, want) = stiff_cylinder(area_b);
        let est = largest_stable_step(&plant).unwrap();
        // the valve's damping (βe·Kc/V with Kc ~ 1e-18) and the frequency's dependence on
        // the bisection are far below 1e-6
        assert!(
            (est.largest_step / want - 1.0).abs() < 1e-6,
            "A2 = {area_b:e}: {est} vs 2√2/ω = {want:e}"
        );
        assert!(est.at.contains("xp = 0.0000"), "{est}");
    }
}
