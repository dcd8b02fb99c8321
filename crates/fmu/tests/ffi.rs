//! The FMU library driven through its FMI 2 and FMI 3 C APIs (loaded with libloading).

mod common;

use common::{Drive, Fmu2, Fmu3, SIGNALS, default_cfg};
use hydrohil_model::{Inputs, Plant};
use hydrohil_sim::ValveTable;
use std::path::PathBuf;

const OK: i32 = 0;
const WARNING: i32 = 1;
const ERROR: i32 = 3;
const H: f64 = 5e-4;

fn both() -> Vec<Box<dyn Drive>> {
    let cfg = default_cfg();
    vec![Box::new(Fmu2::new("a2", &cfg)), Box::new(Fmu3::new("a3", &cfg))]
}

fn table() -> ValveTable {
    ValveTable::from_csv_path(
        &PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../model/tests/golden/valve-input.csv"),
    )
    .unwrap()
}

/// Runs `n` communication steps of `hc`, inputs from `u(t)` at each communication point.
fn drive(f: &dyn Drive, n: usize, hc: f64, u: impl Fn(f64) -> [f64; 3]) -> Vec<Vec<f64>> {
    let mut rows = Vec::new();
    let mut t = 0.0;
    for k in 0..n {
        let c = u(t);
        for (name, v) in ["u1", "u2", "u3"].iter().zip(c) {
            assert_eq!(f.set(name, v), OK);
        }
        assert_eq!(f.do_step(t, hc), OK, "step {k}: {:?}", f.messages());
        t = (k + 1) as f64 * hc;
        rows.push(f.snapshot());
    }
    rows
}

#[test]
fn lifecycle_fmi2() {
    let f = Fmu2::new("life2", &default_cfg());
    // doStep before initialization is refused, with a message
    assert_eq!(f.do_step(0.0, H), ERROR);
    assert!(
        f.messages().iter().any(|m| m.2.contains("step mode")),
        "{:?}",
        f.messages()
    );
    assert_eq!(f.setup(0.0), OK);
    assert_eq!(f.call("fmi2EnterInitializationMode"), OK);
    // outputs are available in initialization mode: the initial state
    assert_eq!(f.get("theta1"), 2.355);
    assert_eq!(f.get("p1a"), 70e5);
    assert_eq!(f.call("fmi2ExitInitializationMode"), OK);
    assert_eq!(f.set("u3", 0.5), OK);
    for k in 0..20 {
        assert_eq!(f.do_step(k as f64 * 1e-3, 1e-3), OK);
    }
    assert!((f.get("time") - 0.02).abs() < 1e-15);
    assert!(f.get("vp") > 0.0, "a positive command extends the cylinder");
    assert_eq!(f.get_int("mode3"), 0);
    // outputs and fixed parameters cannot be set in step mode
    assert_eq!(f.set("xp", 0.1), ERROR);
    assert_eq!(f.set("arm.m2", 40.0), ERROR);
    assert_eq!(f.set_int("mode1", 1), ERROR);
    assert!(f.messages().iter().any(|m| m.2.contains("fixed parameter")));
    assert_eq!(f.call("fmi2Terminate"), OK);
    assert_eq!(f.do_step(0.02, 1e-3), ERROR);
    // reset: back to instantiated, then a full second run
    assert_eq!(f.call("fmi2Reset"), OK);
    assert_eq!(f.init(), OK);
    assert_eq!(f.get("u3"), 0.0);
    assert_eq!(f.do_step(0.0, 1e-3), OK);
    // every error went through the logger with an error status
    assert!(
        f.messages()
            .iter()
            .all(|m| m.0 == ERROR && m.1 == "logStatusError")
    );
}

#[test]
fn lifecycle_fmi3() {
    let f = Fmu3::new("life3", &default_cfg());
    assert_eq!(f.do_step(0.0, H), ERROR);
    assert_eq!(f.enter_init(1.0), OK);
    assert_eq!(f.get("time"), 1.0);
    assert_eq!(f.call("fmi3ExitInitializationMode"), OK);
    assert_eq!(f.set("u1", 1.0), OK);
    for k in 0..10 {
        assert_eq!(f.do_step(1.0 + k as f64 * 2e-3, 2e-3), OK);
    }
    assert!(f.get("omega1") > 0.0);
    assert_eq!(f.set("solver.step", 1e-4), ERROR);
    // unsupported parts say so
    assert_eq!(f.call("fmi3EnterEventMode"), ERROR);
    assert!(f.messages().iter().any(|m| m.2.contains("no event mode")));
    assert_eq!(f.call("fmi3Terminate"), OK);
    assert_eq!(f.call("fmi3Reset"), OK);
    assert_eq!(f.init(), OK);
    assert_eq!(f.get("time"), 0.0);
}

