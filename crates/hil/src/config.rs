//! The scenario's `[rt]` and `[io]` tables as an [`ExecutiveConfig`].

use std::path::PathBuf;

use hydrohil_config::{ConfigError, Experiment};
use hydrohil_rt::{ExecutiveConfig, Pacing, RecorderConfig};

/// Command-line choices that override the scenario's `[rt]` / `[io]` tables.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ServeOptions {
    /// Force lockstep on (`--lockstep`).
    pub lockstep: bool,
    /// Pace as fast as possible (`--fast`).
    pub fast: bool,
    /// Run length \[s\] (`--duration`); infinity runs until stopped. `None`: `rt.duration`,
    /// else the scenario's `duration`.
    pub duration: Option<f64>,
    /// Record every `rt.record.decimation`-th step (default: `output.decimation`) to this
    /// file; `None` records nothing.
    pub record: Option<PathBuf>,
}

fn key_err(exp: &Experiment, key: &str, message: impl ToString) -> ConfigError {
    ConfigError::Key {
        path: exp.scenario_path.clone(),
        key: key.to_string(),
        message: message.to_string(),
    }
}

fn value_err(exp: &Experiment, key: &str, value: impl ToString, allowed: impl ToString) -> ConfigError {
    ConfigError::Value {
        path: exp.scenario_path.clone(),
        key: key.to_string(),
        value: value.to_string(),
        allowed: allowed.to_string(),
    }
}

fn as_f64(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// `backend = "comedi"`: the device must be named, and keys of the frame backends and the
/// emulated converter are refused (the board's own resolution applies).
fn comedi_keys(exp: &Experiment, io: &toml::Table) -> Result<(), ConfigError> {
    for key in ["bind", "peer", "baud", "bits", "loopback_capacity"] {
        if let Some(v) = io.get(key) {
            return Err(value_err(
                exp,
                &format!("io.{key}"),
                v,
                if key == "bits" {
                    "backend = \"comedi\" converts with the board's own resolution (its maxdata, listed at start-up); remove io.bits"
                } else {
                    "backend = \"comedi\" does not use it; remove it"
                },
            ));
        }
    }
    if !io.contains_key("device") {
        return Err(key_err(
            exp,
            "io.device",
            "backend = \"comedi\" needs the device, e.g. device = \"/dev/comedi0\"",
        ));
    }
    Ok(())
}

/// Builds the executive configuration of `exp` (the `[rt]` and `[io]` tables of its
/// scenario, `deny_unknown_fields`, errors naming the scenario file and the key), then
/// applies `opts` and validates the result.
///
/// Rules on top of the rt crate's defaults:
/// - `rt.period` defaults to `solver.step` and, if given, must equal it (the model advances
///   by exactly one solver step per period, so sim time tracks wall time).
/// - `rt.duration` defaults to the scenario's `duration`.
/// - `rt.record` may set `decimation` (default `output.decimation`), `capacity` and
///   `flush_interval`; the file is chosen by the caller (`opts.record`), so `path` is
///   refused.
pub fn executive_config(exp: &Experiment, opts: &ServeOptions) -> Result<ExecutiveConfig, ConfigError> {
    let s = &exp.scenario;
    let h = s.solver.step;
    let mut rt = s.rt.clone().unwrap_or_default();
    let io = s.io.clone().unwrap_or_default();
    match rt.get("period") {
        None => {
            rt.insert("period".into(), toml::Value::Float(h));
        }
        Some(v) => match as_f64(v) {
            Some(p) if (p - h).abs() <= 1e-12 * h.max(1e-9) => {
                rt.insert("period".into(), toml::Value::Float(h));
            }
            Some(p) => {
                return Err(value_err(
                    exp,
                    "rt.period",
                    p,
                    format!(
                        "must equal solver.step = {h} s (one model step per period); omit rt.period to use solver.step"
                    ),
                ));
            }
            None => return Err(key_err(exp, "rt.period", format!("expected a number, found {v}"))),
        },
    }
    if !rt.contains_key("duration") {
        rt.insert("duration".into(), toml::Value::Float(s.duration));
    }
    let mut rec = match rt.remove("record") {
        None => toml::Table::new(),
        Some(toml::Value::Table(t)) => t,
        Some(v) => return Err(key_err(exp, "rt.record", format!("expected a table, found {v}"))),
    };
    if rec.contains_key("path") {
        return Err(value_err(
            exp,
            "rt.record.path",
            rec["path"].to_string(),
            "`hydrohil serve` records to --out DIR/run.csv; remove rt.record.path",
        ));
    }
    rec.insert("path".into(), toml::Value::String("run.csv".into()));
    if !rec.contains_key("decimation") {
        rec.insert(
            "decimation".into(),
            toml::Value::Integer(i64::from(s.output.decimation)),
        );
    }
    let mut rec_rt = toml::Table::new();
    rec_rt.insert("record".into(), toml::Value::Table(rec));
    let record: RecordOnly = deserialize(exp, "rt", rec_rt)?;
    if io.get("backend").and_then(toml::Value::as_str) == Some("comedi") {
        comedi_keys(exp, &io)?;
    }
    let mut top = toml::Table::new();
    top.insert("rt".into(), toml::Value::Table(rt));
    top.insert("io".into(), toml::Value::Table(io));
    let mut cfg: ExecutiveConfig = deserialize(exp, "", top)?;
    if opts.lockstep {
        cfg.io.lockstep = true;
    }
    if opts.fast {
        cfg.rt.pacing = Pacing::Fast;
    }
    if let Some(d) = opts.duration {
        if d.is_infinite() && d > 0.0 {
            cfg.rt.duration = None;
        } else if d.is_finite() && d > 0.0 {
            cfg.rt.duration = Some(d);
        } else {
            return Err(value_err(
                exp,
                "--duration",
                d,
                "use a positive number of seconds, or inf to run until stopped",
            ));
        }
    }
    cfg.rt.record = opts.record.as_ref().map(|p| RecorderConfig {
        path: p.clone(),
        ..record.record.clone()
    });
    cfg.validate()
        .map_err(|e| value_err(exp, &e.key, e.value, e.allowed))?;
    Ok(cfg)
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RecordOnly {
    record: RecorderConfig,
}

fn deserialize<T: serde::de::DeserializeOwned>(
    exp: &Experiment,
    prefix: &str,
    table: toml::Table,
) -> Result<T, ConfigError> {
    serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(|e| {
        let p = e.path().to_string();
        let key = if prefix.is_empty() {
            p
        } else {
            format!("{prefix}.{p}")
        };
        key_err(exp, &key, e.into_inner())
    })
}
