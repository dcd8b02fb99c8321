//! The model reproduces the golden vectors of `shared/golden` (copied into `tests/golden`):
//! states of the default plant under an open-loop valve input, from an independent
//! implementation of MODEL.md, to about 1e-6 rad and 1e-3 bar (the golden README's
//! tolerance: the two implementations differ by floating-point evaluation order only).

use hydrohil_model::{Inputs, Plant, PlantParams};
use std::path::Path;

mod common;
use common::{read, valve_at};

fn check(spool: bool, file: &str) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden");
    let (_, table) = read(&dir.join("valve-input.csv"));
    let (names, expected) = read(&dir.join(file));
    let mut params = PlantParams::default();
    params.valve.spool.enabled = spool;
    let h = 5e-4;
    let mut plant = Plant::new(&params, h).unwrap();
    let col = |n: &str| names.iter().position(|c| c == n).unwrap();
    let mut worst_angle: f64 = 0.0;
    let mut worst_pressure: f64 = 0.0;
    let mut worst_xp: f64 = 0.0;
    for (row_i, row) in expected.iter().enumerate() {
        let target_steps = row_i * 20; // one row every 10 ms
        while (plant.time() / h).round() as usize != target_steps {
            let t = plant.time();
            plant
                .step(&Inputs {
                    u: valve_at(&table, t),
                    ..Inputs::default()
                })
                .unwrap();
        }
        let x = plant.state();
        let m = plant.modes();
        for (i, n) in ["theta1", "theta2"].iter().enumerate() {
            worst_angle = worst_angle.max((x[4 * i] - row[col(n)]).abs());
        }
        worst_xp = worst_xp.max((x[8] - row[col("xp")]).abs());
        for (k, n) in ["p1a", "p1b", "p2a", "p2b", "p3a", "p3b"].iter().enumerate() {
            let idx = 4 * (k / 2) + 2 + k % 2;
            worst_pressure = worst_pressure.max((x[idx] - row[col(n)]).abs());
        }
        for (a, n) in ["mode1", "mode2", "mode3"].iter().enumerate() {
            let want = row[col(n)];
            assert_eq!(m[a].as_f64(), want, "{file}: {n} at t = {}", row[0]);
        }
    }
    eprintln!(
        "{file}: worst |Δθ| = {worst_angle:e} rad, |Δxp| = {worst_xp:e} m, |Δp| = {worst_pressure:e} Pa"
    );
    // The golden README allows 1e-6 rad and 1e-3 bar; this implementation agrees to the
    // CSV's printed digits (~5e-10), so a tighter bound catches any drift of the spec's reading.
    assert!(
        worst_angle < 1e-8,
        "{file}: worst angle error {worst_angle:e} rad"
    );
    assert!(worst_xp < 1e-8, "{file}: worst xp error {worst_xp:e} m");
    assert!(
        worst_pressure < 1.0,
        "{file}: worst pressure error {worst_pressure:e} Pa"
    );
}

#[test]
fn reproduces_golden_vectors_with_spool_dynamics() {
    check(true, "expected-spool-on.csv");
}

#[test]
fn reproduces_golden_vectors_with_the_algebraic_valve() {
    check(false, "expected-spool-off.csv");
}