#[test]
fn wrong_token_or_missing_resources_are_refused() {
    let cfg = default_cfg();
    let log = Fmu2::try_new("bad", &cfg, Some("{00000000-0000-0000-0000-000000000000}"))
        .err()
        .expect("instantiation must fail");
    let m = log.lock().unwrap();
    assert!(m[0].2.contains("does not match"), "{m:?}");
    let log = Fmu3::try_new("bad", &cfg, Some("nope"))
        .err()
        .expect("instantiation must fail");
    assert!(log.lock().unwrap()[0].2.contains("does not match"));
}

#[test]
fn two_instances_with_different_parameters_are_independent() {
    let cfg = default_cfg();
    for version in [2, 3] {
        let mk = |n: &str| -> Box<dyn Drive> {
            if version == 2 {
                Box::new(Fmu2::new(n, &cfg))
            } else {
                Box::new(Fmu3::new(n, &cfg))
            }
        };
        let (a, b, solo) = (mk("a"), mk("b"), mk("solo"));
        assert_eq!(b.set("arm.m2", 50.0), OK);
        assert_eq!(b.set("cylinder.mass", 30.0), OK);
        for f in [&a, &b, &solo] {
            assert_eq!(f.init(), OK);
        }
        let u = |t: f64| [0.4 * (5.0 * t).sin(), -0.3, 0.6 * (3.0 * t).cos()];
        // a and b stepped in lockstep, interleaved
        let mut t = 0.0;
        let (mut ra, mut rb) = (Vec::new(), Vec::new());
        for k in 0..400 {
            for f in [&a, &b] {
                for (n, v) in ["u1", "u2", "u3"].iter().zip(u(t)) {
                    assert_eq!(f.set(n, v), OK);
                }
                assert_eq!(f.do_step(t, 1e-3), OK);
            }
            t = (k + 1) as f64 * 1e-3;
            ra.push(a.snapshot());
            rb.push(b.snapshot());
        }
        let rs = drive(&*solo, 400, 1e-3, u);
        assert_eq!(ra, rs, "FMI {version}: instance a is disturbed by instance b");
        assert_ne!(
            ra, rb,
            "FMI {version}: different parameters must give different results"
        );
        let last = (ra.last().unwrap(), rb.last().unwrap());
        assert!(
            (last.0[0] - last.1[0]).abs() > 1e-4,
            "heavier arm moves differently"
        );
        assert_eq!(b.get("arm.m2"), 50.0);
        assert_eq!(a.get("arm.m2"), 33.0);
    }
}

#[test]
fn reset_and_rerun_gives_identical_results() {
    for f in both() {
        assert_eq!(f.set("F_ext", -50.0), OK);
        assert_eq!(f.init(), OK);
        let u = |t: f64| [0.5, 0.2 * t, -0.8];
        let first = drive(&*f, 500, 2e-3, u);
        assert_eq!(f.reset(), OK);
        assert_eq!(f.get("F_ext"), 0.0, "reset restores the inputs' start values");
        assert_eq!(f.set("F_ext", -50.0), OK);
        assert_eq!(f.init(), OK);
        let second = drive(&*f, 500, 2e-3, u);
        assert_eq!(first, second);
    }
}

