//! API contract tests: every endpoint with good and bad input, against an in-process target
//! and server on an ephemeral loopback port (the Figure 9 HIL scenario, loopback backend).

mod common;

use std::io::Read;
use std::time::Duration;

use common::*;
use serde_json::{Value, json};

fn mean(rows: &[Vec<f64>], col: usize) -> f64 {
    rows.iter().map(|r| r[col]).sum::<f64>() / rows.len() as f64
}

#[test]
fn lifecycle_start_stop_reset() {
    let (_s, c) = start();
    let st = status(&c);
    assert_eq!(st["state"], "idle");
    assert_eq!(st["sim_time"], 0.0);
    for key in [
        "tet_last_ns",
        "tet_mean_ns",
        "tet_max_ns",
        "overruns",
        "periods_elapsed",
        "dropped_samples",
        "watchdog",
        "frames",
    ] {
        assert!(st.get(key).is_some(), "status has {key}: {st}");
    }
    assert_eq!(c.lifecycle("start").unwrap()["state"], "running");
    let (code, v) = c.raw("POST", "/api/start", None).unwrap();
    assert_eq!(code, 409, "{v}");
    assert!(v["error"].as_str().unwrap().contains("already running"));
    wait_for(10.0, "sim time > 0.3 s", || {
        (status(&c)["sim_time"].as_f64().unwrap() > 0.3).then_some(())
    });
    assert_eq!(c.lifecycle("stop").unwrap()["state"], "stopped");
    let t_stop = status(&c)["sim_time"].as_f64().unwrap();
    std::thread::sleep(Duration::from_millis(200));
    let st = status(&c);
    assert_eq!(st["state"], "stopped");
    assert_eq!(
        st["sim_time"].as_f64().unwrap(),
        t_stop,
        "a stopped target does not step"
    );
    assert!(
        st["last_run_end"]
            .as_str()
            .unwrap()
            .contains("stopped on request")
    );
    // Start again: continues from where it stopped.
    c.lifecycle("start").unwrap();
    wait_for(10.0, "sim time advances after restart", || {
        (status(&c)["sim_time"].as_f64().unwrap() > t_stop + 0.1).then_some(())
    });
    // Reset while running: back to t ≈ 0 without stopping.
    c.lifecycle("reset").unwrap();
    let st = status(&c);
    assert_eq!(st["state"], "running");
    wait_for(5.0, "reset to t≈0 while running", || {
        (status(&c)["sim_time"].as_f64().unwrap() < 0.2).then_some(())
    });
    c.lifecycle("stop").unwrap();
    // Reset while stopped: rebuilt, idle, t = 0.
    assert_eq!(c.lifecycle("reset").unwrap()["state"], "idle");
    let st = status(&c);
    assert_eq!(st["sim_time"], 0.0);
    assert_eq!(st["periods_elapsed"], 0);
    // Stop when not running is harmless.
    let v = c.lifecycle("stop").unwrap();
    assert_eq!(v["was_running"], false);
}

#[test]
fn load_scenario_good_and_bad() {
    let (_s, c) = start();
    let path = scenario().display().to_string();
    let v = c
        .call(
            "POST",
            "/api/scenario",
            Some(&json!({"path": path, "set": ["io.backend=loopback", "loads.f_ext=5"]})),
        )
        .unwrap();
    assert_eq!(v["state"], "idle");
    assert_eq!(
        c.call("GET", "/api/params/loads.f_ext", None).unwrap()["value"],
        5.0
    );
    // A missing file in the scenario directory: the usual config error, naming the file.
    let missing = root().join("scenarios/none.toml").display().to_string();
    let (code, v) = c
        .raw("POST", "/api/scenario", Some(&json!({"path": missing})))
        .unwrap();
    assert_eq!(code, 400);
    assert!(v["error"].as_str().unwrap().contains("none.toml"), "{v}");
    // Outside the scenario directories: "not allowed", whether it exists or not.
    for p in ["/nonexistent/x.toml", "/etc/passwd", "../Cargo.toml"] {
        let (code, v) = c.raw("POST", "/api/scenario", Some(&json!({"path": p}))).unwrap();
        assert_eq!(code, 400, "{p}");
        assert!(
            v["error"].as_str().unwrap().starts_with("not allowed"),
            "{p}: {v}"
        );
    }
    // The scenario names its plant file: the API does not redirect it.
    let (code, v) = c
        .raw(
            "POST",
            "/api/scenario",
            Some(&json!({"path": path, "set": ["plant=/etc/passwd"]})),
        )
        .unwrap();
    assert_eq!(code, 400);
    assert!(v["error"].as_str().unwrap().contains("not allowed"), "{v}");
    // A bad value: the config error names the key.
    let (code, v) = c
        .raw(
            "POST",
            "/api/scenario",
            Some(&json!({"path": path, "set": ["io.backend=loopback", "solver.step=-1"]})),
        )
        .unwrap();
    assert_eq!(code, 400);
    assert!(v["error"].as_str().unwrap().contains("solver.step"), "{v}");
    // A malformed override and a malformed body.
    let (code, _) = c
        .raw(
            "POST",
            "/api/scenario",
            Some(&json!({"path": path, "set": ["nokey"]})),
        )
        .unwrap();
    assert_eq!(code, 400);
    let (code, _) = c.raw("POST", "/api/scenario", Some(&json!({"set": []}))).unwrap();
    assert_eq!(code, 400);
    let (code, _) = c
        .raw("POST", "/api/scenario", Some(&json!({"path": path, "set": "x"})))
        .unwrap();
    assert_eq!(code, 400);
    // Not while running.
    c.lifecycle("start").unwrap();
    let (code, v) = c
        .raw(
            "POST",
            "/api/scenario",
            Some(&json!({"path": path, "set": ["io.backend=loopback"]})),
        )
        .unwrap();
    assert_eq!(code, 409, "{v}");
    c.lifecycle("stop").unwrap();
    // The target still works after the failed loads.
    c.lifecycle("start").unwrap();
    wait_for(10.0, "running after failed loads", || {
        (status(&c)["sim_time"].as_f64().unwrap() > 0.1).then_some(())
    });
}

