//! Physics of the valve, the vanes and the cylinder checked directly, written against the
//! mutants cargo-mutants left alive in `valve.rs`, `vane.rs`, `cylinder.rs` and `stability.rs` (see
//! docs/mutants.md). Every expectation comes from the physics (invariance, conservation,
//! analytic solutions), not from the code's output.

use hydrohil_model::rk4::rk4_step;
use hydrohil_model::valve::orifice_root_slope;
use hydrohil_model::{Plant, PlantParams, PseudoSections, Valve, ValveDataSheet, largest_stable_step};

/// Asserts `|a − b| ≤ tol·scale` with a message naming what is compared.
fn close(what: &str, a: f64, b: f64, tol: f64, scale: f64) {
    assert!(
        (a - b).abs() <= tol * scale,
        "{what}: {a} vs {b} (tolerance {tol} × {scale})"
    );
}

/// Pseudo-sections whose root is a perfect square, exact in binary:
/// `k3 = 1, k4 = 2, k5 = 1` gives `sqrt((x + 1)²) = |x + 1|`, so `Ap(x) = ½x + ¼ + |x + 1|`.
/// (`check` refuses it — `k4² = 4·k3·k5` — but `ap`/`an`/`ap_slope` are plain formulas.)
const SQUARE: PseudoSections = PseudoSections {
    k1: 0.5,
    k2: 0.25,
    k3: 1.0,
    k4: 2.0,
    k5: 1.0,
};

/// An asymmetric, valid valve: every coefficient non-zero, `k4² < 4·k3·k5`, `Ap > 0`.
const SKEWED: PseudoSections = PseudoSections {
    k1: 0.2e-7,
    k2: 0.1e-7,
    k3: 1.0e-16,
    k4: 0.3e-16,
    k5: 0.5e-16,
};

#[test]
fn ap_is_the_line_plus_the_root_for_a_perfect_square_root() {
    for x in [-1.0, -0.5, 0.0, 0.25, 0.5, 1.0, 3.0] {
        let exact = 0.5 * x + 0.25 + (x + 1.0_f64).abs();
        assert_eq!(SQUARE.ap(x), exact, "Ap({x})");
        assert_eq!(
            SQUARE.an(x),
            0.5 * -x + 0.25 + (1.0 - x).abs(),
            "An({x}) = Ap(−x)"
        );
    }
}

#[test]
fn ap_slope_is_the_derivative_of_ap_on_the_whole_spool_range() {
    assert!(SKEWED.check().is_ok(), "{:?}", SKEWED.check());
    for s in [SKEWED, ValveDataSheet::default().fit().unwrap()] {
        for i in -10..=10 {
            let x = 0.1 * i as f64;
            let e = 1e-6;
            // central difference: error ~ e²·Ap'''/6, far below 1e-7 relative here
            let num = (s.ap(x + e) - s.ap(x - e)) / (2.0 * e);
            let slope = s.ap_slope(x);
            close(
                &format!("Ap'({x}) of {s:?}"),
                slope,
                num,
                1e-7,
                num.abs().max(s.k1.abs()),
            );
        }
    }
    // the perfect square on its smooth side x > −1: Ap' = ½ + 1, exactly
    for x in [-0.5, 0.0, 0.5, 1.0] {
        assert_eq!(SQUARE.ap_slope(x), 1.5, "Ap'({x})");
    }
}

fn flows(v: &Valve, xs: f64, p: [f64; 4]) -> [f64; 4] {
    let f = v.flows(xs, p[0], p[1], p[2], p[3]);
    [f.qa, f.qb, f.qs, f.qt]
}

