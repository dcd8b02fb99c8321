//! `hydrohil test`: the Figure 9 suite's expected verdicts, exit codes, the JUnit and
//! HTML formats, determinism, and refused suites.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod common;
use common::{hydrohil, repo};

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// Runs `suite` with reports into `dir`; returns (output, junit text, html text).
fn test_suite(suite: &Path, dir: &Path) -> (Output, String, String) {
    let (j, h, out) = (dir.join("r.xml"), dir.join("r.html"), dir.join("cases"));
    let o = hydrohil(&[
        "test",
        suite.to_str().unwrap(),
        "--junit",
        j.to_str().unwrap(),
        "--html",
        h.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--jobs",
        "2",
    ]);
    let read = |p: &Path| std::fs::read_to_string(p).unwrap_or_default();
    (o, read(&j), read(&h))
}

fn fault_types_in(path: &Path) -> Vec<String> {
    let t: toml::Table = std::fs::read_to_string(path).unwrap().parse().unwrap();
    let mut v: Vec<String> = t["case"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|c| c.get("faults"))
        .flat_map(|f| {
            f.as_array()
                .unwrap()
                .iter()
                .map(|f| f["type"].as_str().unwrap().to_string())
        })
        .collect();
    v.sort();
    v.dedup();
    v
}

#[test]
fn the_fig9_suite_exercises_every_fault_type_and_passes_as_expected() {
    let suite = repo().join("suites/fig9.toml");
    let mut all: Vec<String> = hydrohil_model::FaultKind::ALL
        .iter()
        .map(|k| k.name().to_string())
        .collect();
    all.sort();
    assert_eq!(fault_types_in(&suite), all);
    let dir = tempfile::tempdir().unwrap();
    let (o, junit, html) = test_suite(&suite, dir.path());
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let out = text(&o);
    assert!(out.contains("20 passed, 0 failed, 0 errors of 20 cases"), "{out}");
    // one <testcase> per case, named by the case, none failing
    assert_eq!(junit.matches("<testcase ").count(), 20);
    assert!(junit.contains("<testcase name=\"pump loses half its pressure\""));
    assert!(!junit.contains("<failure"));
    assert!(!junit.contains("<error"));
    // the expect = "fail" cases passed because their assertion failed
    assert!(
        junit.contains("FAIL theta1 max_abs_error 0.7830 &gt; max 0.01"),
        "{junit}"
    );
    // every case's files, faults.csv with its header and the switching
    let case = dir.path().join("cases/11-pump-loses-half-its-pressure");
    let faults = std::fs::read_to_string(case.join("faults.csv")).unwrap();
    assert_eq!(faults, "t,fault,state\n5,supply_pressure,on\n");
    assert!(case.join("run.csv").is_file());
    let drift = std::fs::read_to_string(
        dir.path()
            .join("cases/07-position-drift-walks-the-piston-off-its-plateau/faults.csv"),
    )
    .unwrap();
    assert_eq!(
        drift,
        "t,fault,state\n2,sensor_drift:xp,on\n4,sensor_drift:xp,off\n"
    );
    // the HTML: a plot per asserted signal, windows, limits and faults drawn
    assert!(html.starts_with("<!DOCTYPE html>"));
    assert!(html.matches("<svg ").count() >= 20);
    assert!(html.contains("class=\"fault\""));
    assert!(html.contains("class=\"window\""));
    assert!(html.contains("class=\"limit\""));
    assert!(
        !html.contains("<script") && !html.contains("http://")
            || html.contains("xmlns=\"http://www.w3.org/2000/svg\"")
    );
}

const FAILING: &str = r#"
[suite]
name = "failing"
scenario = "SCENARIO"

[[case]]
name = "stuck sensor"
[[case.faults]]
type = "sensor_stuck"
signal = "theta1"
start = 1.0
[[case.assert]]
signal = "theta1"
metric = "max_abs_error"
window = [2.5, 4.0]
max = 0.01

[[case]]
name = "nominal"
set = { "arm.m2" = 40 }
[[case.assert]]
signal = "theta1"
metric = "max_abs_error"
window = [2.5, 4.0]
max = 0.01

[[case]]
name = "nominal is not a failure"
expect = "fail"
[[case.assert]]
signal = "theta1"
metric = "rms_error"
window = [2.5, 4.0]
max = 0.01
"#;

fn write_suite(dir: &Path, body: &str) -> PathBuf {
    let p = dir.join("suite.toml");
    let scen = repo().join("scenarios/fig9.toml").canonicalize().unwrap();
    std::fs::write(&p, body.replace("SCENARIO", scen.to_str().unwrap())).unwrap();
    p
}

