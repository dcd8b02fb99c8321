//! Parameter validation at the edges the main tests (`tests/params.rs`) leave open: each
//! term of the inertia condition on its own, a negative centre-of-mass distance refused
//! once, the full-turn bound of a vane's stroke, and
//! bounds that come from other (possibly infinite) parameters.

use hydrohil_model::PlantParams;

fn with(f: impl FnOnce(&mut PlantParams)) -> Vec<String> {
    let mut p = PlantParams::default();
    f(&mut p);
    match p.validate() {
        Ok(()) => vec![],
        Err(v) => v.into_iter().map(|v| v.to_string()).collect(),
    }
}

#[test]
fn each_term_of_the_inertia_condition_is_enough_on_its_own() {
    // link 2: J22 = m2·lc2² + i2 > 0 — the own inertia alone suffices
    assert!(with(|p| p.arm.lc2 = 0.0).is_empty());
    assert!(with(|p| p.arm.i2 = 0.0).is_empty());
    // link 1: m1·lc1² + i1 + i2 > 0 — i1 alone (with i2 = 0 and lc1 = 0) suffices
    assert!(
        with(|p| {
            p.arm.lc1 = 0.0;
            p.arm.i2 = 0.0;
        })
        .is_empty()
    );
    // and m1·lc1² alone
    assert!(
        with(|p| {
            p.arm.i1 = 0.0;
            p.arm.i2 = 0.0;
        })
        .is_empty()
    );
    // all of link 1's terms zero, link 2 still positive through lc2: refused once, as i2
    let v = with(|p| {
        p.arm.lc1 = 0.0;
        p.arm.i1 = 0.0;
        p.arm.i2 = 0.0;
    });
    assert_eq!(v.len(), 1, "{v:?}");
    assert!(
        v[0].starts_with("arm.i2 = 0: the arm's inertia matrix must be positive definite"),
        "{v:?}"
    );
}

#[test]
fn a_vane_may_turn_almost_a_full_turn() {
    let two_pi = 2.0 * core::f64::consts::PI;
    // 6 rad < 2π: allowed (and the initial angle and offset default inside it)
    assert!(with(|p| p.vane1.stroke = 6.0).is_empty());
    assert!(with(|p| p.vane1.stroke = two_pi * (1.0 - 1e-15)).is_empty());
    let v = with(|p| p.vane1.stroke = two_pi);
    assert_eq!(v.len(), 1, "{v:?}");
    assert!(
        v[0].starts_with(
            "vane1.stroke = 6.283185307179586: must be a finite number in (0, 6.283185307179586) rad"
        ),
        "{v:?}"
    );
}

#[test]
fn bounds_taken_from_infinite_parameters_still_refuse_infinite_values() {
    // vane2.stroke = ∞ is refused itself; the offset checked against it must still be finite
    let v = with(|p| {
        p.vane2.stroke = f64::INFINITY;
        p.arm.theta2_offset = f64::INFINITY;
    });
    assert_eq!(
        v,
        [
            "vane2.stroke = inf: must be a finite number in (0, 6.283185307179586) rad",
            "arm.theta2_offset = inf: must be a finite number in [0, ∞] rad (within vane2.stroke)",
        ]
    );
    // a cavitation floor of −∞ is printed as such in the bound of the initial pressures
    let v = with(|p| {
        p.fluid.min_pressure = f64::NEG_INFINITY;
        p.initial.pressures = Some([f64::NEG_INFINITY; 6]);
    });
    assert_eq!(
        v[0], "fluid.min_pressure = -inf: must be a finite number in [-1.01325e5, 0] Pa gauge",
        "{v:?}"
    );
    assert_eq!(v.len(), 7, "{v:?}");
    assert_eq!(
        v[1],
        "initial.pressures[0] = -inf: must be a finite number in [-∞, 1e9] Pa (at or above fluid.min_pressure)"
    );
}

// The inertia condition of `PlantParams::validate` (`m2·lc2² + i2 > 0` and
// `m1·lc1² + i1 + i2 > 0`, the diagonal of the arm's inertia matrix at its smallest)
// is a statement about squares: a negative centre-of-mass distance is refused under
// its own key only, never also as a singular inertia matrix — with `lc` squared the
// diagonal stays positive. (Kills `m2·lc2·lc2` → `m2·lc2 + lc2` and `m1·lc1·lc1` →
// `m1·lc1 + lc1`, which only differ from the squares for a negative `lc`.)
#[test]
fn a_negative_centre_of_mass_distance_is_refused_once_under_its_own_key() {
    // link 2: m2·lc2² + i2 = 33·1 + 1.7 > 0 — the inertia matrix is fine, lc2 alone is out
    // of its range [0, 10] m
    assert_eq!(
        with(|p| p.arm.lc2 = -1.0),
        ["arm.lc2 = -1: must be a finite number in [0, 10] m"]
    );
    // link 1: m1·lc1² + i1 + i2 = 7·1 + 0.675 + 1.7 > 0
    assert_eq!(
        with(|p| p.arm.lc1 = -1.0),
        ["arm.lc1 = -1: must be a finite number in [0, 10] m"]
    );
}
