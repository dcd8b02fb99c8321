//! Live faults through the API (`/api/faults`): added to a running target, seen in its
//! signals and status, deleted, and bad bodies refused with the scenario file's messages.

mod common;

use common::*;
use serde_json::{Value, json};

fn mean(rows: &[Vec<f64>], col: usize) -> f64 {
    rows.iter().map(|r| r[col]).sum::<f64>() / rows.len() as f64
}

fn sim_time(c: &hydrohil_host::Client) -> f64 {
    status(c)["sim_time"].as_f64().unwrap()
}

/// Waits until the target's sim time passes `t`.
fn wait_sim(c: &hydrohil_host::Client, t: f64) {
    wait_for(60.0, &format!("sim time > {t} s"), || {
        (sim_time(c) > t).then_some(())
    });
}

/// Mean tracking error `theta2_ref − theta2` over 0.3 s of streamed rows [rad].
fn theta2_error(c: &hydrohil_host::Client) -> f64 {
    let (n, rows) = collect(c, "theta2_ref,theta2", 200.0, 0.3);
    assert_eq!(&n[1..], ["theta2_ref", "theta2"]);
    assert!(rows.len() > 10, "rows streamed: {}", rows.len());
    mean(&rows, 1) - mean(&rows, 2)
}

#[test]
fn sensor_offset_shifts_the_controlled_position_until_deleted() {
    let (_s, c) = start();
    c.lifecycle("start").unwrap();
    // theta2 is held at its initial position all run long.
    wait_sim(&c, 0.5);
    let e0 = theta2_error(&c);
    assert!(e0.abs() < 5e-3, "held: {e0}");
    let v = 0.05;
    let (code, f) = c
        .raw(
            "POST",
            "/api/faults",
            Some(&json!({"type": "sensor_offset", "signal": "theta2", "value": v})),
        )
        .unwrap();
    assert_eq!(code, 201, "{f}");
    let id = f["id"].as_u64().unwrap();
    assert_eq!(f["source"], "api");
    assert_eq!(f["type"], "sensor_offset");
    assert_eq!(f["signal"], "theta2");
    assert_eq!(f["end"], Value::Null);
    let t0 = f["start"].as_f64().unwrap();
    assert!(t0 > 0.4, "start is the sim time of the request: {t0}");
    // Listed, and active in the status.
    let list = c.call("GET", "/api/faults", None).unwrap();
    let ids: Vec<u64> = list["faults"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["id"].as_u64().unwrap())
        .collect();
    assert!(ids.contains(&id), "{list}");
    // The controller sees theta2 + v, so it holds the true theta2 at ref − v.
    wait_sim(&c, t0 + 3.0);
    let st = status(&c);
    let active = st["faults"].as_array().unwrap();
    assert!(
        active
            .iter()
            .any(|f| f["id"].as_u64() == Some(id) && f["state"] == "active"),
        "status lists the active fault: {st}"
    );
    let e1 = theta2_error(&c);
    assert!((e1 - v).abs() < 5e-3, "offset {v}: error {e1}");
    // Deleted: the error goes back to ≈ 0; the list and the status no longer have it.
    let d = c.call("DELETE", &format!("/api/faults/{id}"), None).unwrap();
    assert_eq!(d["deleted"]["id"].as_u64(), Some(id));
    let t1 = sim_time(&c);
    assert!(
        !c.call("GET", "/api/faults", None).unwrap()["faults"]
            .as_array()
            .unwrap()
            .iter()
            .any(|f| f["id"].as_u64() == Some(id))
    );
    assert!(status(&c)["faults"].as_array().unwrap().is_empty());
    wait_sim(&c, t1 + 3.0);
    let e2 = theta2_error(&c);
    assert!(e2.abs() < 5e-3, "after delete: {e2}");
    // Deleting it again: 404.
    let (code, v) = c.raw("DELETE", &format!("/api/faults/{id}"), None).unwrap();
    assert_eq!(code, 404, "{v}");
    assert!(
        v["error"]
            .as_str()
            .unwrap()
            .contains(&format!("no fault with id {id}"))
    );
}

