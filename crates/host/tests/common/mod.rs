#![allow(dead_code)]
//! Helpers: an in-process target + API server on an ephemeral loopback port.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use hydrohil_config::{Override, load_experiment};
use hydrohil_host::{Client, Server, ServerConfig, Target, TargetOptions};
use serde_json::Value;

pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

pub fn scenario() -> PathBuf {
    root().join("scenarios/fig9-hil.toml")
}

/// The Figure 9 HIL scenario on the loopback backend (the in-process PD closes the loop).
pub fn experiment(extra: &[&str]) -> hydrohil_config::Experiment {
    let mut sets = vec!["io.backend=loopback"];
    sets.extend_from_slice(extra);
    let o: Vec<Override> = sets.iter().map(|s| Override::parse(s).unwrap()).collect();
    load_experiment(&scenario(), &o, false).unwrap()
}

/// A fresh recordings directory for one server (kept: the test process is short-lived
/// and its files are looked at).
pub fn data_dir() -> PathBuf {
    tempfile::Builder::new()
        .prefix("hydrohil-rec-")
        .tempdir()
        .unwrap()
        .keep()
}

/// A target and its server with `token` (None: a generated one), recordings in a fresh
/// directory, and a client that carries the token.
pub fn start_with(extra: &[&str], token: Option<&str>) -> (Server, Client) {
    let mut cfg = ServerConfig::new("127.0.0.1:0".parse().unwrap(), token.map(str::to_string));
    cfg.data_dir = data_dir();
    start_config(extra, cfg)
}

/// A target and its server with the given settings; the client carries the token.
pub fn start_config(extra: &[&str], cfg: ServerConfig) -> (Server, Client) {
    let target = Target::start(experiment(extra), TargetOptions::default()).unwrap();
    let token = cfg.token.clone();
    let server = Server::start(target, cfg).unwrap();
    let url = format!("http://{}", server.addr);
    let client = Client::new(&url, token);
    (server, client)
}

/// The token of a running server.
pub fn token(s: &Server) -> String {
    s.app.config.token.clone().unwrap()
}

pub fn start() -> (Server, Client) {
    start_with(&[], None)
}

/// Polls `f` every 20 ms until it returns Some, or panics after `secs`.
pub fn wait_for<T>(secs: f64, what: &str, mut f: impl FnMut() -> Option<T>) -> T {
    let t0 = Instant::now();
    loop {
        if let Some(v) = f() {
            return v;
        }
        if t0.elapsed().as_secs_f64() > secs {
            panic!("timed out after {secs} s waiting for {what}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

pub fn status(c: &Client) -> Value {
    c.status().unwrap()
}

/// Collects stream rows of `signals` for `secs` seconds: (names, rows).
pub fn collect(c: &Client, signals: &str, rate: f64, secs: f64) -> (Vec<String>, Vec<Vec<f64>>) {
    let t0 = Instant::now();
    let mut names = Vec::new();
    let mut rows = Vec::new();
    c.watch(signals, rate, |v| {
        if v["type"] == "hello" {
            names = v["signals"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_str().unwrap().to_string())
                .collect();
        } else {
            for r in v["rows"].as_array().unwrap() {
                rows.push(
                    r.as_array()
                        .unwrap()
                        .iter()
                        .map(|x| x.as_f64().unwrap_or(f64::NAN))
                        .collect(),
                );
            }
        }
        t0.elapsed().as_secs_f64() < secs
    })
    .unwrap();
    (names, rows)
}