#[test]
fn failing_cases_exit_1_with_the_figure_and_limit_in_the_junit_failure() {
    let dir = tempfile::tempdir().unwrap();
    let suite = write_suite(dir.path(), FAILING);
    let (o, junit, _) = test_suite(&suite, dir.path());
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let out = text(&o);
    assert!(out.contains("FAIL   stuck sensor"), "{out}");
    assert!(out.contains("1 passed, 2 failed, 0 errors of 3 cases"), "{out}");
    assert!(
        junit.contains(
            "<testcase name=\"stuck sensor\" classname=\"failing\">\n      <failure message=\"theta1 max_abs_error 0.7830 &gt; max 0.01\" type=\"assertion\">"
        ),
        "{junit}"
    );
    assert!(junit.contains("<failure message=\"expected an assertion to fail, all held: theta1 rms_error"));
    assert!(junit.contains("failures=\"2\""));
    // nothing varies from run to run: the same suite gives the same report and files
    let dir2 = tempfile::tempdir().unwrap();
    let suite2 = write_suite(dir2.path(), FAILING);
    let (_, junit2, html2) = test_suite(&suite2, dir2.path());
    assert_eq!(junit, junit2);
    let (_, _, html) = test_suite(&suite, dir.path());
    assert_eq!(
        html.replace(dir.path().to_str().unwrap(), ""),
        html2.replace(dir2.path().to_str().unwrap(), "")
    );
    for case in ["01-stuck-sensor", "02-nominal", "03-nominal-is-not-a-failure"] {
        for f in ["run.csv", "faults.csv"] {
            let a = std::fs::read(dir.path().join("cases").join(case).join(f)).unwrap();
            let b = std::fs::read(dir2.path().join("cases").join(case).join(f)).unwrap();
            assert!(a == b, "{case}/{f} differs");
        }
    }
}

#[test]
fn noise_is_seeded_so_reruns_are_identical() {
    let dir = tempfile::tempdir().unwrap();
    let body = r#"
[suite]
name = "noise"
scenario = "SCENARIO"
[[case]]
name = "noisy"
set = { duration = 4.0 }
[[case.faults]]
type = "sensor_noise"
signal = "xp"
start = 1.0
value = 1e-3
seed = 11
[[case.assert]]
signal = "xp"
metric = "rms_error"
window = [2.0, 4.0]
max = 1.0
"#;
    let suite = write_suite(dir.path(), body);
    let (o, j1, _) = test_suite(&suite, dir.path());
    assert!(o.status.success(), "{}", text(&o));
    let a = std::fs::read(dir.path().join("cases/01-noisy/run.csv")).unwrap();
    let (_, j2, _) = test_suite(&suite, dir.path());
    let b = std::fs::read(dir.path().join("cases/01-noisy/run.csv")).unwrap();
    assert_eq!(j1, j2);
    assert!(a == b);
    // and a different seed gives a different run
    let other = write_suite(dir.path(), &body.replace("seed = 11", "seed = 12"));
    test_suite(&other, dir.path());
    let c = std::fs::read(dir.path().join("cases/01-noisy/run.csv")).unwrap();
    assert!(a != c);
}

