//! The batch engine: `Engine::run_chunk` runs its cases `LANES` at a time on one
//! `PlantBatch`, and every row (and every `--keep-runs` file) equals what the case gives
//! on its own scalar plant (`Engine::run_case`), bit for bit — across different step
//! sizes and durations (lanes ending at different steps and taking new cases), scripted
//! plant and sensor faults (a fault set per lane), refused cases, a diverging case and
//! chunks shorter than, equal to and longer than the lane count.

use hydrohil_sweep::{CaseRow, Engine, LANES, Status, Sweep, run_dir};
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Figure 9 with scripted faults of every kind a lane must carry: a spool frozen where
/// it is (`valve_stuck` without a value reads the lane's spool), a supply-pressure ramp
/// (from the lane's own supply pressure), a leak that ends, seeded sensor noise.
fn scenario_with_faults(dir: &Path) -> PathBuf {
    let fig9 = std::fs::read_to_string(repo().join("scenarios/fig9.toml")).unwrap();
    let plant = repo().join("plants/scara.toml");
    assert!(fig9.contains("plant = \"../plants/scara.toml\""));
    let fig9 = fig9.replace("../plants/scara.toml", &plant.display().to_string());
    let faults = r#"
[[faults]]
type = "valve_stuck"
signal = "valve2"
start = 0.15
end = 0.3

[[faults]]
type = "supply_pressure"
start = 0.1
value = 100e5
ramp = 0.1

[[faults]]
type = "internal_leak"
signal = "theta1"
start = 0.05
end = 0.25
value = 5.0

[[faults]]
type = "sensor_noise"
signal = "theta1"
start = 0.0
value = 1e-4
seed = 3
"#;
    let p = dir.join("faulted.toml");
    std::fs::write(&p, format!("{fig9}\n{faults}")).unwrap();
    p
}

fn sweep(dir: &Path, scenario: &Path, head: &str, params: &str) -> Sweep {
    let text = format!(
        r#"[sweep]
scenario = "{}"
{head}
{params}
[[sweep.metric]]
name = "theta1_err"
signal = "theta1"
metric = "max_abs_error"
window = [0.1, 0.3]
[[sweep.metric]]
name = "p1a_max"
signal = "p1a"
metric = "max"
window = [0.0, 0.3]
[[sweep.metric]]
name = "xp_rms"
signal = "xp"
metric = "rms_error"
window = [0.0, 0.3]
"#,
        scenario.display()
    );
    let p = dir.join(format!("sweep{}.toml", text.len()));
    std::fs::write(&p, text).unwrap();
    Sweep::load(&p).unwrap()
}

fn bits(r: &CaseRow) -> (u64, Vec<u64>, Vec<u64>, Status, String) {
    let b = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect();
    (r.index, b(&r.values), b(&r.metrics), r.status, r.message.clone())
}

/// `run_chunk` over `indices` against `run_case` per case: equal rows, equal run.csv
/// files, equal step counts.
fn batch_equals_scalar(s: &Sweep, indices: &[u64]) -> Vec<CaseRow> {
    let dir = tempfile::tempdir().unwrap();
    let (kb, ks) = (dir.path().join("batch"), dir.path().join("scalar"));
    let batch = Engine::new(s, Some(&kb)).unwrap();
    let scalar = Engine::new(s, Some(&ks)).unwrap();
    let calls = std::sync::atomic::AtomicUsize::new(0);
    let rows = batch.run_chunk(indices, &|| {
        calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    });
    assert_eq!(calls.into_inner(), indices.len(), "done() once per case");
    assert_eq!(rows.len(), indices.len());
    for (row, &i) in rows.iter().zip(indices) {
        let want = scalar.run_case(&s.case(i));
        assert_eq!(bits(row), bits(&want), "case {i}");
        let (a, b) = (run_dir(&kb, i).join("run.csv"), run_dir(&ks, i).join("run.csv"));
        assert_eq!(
            a.exists(),
            b.exists(),
            "case {i}: run.csv written by one engine only"
        );
        if a.exists() {
            assert!(
                std::fs::read(&a).unwrap() == std::fs::read(&b).unwrap(),
                "case {i}: run.csv differs"
            );
        }
    }
    assert_eq!(batch.steps(), scalar.steps(), "plant steps counted");
    rows
}

#[test]
fn every_lane_of_the_batch_engine_equals_its_case_run_alone() {
    assert!(LANES >= 2, "a batch of one lane would test nothing");
    let tmp = tempfile::tempdir().unwrap();
    let scen = scenario_with_faults(tmp.path());
    // 2 steps × 2 durations × 3 payloads (one refused) × 2 supply pressures: 24 cases;
    // lanes end after 600, 800, 1200 or 1600 steps and take the next case.
    let s = sweep(
        tmp.path(),
        &scen,
        "",
        r#"
[[sweep.param]]
key = "solver.step"
values = [5e-4, 2.5e-4]
[[sweep.param]]
key = "duration"
values = [0.3, 0.4]
[[sweep.param]]
key = "arm.m2"
values = [20, -1, 50]
[[sweep.param]]
key = "supply.pressure"
values = [140e5, 160e5]
"#,
    );
    assert_eq!(s.n_cases(), 24);
    let all: Vec<u64> = (0..24).collect();
    let rows = batch_equals_scalar(&s, &all);
    let count = |st: Status| rows.iter().filter(|r| r.status == st).count();
    assert_eq!((count(Status::Ok), count(Status::Refused)), (16, 8), "{rows:?}");
    // the faults acted: the stuck spool and the ramp leave their mark on the metrics, so
    // a lane that ignored its fault set would differ from the scalar run above; here,
    // the two supply pressures give different pressure maxima
    assert!(rows[0].metrics[1] != rows[1].metrics[1]);
    // chunks of 1, of exactly LANES and of an odd size, in another order
    batch_equals_scalar(&s, &[5]);
    batch_equals_scalar(&s, &all[..LANES]);
    batch_equals_scalar(&s, &[23, 2, 17, 8, 0, 11, 3]);
}

#[test]
fn a_lane_that_diverges_ends_its_case_and_the_other_lanes_go_on() {
    let tmp = tempfile::tempdir().unwrap();
    // forced, a too large step on a stiff cylinder blows the integration up (as in
    // sweep.rs): the diverged case's lane takes the next case, the others run unchanged
    let s = sweep(
        tmp.path(),
        &repo().join("scenarios/fig9.toml"),
        "force = true\nset = { duration = 0.5, \"arm.m1\" = 1e-3, \"arm.m2\" = 1e-3, \"cylinder.dead_volume_a\" = 1e-7 }",
        "[[sweep.param]]\nkey = \"solver.step\"\nvalues = [5e-4, 5e-3, 2.5e-4, 5e-3, 1e-4, 5e-4]\n",
    );
    let rows = batch_equals_scalar(&s, &(0..6).collect::<Vec<_>>());
    let st: Vec<Status> = rows.iter().map(|r| r.status).collect();
    assert_eq!(
        st,
        [
            Status::Ok,
            Status::Diverged,
            Status::Ok,
            Status::Diverged,
            Status::Ok,
            Status::Ok
        ]
    );
    assert!(rows[1].message.contains("diverged"), "{}", rows[1].message);
}