#[test]
fn params_list_and_get() {
    let (_s, c) = start();
    let v = c.params().unwrap();
    let list = v["params"].as_array().unwrap();
    let names: Vec<&str> = list.iter().map(|p| p["name"].as_str().unwrap()).collect();
    for n in [
        "supply.pressure",
        "cylinder.mass",
        "arm.m2",
        "loads.tau_ext1",
        "loads.tau_ext2",
        "loads.f_ext",
        "axis.theta1.kp",
        "axis.theta1.kd",
        "axis.theta1.filter",
        "axis.theta1.limit",
        "axis.xp.target",
        "axis.xp.move_time",
        "valve.transition_pressure",
        "valve.spool.natural_frequency",
        "valve.spool.damping",
        "valve.spool.velocity_limit",
        "valve.spool.acceleration_limit",
        "valve.datasheet.nominal_flow",
    ] {
        assert!(names.contains(&n), "{n} listed");
    }
    let sp = list.iter().find(|p| p["name"] == "supply.pressure").unwrap();
    assert_eq!(sp["unit"], "Pa");
    assert_eq!(sp["value"], 140e5);
    assert_eq!(sp["min"], 0.0);
    assert_eq!(sp["range"], "(0, 1e9) Pa");
    assert!(!sp["description"].as_str().unwrap().is_empty());
    let v = c.call("GET", "/api/params/axis.theta1.kp", None).unwrap();
    assert_eq!(v["value"], 3.0);
    assert_eq!(v["unit"], "1/rad");
    let (code, v) = c.raw("GET", "/api/params/no.such", None).unwrap();
    assert_eq!(code, 404);
    assert!(v["error"].as_str().unwrap().contains("no.such"));
}