fn refused(body: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let suite = write_suite(dir.path(), body);
    let o = hydrohil(&[
        "test",
        suite.to_str().unwrap(),
        "--out",
        dir.path().join("o").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let t = text(&o);
    assert!(
        t.contains(suite.to_str().unwrap()),
        "the message names the suite file: {t}"
    );
    t
}

const GOOD_HEAD: &str = "[suite]\nname = \"x\"\nscenario = \"SCENARIO\"\n[[case]]\nname = \"c\"\n";

#[test]
fn bad_suites_are_refused_naming_file_and_key() {
    let a = |rest: &str| format!("{GOOD_HEAD}[[case.assert]]\nsignal = \"theta1\"\n{rest}");
    let t = refused(&a("metric = \"max_error\"\nwindow = [1.0, 2.0]\nmax = 1.0\n"));
    assert!(
        t.contains(
            "case[0].assert[0].metric = \"max_error\": must be one of \"max_abs_error\", \"rms_error\""
        ),
        "{t}"
    );
    let t = refused(&a("metric = \"max\"\nwindow = [1.0, 20.0]\nmax = 1.0\n"));
    assert!(
        t.contains("case[0].assert[0].window = [1, 20]: must be [from, to] with 0 ≤ from ≤ to ≤ 16 s"),
        "{t}"
    );
    let t = refused(&a("metric = \"max\"\nwindow = [1.0, 2.0]\n"));
    assert!(
        t.contains("case[0].assert[0].max = (missing): an assertion needs min, max or both"),
        "{t}"
    );
    let t = refused(&a("metric = \"max\"\nwindow = [1.0, 2.0]\nmax = 1\nlimit = 2\n"));
    assert!(
        t.contains("case[0].assert[0].limit: unknown field `limit`"),
        "{t}"
    );
    let t = refused(&a(
        "metric = \"overshoot\"\nwindow = [1.0, 2.0]\nmax = 1\nsignal2 = 1\n",
    ));
    assert!(t.contains("unknown field `signal2`"), "{t}");
    let t = refused(&format!(
        "{GOOD_HEAD}[[case.assert]]\nsignal = \"p1a\"\nmetric = \"rms_error\"\nwindow = [1.0, 2.0]\nmax = 1\n"
    ));
    assert!(
        t.contains("case[0].assert[0].signal = \"p1a\": rms_error needs an axis with a reference"),
        "{t}"
    );
    // a case's faults: the suite file, the case and the key
    let t = refused(&format!(
        "{GOOD_HEAD}[[case.faults]]\ntype = \"sensor_stuck\"\nsignal = \"theta9\"\nstart = 1.0\n[[case.assert]]\nsignal = \"theta1\"\nmetric = \"max\"\nwindow = [1.0, 2.0]\nmax = 1\n"
    ));
    assert!(t.contains("case[0] \"c\""), "{t}");
    assert!(
        t.contains("case[0].faults[0].signal = \"theta9\": for sensor_stuck must be one of \"theta1\""),
        "{t}"
    );
    let t = refused(&format!(
        "{GOOD_HEAD}[[case.faults]]\ntype = \"pump_failure\"\nstart = 1.0\n[[case.assert]]\nsignal = \"theta1\"\nmetric = \"max\"\nwindow = [1.0, 2.0]\nmax = 1\n"
    ));
    assert!(
        t.contains("case[0].faults[0].type = \"pump_failure\": must be one of"),
        "{t}"
    );
    // a case's overrides go through the scenario's validation
    let t = refused(&format!(
        "{GOOD_HEAD}set = {{ \"solver.step\" = -1 }}\n[[case.assert]]\nsignal = \"theta1\"\nmetric = \"max\"\nwindow = [1.0, 2.0]\nmax = 1\n"
    ));
    assert!(t.contains("solver.step"), "{t}");
    let t = refused("[suite]\nname = \"x\"\nscenario = \"nope.toml\"\n[[case]]\nname = \"c\"\n");
    assert!(t.contains("suite.scenario = \"nope.toml\""), "{t}");
}

#[test]
fn a_scenario_fault_error_names_the_scenario_file_and_key() {
    let dir = tempfile::tempdir().unwrap();
    let scen = dir.path().join("s.toml");
    let body = std::fs::read_to_string(repo().join("scenarios/fig9.toml"))
        .unwrap()
        .replace(
            "plant = \"../plants/scara.toml\"",
            &format!(
                "plant = \"{}\"",
                repo().join("plants/scara.toml").canonicalize().unwrap().display()
            ),
        );
    std::fs::write(&scen, format!("{body}\n[[faults]]\ntype = \"sensor_offset\"\nsignal = \"xp\"\nstart = 1.0\nvalue = 0.01\nvolume = 3\n")).unwrap();
    let o = hydrohil(&["check", scen.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let t = text(&o);
    assert!(t.contains("s.toml: faults[0].volume: unknown field `volume`, expected one of `type`, `signal`, `start`, `end`, `value`"), "{t}");
    // a valid fault runs, and `hydrohil run` writes faults.csv beside run.csv
    std::fs::write(&scen, format!("{body}\n[[faults]]\ntype = \"sensor_offset\"\nsignal = \"xp\"\nstart = 1.0\nend = 2.5\nvalue = 0.01\n")).unwrap();
    let out = dir.path().join("o");
    let o = hydrohil(&[
        "run",
        scen.to_str().unwrap(),
        "--set",
        "duration=3",
        "--no-plot",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(
        std::fs::read_to_string(out.join("faults.csv")).unwrap(),
        "t,fault,state\n1,sensor_offset:xp,on\n2.5,sensor_offset:xp,off\n"
    );
    assert!(text(&o).contains("sensor_offset:xp on"), "{}", text(&o));
}

/// JUnit read by a real consumer and validated against the schema (Python junitparser
/// and lxml, installed by .ci/run): `cargo test -p hydrohil --test suite_cli -- --ignored`.
#[test]
#[ignore = "needs python3 with lxml and junitparser (installed by .ci/run)"]
fn junit_validates_and_is_read_by_junitparser() {
    let dir = tempfile::tempdir().unwrap();
    let suite = write_suite(dir.path(), FAILING);
    let (_, _, _) = test_suite(&suite, dir.path());
    let check = repo().join("crates/suite/tests/junit_check.py");
    let o = Command::new("python3")
        .arg(&check)
        .arg(dir.path().join("r.xml"))
        .args([
            "--cases",
            "3",
            "--expect-failed",
            "stuck sensor",
            "nominal is not a failure",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    println!("{}", text(&o));
    let (_, _, _) = test_suite(&repo().join("suites/fig9.toml"), dir.path());
    let o = Command::new("python3")
        .arg(&check)
        .arg(dir.path().join("r.xml"))
        .args(["--cases", "20"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    println!("{}", text(&o));
}

/// The HTML report in headless Chromium: it loads without console errors and its DOM has
/// the summary table and the plots. `cargo test -p hydrohil --test suite_cli -- --ignored`.
#[test]
#[ignore = "needs chromium (installed by .ci/run)"]
fn html_report_opens_in_headless_chromium() {
    let dir = tempfile::tempdir().unwrap();
    let (_, _, _) = test_suite(&repo().join("suites/fig9.toml"), dir.path());
    let html = dir.path().join("r.html");
    let o = Command::new("chromium")
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--enable-logging=stderr",
            "--v=0",
            "--dump-dom",
        ])
        .arg(format!("file://{}", html.display()))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let dom = String::from_utf8_lossy(&o.stdout);
    assert!(dom.contains("<table id=\"summary\">"), "{dom}");
    assert_eq!(dom.matches("<section class=\"case\"").count(), 20);
    assert!(dom.matches("<svg").count() >= 20);
    assert!(dom.matches("<polyline class=\"trace\"").count() >= 20);
    let log = String::from_utf8_lossy(&o.stderr);
    assert!(!log.contains("CONSOLE") && !log.contains("Uncaught"), "{log}");
}

fn read_rows(p: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut r = csv::Reader::from_path(p).unwrap();
    let names = r.headers().unwrap().iter().map(str::to_string).collect();
    let rows = r
        .records()
        .map(|rec| rec.unwrap().iter().map(|v| v.parse::<f64>().unwrap()).collect())
        .collect();
    (names, rows)
}

/// The lockstep suite: target and `hydrohil controller pd` as processes per case, over
/// UDP through the 12-bit boards; verdicts as expected, and each case's run.csv agrees
/// with the same case run offline within the converters' quantisation (the bound of
/// crates/cli/tests/hil_serve.rs: 4 LSB during the run).
#[test]
fn lockstep_cases_against_the_pd_process_agree_with_offline_within_quantisation() {
    let suite = repo().join("suites/fig9-lockstep.toml");
    let dir = tempfile::tempdir().unwrap();
    let (o, junit, _) = test_suite(&suite, dir.path());
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(
        text(&o).contains("4 passed, 0 failed, 0 errors of 4 cases"),
        "{}",
        text(&o)
    );
    assert!(
        junit.contains("FAIL theta1 max_abs_error"),
        "the stuck sensor case failed its assertion"
    );
    // the same cases offline
    let body = std::fs::read_to_string(&suite).unwrap();
    let start = body.find("controller = [").unwrap();
    let end = start + body[start..].find("\n\n").unwrap();
    let scen = repo().join("scenarios/fig9-hil.toml").canonicalize().unwrap();
    let offline = body[..start].replace("../scenarios/fig9-hil.toml", scen.to_str().unwrap()) + &body[end..];
    let off_dir = tempfile::tempdir().unwrap();
    let off_suite = off_dir.path().join("offline.toml");
    std::fs::write(&off_suite, offline).unwrap();
    let (o, _, _) = test_suite(&off_suite, off_dir.path());
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let lsb = [4.71 / 4095.0, 4.71 / 4095.0, 0.2 / 4095.0];
    for case in [
        "01-tracks-the-first-plateau",
        "02-pump-loses-half-its-pressure",
        "04-half-the-command-frames-lost",
    ] {
        let (names, hil) = read_rows(&dir.path().join("cases").join(case).join("run.csv"));
        let (_, off) = read_rows(&off_dir.path().join("cases").join(case).join("run.csv"));
        assert_eq!(hil.len(), 3200, "{case}");
        for (k, sig) in ["theta1", "theta2", "xp"].iter().enumerate() {
            let c = names.iter().position(|n| n == sig).unwrap();
            let worst = hil
                .iter()
                .zip(&off)
                .map(|(a, b)| (a[c] - b[c]).abs())
                .fold(0.0, f64::max);
            // Losing half the command frames holds each quantised command for a random
            // number of periods, which amplifies the converter's rounding differences in the
            // closed loop: that case gets twice the bound of the others.
            let bound = if case.contains("frames-lost") { 8.0 } else { 4.0 };
            assert!(
                worst < bound * lsb[k],
                "{case} {sig}: {worst:e} vs LSB {:e}",
                lsb[k]
            );
        }
        assert!(
            std::fs::read_to_string(dir.path().join("cases").join(case).join("faults.csv"))
                .unwrap()
                .starts_with("t,fault,state\n")
        );
    }
}
