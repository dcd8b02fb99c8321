//! The valve's functions at the edges the plant tests do not reach: the slope of the
//! regularised root away from zero, and `PseudoSections::check` at each of its limits.

use hydrohil_model::valve::{orifice_root, orifice_root_slope};
use hydrohil_model::{PseudoSections, ValveDataSheet};

#[test]
fn orifice_root_slope_is_the_derivative_of_the_root_everywhere() {
    let tr2 = 1e8;
    for dp in [-1e7_f64, -3e5, -1e4, -10.0, 0.0, 2.0, 5e3, 1e4, 4e5, 1.4e7] {
        let e = 1e-6 * dp.abs().max(1.0);
        let num = (orifice_root(dp + e, tr2) - orifice_root(dp - e, tr2)) / (2.0 * e);
        let slope = orifice_root_slope(dp, tr2);
        assert!(
            (num - slope).abs() <= 1e-6 * slope.abs(),
            "Δp = {dp}: {slope} vs {num}"
        );
        assert!(slope > 0.0);
    }
}

fn valve() -> PseudoSections {
    ValveDataSheet::default().fit().unwrap()
}

#[test]
fn check_names_the_first_non_finite_coefficient() {
    let mut k = valve();
    k.k4 = f64::NAN;
    assert_eq!(k.check().unwrap_err(), "k4 = NaN is not a finite number");
    let mut k = valve();
    k.k1 = f64::INFINITY;
    k.k5 = f64::NAN;
    assert_eq!(k.check().unwrap_err(), "k1 = inf is not a finite number");
}

#[test]
fn check_refuses_a_root_that_is_not_real_everywhere_including_its_limits() {
    for (k3, k5) in [(0.0, 1.0), (1.0, 0.0), (-1.0, 1.0), (1.0, -1.0)] {
        let mut k = valve();
        k.k3 *= k3;
        k.k5 *= k5;
        let e = k.check().unwrap_err();
        assert!(e.starts_with("k3 = ") && e.contains("must both be > 0"), "{e}");
    }
    // k4² = 4·k3·k5 exactly: the root's argument touches 0 — refused; just inside: fine
    let base = valve();
    let mut k = base;
    k.k3 = 1.0;
    k.k5 = 4.0;
    k.k4 = 4.0;
    k.k1 = 0.0;
    k.k2 = 10.0;
    assert!(
        k.check()
            .unwrap_err()
            .starts_with("k4² = 1.6e1 must be < 4·k3·k5 = 1.6e1")
    );
    k.k4 = 3.999;
    assert!(k.check().is_ok(), "{:?}", k.check());
}

#[test]
fn check_finds_a_non_positive_section_anywhere_on_the_spool_range() {
    // Ap(x) = 2x + k2 + sqrt(x² + 1), increasing on [−1, 1]: Ap(−1) = k2 − 2 + √2 < 0 and
    // Ap(−0.95) = k2 − 0.5207 > 0 for k2 = 0.55: only the closed end fails.
    let k = PseudoSections {
        k1: 2.0,
        k2: 0.55,
        k3: 1.0,
        k4: 0.0,
        k5: 1.0,
    };
    assert!(k.ap(-1.0) < 0.0 && k.ap(-0.95) > 0.0);
    let e = k.check().unwrap_err();
    assert!(e.starts_with("Ap(-1.0000) = "), "{e}");
    assert!(e.ends_with("must be > 0 on the whole spool range [-1, 1]"), "{e}");
    // mirrored: only the end x > 0.95 fails, and the first failing sample is reported
    let k = PseudoSections { k1: -2.0, ..k };
    let e = k.check().unwrap_err();
    let x: f64 = e["Ap(".len()..e.find(')').unwrap()].parse().unwrap();
    assert!(
        x > 0.95 && x <= 1.0 && k.ap(x) <= 0.0 && k.ap(x - 1e-3) > 0.0,
        "{e}"
    );
    // a zero section counts as non-positive: Ap(x) = 3x + 1 + sqrt(x² + 3), Ap(−1) = 0 exactly
    let k = PseudoSections {
        k1: 3.0,
        k2: 1.0,
        k3: 1.0,
        k4: 0.0,
        k5: 3.0,
    };
    assert_eq!(k.ap(-1.0), 0.0);
    assert!(
        k.check().unwrap_err().starts_with("Ap(-1.0000) = 0e0"),
        "{:?}",
        k.check()
    );
    // and a positive one passes
    assert!(PseudoSections { k2: 1.01, ..k }.check().is_ok());
}

#[test]
fn spool_acceleration_obeys_its_limits_exactly_at_their_edges() {
    use hydrohil_model::spool::Spool;
    let s = Spool::new(&hydrohil_model::PlantParams::default().valve.spool);
    let wn = 2.0 * std::f64::consts::PI * 80.0;
    assert!((s.wn2 - wn * wn).abs() < 1e-9 && (s.two_zeta_wn - 1.4 * wn).abs() < 1e-9);
    assert_eq!((s.lv, s.la), (200.0, 1e5));
    // inside the limits: the linear second order
    let a = s.acceleration(0.001, 0.0, 0.01);
    assert!((a - (s.wn2 * 0.001 - s.two_zeta_wn * 0.01)).abs() < 1e-9, "{a}");
    // a large error saturates at exactly ±La
    assert_eq!(s.acceleration(1.0, -1.0 + 1e-9, 0.0), s.la);
    assert_eq!(s.acceleration(-1.0, 1.0 - 1e-9, 0.0), -s.la);
    // at the velocity limit: no further acceleration, deceleration allowed
    assert_eq!(s.acceleration(1.0, 0.0, s.lv), 0.0);
    assert_eq!(s.acceleration(-1.0, 0.0, -s.lv), 0.0);
    assert!(s.acceleration(-1.0, 0.0, s.lv) < 0.0);
    assert!(s.acceleration(1.0, 0.0, -s.lv) > 0.0);
    // at a stroke end: no outward acceleration even while moving inward (the damping
    // term pushes out), inward allowed
    assert_eq!(s.acceleration(1.0, 1.0, -10.0), 0.0);
    assert_eq!(s.acceleration(-1.0, -1.0, 10.0), 0.0);
    assert!(s.acceleration(0.0, 1.0, 0.0) < 0.0);
    assert!(s.acceleration(0.0, -1.0, 0.0) > 0.0);
    // the clamp after a step
    for (xs, vs, want) in [
        (0.5, 250.0, (0.5, 200.0)),
        (0.5, -250.0, (0.5, -200.0)),
        (1.01, 100.0, (1.0, 0.0)),
        (-1.01, -100.0, (-1.0, 0.0)),
        (1.0, 50.0, (1.0, 50.0)),
        (-0.3, 120.0, (-0.3, 120.0)),
    ] {
        let (mut x, mut v) = (xs, vs);
        s.clamp(&mut x, &mut v);
        assert_eq!((x, v), want, "clamp({xs}, {vs})");
    }
}