#[test]
fn set_params_validation() {
    let (_s, c) = start();
    let put = |b: Value| c.raw("PUT", "/api/params", Some(&b)).unwrap();
    let (code, v) = put(json!({"cylinder.mass": 30}));
    assert_eq!(code, 200, "{v}");
    assert_eq!(v["applied"]["cylinder.mass"], 30.0);
    assert_eq!(
        c.call("GET", "/api/params/cylinder.mass", None).unwrap()["value"],
        30.0
    );
    // Unknown name → 400 naming it; nothing of the batch applied.
    let (code, v) = put(json!({"arm.m2": 40, "cylinder.masss": 1}));
    assert_eq!(code, 400);
    assert!(v["error"].as_str().unwrap().contains("\"cylinder.masss\""), "{v}");
    assert_eq!(
        c.call("GET", "/api/params/arm.m2", None).unwrap()["value"],
        33.0,
        "atomic: all or nothing"
    );
    // Out of range → 400 with the range.
    let (code, v) = put(json!({"supply.pressure": -1}));
    assert_eq!(code, 400);
    assert!(v["error"].as_str().unwrap().contains("(0, 1e9) Pa"), "{v}");
    let (code, v) = put(json!({"axis.xp.limit": 1.5}));
    assert_eq!(code, 400);
    assert!(v["error"].as_str().unwrap().contains("(0, 1]"), "{v}");
    // Wrong type → 400.
    for bad in [
        json!({"cylinder.mass": "30"}),
        json!({"cylinder.mass": null}),
        json!({"cylinder.mass": [1]}),
        json!({"cylinder.mass": true}),
    ] {
        let (code, v) = put(bad);
        assert_eq!(code, 400);
        assert!(v["error"].as_str().unwrap().contains("expected a number"), "{v}");
    }
    // Not an object, empty, not JSON.
    assert_eq!(put(json!([1, 2])).0, 400);
    assert_eq!(put(json!({})).0, 400);
    let (code, v) = c
        .raw("PUT", "/api/params", Some(&Value::String("{".into())))
        .unwrap();
    assert_eq!(code, 400, "{v}");
    // The final gate (PreparedParams::new: the valve fit) rejects what the table cannot see.
    let (code, v) = put(json!({"valve.datasheet.leakage_flow": 1.0}));
    assert_eq!(code, 400, "{v}");
    assert!(v["error"].as_str().unwrap().contains("valve"), "{v}");
    // Oversized body → 413.
    // (raw HTTP: the server answers as soon as it knows, without reading the whole body)
    use std::io::Write;
    let addr = c.url().trim_start_matches("http://").to_string();
    let auth = format!("Authorization: Bearer {}\r\n", token(&_s));
    for chunked in [false, true] {
        let mut s = std::net::TcpStream::connect(&addr).unwrap();
        let body = format!(
            "{{\"cylinder.mass\": 30, \"pad\": \"{}\"}}",
            "x".repeat(100 * 1024)
        );
        let head = if chunked {
            format!(
                "PUT /api/params HTTP/1.1\r\nHost: 127.0.0.1\r\n{auth}Content-Type: application/json\r\nTransfer-Encoding: chunked\r\n\r\n{:x}\r\n",
                body.len()
            )
        } else {
            format!(
                "PUT /api/params HTTP/1.1\r\nHost: 127.0.0.1\r\n{auth}Content-Type: application/json\r\nContent-Length: {}\r\n\r\n",
                body.len()
            )
        };
        s.write_all(head.as_bytes()).unwrap();
        let _ = s.write_all(body.as_bytes());
        let _ = s.write_all(b"\r\n0\r\n\r\n");
        let mut buf = [0u8; 1024];
        let n = s.read(&mut buf).unwrap();
        let line = String::from_utf8_lossy(&buf[..n]).to_string();
        assert!(line.starts_with("HTTP/1.1 413"), "chunked {chunked}: {line}");
        // The documented error body, not the framework's text/plain.
        assert!(line.contains("content-type: application/json"), "{line}");
        assert!(
            line.contains("{\"error\":\"the body is larger than 65536 bytes\"}"),
            "{line}"
        );
    }
    assert_eq!(
        c.call("GET", "/api/params/cylinder.mass", None).unwrap()["value"],
        30.0
    );
}

#[test]
fn unknown_endpoint_and_assets() {
    let (_s, c) = start();
    let (code, v) = c.raw("GET", "/api/nothing", None).unwrap();
    assert_eq!(code, 404);
    assert!(v["error"].as_str().unwrap().contains("/api/nothing"));
    let (code, v) = c.raw("DELETE", "/api/status", None).unwrap();
    assert_eq!(code, 405);
    assert!(v["error"].as_str().unwrap().contains("DELETE"), "{v}");
    for (p, needle) in [
        ("/", "<title>hydrohil target</title>"),
        ("/assets/app.js", "api/stream"),
        ("/assets/uPlot.iife.min.js", "uPlot"),
        ("/assets/uPlot.min.css", ".uplot"),
        ("/assets/uPlot.LICENSE", "MIT"),
    ] {
        let r = ureq::get(&format!("{}{p}", c.url()))
            .set("Authorization", &format!("Bearer {}", token(&_s)))
            .call()
            .unwrap();
        let body = r.into_string().unwrap();
        assert!(body.contains(needle), "{p}");
    }
    let (code, _) = c.raw("GET", "/assets/nope.js", None).unwrap();
    assert_eq!(code, 404);
}

#[test]
fn signals_and_stream_validation() {
    let (_s, c) = start();
    let v = c.call("GET", "/api/signals", None).unwrap();
    let names: Vec<&str> = v["signals"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, hydrohil_sim::COLUMNS.to_vec());
    assert_eq!(v["stream_rate"], 200.0);
    // Unknown signal → 400 naming it (before the upgrade).
    let e = c.watch("theta1,bogus", 10.0, |_| true).unwrap_err();
    let e = e.downcast::<hydrohil_host::ApiError>().unwrap();
    assert_eq!(e.status, 400);
    assert!(e.message.contains("\"bogus\""), "{e}");
    for q in [
        "",
        "signals=",
        "signals=theta1&rate=0",
        "signals=theta1&rate=abc",
        "signals=theta1&format=xml",
    ] {
        let (code, _) = c.raw("GET", &format!("/api/stream?{q}"), None).unwrap();
        assert_eq!(code, 400, "{q}");
    }
    // Valid query but not a WebSocket request → 400.
    let (code, v) = c.raw("GET", "/api/stream?signals=theta1", None).unwrap();
    assert_eq!(code, 400, "{v}");
}

