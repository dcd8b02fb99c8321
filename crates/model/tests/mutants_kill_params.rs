//! The inertia condition of `PlantParams::validate` (`m2·lc2² + i2 > 0` and
//! `m1·lc1² + i1 + i2 > 0`, the diagonal of the arm's inertia matrix at its smallest)
//! is a statement about squares: a negative centre-of-mass distance is refused under
//! its own key only, never also as a singular inertia matrix — with `lc` squared the
//! diagonal stays positive. (Kills `m2·lc2·lc2` → `m2·lc2 + lc2` and `m1·lc1·lc1` →
//! `m1·lc1 + lc1`, which only differ from the squares for a negative `lc`.)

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
