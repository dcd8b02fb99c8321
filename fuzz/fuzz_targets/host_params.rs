//! The body of `PUT /api/params` (hydrohil-host): parsed as JSON and applied with the
//! public `hydrohil_host::server::apply_params` — the function the handler calls — against
//! the parameter table of a target built once (the Figure 9 HIL scenario on the loopback
//! board, idle). The other request bodies are parsed inside private handlers and are not
//! reached from here.
//!
//! Input: byte 0 even: the rest is the JSON body as text. Odd: a body built from the rest,
//! pairs of (a parameter of the table, or an unknown name; a number or another JSON value),
//! so that valid names are reached at once.
//!
//! Invariants, beyond "no panic":
//! - all or nothing: a refused body leaves the target's values (`Tunables`) unchanged, and
//!   the status is 400, 409 or 503;
//! - an accepted body only names parameters of the table, with numbers inside their
//!   ranges; afterwards each reads back (GET's value) as the number given, and the reply's
//!   `applied` lists exactly the body's names.

#![no_main]

use hydrohil_config::{Override, load_experiment};
use hydrohil_host::hub::Hub;
use hydrohil_host::server::{App, apply_params};
use hydrohil_host::{ServerConfig, Target, TargetOptions};
use libfuzzer_sys::fuzz_target;
use serde_json::{Map, Value, json};
use std::path::Path;
use std::sync::{Arc, OnceLock};

/// The target's values as loaded, restored before each input so that an input's outcome
/// does not depend on the ones before it.
static START: OnceLock<hydrohil_host::params::Tunables> = OnceLock::new();

fn app() -> &'static App {
    static APP: OnceLock<App> = OnceLock::new();
    APP.get_or_init(|| {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let o = [Override::parse("io.backend=loopback").unwrap()];
        let exp = load_experiment(&root.join("scenarios/fig9-hil.toml"), &o, false).unwrap();
        let target = Target::start(exp, TargetOptions::default()).unwrap();
        let _ = START.set(target.control.lock().unwrap().tun.clone());
        let names = hydrohil_sim::COLUMNS.iter().map(|s| s.to_string()).collect();
        let hub = Hub::start(Arc::clone(&target.stream_slot), names);
        let config = ServerConfig::new("127.0.0.1:0".parse().unwrap(), None);
        let cookie = "hydrohil_token_0".to_string();
        App {
            target,
            hub,
            config,
            cookie,
        }
    })
}

fn body_from(data: &[u8], names: &[String]) -> Value {
    let mut m = Map::new();
    for c in data.chunks(10).take(6) {
        let b = |i: usize| c.get(i).copied().unwrap_or(0);
        let name = if b(0) < 240 {
            names[b(0) as usize % names.len()].clone()
        } else {
            format!("no.such{}", b(1))
        };
        let x = f64::from_le_bytes([b(2), b(3), b(4), b(5), b(6), b(7), b(8), b(9)]);
        let v = match b(1) % 8 {
            0 => json!(null),
            1 => json!("3"),
            2 => json!([x]),
            3 => json!(b(2) as i64 - 100),
            4 => json!(f64::from(b(2)) * 0.01),
            _ => serde_json::Number::from_f64(x)
                .map(Value::Number)
                .unwrap_or(json!(x.to_bits())),
        };
        m.insert(name, v);
    }
    Value::Object(m)
}

fuzz_target!(|data: &[u8]| {
    let Some((&mode, rest)) = data.split_first() else {
        return;
    };
    let app = app();
    let (names, before, full_before) = {
        let mut c = app.target.control.lock().unwrap();
        c.tun = START.get().unwrap().clone();
        let names: Vec<String> = c.table.iter().map(|p| p.name.clone()).collect();
        (names, format!("{:?}", c.tun), c.ring_full)
    };
    let body = if mode % 2 == 0 {
        match serde_json::from_slice::<Value>(rest) {
            Ok(v) => v,
            Err(_) => return,
        }
    } else {
        body_from(rest, &names)
    };
    match apply_params(app, &body) {
        Ok(reply) => {
            let map = body.as_object().expect("only an object is accepted");
            let c = app.target.control.lock().unwrap();
            let applied = reply["applied"].as_object().expect("applied");
            assert_eq!(applied.len(), map.len());
            for (k, v) in map {
                let p = c
                    .table
                    .iter()
                    .find(|p| &p.name == k)
                    .expect("a name of the table");
                let x = v.as_f64().expect("a number");
                assert!(p.contains(x), "{k} = {x} accepted outside {}", p.range_text());
                assert_eq!(p.get(&c.tun), Some(x), "{k} reads back");
                assert_eq!(applied[k].as_f64(), Some(x), "{k} in the reply");
            }
        }
        Err((code, msg)) => {
            assert!(
                [400u16, 409, 503].contains(&code.as_u16()),
                "status {code} ({msg})"
            );
            assert!(!msg.is_empty());
            let c = app.target.control.lock().unwrap();
            assert_eq!(
                format!("{:?}", c.tun),
                before,
                "a refused body changed values: {msg}"
            );
            let full = c.ring_full > full_before;
            drop(c);
            if full {
                // the idle target's command ring filled up: a fresh session empties it
                app.target.reset().unwrap();
            }
        }
    }
});