#[test]
fn stream_delivers_rows_at_the_rate() {
    let (_s, c) = start();
    c.lifecycle("start").unwrap();
    // Past the start transient (the chambers fill in the first steps).
    wait_for(60.0, "t > 0.5", || {
        (status(&c)["sim_time"].as_f64().unwrap() > 0.5).then_some(())
    });
    let (names, rows) = collect(&c, "theta1,xp,p1a", 50.0, 2.0);
    assert_eq!(names, ["t", "theta1", "xp", "p1a"]);
    assert!(
        rows.len() >= 50 && rows.len() <= 130,
        "{} rows in 2 s at 50/s",
        rows.len()
    );
    for w in rows.windows(2) {
        let dt = w[1][0] - w[0][0];
        assert!((dt - 0.02).abs() < 1e-6, "rows 20 ms apart in sim time: {dt}");
    }
    // Physical values: θ1 within its travel, p1a between the vacuum floor (−1 bar gauge) and
    // the supply pressure (it reaches the floor while θ1's first move saturates the valve).
    let bad: Vec<_> = rows
        .iter()
        .filter(|r| !(r.len() == 4 && r[1] > 0.0 && (-1e5..=14e6).contains(&r[3])))
        .collect();
    assert!(bad.is_empty(), "{bad:?}");
}

#[test]
fn compact_frames() {
    use tungstenite::Message;
    let (_s, c) = start();
    c.lifecycle("start").unwrap();
    let url = format!(
        "{}/api/stream?signals=xp,u3&rate=100&format=compact",
        c.url().replace("http://", "ws://")
    );
    use tungstenite::client::IntoClientRequest;
    let mut req = url.into_client_request().unwrap();
    req.headers_mut()
        .insert("Authorization", format!("Bearer {}", token(&_s)).parse().unwrap());
    let (mut ws, _) = tungstenite::connect(req).unwrap();
    let hello: Value = serde_json::from_str(ws.read().unwrap().to_text().unwrap()).unwrap();
    assert_eq!(hello["format"], "compact");
    assert_eq!(hello["rate"], 100.0);
    let mut got = 0;
    while got < 3 {
        if let Message::Binary(b) = ws.read().unwrap() {
            let u64_at = |i: usize| u64::from_le_bytes(b[i..i + 8].try_into().unwrap());
            let rows = u32::from_le_bytes(b[16..20].try_into().unwrap()) as usize;
            let width = u32::from_le_bytes(b[20..24].try_into().unwrap()) as usize;
            assert_eq!(width, 3);
            assert_eq!(b.len(), 24 + 8 * rows * width);
            assert_eq!(u64_at(0), got as u64, "seq");
            let xp = f64::from_le_bytes(b[24 + 8..24 + 16].try_into().unwrap());
            assert!(xp > 0.0 && xp < 0.2, "xp {xp}");
            got += 1;
        }
    }
}

