//! Frozen trajectories: the model reproduces, to 1e-12 relative, state trajectories that an
//! earlier version of this code wrote (`tests/frozen/*.csv`, see its README). They guard
//! the model's speed work — rewritten algebra, vectorised flows, the batch engine — against
//! any change of the results beyond rounding.
//!
//! Runs: (a) the golden valve input with the spool on and (b) off; (c) square-wave commands
//! with external torques that put every axis into both of its end stops; (d) one fault of
//! every kind, the sensed signals recorded too. Regenerate (only when the physics changes on
//! purpose) with `cargo test -p hydrohil-model --test frozen -- --ignored regenerate`.

use hydrohil_model::fault::{CommandLink, SENSOR_SIGNALS, sensor};
use hydrohil_model::{
    FaultKind as K, FaultSet, FaultSpec, FaultTarget, Inputs, Plant, PlantParams, STATE_NAMES,
};
use std::path::{Path, PathBuf};

const H: f64 = 5e-4;

fn dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests")
}

mod common;
use common::{read, square_waves, valve_at};

/// One recorded trajectory: column names and rows.
struct Trajectory {
    names: Vec<String>,
    rows: Vec<Vec<f64>>,
}

/// Columns every run records: t, the 18 states, the three modes, the three published
/// accelerations.
fn columns() -> Vec<String> {
    let mut c = vec!["t".to_string()];
    c.extend(STATE_NAMES.iter().map(|s| s.to_string()));
    c.extend(["mode1", "mode2", "mode3", "alpha1", "alpha2", "ap"].map(String::from));
    c
}

fn record(plant: &Plant) -> Vec<f64> {
    let o = plant.outputs();
    let mut r = vec![plant.time()];
    r.extend_from_slice(plant.state());
    r.extend(o.mode.map(|m| m.as_f64()));
    r.extend(o.acc);
    r
}

/// Every `EVERY` steps one row: 250 instants over 10 s.
const EVERY: usize = 40;
const STEPS: usize = 20_000;

/// (a), (b): the golden valve input, open loop.
fn golden(spool: bool) -> Trajectory {
    let (_, table) = read(&dir().join("golden/valve-input.csv"));
    let mut params = PlantParams::default();
    params.valve.spool.enabled = spool;
    let mut plant = Plant::new(&params, H).unwrap();
    let mut rows = vec![record(&plant)];
    for k in 1..=STEPS {
        let u = valve_at(&table, plant.time());
        plant
            .step(&Inputs {
                u,
                ..Inputs::default()
            })
            .unwrap();
        if k % EVERY == 0 {
            rows.push(record(&plant));
        }
    }
    Trajectory {
        names: columns(),
        rows,
    }
}

/// (c): full-stroke square waves of different periods on the three valves, with external
/// torques and force, so that every axis enters and leaves both of its stops.
fn end_stops() -> Trajectory {
    let mut plant = Plant::new(&PlantParams::default(), H).unwrap();
    let mut rows = vec![record(&plant)];
    for k in 1..=STEPS {
        let t = plant.time();
        let inp = Inputs {
            u: square_waves(t),
            tau_ext: [5.0 * (1.3 * t).sin(), -3.0 * (0.7 * t).cos()],
            f_ext: 40.0 * (2.1 * t).sin(),
        };
        plant.step(&inp).unwrap();
        if k % EVERY == 0 {
            rows.push(record(&plant));
        }
    }
    Trajectory {
        names: columns(),
        rows,
    }
}

/// The faults of run (d): every kind, staggered so that each switches on (and some off)
/// during the run.
fn all_faults() -> Vec<FaultSpec> {
    let f = |kind: K, signal: Option<&str>, start: f64, value: Option<f64>| {
        FaultSpec::new(kind, FaultTarget::resolve(kind, signal).unwrap(), start, value)
    };
    let mut ramp = f(K::SupplyPressure, None, 6.0, Some(110e5));
    ramp.ramp = 1.0;
    let mut noise = f(K::SensorNoise, Some("p2a"), 0.3, Some(2e4));
    noise.seed = 11;
    let mut loss = f(K::FrameLoss, None, 1.5, Some(0.2));
    loss.seed = 5;
    vec![
        f(K::SensorStuck, Some("omega1"), 0.5, None).until(2.0),
        f(K::SensorOffset, Some("theta1"), 0.2, Some(0.01)),
        f(K::SensorGain, Some("vp"), 1.0, Some(1.1)),
        noise,
        f(K::SensorDrift, Some("xp"), 2.0, Some(1e-3)),
        f(K::SensorDropout, Some("p1b"), 3.0, None).until(4.0),
        f(K::SensorDelay, Some("theta2"), 0.1, Some(0.004)),
        ramp,
        f(K::ValveStuck, Some("valve1"), 4.0, None).until(5.0),
        f(K::ValveLeak, Some("valve2"), 1.0, Some(3.0)),
        f(K::InternalLeak, Some("xp"), 2.5, Some(4.0)),
        f(K::ExternalLeak, Some("p3a"), 3.5, Some(2e-6)),
        f(K::BulkModulus, None, 5.0, Some(0.5)),
        f(K::LoadStep, Some("theta2"), 1.2, Some(8.0)).until(8.0),
        loss,
        f(K::LinkDelay, None, 7.0, Some(0.003)),
    ]
}