#[test]
fn supply_pressure_fault_lowers_held_chamber_pressures() {
    let (_s, c) = start();
    c.lifecycle("start").unwrap();
    wait_sim(&c, 0.5);
    let pm = |c: &hydrohil_host::Client| {
        let (_, r) = collect(c, "p2a,p2b", 200.0, 0.3);
        (mean(&r, 1) + mean(&r, 2)) / 2.0
    };
    let before = pm(&c);
    // A held vane sits at about Ps/2 (140 bar supply) in both chambers.
    assert!((before - 70e5).abs() < 10e5, "before: {before}");
    // Scheduled 0.2 s after the request, for 100 s.
    let f = c
        .call(
            "POST",
            "/api/faults",
            Some(&json!({"type": "supply_pressure", "value": 70e5, "start": 0.2, "end": 100.2})),
        )
        .unwrap();
    let t0 = f["start"].as_f64().unwrap();
    assert!((f["end"].as_f64().unwrap() - t0 - 100.0).abs() < 1e-9, "{f}");
    wait_sim(&c, t0 + 2.0);
    let after = pm(&c);
    assert!((after - 35e5).abs() < 10e5, "after: {after}");
}

#[test]
fn scripted_faults_are_listed_and_bad_bodies_refused() {
    let (_s, c) = start_with(
        &["faults=[{type=\"sensor_stuck\", signal=\"theta1\", start=10.0}]"],
        None,
    );
    let list = c.call("GET", "/api/faults", None).unwrap();
    let fs = list["faults"].as_array().unwrap();
    assert_eq!(fs.len(), 1, "{list}");
    assert_eq!(fs[0]["id"], 1);
    assert_eq!(fs[0]["source"], "scenario");
    assert_eq!(fs[0]["state"], "scheduled");
    assert!(status(&c)["faults"].as_array().unwrap().is_empty());
    // A live one gets the next id.
    let f = c
        .call(
            "POST",
            "/api/faults",
            Some(&json!({"type": "sensor_stuck", "signal": "xp", "start": 1.0})),
        )
        .unwrap();
    assert_eq!(f["id"], 2);
    assert_eq!(f["state"], "scheduled");
    // Bad bodies: 400 naming the key, with the scenario file's rule.
    for (body, key, rule) in [
        (
            json!({"type": "nope", "signal": "theta1"}),
            "type = \"nope\"",
            "must be one of",
        ),
        (
            json!({"type": "sensor_offset", "signal": "theta1"}),
            "value = (missing)",
            "needs a value",
        ),
        (
            json!({"type": "sensor_offset", "signal": "bogus", "value": 1.0}),
            "signal = \"bogus\"",
            "must be one of",
        ),
        (
            json!({"type": "sensor_offset", "signal": "theta1", "value": 1.0, "start": -1.0}),
            "start = -1",
            "must be a time",
        ),
        (
            json!({"type": "sensor_offset", "signal": "theta1", "value": 1.0, "start": 2.0, "end": 1.0}),
            "end = 1",
            "after start",
        ),
        (
            json!({"type": "sensor_offset", "signal": "theta1", "value": 1.0, "ramp": 1.0}),
            "ramp = 1",
            "supply_pressure",
        ),
        (
            json!({"type": "sensor_offset", "signal": "theta1", "value": 1.0, "colour": 1}),
            "colour",
            "unknown field",
        ),
        (json!({"signal": "theta1"}), "type", "missing field"),
        (json!([1, 2]), "fault table", ""),
    ] {
        let (code, v) = c.raw("POST", "/api/faults", Some(&body)).unwrap();
        assert_eq!(code, 400, "{body}: {v}");
        let m = v["error"].as_str().unwrap();
        assert!(m.contains(key) && m.contains(rule), "{body}: {m}");
    }
    // Unknown and malformed ids: 404.
    for id in ["99", "x", "-1"] {
        let (code, v) = c.raw("DELETE", &format!("/api/faults/{id}"), None).unwrap();
        assert_eq!(code, 404, "{id}: {v}");
    }
    // The scripted one can be deleted too; the list keeps the live one.
    c.call("DELETE", "/api/faults/1", None).unwrap();
    let list = c.call("GET", "/api/faults", None).unwrap();
    assert_eq!(list["faults"].as_array().unwrap().len(), 1);
    assert_eq!(list["faults"][0]["id"], 2);
}