#[test]
fn recording_to_csv() {
    let (s, c) = start();
    let dir = s.app.config.data_dir.clone();
    let (code, _) = c.raw("POST", "/api/record/stop", None).unwrap();
    assert_eq!(code, 409, "nothing to stop");
    for bad in ["/tmp/x.csv", "../x.csv", "sub/x.csv", "x.txt", ".x.csv", ""] {
        let (code, v) = c
            .raw("POST", "/api/record/start", Some(&json!({"name": bad})))
            .unwrap();
        assert_eq!(code, 400, "{bad}: {v}");
        assert!(v["error"].as_str().unwrap().starts_with("not allowed"), "{v}");
    }
    let (code, _) = c
        .raw("POST", "/api/record/start", Some(&json!({"path": "rec.csv"})))
        .unwrap();
    assert_eq!(code, 400, "the key is name");
    c.lifecycle("start").unwrap();
    c.call("POST", "/api/record/start", Some(&json!({"name": "rec.csv"})))
        .unwrap();
    let (code, _) = c
        .raw("POST", "/api/record/start", Some(&json!({"name": "rec2.csv"})))
        .unwrap();
    assert_eq!(code, 409, "already recording");
    assert!(!dir.join("rec2.csv").exists());
    assert_eq!(c.call("GET", "/api/record", None).unwrap()["active"], true);
    wait_for(60.0, "100 rows recorded", || {
        (c.call("GET", "/api/record", None).unwrap()["rows"]
            .as_u64()
            .unwrap()
            > 100)
            .then_some(())
    });
    let v = c.call("POST", "/api/record/stop", None).unwrap();
    assert_eq!(v["name"], "rec.csv");
    let rows = v["rows"].as_u64().unwrap();
    let path = dir.join("rec.csv");
    let text = std::fs::read_to_string(&path).unwrap();
    use std::os::unix::fs::PermissionsExt;
    assert_eq!(
        std::fs::metadata(&path).unwrap().permissions().mode() & 0o777,
        0o600
    );
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        hydrohil_sim::COLUMNS.join(","),
        "run.csv header"
    );
    let body: Vec<&str> = lines.collect();
    assert_eq!(body.len() as u64, rows);
    let t: Vec<f64> = body
        .iter()
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert!(
        t.windows(2).all(|w| (w[1] - w[0] - 0.005).abs() < 1e-9),
        "5 ms rows, as run.csv"
    );
    let info = c.call("GET", "/api/record", None).unwrap();
    assert_eq!(info["active"], false);
    assert_eq!(info["files"], json!([{"name": "rec.csv", "bytes": text.len()}]));
    // Downloaded byte for byte.
    assert_eq!(c.download("/api/record/rec.csv").unwrap(), text.as_bytes());
    let e = c.download("/api/record/none.csv").unwrap_err();
    assert_eq!(e.downcast::<hydrohil_host::ApiError>().unwrap().status, 404);
    let e = c.download("/api/record/..%2F..%2Fetc%2Fpasswd").unwrap_err();
    let e = e.downcast::<hydrohil_host::ApiError>().unwrap();
    assert_eq!(e.status, 400);
    assert!(!e.message.contains("root:"), "{e}");
    // An existing file is not overwritten.
    let (code, v) = c
        .raw("POST", "/api/record/start", Some(&json!({"name": "rec.csv"})))
        .unwrap();
    assert_eq!(code, 409, "{v}");
    assert!(v["error"].as_str().unwrap().contains("not overwritten"), "{v}");
    assert_eq!(std::fs::read_to_string(&path).unwrap(), text);
}

#[test]
fn supply_pressure_change_takes_effect() {
    let (_s, c) = start();
    c.lifecycle("start").unwrap();
    // Settle past the start transient (θ1 holds until t = 1 s).
    wait_for(10.0, "t > 0.5", || {
        (status(&c)["sim_time"].as_f64().unwrap() > 0.5).then_some(())
    });
    let (n, before) = collect(&c, "p1a,p1b", 200.0, 0.3);
    assert_eq!(n[1], "p1a");
    let pm_before = (mean(&before, 1) + mean(&before, 2)) / 2.0;
    c.set(&serde_json::from_value(json!({"supply.pressure": 70e5})).unwrap())
        .unwrap();
    std::thread::sleep(Duration::from_millis(300));
    let (_, after) = collect(&c, "p1a,p1b", 200.0, 0.3);
    let pm_after = (mean(&after, 1) + mean(&after, 2)) / 2.0;
    // A held vane sits at about Ps/2 in both chambers.
    assert!((pm_before - 70e5).abs() < 10e5, "before: {pm_before}");
    assert!((pm_after - 35e5).abs() < 10e5, "after: {pm_after}");
    assert!(status(&c)["commands"]["applied"].as_u64().unwrap() >= 1);
}

#[test]
fn cylinder_mass_change_takes_effect() {
    let (_s, c) = start();
    c.lifecycle("start").unwrap();
    wait_for(10.0, "t > 0.5", || {
        (status(&c)["sim_time"].as_f64().unwrap() > 0.5).then_some(())
    });
    // Holding position, the chambers carry the weight: m·g = p3b·Ab − p3a·Aa.
    let (_, before) = collect(&c, "p3a,p3b", 200.0, 0.3);
    let d_before = mean(&before, 2) - mean(&before, 1);
    c.set(&serde_json::from_value(json!({"cylinder.mass": 60})).unwrap())
        .unwrap();
    std::thread::sleep(Duration::from_millis(500));
    let (_, after) = collect(&c, "p3a,p3b", 200.0, 0.3);
    let d_after = mean(&after, 2) - mean(&after, 1);
    assert!(
        (d_after - d_before).abs() > 1e5,
        "the pressure difference carrying the load changes: {d_before} → {d_after}"
    );
}