#[test]
fn valve_flows_depend_only_on_pressure_differences() {
    // Shifting every pressure (supply, tank, both chambers) by the same amount changes no
    // pressure drop, so no flow: the tank need not be at 0 bar.
    let v = Valve {
        sections: ValveDataSheet::default().fit().unwrap(),
        transition_pressure: 1e4,
    };
    for xs in [-0.7, -0.05, 0.0, 0.3, 1.0] {
        for (pa, pb) in [(2e6, 9e6), (12e6, 1e5), (7e6, 7e6), (15e6, 16e6)] {
            let at_zero = flows(&v, xs, [14e6, 0.0, pa, pb]);
            let c = 3e5;
            let shifted = flows(&v, xs, [14e6 + c, c, pa + c, pb + c]);
            let scale = at_zero.iter().fold(0.0_f64, |m, q| m.max(q.abs()));
            for k in 0..4 {
                close(
                    &format!("flow {k} at xs {xs}, pA {pa}, pB {pb}"),
                    shifted[k],
                    at_zero[k],
                    1e-9,
                    scale,
                );
            }
        }
    }
}

#[test]
fn what_the_supply_gives_less_what_the_tank_takes_is_what_the_chambers_receive() {
    // Volume balance of the valve body: qs − qt = qa + qb, and with a tank above 0 bar.
    let v = Valve {
        sections: SKEWED,
        transition_pressure: 1e4,
    };
    for xs in [-1.0, -0.4, 0.0, 0.2, 0.9] {
        for p in [
            [14e6, 2e5, 3e6, 8e6],
            [21e6, 1e6, 20e6, 1.5e6],
            [14e6, 5e5, 14.5e6, 4e5],
        ] {
            let [qa, qb, qs, qt] = flows(&v, xs, p);
            let scale = qs.abs() + qt.abs();
            close(
                &format!("qs − qt at xs {xs}, {p:?}"),
                qs - qt,
                qa + qb,
                1e-12,
                scale,
            );
        }
    }
}

#[test]
fn each_port_flow_is_the_turbulent_orifice_law_of_its_two_edges() {
    // With a vanishing transition pressure the regularised root is the plain root:
    // Q = A·√Δp. A chamber at supply pressure only drains to tank through An (A) or
    // Ap (B); a chamber at tank pressure only fills from supply through Ap (A) or An (B).
    let v = Valve {
        sections: SKEWED,
        transition_pressure: 1e-6,
    };
    let (ps, pt): (f64, f64) = (14e6, 4e5);
    let root = (ps - pt).sqrt();
    for xs in [-0.8, 0.0, 0.6] {
        let (ap, an) = (SKEWED.ap(xs), SKEWED.an(xs));
        let [qa, qb, qs, qt] = flows(&v, xs, [ps, pt, ps, pt]);
        close("qa, A at supply", qa, -an * root, 1e-12, an * root);
        close("qb, B at tank", qb, an * root, 1e-12, an * root);
        close("qs: only supply→B is open", qs, an * root, 1e-12, an * root);
        close("qt: only A→tank is open", qt, an * root, 1e-12, an * root);
        let [qa, qb, qs, qt] = flows(&v, xs, [ps, pt, pt, ps]);
        close("qa, A at tank", qa, ap * root, 1e-12, ap * root);
        close("qb, B at supply", qb, -ap * root, 1e-12, ap * root);
        close("qs: only supply→A is open", qs, ap * root, 1e-12, ap * root);
        close("qt: only B→tank is open", qt, ap * root, 1e-12, ap * root);
    }
}

/// `VA·pA'/βe + VB·pB'/βe` [m³/s]: the rate at which the fluid in both chambers is
/// compressed. By volume balance it is the net valve inflow less the rate the actuator
/// sweeps out of both chambers together (`dVA/dt + dVB/dt`).
fn compressed_rate(v: (f64, f64), rates: (f64, f64), beta: f64) -> f64 {
    v.0 * rates.0 / beta + v.1 * rates.1 / beta
}

