//! `hydrohil ctl`: the command-line client of a `hydrohil serve --api` target (docs/api.yaml).

use anyhow::Context;
use serde_json::{Value, json};

use hydrohil_host::Client;

#[derive(clap::Args)]
pub struct CtlArgs {
    /// The target's API.
    #[arg(
        long,
        env = "HYDROHIL_URL",
        default_value = "http://127.0.0.1:8080",
        global = true
    )]
    pub url: String,
    /// API token (default: read from the target's runtime file, found by the URL's port,
    /// when this user started it; see docs/security.md).
    #[arg(long, env = "HYDROHIL_TOKEN", hide_env_values = true, global = true)]
    pub token: Option<String>,
    #[command(subcommand)]
    pub cmd: CtlCmd,
}

#[derive(clap::Subcommand)]
pub enum CtlCmd {
    /// State, simulation time, TET, overruns, watchdog, dropped samples, frames (JSON).
    Status,
    /// Start the loop.
    Start,
    /// Stop the loop.
    Stop,
    /// Reset the plant to its initial state (tuned parameters are kept).
    Reset,
    /// Load a scenario (a path on the target machine), target stopped.
    Load {
        /// Scenario file on the target.
        scenario: String,
        /// Overrides, as for `run --set`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// List the tunable parameters: name, value, unit, range, description.
    Params,
    /// Print one parameter's value.
    Get {
        /// Parameter name.
        name: String,
    },
    /// Set parameters at run time: `ctl set cylinder.mass=30 supply.pressure=1e7`.
    Set {
        /// NAME=VALUE pairs, applied together.
        #[arg(required = true, value_name = "NAME=VALUE")]
        pairs: Vec<String>,
    },
    /// List the signals one can watch or record.
    Signals,
    /// Print live values: `ctl watch theta1,xp --rate 10`.
    Watch {
        /// Comma-separated signal names.
        signals: String,
        /// Rows per second.
        #[arg(long, default_value_t = 10.0)]
        rate: f64,
        /// Stop after this many rows (default: until Ctrl-C).
        #[arg(long)]
        count: Option<u64>,
    },
    /// Recording on the target: `record start FILE`, `record stop`, `record status`.
    Record {
        #[command(subcommand)]
        what: RecordCmd,
    },
    /// Live faults: `fault add TYPE --signal S [--start T] …`, `fault list`, `fault clear ID`.
    Fault {
        #[command(subcommand)]
        what: FaultCmd,
    },
}

#[derive(clap::Subcommand)]
pub enum FaultCmd {
    /// Insert a fault (a `[[faults]]` table; times relative to the target's sim time now).
    Add {
        /// The fault type, e.g. sensor_offset (docs/config.md, "Faults").
        kind: String,
        /// What it acts on (per type: a sensor signal, valve1..3, an axis, a chamber).
        #[arg(long)]
        signal: Option<String>,
        /// Seconds from now until it switches on (default 0: now).
        #[arg(long, value_name = "S")]
        start: Option<f64>,
        /// Seconds from now until it switches off (default: until cleared).
        #[arg(long, value_name = "S")]
        end: Option<f64>,
        /// The value, SI units (per type).
        #[arg(long, allow_negative_numbers = true)]
        value: Option<f64>,
        /// supply_pressure: seconds to reach the new pressure.
        #[arg(long, value_name = "S")]
        ramp: Option<f64>,
        /// sensor_noise, frame_loss: random seed.
        #[arg(long)]
        seed: Option<u64>,
        /// sensor_dropout: high or low (default: the channel reads 0 V).
        #[arg(long)]
        rail: Option<String>,
    },
    /// List the faults (scripted and live) with ids and states.
    List,
    /// Remove fault ID.
    Clear {
        /// The fault's id (from `fault list`).
        id: u32,
    },
}

#[derive(clap::Subcommand)]
pub enum RecordCmd {
    /// Start recording every stream row to NAME in the target's recordings directory
    /// (run.csv format; an existing file is not overwritten).
    Start {
        /// File name, e.g. run-1.csv (no directories).
        name: String,
    },
    /// Download a recording: `record get run-1.csv [--out FILE]` (default: the same name
    /// here).
    Get {
        /// The recording's name.
        name: String,
        /// Where to write it.
        #[arg(long, value_name = "FILE")]
        out: Option<std::path::PathBuf>,
    },
    /// Stop the recording.
    Stop,
    /// Recording state.
    Status,
}

fn print(v: &Value) -> anyhow::Result<()> {
    println!("{}", serde_json::to_string_pretty(v)?);
    Ok(())
}

fn fmt_value(v: &Value) -> String {
    match v {
        Value::Null => "-".into(),
        Value::Number(n) => n.to_string(),
        other => other.to_string(),
    }
}

/// The token: `--token` / `HYDROHIL_TOKEN`, else the runtime file of the URL's port.
fn token(a: &CtlArgs) -> Option<String> {
    a.token.clone().or_else(|| {
        let port = hydrohil_host::runtime::url_port(&a.url)?;
        hydrohil_host::runtime::read(port)?.token
    })
}

pub fn run(a: CtlArgs) -> anyhow::Result<()> {
    let c = Client::new(&a.url, token(&a));
    match a.cmd {
        CtlCmd::Status => print(&c.status()?),
        CtlCmd::Start => print(&c.lifecycle("start")?),
        CtlCmd::Stop => print(&c.lifecycle("stop")?),
        CtlCmd::Reset => print(&c.lifecycle("reset")?),
        CtlCmd::Load { scenario, set } => print(&c.call(
            "POST",
            "/api/scenario",
            Some(&json!({"path": scenario, "set": set})),
        )?),
        CtlCmd::Params => {
            let v = c.params()?;
            let list = v["params"].as_array().cloned().unwrap_or_default();
            println!(
                "{:<40} {:>14} {:<10} {:<24} description",
                "name", "value", "unit", "range"
            );
            for p in list {
                println!(
                    "{:<40} {:>14} {:<10} {:<24} {}",
                    p["name"].as_str().unwrap_or(""),
                    fmt_value(&p["value"]),
                    p["unit"].as_str().unwrap_or(""),
                    p["range"].as_str().unwrap_or(""),
                    p["description"].as_str().unwrap_or("")
                );
            }
            Ok(())
        }
        CtlCmd::Get { name } => {
            let v = c.call("GET", &format!("/api/params/{name}"), None)?;
            println!(
                "{} = {} {}",
                name,
                fmt_value(&v["value"]),
                v["unit"].as_str().unwrap_or("")
            );
            Ok(())
        }
        CtlCmd::Set { pairs } => {
            let mut m = serde_json::Map::new();
            for p in &pairs {
                let (k, v) = p
                    .split_once('=')
                    .with_context(|| format!("{p}: write NAME=VALUE, e.g. cylinder.mass=30"))?;
                let x: f64 = v
                    .trim()
                    .parse()
                    .with_context(|| format!("{p}: the value must be a number"))?;
                m.insert(k.trim().to_string(), json!(x));
            }
            print(&c.set(&m)?)
        }
        CtlCmd::Signals => {
            let v = c.call("GET", "/api/signals", None)?;
            for s in v["signals"].as_array().cloned().unwrap_or_default() {
                println!(
                    "{:<12} {}",
                    s["name"].as_str().unwrap_or(""),
                    s["unit"].as_str().unwrap_or("")
                );
            }
            println!("(stream rate {} rows/s)", fmt_value(&v["stream_rate"]));
            Ok(())
        }
        CtlCmd::Watch { signals, rate, count } => {
            let mut names: Vec<String> = Vec::new();
            let mut n = 0u64;
            c.watch(&signals, rate, |v| {
                if v["type"] == "hello" {
                    names = v["signals"]
                        .as_array()
                        .map(|a| a.iter().filter_map(|x| x.as_str().map(str::to_string)).collect())
                        .unwrap_or_default();
                    println!("{}", names.join("\t"));
                    return true;
                }
                for row in v["rows"].as_array().into_iter().flatten() {
                    let cells: Vec<String> = row
                        .as_array()
                        .into_iter()
                        .flatten()
                        .map(|x| x.as_f64().map_or("NaN".into(), |f| format!("{f:.6}")))
                        .collect();
                    println!("{}", cells.join("\t"));
                    n += 1;
                    if count.is_some_and(|c| n >= c) {
                        return false;
                    }
                }
                true
            })
        }
        CtlCmd::Record { what } => match what {
            RecordCmd::Start { name } => {
                print(&c.call("POST", "/api/record/start", Some(&json!({"name": name})))?)
            }
            RecordCmd::Get { name, out } => {
                let text = c.download(&format!("/api/record/{name}"))?;
                let out = out.unwrap_or_else(|| name.clone().into());
                std::fs::write(&out, &text).with_context(|| format!("{}: cannot write", out.display()))?;
                eprintln!("wrote {} ({} bytes)", out.display(), text.len());
                Ok(())
            }
            RecordCmd::Stop => print(&c.call("POST", "/api/record/stop", None)?),
            RecordCmd::Status => print(&c.call("GET", "/api/record", None)?),
        },
        CtlCmd::Fault { what } => match what {
            FaultCmd::Add {
                kind,
                signal,
                start,
                end,
                value,
                ramp,
                seed,
                rail,
            } => {
                let mut m = serde_json::Map::new();
                m.insert("type".into(), json!(kind));
                let opt = [
                    ("signal", signal.map(Value::from)),
                    ("start", start.map(Value::from)),
                    ("end", end.map(Value::from)),
                    ("value", value.map(Value::from)),
                    ("ramp", ramp.map(Value::from)),
                    ("seed", seed.map(Value::from)),
                    ("rail", rail.map(Value::from)),
                ];
                for (k, v) in opt {
                    if let Some(v) = v {
                        m.insert(k.into(), v);
                    }
                }
                print(&c.add_fault(&Value::Object(m))?)
            }
            FaultCmd::List => {
                let v = c.faults()?;
                println!("sim time {} s", fmt_value(&v["sim_time"]));
                println!(
                    "{:>4} {:<16} {:<10} {:>12} {:>12} {:>12} {:<9} source",
                    "id", "type", "signal", "start", "end", "value", "state"
                );
                for f in v["faults"].as_array().cloned().unwrap_or_default() {
                    println!(
                        "{:>4} {:<16} {:<10} {:>12} {:>12} {:>12} {:<9} {}",
                        fmt_value(&f["id"]),
                        f["type"].as_str().unwrap_or(""),
                        f["signal"].as_str().unwrap_or("-"),
                        fmt_value(&f["start"]),
                        fmt_value(&f["end"]),
                        fmt_value(&f["value"]),
                        f["state"].as_str().unwrap_or(""),
                        f["source"].as_str().unwrap_or("")
                    );
                }
                Ok(())
            }
            FaultCmd::Clear { id } => print(&c.clear_fault(id)?),
        },
    }
}