#[test]
fn new_reference_moves_the_axis() {
    let (_s, c) = start();
    c.lifecycle("start").unwrap();
    c.set(&serde_json::from_value(json!({"axis.xp.move_time": 0.2, "axis.xp.target": 0.05})).unwrap())
        .unwrap();
    assert_eq!(
        c.call("GET", "/api/params/axis.xp.target", None).unwrap()["value"],
        0.05
    );
    let (_, rows) = collect(&c, "xp_ref,xp", 200.0, 1.5);
    let last = rows.last().unwrap();
    assert!((last[1] - 0.05).abs() < 1e-9, "reference at the target: {last:?}");
    assert!((last[2] - 0.05).abs() < 2e-3, "xp reached the target: {last:?}");
    // Gains: kp = 0 on xp leaves the axis where it is when a new target comes.
    c.set(&serde_json::from_value(json!({"axis.xp.kp": 0.0, "axis.xp.kd": 0.0})).unwrap())
        .unwrap();
    std::thread::sleep(Duration::from_millis(100));
    c.set(&serde_json::from_value(json!({"axis.xp.target": 0.15})).unwrap())
        .unwrap();
    let (_, rows) = collect(&c, "xp_ref,xp", 200.0, 1.0);
    let last = rows.last().unwrap();
    assert!((last[1] - 0.15).abs() < 1e-9);
    assert!(
        (last[2] - 0.05).abs() < 5e-3,
        "with kp = kd = 0 the axis does not follow: {last:?}"
    );
}

#[test]
fn token_required_when_configured() {
    let (s, c) = start_with(&[], Some("s3cret"));
    let url = c.url().to_string();
    let cookie_name = format!("hydrohil_token_{}", s.addr.port());
    let get = |h: Option<(&str, String)>, q: &str| {
        let mut r = ureq::get(&format!("{url}/api/status{q}"));
        if let Some((k, v)) = h {
            r = r.set(k, &v);
        }
        match r.call() {
            Ok(r) => (r.status(), r.header("set-cookie").map(str::to_string)),
            Err(ureq::Error::Status(code, r)) => (code, r.header("www-authenticate").map(str::to_string)),
            Err(e) => panic!("{e}"),
        }
    };
    assert_eq!(get(None, ""), (401, Some("Bearer".into())));
    assert_eq!(get(Some(("Authorization", "Bearer wrong".into())), "").0, 401);
    assert_eq!(
        get(Some(("Authorization", "s3cret".into())), "").0,
        401,
        "needs the Bearer scheme"
    );
    assert_eq!(get(Some(("Authorization", "Bearer s3cret".into())), "").0, 200);
    assert_eq!(get(None, "?token=wrong").0, 401);
    let (code, cookie) = get(None, "?token=s3cret");
    assert_eq!(code, 200);
    let cookie = cookie.unwrap();
    assert!(cookie.starts_with(&format!("{cookie_name}=s3cret;")), "{cookie}");
    assert!(
        cookie.contains("HttpOnly") && cookie.contains("SameSite=Strict"),
        "{cookie}"
    );
    assert_eq!(
        get(Some(("Cookie", format!("a=b; {cookie_name}=s3cret"))), "").0,
        200
    );
    assert_eq!(get(Some(("Cookie", format!("{cookie_name}=nope"))), "").0, 401);
    assert_eq!(
        get(Some(("Cookie", "hydrohil_token_1=s3cret".into())), "").0,
        401,
        "another port's cookie"
    );
    // Every route is behind it, the dashboard and the stream too.
    assert_eq!(
        ureq::get(&format!("{url}/"))
            .call()
            .unwrap_err()
            .into_response()
            .unwrap()
            .status(),
        401
    );
    let e = hydrohil_host::Client::new(&url, None)
        .watch("theta1", 1.0, |_| false)
        .unwrap_err();
    assert_eq!(e.downcast::<hydrohil_host::ApiError>().unwrap().status, 401);
    // The client with the right token works for both.
    assert_eq!(c.status().unwrap()["state"], "idle");
    c.lifecycle("start").unwrap();
    let mut n = 0;
    c.watch("theta1", 50.0, |_| {
        n += 1;
        n < 3
    })
    .unwrap();
}

#[test]
fn every_address_gets_a_token() {
    use hydrohil_host::ServerConfig;
    for a in [
        "127.0.0.1:8080",
        "[::1]:8080",
        "0.0.0.0:8080",
        "192.168.1.10:8080",
    ] {
        let c = ServerConfig::new(a.parse().unwrap(), None);
        assert_eq!(
            c.token.as_ref().unwrap().len(),
            32,
            "{a}: a generated 128-bit token"
        );
    }
    let c1 = ServerConfig::new("127.0.0.1:8080".parse().unwrap(), None);
    let c2 = ServerConfig::new("127.0.0.1:8080".parse().unwrap(), None);
    assert_ne!(c1.token, c2.token, "one per start");
    let c = ServerConfig::new("10.0.0.1:8080".parse().unwrap(), Some("given".into()));
    assert_eq!(c.token.as_deref(), Some("given"));
    // --no-token: loopback only.
    assert!(
        ServerConfig::without_token("127.0.0.1:8080".parse().unwrap())
            .unwrap()
            .token
            .is_none()
    );
    assert!(ServerConfig::without_token("[::1]:8080".parse().unwrap()).is_ok());
    for a in ["0.0.0.0:8080", "192.168.1.10:8080", "[::]:8080"] {
        let e = ServerConfig::without_token(a.parse().unwrap()).unwrap_err();
        assert!(e.contains("loopback"), "{e}");
    }
}