#[test]
fn bad_parameters_and_inputs_are_refused_with_a_logged_message() {
    for f in both() {
        assert_eq!(
            f.set("arm.m2", -3.0),
            OK,
            "ranges are checked once all parameters are set"
        );
        assert_eq!(f.set("cylinder.stroke", f64::NAN), ERROR);
        assert!(
            f.messages()
                .iter()
                .any(|m| m.0 == ERROR && m.2.contains("cylinder.stroke = NaN refused")),
            "{:?}",
            f.messages()
        );
        assert_eq!(f.init(), ERROR);
        let msgs = f.messages();
        let m = msgs
            .iter()
            .find(|m| m.2.contains("arm.m2"))
            .unwrap_or_else(|| panic!("{msgs:?}"));
        assert_eq!(m.0, ERROR);
        assert_eq!(m.1, "logStatusError");
        assert!(
            m.2.starts_with("bad parameter arm.m2 = -3: must be") && m.2.ends_with("kg"),
            "{}",
            m.2
        );
        // still refused when stepping
        assert_eq!(f.do_step(0.0, H), ERROR);
        // cross-conditions name both keys
        assert_eq!(f.reset(), OK);
        assert_eq!(f.set("initial.theta1", 5.0), OK);
        assert_eq!(f.init(), ERROR);
        assert!(
            f.messages()
                .iter()
                .any(|m| m.2.contains("initial.theta1 = 5") && m.2.contains("vane1.stroke"))
        );
        // a good configuration works, and a non-finite input is refused
        assert_eq!(f.reset(), OK);
        assert_eq!(f.init(), OK);
        assert_eq!(f.set("u2", f64::INFINITY), ERROR);
        assert!(
            f.messages()
                .iter()
                .any(|m| m.2.contains("input u2 = inf refused"))
        );
        assert_eq!(f.get("u2"), 0.0);
        assert_eq!(f.do_step(0.0, H), OK);
    }
}

#[test]
fn numerical_fault_stops_the_instance_until_reset() {
    for f in both() {
        // a stiff plant and a step far beyond the RK4 stability limit, forced: initialises
        // (OK, the override logged), then the pressures overflow to infinity
        assert_eq!(f.set("solver.step", 0.1), OK);
        assert_eq!(f.set("fluid.bulk_modulus", 9e10), OK);
        assert_eq!(f.set("vane1.dead_volume_a", 1e-9), OK);
        assert_eq!(f.set("vane1.dead_volume_b", 1e-9), OK);
        assert_eq!(f.set_bool("solver.force", true), OK);
        assert_eq!(f.init(), OK);
        assert!(
            f.messages()
                .iter()
                .any(|m| m.0 == WARNING && m.2.contains("running anyway because solver.force = true"))
        );
        assert_eq!(f.set("u1", 1.0), OK);
        let mut t = 0.0;
        let mut status = OK;
        for _ in 0..1000 {
            status = f.do_step(t, 0.1);
            if status != OK {
                break;
            }
            t += 0.1;
        }
        assert_eq!(status, ERROR, "the step must diverge");
        assert!(
            f.messages().iter().any(|m| m.2.contains("numerical fault")),
            "{:?}",
            f.messages()
        );
        assert_eq!(f.do_step(t, 0.1), ERROR);
        assert!(
            f.messages()
                .last()
                .unwrap()
                .2
                .contains("refused after an earlier error")
        );
        assert_eq!(f.reset(), OK);
        assert!(!f.get_bool("solver.force"), "reset restores the start value");
        assert_eq!(f.init(), OK);
        assert_eq!(f.do_step(0.0, H), OK);
    }
}