#[test]
fn a_vane_moves_fluid_from_one_chamber_to_the_other_and_leaks_it_from_high_to_low() {
    let p = PlantParams::default();
    let mut v = p.vane1;
    v.leakage = 3e-12;
    let beta = 1.2e9;
    // both volumes sum to the dead volumes plus the displacement over the stroke
    for theta in [0.0, 0.7, 2.0, v.stroke] {
        let (va, vb) = v.volumes(theta);
        close(
            &format!("VA + VB at θ {theta}"),
            va + vb,
            v.dead_volume_a + v.dead_volume_b + v.displacement * v.stroke,
            1e-12,
            va + vb,
        );
        close(
            &format!("dVA/dθ at θ {theta}"),
            v.volumes(theta + 0.5).0 - va,
            0.5 * v.displacement,
            1e-9,
            va,
        );
    }
    assert_eq!(v.volumes(0.0).0, v.dead_volume_a);
    close(
        "VB at the stroke's end",
        v.volumes(v.stroke).1,
        v.dead_volume_b,
        1e-12,
        v.dead_volume_a,
    );
    for (theta, omega, pa, pb, qa, qb) in [
        (1.0, 0.8, 9e6, 3e6, 2e-5, -1e-5),
        (3.0, -1.5, 2e6, 11e6, -3e-5, 4e-5),
        (2.0, 0.0, 5e6, 5e6, 1e-5, 1e-5),
    ] {
        let vol = v.volumes(theta);
        let r = v.pressure_rates(beta, theta, omega, pa, pb, qa, qb);
        // the vane sweeps D·ω out of B into A: the sum of the volumes does not change
        close(
            "vane: total compression = net inflow",
            compressed_rate(vol, r, beta),
            qa + qb,
            1e-12,
            1e-4,
        );
        // chamber A alone: inflow less growth of A less leakage to B
        let leak = v.leakage * (pa - pb);
        close(
            "vane: chamber A",
            vol.0 * r.0 / beta,
            qa - v.displacement * omega - leak,
            1e-12,
            1e-4,
        );
    }
    // blocked and at rest, the leakage equalises the chambers with the analytic rate
    // Δp' = −βe·g·(1/VA + 1/VB)·Δp
    let theta = 1.3;
    let (va, vb) = v.volumes(theta);
    let rate = beta * v.leakage * (1.0 / va + 1.0 / vb);
    let h = 0.01 / rate;
    let mut x = [8e6, 2e6];
    for _ in 0..100 {
        rk4_step(&mut x, h, |x, d| {
            let r = v.pressure_rates(beta, theta, 0.0, x[0], x[1], 0.0, 0.0);
            *d = [r.0, r.1];
        });
    }
    // after t = 1/rate: Δp = 6e6·e⁻¹; RK4 at h·rate = 0.01 is exact to ~1e-12
    close("vane: leak decay", x[0] - x[1], 6e6 * (-1.0_f64).exp(), 1e-9, 6e6);
    // and the volume-weighted mean pressure stays (VA·ΔpA = −VB·ΔpB)
    close(
        "vane: leak keeps VA·pA + VB·pB",
        va * x[0] + vb * x[1],
        va * 8e6 + vb * 2e6,
        1e-12,
        va * 8e6,
    );
}

#[test]
fn a_vane_torque_is_the_pressure_difference_times_displacement_less_friction() {
    let v = PlantParams::default().vane1;
    let d = v.displacement;
    close(
        "pure pressure torque",
        v.torque(0.0, 9e6, 2e6, 0.0),
        d * 7e6,
        1e-12,
        d * 7e6,
    );
    close(
        "friction opposes ω",
        v.torque(2.0, 5e6, 5e6, 0.0),
        -2.0 * v.viscous_friction,
        1e-12,
        v.viscous_friction,
    );
    close(
        "external torque adds",
        v.torque(0.0, 5e6, 5e6, 13.0),
        13.0,
        1e-12,
        13.0,
    );
}