/// (d): a closed loop (a P controller on the sensed positions towards moving targets)
/// through the command link, with every fault kind active at some time.
fn faults() -> Trajectory {
    let params = PlantParams::default();
    let mut plant = Plant::new(&params, H).unwrap();
    let specs = all_faults();
    for k in K::ALL {
        assert_eq!(
            specs.iter().filter(|s| s.kind == k).count(),
            1,
            "one fault of kind {k:?}"
        );
    }
    let mut switched_on = [false; 16];
    let mut set = FaultSet::scripted(H, &specs, |t| match t {
        FaultTarget::Sensor(i) => hydrohil_model::fault::default_sensor_range(&params, i as usize),
        _ => [0.0, 1.0],
    });
    let mut link = CommandLink::new(H, 0.01, [0.0; 3]);
    let mut names = columns();
    names.extend(SENSOR_SIGNALS.iter().map(|s| format!("sensed_{s}")));
    let mut rows = Vec::new();
    for k in 0..=STEPS {
        set.update(plant.time(), &mut plant, |e| {
            if e.on {
                switched_on[e.id as usize - 1] = true;
            }
        });
        let sensed = set.sense(plant.outputs());
        if k % EVERY == 0 {
            let mut r = record(&plant);
            r.extend((0..SENSOR_SIGNALS.len()).map(|i| sensor(&sensed, i)));
            rows.push(r);
        }
        if k == STEPS {
            break;
        }
        let t = plant.time();
        let target = [
            2.3 + 1.5 * (0.5 * t).sin(),
            2.3 + 1.8 * (0.4 * t).cos(),
            0.1 + 0.08 * (0.6 * t).sin(),
        ];
        let gains = [2.0, 2.0, 40.0];
        let u = [0, 1, 2].map(|a| gains[a] * (target[a] - sensed.pos[a]));
        let u = link.pass(&mut set, u);
        plant
            .step(&Inputs {
                u,
                ..Inputs::default()
            })
            .unwrap();
    }
    assert!(
        switched_on.iter().all(|&on| on),
        "every fault switched on: {switched_on:?}"
    );
    Trajectory { names, rows }
}

/// A run that writes one fixture file.
type Run = fn() -> Trajectory;

const RUNS: [(&str, Run); 4] = [
    ("golden-spool-on", || golden(true)),
    ("golden-spool-off", || golden(false)),
    ("end-stops", end_stops),
    ("faults", faults),
];

fn path(name: &str) -> PathBuf {
    dir().join("frozen").join(format!("{name}.csv"))
}

#[test]
#[ignore = "writes the fixture; run only when the physics changes on purpose"]
fn regenerate() {
    for (name, run) in RUNS {
        let tr = run();
        let mut w = csv::Writer::from_path(path(name)).unwrap();
        w.write_record(&tr.names).unwrap();
        for r in &tr.rows {
            // 17 significant digits: reads back to the same f64
            w.write_record(r.iter().map(|v| format!("{v:.16e}"))).unwrap();
        }
        w.flush().unwrap();
    }
}

/// Compares a run with its fixture: each value within 1e-12 of the fixture's, relative,
/// with an absolute floor of 1e-12 × the column's largest magnitude in the run (a state
/// crossing zero — a velocity, a spool position — is compared at the scale it moves on).
fn check(name: &str, tr: &Trajectory) {
    let (names, rows) = read(&path(name));
    assert_eq!(names, tr.names, "{name}: columns");
    assert_eq!(rows.len(), tr.rows.len(), "{name}: rows");
    let ncol = names.len();
    let scale: Vec<f64> = (0..ncol)
        .map(|c| rows.iter().map(|r| r[c].abs()).fold(0.0, f64::max))
        .collect();
    let mut worst = (0.0, String::new());
    for (want, got) in rows.iter().zip(&tr.rows) {
        for c in 0..ncol {
            let err = (got[c] - want[c]).abs();
            let tol = 1e-12 * want[c].abs().max(scale[c]);
            // a mode is discrete: it must be the same
            let tol = if names[c].starts_with("mode") { 0.0 } else { tol };
            assert!(
                err <= tol,
                "{name}: {} at t = {}: {:e} vs fixture {:e} (|Δ| {err:e} > {tol:e})",
                names[c],
                want[0],
                got[c],
                want[c]
            );
            if scale[c] > 0.0 && err / scale[c] > worst.0 {
                worst = (err / scale[c], names[c].clone());
            }
        }
    }
    eprintln!(
        "{name}: worst deviation {:e} of its column's scale ({})",
        worst.0, worst.1
    );
}

#[test]
fn golden_input_with_the_spool_matches_the_fixture() {
    check("golden-spool-on", &golden(true));
}

#[test]
fn golden_input_with_the_algebraic_valve_matches_the_fixture() {
    check("golden-spool-off", &golden(false));
}

#[test]
fn the_end_stop_run_matches_the_fixture_and_visits_every_stop() {
    let tr = end_stops();
    check("end-stops", &tr);
    // the fixture is only a guard of the stops if the run really visits all six
    for (a, m) in ["mode1", "mode2", "mode3"].iter().enumerate() {
        let c = tr.names.iter().position(|n| n == m).unwrap();
        for want in [-1.0, 0.0, 1.0] {
            assert!(
                tr.rows.iter().any(|r| r[c] == want),
                "axis {} never in mode {want}",
                a + 1
            );
        }
    }
}

#[test]
fn the_run_with_every_fault_kind_matches_the_fixture() {
    check("faults", &faults());
}

#[test]
fn a_changed_state_is_caught() {
    // the comparison is not vacuous: a relative change of 1e-11 in one pressure fails it
    let mut tr = golden(true);
    let c = tr.names.iter().position(|n| n == "p2b").unwrap();
    tr.rows[100][c] *= 1.0 + 1e-11;
    let r = std::panic::catch_unwind(|| check("golden-spool-on", &tr));
    assert!(r.is_err());
}