#[test]
fn an_unstable_step_is_refused_at_initialization_unless_forced() {
    let cfg = default_cfg();
    let largest = hydrohil_model::largest_stable_step(&Plant::new(&cfg.plant_params(), H).unwrap())
        .unwrap()
        .largest_step;
    for f in both() {
        let v = f.version();
        assert!(!f.get_bool("solver.force"), "FMI {v}: off by default");
        assert_eq!(f.set("solver.step", 2e-3), OK);
        let exit = if v == 2 {
            "fmi2ExitInitializationMode"
        } else {
            "fmi3ExitInitializationMode"
        };
        assert_eq!(f.init(), ERROR, "FMI {v}");
        let msgs = f.messages();
        let m = msgs.last().unwrap();
        assert_eq!((m.0, m.1.as_str()), (ERROR, "logStatusError"), "FMI {v}");
        let head = format!(
            "solver.step = 0.002 s: too large for explicit RK4 with these parameters: largest stable step {largest:.3e} s"
        );
        assert!(m.2.starts_with(&head), "FMI {v}: {}", m.2);
        let tail = format!(
            "fix: set solver.step to {:.1e} s or less, or set solver.force = true to run anyway",
            0.9 * largest
        );
        assert!(m.2.ends_with(&tail), "FMI {v}: {}", m.2);
        // no outputs, no steps
        assert_eq!(f.get_reals(&[common::vr("theta1")]).0, ERROR);
        assert_eq!(f.do_step(0.0, 2e-3), ERROR);
        // still in initialization mode: force it, and exit succeeds with OK
        assert_eq!(f.set_bool("solver.force", true), OK);
        assert!(f.get_bool("solver.force"));
        let n = f.messages().len();
        assert_eq!(f.call(exit), OK, "FMI {v}: {:?}", &f.messages()[n..]);
        let new = &f.messages()[n..];
        assert_eq!(new.len(), 1, "{new:?}");
        assert_eq!(new[0].0, WARNING);
        assert!(
            new[0]
                .2
                .starts_with("solver.step = 0.002 s exceeds the RK4 stability estimate (largest stable step"),
            "{}",
            new[0].2
        );
        // and it steps (the default plant at 2 ms and a moderate command stays finite)
        assert_eq!(f.set("u1", 0.2), OK);
        for k in 0..50 {
            assert_eq!(f.do_step(k as f64 * 2e-3, 2e-3), OK, "FMI {v} step {k}");
        }
        // fixed: refused in step mode
        assert_eq!(f.set_bool("solver.force", false), ERROR);
        assert!(
            f.messages()
                .last()
                .unwrap()
                .2
                .contains("solver.force is a fixed parameter")
        );
        // a stable step needs no force
        assert_eq!(f.reset(), OK);
        assert_eq!(f.set("solver.step", 0.9 * largest), OK);
        assert_eq!(f.init(), OK);
    }
}

/// The in-process model driven the way `hydrohil run --valve-input` drives it: the table
/// interpolated at the start of every internal step.
fn in_process(steps: usize) -> Vec<Plant> {
    let cfg = default_cfg();
    let table = table();
    let mut p = Plant::new(&cfg.plant_params(), H).unwrap();
    let mut out = Vec::new();
    for _ in 0..steps {
        let u = table.at(p.time());
        p.step(&Inputs {
            u,
            ..Inputs::default()
        })
        .unwrap();
        out.push(p.clone());
    }
    out
}

#[test]
fn valve_table_matches_the_in_process_model() {
    let steps = 20_000; // the table's 10 s
    let reference = in_process(steps);
    let table = table();
    for f in both() {
        assert_eq!(f.init(), OK);
        // 1. communication step = internal step, input sampled at each step start: the
        //    same arithmetic as the in-process run, so the results are bit-identical.
        let rows = drive(&*f, steps, H, |t| table.at(t));
        for (k, (row, p)) in rows.iter().zip(&reference).enumerate() {
            let o = p.outputs();
            let expect: Vec<f64> = (0..3)
                .flat_map(|a| [o.pos[a], o.vel[a], o.acc[a], o.pa[a], o.pb[a], o.xs[a]])
                .chain(o.mode.iter().map(|m| m.as_f64()))
                .collect();
            assert_eq!(&row[..21], &expect[..], "step {k}");
        }
        // 2. communication step 10 ms: inputs held for 20 internal steps (ZOH) instead of
        //    re-interpolated each step; they lag by up to 10 ms, so positions may differ by
        //    up to max|velocity| * 10 ms.
        assert_eq!(f.reset(), OK);
        assert_eq!(f.init(), OK);
        let hc = 0.01;
        let rows = drive(&*f, 1000, hc, |t| table.at(t));
        for (a, (pos, vel)) in [(0, 1), (6, 7), (12, 13)].into_iter().enumerate() {
            let vmax = reference
                .iter()
                .map(|p| p.outputs().vel[a].abs())
                .fold(0.0, f64::max);
            let worst = rows
                .iter()
                .enumerate()
                .map(|(k, r)| (r[pos] - reference[20 * (k + 1) - 1].outputs().pos[a]).abs())
                .fold(0.0, f64::max);
            assert!(
                worst <= vmax * hc,
                "{}: ZOH differs by {worst} > max|{}|*H = {}",
                SIGNALS[pos],
                SIGNALS[vel],
                vmax * hc
            );
            assert!(worst > 0.0, "ZOH and per-step interpolation must differ");
        }
    }
}