#[test]
fn a_cylinder_moves_fluid_by_its_two_areas_and_leaks_it_from_high_to_low() {
    let mut c = PlantParams::default().cylinder;
    c.leakage = 2e-12;
    assert!(c.area_a != c.area_b, "the default cylinder is single-rod");
    let beta = 1.1e9;
    for xp in [0.0, 0.05, c.stroke] {
        let (va, vb) = c.volumes(xp);
        // the piston end grows A by A1·xp and shrinks B by A2·xp
        let expect = c.dead_volume_a + c.dead_volume_b + c.area_b * c.stroke + (c.area_a - c.area_b) * xp;
        close(&format!("VA + VB at xp {xp}"), va + vb, expect, 1e-12, expect);
    }
    assert_eq!(c.volumes(0.0).0, c.dead_volume_a);
    close(
        "VB at the stroke's end",
        c.volumes(c.stroke).1,
        c.dead_volume_b,
        1e-12,
        c.dead_volume_a,
    );
    for (xp, vp, pa, pb, qa, qb) in [
        (0.05, 0.2, 9e6, 3e6, 2e-5, -1e-5),
        (0.15, -0.3, 2e6, 11e6, -3e-5, 4e-5),
        (0.1, 0.0, 5e6, 5e6, 1e-5, 1e-5),
    ] {
        let vol = c.volumes(xp);
        let r = c.pressure_rates(beta, xp, vp, pa, pb, qa, qb);
        // the piston grows A by A1·vp and shrinks B by A2·vp
        let swept = (c.area_a - c.area_b) * vp;
        close(
            "cylinder: total compression",
            compressed_rate(vol, r, beta),
            qa + qb - swept,
            1e-12,
            1e-4,
        );
        let leak = c.leakage * (pa - pb);
        close(
            "cylinder: chamber A",
            vol.0 * r.0 / beta,
            qa - c.area_a * vp - leak,
            1e-12,
            1e-4,
        );
    }
    let xp = 0.08;
    let (va, vb) = c.volumes(xp);
    let rate = beta * c.leakage * (1.0 / va + 1.0 / vb);
    let h = 0.01 / rate;
    let mut x = [3e6, 12e6];
    for _ in 0..100 {
        rk4_step(&mut x, h, |x, d| {
            let r = c.pressure_rates(beta, xp, 0.0, x[0], x[1], 0.0, 0.0);
            *d = [r.0, r.1];
        });
    }
    close(
        "cylinder: leak decay",
        x[1] - x[0],
        9e6 * (-1.0_f64).exp(),
        1e-9,
        9e6,
    );
    close(
        "cylinder: leak keeps VA·pA + VB·pB",
        va * x[0] + vb * x[1],
        va * 3e6 + vb * 12e6,
        1e-12,
        vb * 12e6,
    );
}

#[test]
fn a_cylinder_force_is_the_area_weighted_pressures_less_friction_plus_load() {
    let c = PlantParams::default().cylinder;
    let weight = c.mass * c.gravity;
    let f = c.force(0.0, 9e6, 2e6, 0.0);
    close(
        "pressure force",
        f,
        9e6 * c.area_a - 2e6 * c.area_b + weight,
        1e-12,
        9e6 * c.area_a,
    );
    // balanced pressures pA·A1 = pB·A2: only the weight and the external force remain
    let pb = 6e6;
    let pa = pb * c.area_b / c.area_a;
    close(
        "balance",
        c.force(0.0, pa, pb, 40.0),
        weight + 40.0,
        1e-9,
        pb * c.area_b,
    );
    close(
        "friction opposes vp",
        c.force(0.5, pa, pb, 0.0) - c.force(0.0, pa, pb, 0.0),
        -0.5 * c.viscous_friction,
        1e-9,
        pb * c.area_b,
    );
}

