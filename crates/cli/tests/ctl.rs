//! `hydrohil ctl …` against a live `hydrohil serve --api 127.0.0.1:0` target process
//! (loopback backend: the in-process PD closes the loop). `ctl` is never given the token:
//! it reads it from the target's runtime file. Every wait is a bounded poll of a condition,
//! so the tests hold on a loaded machine.

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_hydrohil");

struct Target {
    child: Child,
    url: String,
    /// The runtime directory (HYDROHIL_RUNTIME_DIR) of the target and of its ctl calls.
    runtime: tempfile::TempDir,
    /// The recordings directory.
    data: tempfile::TempDir,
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
    let runtime = tempfile::tempdir().unwrap();
    let data = tempfile::tempdir().unwrap();
    let mut child = Command::new(BIN)
        .current_dir(root())
        .env("HYDROHIL_RUNTIME_DIR", runtime.path())
        .env_remove("HYDROHIL_TOKEN")
        .args([
            "serve",
            "scenarios/fig9-hil.toml",
            "--set",
            "io.backend=loopback",
            "--api",
            "127.0.0.1:0",
        ])
        .arg("--data-dir")
        .arg(data.path())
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
    Target {
        child,
        url,
        runtime,
        data,
    }
}

fn ctl(t: &Target, args: &[&str]) -> (bool, String, String) {
    let o = Command::new(BIN)
        .env("HYDROHIL_RUNTIME_DIR", t.runtime.path())
        .env_remove("HYDROHIL_TOKEN")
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
    // a new reference moves the axis, seen through ctl watch: the reference is at the
    // target once the move time has passed in simulated time, and θ1 follows it.
    ok(
        &t,
        &["set", "axis.theta1.move_time=0.3", "axis.theta1.target=2.0"],
    );
    let w = poll(60.0, "θ1 at its new target 2.0 rad", || {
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
        ((v[1] - 2.0).abs() < 1e-6 && (v[2] - 2.0).abs() < 0.05).then_some(w)
    });
    assert!(w.starts_with("t\ttheta1_ref\ttheta1\n"), "{w}");
    // recording, by name, into the recordings directory; downloaded with record get
    let (s, _, e) = ctl(&t, &["record", "start", "/tmp/r.csv"]);
    assert!(!s && e.contains("not allowed"), "{e}");
    ok(&t, &["record", "start", "r.csv"]);
    assert_eq!(json(&t, &["record", "status"])["active"], true);
    poll(60.0, "50 rows recorded", || {
        (json(&t, &["record", "status"])["rows"].as_u64().unwrap() > 50).then_some(())
    });
    let r = json(&t, &["record", "stop"]);
    assert!(r["rows"].as_u64().unwrap() > 50);
    let text = std::fs::read_to_string(t.data.path().join("r.csv")).unwrap();
    assert!(text.starts_with("t,theta1_ref,theta1,"));
    let here = tempfile::tempdir().unwrap();
    let got = here.path().join("got.csv");
    ok(&t, &["record", "get", "r.csv", "--out", got.to_str().unwrap()]);
    assert_eq!(std::fs::read_to_string(&got).unwrap(), text);
    let (s, _, e) = ctl(&t, &["record", "stop"]);
    assert!(!s && e.contains("no recording"), "{e}");
    // stop, load (bad and good), reset
    assert_eq!(json(&t, &["stop"])["state"], "stopped");
    let (s, _, e) = ctl(&t, &["load", "scenarios/none.toml"]);
    assert!(!s && e.contains("none.toml"), "{e}");
    let (s, _, e) = ctl(&t, &["load", "/etc/passwd"]);
    assert!(!s && e.contains("not allowed") && !e.contains("root:"), "{e}");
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
    poll(60.0, "sim time 0.2 s", || {
        (json(&t, &["status"])["sim_time"].as_f64().unwrap() >= 0.2).then_some(())
    });
    json(&t, &["stop"]);
    assert_eq!(json(&t, &["reset"])["state"], "idle");
    assert_eq!(json(&t, &["status"])["sim_time"], 0.0);
}