#[test]
fn communication_step_not_a_multiple_of_the_internal_step() {
    for f in both() {
        assert_eq!(f.init(), OK);
        assert_eq!(f.set("u3", 0.7), OK);
        assert_eq!(f.set("u1", 0.3), OK);
        // 2.5 h: two full internal steps and one of h/2; the FMU ends exactly on t + hc
        let hc = 2.5 * H;
        let mut t = 0.0;
        for _ in 0..400 {
            assert_eq!(f.do_step(t, hc), OK);
            t += hc;
        }
        assert_eq!(f.get("time"), t);
        // against the in-process model at the same time (1000 steps of h): RK4 with a
        // shorter step every third step differs only by the integration error
        let mut p = Plant::new(&default_cfg().plant_params(), H).unwrap();
        for _ in 0..1000 {
            p.step(&Inputs {
                u: [0.3, 0.0, 0.7],
                ..Inputs::default()
            })
            .unwrap();
        }
        let o = p.outputs();
        assert!(
            (f.get("theta1") - o.pos[0]).abs() < 1e-6,
            "{} vs {}",
            f.get("theta1"),
            o.pos[0]
        );
        assert!(
            (f.get("xp") - o.pos[2]).abs() < 1e-7,
            "{} vs {}",
            f.get("xp"),
            o.pos[2]
        );
        assert!(
            (f.get("p3a") - o.pa[2]).abs() < 1e2,
            "{} vs {}",
            f.get("p3a"),
            o.pa[2]
        );
    }
}

#[test]
fn fmu_state_get_set_restores_exactly() {
    let cfg = default_cfg();
    let u = |t: f64| [0.6 * (4.0 * t).sin(), 0.3, -0.5];
    // FMI 2
    let f = Fmu2::new("s2", &cfg);
    assert_eq!(f.init(), OK);
    drive(&f, 100, 1e-3, u);
    let mut s = std::ptr::null_mut();
    assert_eq!(f.get_state(&mut s), OK);
    let t0 = f.get("time");
    let shifted = |t: f64| u(t + t0);
    let run = |f: &Fmu2| -> Vec<Vec<f64>> {
        (0..200)
            .map(|k| {
                let t = t0 + k as f64 * 1e-3;
                for (n, v) in ["u1", "u2", "u3"].iter().zip(shifted(t - t0)) {
                    f.set(n, v);
                }
                assert_eq!(f.do_step(t, 1e-3), OK);
                f.snapshot()
            })
            .collect()
    };
    let a = run(&f);
    assert_eq!(f.set_state(s), OK);
    assert_eq!(f.get("time"), t0);
    let b = run(&f);
    assert_eq!(a, b);
    assert_eq!(f.free_state(&mut s), OK);
    assert!(s.is_null());
    // FMI 3
    let f = Fmu3::new("s3", &cfg);
    assert_eq!(f.init(), OK);
    drive(&f, 100, 1e-3, u);
    let mut s = std::ptr::null_mut();
    assert_eq!(f.get_state(&mut s), OK);
    let before = f.snapshot();
    f.do_step(0.1, 0.05);
    assert_ne!(f.snapshot(), before);
    assert_eq!(f.set_state(s), OK);
    assert_eq!(f.snapshot(), before);
    // overwrite the same state object, then free it
    assert_eq!(f.get_state(&mut s), OK);
    assert_eq!(f.free_state(&mut s), OK);
    assert!(s.is_null());
}

#[test]
fn written_fmu_has_the_standard_layout() {
    let cfg = default_cfg();
    for v in [hydrohil_fmu::FmiVersion::Fmi2, hydrohil_fmu::FmiVersion::Fmi3] {
        let z = hydrohil_fmu::fmu_bytes(v, &cfg).unwrap();
        let find = |s: &str| z.windows(s.len()).any(|w| w == s.as_bytes());
        assert!(find("modelDescription.xml"));
        assert!(find(&hydrohil_fmu::library_path_in_fmu(v)));
        assert!(find("resources/start-values.txt"));
        let md =
            hydrohil_fmu::model_description(v, &cfg, &hydrohil_fmu::token(v, &cfg), "2026-01-01T00:00:00Z");
        for name in [
            "arm.m2",
            "valve.pseudo_sections.k1",
            "valve.spool.enabled",
            "solver.step",
            "F_ext",
            "mode3",
        ] {
            assert!(md.contains(&format!("name=\"{name}\"")), "{name}");
        }
        assert!(md.contains("name=\"arm.m2\"") && md.contains("start=\"33\""));
    }
}
