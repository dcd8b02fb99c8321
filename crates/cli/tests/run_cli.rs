//! The `hydrohil` binary: run, plot, bench, check, --set, --valve-input, errors, signals.

use std::path::Path;
use std::process::Command;

mod common;
use common::{hydrohil, repo};

fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let names = r.headers().unwrap().iter().map(str::to_string).collect();
    let rows = r
        .records()
        .map(|rec| rec.unwrap().iter().map(|v| v.parse::<f64>().unwrap()).collect())
        .collect();
    (names, rows)
}

const HEADER: &str = "t,theta1_ref,theta1,omega1,alpha1,p1a,p1b,u1,xs1,theta2_ref,theta2,omega2,alpha2,p2a,p2b,u2,xs2,xp_ref,xp,vp,ap,p3a,p3b,u3,xs3,mode1,mode2,mode3";

#[test]
fn run_writes_the_csv_and_both_plots() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fig9");
    let o = hydrohil(&["run", "scenarios/fig9.toml", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(out.join("run.csv")).unwrap();
    assert_eq!(text.lines().next().unwrap(), HEADER);
    let (_, rows) = read_csv(&out.join("run.csv"));
    assert_eq!(rows.len(), 3201);
    assert!(rows.iter().all(|r| r.len() == 28));
    assert_eq!(rows.last().unwrap()[0], 16.0);
    for f in ["fig9.png", "fig9.svg"] {
        assert!(std::fs::metadata(out.join(f)).unwrap().len() > 10_000, "{f}");
    }
    let svg = std::fs::read_to_string(out.join("fig9.svg")).unwrap();
    for label in ["θ1 [deg]", "xp [mm]", "[bar]", "t [s]"] {
        assert!(svg.contains(label), "SVG lacks {label}");
    }
}

#[test]
fn set_overrides_reach_the_plant_and_the_scenario() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path();
    let o = hydrohil(&[
        "run",
        "--set",
        "solver.step=1e-4",
        "--set",
        "valve.spool.enabled=false",
        "--set",
        "duration=2",
        "--no-plot",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (names, rows) = read_csv(&out.join("run.csv"));
    // 2 s at 0.1 ms, a row every 10 steps (1 ms), both ends
    assert_eq!(rows.len(), 2001);
    assert!((rows[1][0] - 1e-3).abs() < 1e-12);
    // algebraic valve: the spool follows the (clamped) command of the previous step
    let (u1, xs1) = (
        names.iter().position(|n| n == "u1").unwrap(),
        names.iter().position(|n| n == "xs1").unwrap(),
    );
    assert!(rows.iter().any(|r| r[u1].abs() > 0.1));
    assert!(rows.iter().all(|r| r[xs1].abs() <= 1.0));
}

#[test]
fn algebraic_valve_spool_equals_the_clamped_command() {
    let dir = tempfile::tempdir().unwrap();
    let o = hydrohil(&[
        "run",
        "--set",
        "valve.spool.enabled=false",
        "--set",
        "output.decimation=1",
        "--set",
        "duration=3",
        "--no-plot",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (names, rows) = read_csv(&dir.path().join("run.csv"));
    let c = |n: &str| names.iter().position(|x| x == n).unwrap();
    // row k holds the state after step k−1, which applied the command of row k−1
    for w in rows.windows(2) {
        for (u, xs) in [("u1", "xs1"), ("u3", "xs3")] {
            assert_eq!(w[1][c(xs)], w[0][c(u)].clamp(-1.0, 1.0));
        }
    }
}

#[test]
fn valve_input_replays_the_golden_table() {
    // The CLI path reproduces the golden vectors too (same model, same input rules).
    let dir = tempfile::tempdir().unwrap();
    let golden = repo().join("crates/model/tests/golden");
    let o = hydrohil(&[
        "run",
        "--valve-input",
        golden.join("valve-input.csv").to_str().unwrap(),
        "--set",
        "duration=10",
        "--set",
        "output.decimation=20",
        "--no-plot",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (names, rows) = read_csv(&dir.path().join("run.csv"));
    let (gnames, grows) = read_csv(&golden.join("expected-spool-on.csv"));
    assert_eq!(rows.len(), grows.len());
    for col in ["theta1", "theta2", "xp", "p1a", "p2b", "p3a", "xs1", "mode1"] {
        let (a, b) = (
            names.iter().position(|n| n == col).unwrap(),
            gnames.iter().position(|n| n == col).unwrap(),
        );
        let scale = if col.starts_with('p') { 1.0 } else { 1e-8 };
        for (r, g) in rows.iter().zip(&grows) {
            assert!(
                (r[a] - g[b]).abs() <= scale,
                "{col} at t = {}: {} vs {}",
                r[0],
                r[a],
                g[b]
            );
        }
    }
    // references are NaN: the table, not the controllers, drives the valves
    let r = names.iter().position(|n| n == "theta1_ref").unwrap();
    let u = names.iter().position(|n| n == "u3").unwrap();
    assert!(rows[0][r].is_finite()); // the scenario's references are still recorded
    assert_eq!(rows[0][u], 0.5);
}

#[test]
fn bad_input_is_a_clear_error_with_exit_code_2() {
    let cases: &[(&[&str], &str)] = &[
        (
            &["run", "--set", "valve.spool.enabeld=false"],
            "valve.spool.enabeld: unknown field `enabeld`",
        ),
        (
            &["run", "--set", "arm.m2=-1"],
            "arm.m2 = -1: must be a finite number in (0, 10000) kg",
        ),
        (
            &["run", "--set", "solver.step=2e-3"],
            "solver.step = 0.002 s: too large",
        ),
        (
            &["run", "--set", "nothing"],
            "--set nothing: no '=' between key and value",
        ),
        (&["run", "nowhere.toml"], "nowhere.toml: cannot read"),
        (&["run", "--valve-input", "nowhere.csv"], "nowhere.csv"),
        (&["plot", "nowhere.csv", "--out", "/tmp/x.png"], "nowhere.csv"),
    ];
    for (args, expect) in cases {
        let dir = tempfile::tempdir().unwrap();
        let mut a = args.to_vec();
        if a[0] == "run" {
            a.extend(["--out", dir.path().to_str().unwrap()]);
        }
        let o = hydrohil(&a);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(expect), "{args:?}: {err}");
    }
}

#[test]
fn force_runs_a_refused_step() {
    let dir = tempfile::tempdir().unwrap();
    let o = hydrohil(&[
        "run",
        "--set",
        "solver.step=1e-3",
        "--force",
        "--no-plot",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn plot_replots_a_run() {
    let dir = tempfile::tempdir().unwrap();
    let o = hydrohil(&[
        "run",
        "--set",
        "duration=1",
        "--no-plot",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert!(o.status.success());
    for ext in ["png", "svg"] {
        let fig = dir.path().join(format!("again.{ext}"));
        let o = hydrohil(&[
            "plot",
            dir.path().join("run.csv").to_str().unwrap(),
            "--out",
            fig.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(std::fs::metadata(&fig).unwrap().len() > 1000);
    }
}

#[test]
fn bench_and_check_report_their_figures() {
    let o = hydrohil(&["bench", "--steps", "20000"]);
    let s = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        s.contains("ns/step") && s.contains("real-time factor at h = 0.0005 s"),
        "{s}"
    );
    let o = hydrohil(&["check", "scenarios/fig9.toml"]);
    let s = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success() && s.contains("largest stable step 7.8"), "{s}");
}

#[cfg(unix)]
#[test]
fn sigterm_leaves_a_complete_flushed_csv() {
    // A long run (20000 s simulated: minutes of compute), stopped with SIGTERM once it says
    // it runs (its readiness line on stderr comes after the handlers are installed): the
    // CSV has every row up to the stop, none cut short, and the exit status is 2.
    use std::io::{BufRead, BufReader, Read};
    let dir = tempfile::tempdir().unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_hydrohil"))
        .args([
            "run",
            "--set",
            "duration=20000",
            "--no-plot",
            "--out",
            dir.path().to_str().unwrap(),
        ])
        .current_dir(repo())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut err = BufReader::new(child.stderr.take().unwrap());
    let mut first = String::new();
    err.read_line(&mut first).unwrap();
    assert!(
        first.starts_with("run: simulating 20000 s"),
        "readiness line: {first}"
    );
    // Rows are being written: wait until the file holds some (no sleep-and-hope).
    let csv = dir.path().join("run.csv");
    while std::fs::metadata(&csv).map(|m| m.len()).unwrap_or(0) < 100_000 {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    unsafe {
        libc_kill(child.id() as i32, 15);
    }
    let mut rest = String::new();
    err.read_to_string(&mut rest).unwrap();
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{rest}");
    assert!(rest.contains("interrupted at t ="), "{rest}");
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.ends_with('\n'));
    let (_, rows) = read_csv(&csv);
    assert!(rows.len() > 10);
    assert!(rows.iter().all(|r| r.len() == 28));
    assert!(rows.windows(2).all(|w| w[1][0] > w[0][0]));
    assert!(rows.last().unwrap()[0] < 20000.0);
}

#[cfg(unix)]
unsafe extern "C" {
    #[link_name = "kill"]
    fn libc_kill(pid: i32, sig: i32) -> i32;
}
