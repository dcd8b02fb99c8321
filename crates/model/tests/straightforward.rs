//! The straightforward reference step of the benches (`benches/common/straightforward.rs`,
//! the cost yardstick of issue 14) is the same model as [`Plant`]: over the golden valve
//! input and over square waves that put every axis into both of its end stops, its 18
//! states, modes and published accelerations follow the plant's step by step, to rounding.
//! Both runs reach the cavitation floor; no reading of MODEL.md had to be changed to match
//! (the implementation was written from MODEL.md alone and agreed at the first run).

use hydrohil_model::{Inputs, Plant, PlantParams, STATE_NAMES};
use std::path::Path;

#[path = "../benches/common/straightforward.rs"]
mod straightforward;
use straightforward::Straightforward;

mod common;
use common::{read, square_waves, valve_at};

const H: f64 = 5e-4;
const STEPS: usize = 20_000; // 10 s

/// Tolerance on every state and published acceleration, relative to the largest magnitude
/// its column reaches in the run (states that cross zero — velocities, spool positions,
/// accelerations — are compared on the scale they move on).
///
/// Why 1e-11: the two implementations evaluate the same model; they differ only in
/// rounding and algebraic rearrangement — the plant's `Δp·s^(−1/4)` from a bit-level guess
/// and polynomial corrections vs `powf(0.25)`, its sine and cosine from a series about the
/// step's start vs `sin`/`cos`, multiplications by precomputed reciprocals and folded
/// constants (`a + 2b·cos q2`, `1/det`, `1/M`) vs divisions and the full formulas, k1..k5
/// in closed form vs by bisection, `k1 + 2(k2 + k3) + k4` vs `k1 + 2k2 + 2k3 + k4`. Each is
/// an ulp or a few (1e-16 to 1e-15 relative) per evaluation, and the dynamics are
/// dissipative, so they do not grow: measured over the 20 000 steps of each run, the worst
/// column is 2e-14 of its scale (the cylinder's acceleration; the states ≤ 7e-15; see the
/// `eprintln!`). 1e-11 leaves a factor 500 for another CPU's libm (`sin`, `cos`, `powf`
/// within an ulp, the same order again), while a different reading of MODEL.md (a stop
/// rule, the floor, a sign, a missing term) shows as 1e-6 or more — or as a mode that
/// differs, which must never happen.
const TOL: f64 = 1e-11;

/// Steps both from the same commands and checks them against each other; returns the modes
/// the plant visited (per axis StopLeft, Normal, StopRight) and how many chamber-steps sat
/// on the cavitation floor.
fn compare(mut inputs: impl FnMut(f64) -> [f64; 3], what: &str) -> ([[bool; 3]; 3], usize) {
    let mut plant = Plant::new(&PlantParams::default(), H).unwrap();
    let mut naive = Straightforward::new(H);
    let mut diff = vec![[0.0; 21]; STEPS];
    let mut scale = [0.0f64; 21];
    let mut visited = [[false; 3]; 3];
    let mut floored = 0;
    for (k, d) in diff.iter_mut().enumerate() {
        assert_eq!(plant.time(), naive.time());
        let u = inputs(plant.time());
        let out = *plant
            .step(&Inputs {
                u,
                ..Inputs::default()
            })
            .unwrap();
        let x = naive.step(u);
        let (xp, ap) = (plant.state(), out.acc);
        assert_eq!(&x, naive.state());
        floored += [2, 3, 6, 7, 10, 11].iter().filter(|&&i| xp[i] <= -1e5).count();
        for i in 0..18 {
            d[i] = (x[i] - xp[i]).abs();
            scale[i] = scale[i].max(xp[i].abs());
        }
        for a in 0..3 {
            d[18 + a] = (naive.acc()[a] - ap[a]).abs();
            scale[18 + a] = scale[18 + a].max(ap[a].abs());
            let m = out.mode[a].as_f64();
            assert_eq!(
                naive.modes()[a].as_f64(),
                m,
                "{what}: mode of axis {} at step {k} (t = {})",
                a + 1,
                plant.time()
            );
            visited[a][(m + 1.0) as usize] = true;
        }
    }
    let mut worst = [0.0f64; 21];
    for row in &diff {
        for i in 0..21 {
            worst[i] = worst[i].max(row[i] / scale[i]);
        }
    }
    let names: Vec<&str> = STATE_NAMES
        .iter()
        .copied()
        .chain(["alpha1", "alpha2", "ap"])
        .collect();
    let report: Vec<String> = (0..21)
        .map(|i| format!("{} {:.1e}", names[i], worst[i]))
        .collect();
    eprintln!("{what}: worst |Δ|/scale: {}", report.join(", "));
    eprintln!("{what}: chamber-steps at the cavitation floor: {floored}; modes visited {visited:?}");
    for i in 0..21 {
        assert!(
            worst[i] <= TOL,
            "{what}: {} differs by {:e} of its scale {:e}",
            names[i],
            worst[i],
            scale[i]
        );
    }
    (visited, floored)
}

#[test]
fn follows_the_plant_over_the_golden_valve_input() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden");
    let (_, table) = read(&dir.join("valve-input.csv"));
    let (_, floored) = compare(|t| valve_at(&table, t), "golden valve input");
    assert!(floored > 0, "the run should reach the cavitation floor");
}

#[test]
fn follows_the_plant_into_and_out_of_every_end_stop() {
    // The square waves of `tests/frozen.rs` (c), without its external loads.
    let (visited, floored) = compare(square_waves, "square waves");
    for (a, v) in visited.iter().enumerate() {
        assert!(
            v[0] && v[2],
            "axis {} should visit both stops (StopLeft, Normal, StopRight: {v:?})",
            a + 1
        );
    }
    assert!(floored > 0, "the run should reach the cavitation floor");
}