#[test]
fn no_token_server_still_checks_host_and_origin() {
    let mut cfg = hydrohil_host::ServerConfig::without_token("127.0.0.1:0".parse().unwrap()).unwrap();
    cfg.data_dir = data_dir();
    let (_s, c) = start_config(&[], cfg);
    assert_eq!(c.status().unwrap()["state"], "idle");
    let r = ureq::post(&format!("{}/api/start", c.url()))
        .set("Origin", "http://evil.example")
        .call();
    assert_eq!(r.unwrap_err().into_response().unwrap().status(), 403);
    let r = ureq::get(&format!("{}/api/status", c.url()))
        .set("Host", "evil.example")
        .call();
    assert_eq!(r.unwrap_err().into_response().unwrap().status(), 403);
    assert_eq!(c.status().unwrap()["state"], "idle");
}

#[test]
fn allowed_hosts() {
    use hydrohil_host::server::host_allowed;
    let allow = vec!["hil.lab".to_string(), ".example.org".to_string()];
    for h in [
        "127.0.0.1:8080",
        "127.0.0.1",
        "[::1]:8080",
        "10.1.2.3:80",
        "localhost:8080",
        "LOCALHOST",
        "hil.lab:8080",
        "HIL.lab",
        "example.org",
        "a.b.example.org:443",
    ] {
        assert!(host_allowed(h, &allow), "{h}");
    }
    for h in [
        "",
        "evil.example:8080",
        "evil.example",
        "hil.lab.evil",
        "notexample.org",
        "localhost.evil",
        "127.0.0.1.evil.example",
        "[::1].evil",
    ] {
        assert!(!host_allowed(h, &allow), "{h}");
    }
    // Live: --allow-host hil.lab accepts that name, and still refuses others.
    let mut cfg = hydrohil_host::ServerConfig::new("127.0.0.1:0".parse().unwrap(), None);
    cfg.allowed_hosts = vec!["hil.lab".into()];
    cfg.data_dir = data_dir();
    let (s, c) = start_config(&[], cfg);
    let get = |host: &str| match ureq::get(&format!("{}/api/status", c.url()))
        .set("Host", host)
        .set("Authorization", &format!("Bearer {}", token(&s)))
        .call()
    {
        Ok(r) => r.status(),
        Err(ureq::Error::Status(code, _)) => code,
        Err(e) => panic!("{e}"),
    };
    assert_eq!(get("hil.lab:8080"), 200);
    assert_eq!(get("localhost"), 200);
    assert_eq!(get("evil.example:8080"), 403);
}

#[test]
fn openapi_document_lists_every_route() {
    let doc = std::fs::read_to_string(root().join("docs/api.yaml")).unwrap();
    for p in [
        "/api/status:",
        "/api/scenario:",
        "/api/start:",
        "/api/stop:",
        "/api/reset:",
        "/api/params:",
        "/api/params/{name}:",
        "/api/signals:",
        "/api/faults:",
        "/api/faults/{id}:",
        "/api/stream:",
        "/api/record:",
        "/api/record/start:",
        "/api/record/stop:",
        "/api/record/{name}:",
        "/api/openapi.yaml:",
    ] {
        assert!(doc.contains(&format!("  {p}\n")), "docs/api.yaml documents {p}");
    }
    // The target serves the document itself, byte for byte.
    let (_s, c) = start();
    assert_eq!(c.download("/api/openapi.yaml").unwrap(), doc.as_bytes());
}

#[test]
fn gains_need_the_in_process_controller() {
    // UDP backend: the controller is an external process; the plant side still tunes.
    let (_s, c) = start_with(
        &["io.backend=udp", "io.bind=127.0.0.1:0", "io.peer=127.0.0.1:9"],
        None,
    );
    let (code, v) = c
        .raw("PUT", "/api/params", Some(&json!({"axis.theta1.kp": 2.0})))
        .unwrap();
    assert_eq!(code, 409, "{v}");
    assert!(v["error"].as_str().unwrap().contains("external"), "{v}");
    let (code, v) = c
        .raw("PUT", "/api/params", Some(&json!({"supply.pressure": 1e7})))
        .unwrap();
    assert_eq!(code, 200, "{v}");
}

