//! `hydrohil ctl …` against a live `hydrohil serve --api 127.0.0.1:0` target process
//! (loopback backend: the in-process PD closes the loop).

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_hydrohil");

struct Target {
    child: Child,
    url: String,
}

impl Drop for Target {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn root() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn serve(extra: &[&str]) -> Target {
    let mut child = Command::new(BIN)
        .current_dir(root())
        .args([
            "serve",
            "scenarios/fig9-hil.toml",
            "--set",
            "io.backend=loopback",
            "--api",
            "127.0.0.1:0",
        ])
        .args(extra)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut err = BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    let url = loop {
        line.clear();
        assert!(
            err.read_line(&mut line).unwrap() > 0,
            "the target exited before printing its address"
        );
        if let Some(u) = line.trim().strip_prefix("api: listening on ") {
            break u.to_string();
        }
    };
    std::thread::spawn(move || for _ in err.lines() {});
    Target { child, url }
}

fn ctl(t: &Target, args: &[&str]) -> (bool, String, String) {
    let o = Command::new(BIN)
        .arg("ctl")
        .arg("--url")
        .arg(&t.url)
        .args(args)
        .output()
        .unwrap();
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stdout).to_string(),
        String::from_utf8_lossy(&o.stderr).to_string(),
    )
}

fn ok(t: &Target, args: &[&str]) -> String {
    let (s, out, err) = ctl(t, args);
    assert!(s, "ctl {args:?} failed: {err}");
    out
}

fn json(t: &Target, args: &[&str]) -> serde_json::Value {
    serde_json::from_str(&ok(t, args)).unwrap()
}

#[test]
fn ctl_drives_a_live_target() {
    let t = serve(&[]);
    let st = json(&t, &["status"]);
    assert_eq!(st["state"], "idle");
    assert_eq!(json(&t, &["start"])["state"], "running");
    // params table
    let p = ok(&t, &["params"]);
    assert!(
        p.lines()
            .any(|l| l.starts_with("supply.pressure") && l.contains("14000000") && l.contains("(0, 1e9) Pa")),
        "{p}"
    );
    // set / get, and the errors with their messages
    assert_eq!(
        json(&t, &["set", "cylinder.mass=30", "loads.f_ext=-10"])["applied"]["cylinder.mass"],
        30.0
    );
    assert_eq!(
        ok(&t, &["get", "cylinder.mass"]).trim(),
        "cylinder.mass = 30.0 kg"
    );
    let (s, _, e) = ctl(&t, &["set", "cylinder.masss=30"]);
    assert!(
        !s && e.contains("HTTP 400") && e.contains("\"cylinder.masss\""),
        "{e}"
    );
    let (s, _, e) = ctl(&t, &["set", "supply.pressure=-1"]);
    assert!(!s && e.contains("(0, 1e9) Pa"), "{e}");
    let (s, _, e) = ctl(&t, &["set", "supply.pressure=abc"]);
    assert!(!s && e.contains("must be a number"), "{e}");
    // signals and watch
    let sig = ok(&t, &["signals"]);
    assert!(
        sig.lines().any(|l| l.starts_with("theta1 ") && l.contains("rad")),
        "{sig}"
    );
    let w = ok(&t, &["watch", "theta1,xp", "--rate", "20", "--count", "10"]);
    let lines: Vec<&str> = w.lines().collect();
    assert_eq!(lines[0], "t\ttheta1\txp");
    assert_eq!(lines.len(), 11, "{w}");
    let (s, _, e) = ctl(&t, &["watch", "theta1,nope"]);
    assert!(!s && e.contains("\"nope\""), "{e}");
    // a new reference moves the axis, seen through ctl watch
    ok(
        &t,
        &["set", "axis.theta1.move_time=0.3", "axis.theta1.target=2.0"],
    );
    std::thread::sleep(Duration::from_millis(1500));
    let w = ok(
        &t,
        &["watch", "theta1_ref,theta1", "--rate", "10", "--count", "1"],
    );
    let v: Vec<f64> = w
        .lines()
        .nth(1)
        .unwrap()
        .split('\t')
        .map(|x| x.parse().unwrap())
        .collect();
    assert!((v[1] - 2.0).abs() < 1e-6 && (v[2] - 2.0).abs() < 0.05, "{w}");
    // recording
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("r.csv");
    ok(&t, &["record", "start", f.to_str().unwrap()]);
    assert_eq!(json(&t, &["record", "status"])["active"], true);
    std::thread::sleep(Duration::from_millis(500));
    let r = json(&t, &["record", "stop"]);
    assert!(r["rows"].as_u64().unwrap() > 50);
    let text = std::fs::read_to_string(&f).unwrap();
    assert!(text.starts_with("t,theta1_ref,theta1,"));
    let (s, _, e) = ctl(&t, &["record", "stop"]);
    assert!(!s && e.contains("no recording"), "{e}");
    // stop, load (bad and good), reset
    assert_eq!(json(&t, &["stop"])["state"], "stopped");
    let (s, _, e) = ctl(&t, &["load", "scenarios/none.toml"]);
    assert!(!s && e.contains("scenarios/none.toml"), "{e}");
    let l = json(
        &t,
        &[
            "load",
            "scenarios/fig9-hil.toml",
            "--set",
            "io.backend=loopback",
            "--set",
            "loads.tau_ext1=1.5",
        ],
    );
    assert_eq!(l["state"], "idle");
    assert_eq!(
        ok(&t, &["get", "loads.tau_ext1"]).trim(),
        "loads.tau_ext1 = 1.5 N m"
    );
    json(&t, &["start"]);
    let t0 = Instant::now();
    while json(&t, &["status"])["sim_time"].as_f64().unwrap() < 0.2 {
        assert!(t0.elapsed() < Duration::from_secs(10));
        std::thread::sleep(Duration::from_millis(50));
    }
    json(&t, &["stop"]);
    assert_eq!(json(&t, &["reset"])["state"], "idle");
    assert_eq!(json(&t, &["status"])["sim_time"], 0.0);
}

#[test]
fn ctl_token_and_unreachable_target() {
    let t = serve(&["--token", "tok123"]);
    let (s, _, e) = ctl(&t, &["status"]);
    assert!(!s && e.contains("HTTP 401"), "{e}");
    let (s, _, e) = ctl(&t, &["--token", "bad", "status"]);
    assert!(!s && e.contains("HTTP 401"), "{e}");
    let (s, out, e) = ctl(&t, &["--token", "tok123", "status"]);
    assert!(s && out.contains("\"state\": \"idle\""), "{e}");
    let (s, _, e) = ctl(
        &Target {
            child: Command::new("true").spawn().unwrap(),
            url: "http://127.0.0.1:9".into(),
        },
        &["status"],
    );
    assert!(!s && e.contains("127.0.0.1:9"), "{e}");
}