#[test]
fn with_a_raised_tank_and_laminar_orifices_the_step_is_set_at_mid_supply() {
    // A chamber at its dead volume VL with pressure p has the stiffness
    // λ(p) = βe/VL·(Ap·f'(Ps − p) + An·f'(p − Pt) + g_lk), f' the slope of the regularised
    // root. f' is concave on |Δp| ≲ Δp_tr, so for a valve with Ap = An (k1 = k4 = 0) and
    // Δp_tr = Ps − Pt the stiffest chamber is the one midway, p = (Ps + Pt)/2:
    // 2·f'(D/2) = 1.70 > f'(0) + f'(D) = 1.63 (in units Δp_tr^-½). With a large valve
    // this chamber mode is the plant's stiffest, so the estimate must be 2.785/λ((Ps + Pt)/2),
    // 4 % below any other sampled pressure (Pt, Ps, or (Ps − Pt)/2, which is Pt here).
    // Each chamber in turn gets the smaller dead volume (the other twice it), so that the
    // sample's pA and its pB each have to be at mid-supply.
    for small_a in [true, false] {
        let mut p = PlantParams::default();
        let ps = p.supply.pressure;
        let pt = ps / 3.0;
        p.supply.tank_pressure = pt;
        p.valve.transition_pressure = ps - pt;
        p.valve.datasheet = None;
        let a = 1.25e-6_f64;
        let k = PseudoSections {
            k1: 0.0,
            k2: 0.0,
            k3: a * a,
            k4: 0.0,
            k5: 1e-14,
        };
        p.valve.pseudo_sections = Some(k);
        let (vl, large) = (1e-4, 2e-4);
        let (va, vb) = if small_a { (vl, large) } else { (large, vl) };
        for v in [&mut p.vane1, &mut p.vane2] {
            (v.dead_volume_a, v.dead_volume_b) = (va, vb);
        }
        (p.cylinder.dead_volume_a, p.cylinder.dead_volume_b) = (va, vb);
        let plant = Plant::new(&p, 5e-4).unwrap();
        let est = largest_stable_step(&plant).unwrap();
        let tr2 = (ps - pt) * (ps - pt);
        // the widest opening sampled is |xs| = 0.999; Ap = An
        let stiffness = |pc: f64| {
            p.fluid.bulk_modulus / vl
                * (k.ap(0.999) * orifice_root_slope(ps - pc, tr2)
                    + k.an(0.999) * orifice_root_slope(pc - pt, tr2)
                    + p.vane1.leakage)
        };
        let mid = 2.785 / stiffness(0.5 * (ps + pt));
        for other in [pt, ps, 0.5 * (ps - pt)] {
            assert!(
                2.785 / stiffness(other) > 1.04 * mid,
                "the mid-supply chamber is the stiffest"
            );
        }
        // the chamber couples to the arm's motion only weakly (ωh ≪ λ): 0.5 %
        assert!(
            (est.largest_step / mid - 1.0).abs() < 5e-3,
            "small A {small_a}: {est} vs {mid:e} s"
        );
        assert!(est.at.contains("pA = pB = (Ps+Pt)/2"), "{est}");
    }
}

#[test]
fn near_a_zero_pressure_drop_an_orifice_conducts_linearly_with_slope_section_over_root_of_transition() {
    // The regularised root makes an orifice laminar for |Δp| ≪ Δp_tr: Q = A·Δp/√Δp_tr.
    // Both chambers a hair below supply: only the supply edges see the small drop δ.
    for (tr, pt) in [(1e4, 0.0), (2.5e5, 3e5)] {
        let v = Valve {
            sections: SKEWED,
            transition_pressure: tr,
        };
        let ps: f64 = 14e6;
        for xs in [-0.6, 0.0, 0.8] {
            let (ap, an) = (SKEWED.ap(xs), SKEWED.an(xs));
            let delta = 1e-3 * tr;
            let f = v.flows(xs, ps, pt, ps - delta, ps - delta);
            // relative error of the linear law: (δ/Δp_tr)²/4 = 2.5e-7
            let expect = (ap + an) * delta / tr.sqrt();
            close(&format!("qs at Δp_tr {tr}, xs {xs}"), f.qs, expect, 3e-7, expect);
        }
    }
}

#[test]
fn rk4_stability_factor_is_the_modulus_of_the_exponential_to_fifth_order_off_the_axes() {
    // R(z) = 1 + z + z²/2 + z³/6 + z⁴/24 is e^z less its tail z⁵/120 + …, so
    // ||R(z)| − e^{Re z}| ≤ |R(z) − e^z| ≤ |z|⁵/120·e^{|z|}; checked off both axes, where
    // the real and imaginary parts of the complex arithmetic mix.
    for (re, im) in [(0.1, 0.2), (-0.3, 0.25), (0.05, -0.4), (-0.2, -0.1), (-0.5, 0.5)] {
        let m = (re * re + im * im as f64).sqrt();
        let bound = m.powi(5) / 120.0 * m.exp();
        let r = hydrohil_model::rk4::stability_factor(re, im);
        assert!(
            (r - f64::exp(re)).abs() <= bound,
            "z = {re}{im:+}i: |R| = {r}, e^Re z = {}",
            f64::exp(re)
        );
        assert_eq!(
            r,
            hydrohil_model::rk4::stability_factor(re, -im),
            "|R(z̄)| = |R(z)|"
        );
    }
}