#[test]
fn params_max_is_null_only_for_unbounded_ranges() {
    let (_s, c) = start();
    let list = c.params().unwrap()["params"].as_array().unwrap().clone();
    let unbounded: Vec<&str> = list
        .iter()
        .filter(|p| p["max"].is_null())
        .map(|p| p["name"].as_str().unwrap())
        .collect();
    assert_eq!(unbounded.len(), 5, "{unbounded:?}");
    for p in &list {
        let range = p["range"].as_str().unwrap();
        assert_eq!(p["max"].is_null(), range.contains('∞'), "{p}");
        assert!(p["min"].is_number(), "{p}");
        if p["max"].is_null() {
            assert!(p["name"].as_str().unwrap().starts_with("valve.datasheet."), "{p}");
        }
    }
    let one = c
        .call("GET", "/api/params/valve.datasheet.nominal_flow", None)
        .unwrap();
    assert!(one["max"].is_null() && one["max_exclusive"] == true, "{one}");
    let doc = std::fs::read_to_string(root().join("docs/api.yaml")).unwrap();
    assert!(
        doc.contains("max: { type: number, nullable: true"),
        "api.yaml: Param.max nullable"
    );
}

#[test]
fn status_frames_fields_are_the_documented_ones() {
    let (_s, c) = start();
    let f = status(&c)["frames"].clone();
    let mut keys: Vec<&str> = f.as_object().unwrap().keys().map(String::as_str).collect();
    keys.sort();
    assert_eq!(
        keys,
        [
            "accepted",
            "received",
            "rejected",
            "rejected_by_reason",
            "send_dropped",
            "sent"
        ]
    );
    let doc = std::fs::read_to_string(root().join("docs/api.yaml")).unwrap();
    let reasons = f["rejected_by_reason"].as_object().unwrap();
    assert_eq!(reasons.len(), hydrohil_rt::RejectReason::ALL.len());
    for r in hydrohil_rt::RejectReason::ALL {
        assert!(reasons.contains_key(r.name()), "{}", r.name());
        assert!(
            doc.contains(&format!("                {}: {{ type: integer", r.name())),
            "api.yaml documents {}",
            r.name()
        );
    }
}

#[test]
fn every_error_is_json() {
    let (s, c) = start();
    let auth = format!("Bearer {}", token(&s));
    let url = c.url().to_string();
    let cases: Vec<(&str, &str, Option<(&str, &str)>, u16)> = vec![
        ("GET", "/api/nothing", None, 404),
        ("DELETE", "/api/status", None, 405),
        ("PATCH", "/api/params", None, 405),
        ("POST", "/api/status", None, 405),
        ("PUT", "/api/params", Some(("application/json", "{not json")), 400),
        ("PUT", "/api/params", Some(("application/json", "{}")), 400),
        (
            "PUT",
            "/api/params",
            Some(("text/plain", "{\"cylinder.mass\": 30}")),
            415,
        ),
        (
            "PUT",
            "/api/params",
            Some(("application/x-www-form-urlencoded", "a=b")),
            415,
        ),
        ("POST", "/api/scenario", None, 415),
        ("GET", "/api/params/nope", None, 404),
        ("POST", "/api/faults", None, 415),
        (
            "POST",
            "/api/faults",
            Some(("text/plain", "{\"type\": \"sensor_offset\"}")),
            415,
        ),
        (
            "POST",
            "/api/faults",
            Some(("application/json", "{not json")),
            400,
        ),
        ("POST", "/api/faults", Some(("application/json", "{}")), 400),
        ("DELETE", "/api/faults/99", None, 404),
        ("PUT", "/api/faults", None, 405),
        ("GET", "/api/stream?signals=theta1", None, 400),
        ("GET", "/api/record/nope.csv", None, 404),
    ];
    for (m, p, body, want) in cases {
        let r = ureq::request(m, &format!("{url}{p}")).set("Authorization", &auth);
        let res = match body {
            Some((ct, b)) => r.set("Content-Type", ct).send_string(b),
            None => r.call(),
        };
        let resp = match res {
            Ok(r) => r,
            Err(ureq::Error::Status(_, r)) => r,
            Err(e) => panic!("{e}"),
        };
        assert_eq!(resp.status(), want, "{m} {p}");
        assert_eq!(resp.content_type(), "application/json", "{m} {p}");
        let v: Value = serde_json::from_str(&resp.into_string().unwrap()).unwrap();
        assert!(v["error"].as_str().is_some_and(|e| !e.is_empty()), "{m} {p}: {v}");
    }
}