/// Polls `f` every 50 ms until it returns Some, or panics after `secs`.
fn poll<T>(secs: f64, what: &str, mut f: impl FnMut() -> Option<T>) -> T {
    let t0 = Instant::now();
    loop {
        if let Some(v) = f() {
            return v;
        }
        assert!(
            t0.elapsed() < Duration::from_secs_f64(secs),
            "timed out after {secs} s waiting for {what}"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

#[test]
fn ctl_token_and_unreachable_target() {
    let tok = "0123456789abcdef-given";
    let t = serve(&["--token", tok]);
    // The runtime file has the given token: ctl works without being told.
    let (s, out, e) = ctl(&t, &["status"]);
    assert!(s && out.contains("\"state\": \"idle\""), "{e}");
    // A wrong token given explicitly wins over the file, and is refused.
    let (s, _, e) = ctl(&t, &["--token", "bad", "status"]);
    assert!(!s && e.contains("HTTP 401"), "{e}");
    // Without the runtime file (another user's, another directory) and without a token: 401.
    let o = Command::new(BIN)
        .env("HYDROHIL_RUNTIME_DIR", t.data.path())
        .env_remove("HYDROHIL_TOKEN")
        .args(["ctl", "--url", &t.url, "status"])
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && e.contains("HTTP 401"), "{e}");
    let (s, out, e) = ctl(&t, &["--token", tok, "status"]);
    assert!(s && out.contains("\"state\": \"idle\""), "{e}");
    let (s, _, e) = ctl(
        &Target {
            child: Command::new("true").spawn().unwrap(),
            url: "http://127.0.0.1:9".into(),
            runtime: tempfile::tempdir().unwrap(),
            data: tempfile::tempdir().unwrap(),
        },
        &["status"],
    );
    assert!(!s && e.contains("127.0.0.1:9"), "{e}");
}

#[test]
fn weak_token_and_no_token_off_loopback_are_refused() {
    for (args, needle) in [
        (vec!["--api", "127.0.0.1:0", "--token", "short"], "at least 16"),
        (vec!["--api", "0.0.0.0:0", "--no-token"], "loopback"),
    ] {
        let o = Command::new(BIN)
            .current_dir(root())
            .args(["serve", "scenarios/fig9-hil.toml", "--set", "io.backend=loopback"])
            .args(&args)
            .output()
            .unwrap();
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && e.contains(needle), "{args:?}: {e}");
    }
}

#[test]
fn ctl_fault_add_list_clear() {
    let t = serve(&[]);
    // Scheduled 100 s from now on the idle target (sim time 0), so it is listed as such.
    let f = json(
        &t,
        &[
            "fault",
            "add",
            "sensor_offset",
            "--signal",
            "theta2",
            "--start",
            "100",
            "--value",
            "-0.05",
        ],
    );
    let id = f["id"].as_u64().unwrap();
    assert_eq!(f["start"], 100.0);
    assert_eq!(f["value"], -0.05);
    assert_eq!(f["source"], "api");
    let list = ok(&t, &["fault", "list"]);
    let row = list
        .lines()
        .find(|l| l.trim_start().starts_with(&format!("{id} ")))
        .unwrap_or_else(|| panic!("fault {id} listed: {list}"));
    for w in ["sensor_offset", "theta2", "100", "-0.05", "scheduled", "api"] {
        assert!(row.contains(w), "{w} in {row}");
    }
    // A bad one: the scenario file's message, naming the key; ctl fails.
    let (s, _, err) = ctl(
        &t,
        &[
            "fault",
            "add",
            "sensor_offset",
            "--signal",
            "nope",
            "--value",
            "1",
        ],
    );
    assert!(!s);
    assert!(
        err.contains("signal = \"nope\"") && err.contains("must be one of"),
        "{err}"
    );
    // Cleared: gone from the list; clearing it again fails with 404's message.
    assert_eq!(
        json(&t, &["fault", "clear", &id.to_string()])["deleted"]["id"].as_u64(),
        Some(id)
    );
    assert!(!ok(&t, &["fault", "list"]).contains("sensor_offset"));
    let (s, _, err) = ctl(&t, &["fault", "clear", &id.to_string()]);
    assert!(!s);
    assert!(err.contains(&format!("no fault with id {id}")), "{err}");
}
