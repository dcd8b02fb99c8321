//! `[[faults]]` tables: scripted faults in a scenario (and `[[case.faults]]` in a test
//! suite), validated into the model's [`FaultSpec`]s.
//!
//! ```toml
//! [[faults]]
//! type = "sensor_stuck"   # hydrohil_model::FaultKind names
//! signal = "theta1"       # sensor faults: a run.csv sensor signal; plant faults: an axis, valve or chamber
//! start = 5.0             # s
//! end = 8.0               # s, optional: to the end of the run
//! value = 2.0             # meaning per type, SI units
//! ```

use crate::error::ConfigError;
use hydrohil_model::fault::{MAX_FAULTS, Rail, ValueUse};
use hydrohil_model::{FaultKind, FaultSpec, FaultTarget};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// One `[[faults]]` table as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultEntry {
    /// The fault type, e.g. `"sensor_stuck"`.
    #[serde(rename = "type")]
    pub kind: String,
    /// What it acts on (per type).
    #[serde(default)]
    pub signal: Option<String>,
    /// Activation time [s].
    pub start: f64,
    /// Deactivation time [s]; absent: to the end of the run.
    #[serde(default)]
    pub end: Option<f64>,
    /// The value, SI units (per type).
    #[serde(default)]
    pub value: Option<f64>,
    /// `supply_pressure`: time to reach the new pressure [s] (default 0: a step).
    #[serde(default)]
    pub ramp: Option<f64>,
    /// `sensor_noise`, `frame_loss`: random seed (default 0).
    #[serde(default)]
    pub seed: Option<u64>,
    /// `sensor_dropout`: `"high"` or `"low"` for a rail (default: the channel reads 0 V).
    #[serde(default)]
    pub rail: Option<String>,
}

fn names(list: &[&str]) -> String {
    list.iter()
        .map(|s| format!("\"{s}\""))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Validates `entries` (found under `key` in `path`, e.g. `faults` or `case[2].faults`)
/// for a run of `duration` seconds and returns them as fault specs. Every problem is
/// reported, each naming the file, the key, the value and what is allowed.
pub fn resolve_faults(
    path: &Path,
    key: &str,
    entries: &[FaultEntry],
    duration: f64,
) -> Result<Vec<FaultSpec>, ConfigError> {
    let mut errs = Vec::new();
    let mut bad = |k: String, value: String, allowed: String| {
        errs.push(ConfigError::Value {
            path: path.to_path_buf(),
            key: k,
            value,
            allowed,
        })
    };
    if entries.len() > MAX_FAULTS {
        bad(
            key.to_string(),
            format!("{} tables", entries.len()),
            format!("at most {MAX_FAULTS} faults per run"),
        );
    }
    let mut specs = Vec::new();
    for (i, e) in entries.iter().enumerate() {
        let k = |field: &str| format!("{key}[{i}].{field}");
        let Some(kind) = FaultKind::from_name(&e.kind) else {
            let all: Vec<&str> = FaultKind::ALL.iter().map(|k| k.name()).collect();
            bad(
                k("type"),
                format!("\"{}\"", e.kind),
                format!("must be one of {}", names(&all)),
            );
            continue;
        };
        let allowed = kind.signals();
        let target = FaultTarget::resolve(kind, e.signal.as_deref());
        match (&e.signal, target) {
            (_, Some(_)) => {}
            (None, None) => bad(
                k("signal"),
                "(missing)".into(),
                format!("{} needs a signal: one of {}", kind.name(), names(allowed)),
            ),
            (Some(s), None) if allowed.is_empty() => bad(
                k("signal"),
                format!("\"{s}\""),
                format!("{} takes no signal; remove the key", kind.name()),
            ),
            (Some(s), None) => bad(
                k("signal"),
                format!("\"{s}\""),
                format!("for {} must be one of {}", kind.name(), names(allowed)),
            ),
        }
        if !(e.start.is_finite() && e.start >= 0.0 && e.start <= duration) {
            bad(
                k("start"),
                e.start.to_string(),
                format!("must be a time in [0, {duration}] s (the run's duration)"),
            );
        }
        if let Some(end) = e.end.filter(|end| !(end.is_finite() && *end > e.start)) {
            bad(
                k("end"),
                end.to_string(),
                format!(
                    "must be a time after start = {} s, or absent (active to the end)",
                    e.start
                ),
            );
        }
        match (kind.value_use(), e.value) {
            (ValueUse::Required, None) => bad(
                k("value"),
                "(missing)".into(),
                format!("{} needs a value: {}", kind.name(), kind.value_rule()),
            ),
            (ValueUse::None, Some(v)) => bad(
                k("value"),
                v.to_string(),
                format!("{} takes {}", kind.name(), kind.value_rule()),
            ),
            (_, Some(v)) if !kind.value_ok(v) => bad(
                k("value"),
                v.to_string(),
                format!("for {}: {}", kind.name(), kind.value_rule()),
            ),
            _ => {}
        }
        if let Some(r) = e.ramp {
            if kind != FaultKind::SupplyPressure {
                bad(
                    k("ramp"),
                    r.to_string(),
                    "applies to type = \"supply_pressure\" only".into(),
                );
            } else if !(r.is_finite() && r >= 0.0) {
                bad(
                    k("ramp"),
                    r.to_string(),
                    "must be a time ≥ 0 s (0: a step)".into(),
                );
            }
        }
        if let Some(s) = e.seed
            && !matches!(kind, FaultKind::SensorNoise | FaultKind::FrameLoss)
        {
            bad(
                k("seed"),
                s.to_string(),
                "applies to type = \"sensor_noise\" or \"frame_loss\" only".into(),
            );
        }
        let rail = match e.rail.as_deref() {
            None => Rail::Zero,
            Some(r) if kind != FaultKind::SensorDropout => {
                bad(
                    k("rail"),
                    format!("\"{r}\""),
                    "applies to type = \"sensor_dropout\" only".into(),
                );
                Rail::Zero
            }
            Some("high") => Rail::High,
            Some("low") => Rail::Low,
            Some(r) => {
                bad(
                    k("rail"),
                    format!("\"{r}\""),
                    "must be \"high\" or \"low\" (absent: the channel reads 0 V)".into(),
                );
                Rail::Zero
            }
        };
        if let Some(target) = target {
            specs.push(FaultSpec {
                kind,
                target,
                start: e.start,
                end: e.end.unwrap_or(f64::INFINITY),
                value: e.value,
                ramp: e.ramp.unwrap_or(0.0),
                seed: e.seed.unwrap_or(0),
                rail,
            });
        }
    }
    match errs.len() {
        0 => Ok(specs),
        1 => Err(errs.pop().unwrap()),
        _ => Err(ConfigError::Many(errs)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entry(kind: &str, signal: Option<&str>, value: Option<f64>) -> FaultEntry {
        FaultEntry {
            kind: kind.into(),
            signal: signal.map(Into::into),
            start: 1.0,
            end: None,
            value,
            ramp: None,
            seed: None,
            rail: None,
        }
    }

    fn err(e: FaultEntry) -> String {
        resolve_faults(Path::new("s.toml"), "faults", &[e], 10.0)
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn every_kind_resolves_with_a_valid_entry() {
        for kind in FaultKind::ALL {
            let signal = kind.signals().first().copied();
            let value = match kind.value_use() {
                ValueUse::None => None,
                _ => Some(if kind == FaultKind::SupplyPressure {
                    70e5
                } else {
                    0.5
                }),
            };
            let s = resolve_faults(
                Path::new("s.toml"),
                "faults",
                &[entry(kind.name(), signal, value)],
                10.0,
            )
            .unwrap_or_else(|e| panic!("{}: {e}", kind.name()));
            assert_eq!(s[0].kind, kind);
            assert_eq!(s[0].end, f64::INFINITY);
        }
    }

    #[test]
    fn errors_name_file_key_value_and_what_is_allowed() {
        let m = err(entry("sensor_stick", Some("theta1"), None));
        assert!(
            m.starts_with("s.toml: faults[0].type = \"sensor_stick\": must be one of \"sensor_stuck\""),
            "{m}"
        );
        assert!(m.contains("\"link_delay\""), "{m}");
        let m = err(entry("sensor_offset", Some("theta3"), Some(1.0)));
        assert!(
            m.contains("faults[0].signal = \"theta3\": for sensor_offset must be one of \"theta1\""),
            "{m}"
        );
        let m = err(entry("valve_stuck", Some("theta1"), None));
        assert!(
            m.contains("must be one of \"valve1\", \"valve2\", \"valve3\""),
            "{m}"
        );
        let m = err(entry("supply_pressure", Some("p1a"), Some(1e6)));
        assert!(m.contains("supply_pressure takes no signal"), "{m}");
        let m = err(entry("sensor_gain", Some("theta1"), None));
        assert!(
            m.contains("faults[0].value = (missing): sensor_gain needs a value"),
            "{m}"
        );
        let m = err(entry("frame_loss", None, Some(1.5)));
        assert!(
            m.contains("faults[0].value = 1.5: for frame_loss: the probability"),
            "{m}"
        );
        let mut e = entry("sensor_dropout", Some("xp"), None);
        e.rail = Some("top".into());
        assert!(err(e).contains("faults[0].rail = \"top\": must be \"high\" or \"low\""));
        let mut e = entry("sensor_offset", Some("xp"), Some(0.1));
        e.end = Some(0.5);
        assert!(err(e).contains("faults[0].end = 0.5: must be a time after start = 1 s"));
        let mut e = entry("sensor_offset", Some("xp"), Some(0.1));
        e.start = 11.0;
        assert!(err(e).contains("faults[0].start = 11: must be a time in [0, 10] s"));
        let mut e = entry("sensor_offset", Some("xp"), Some(0.1));
        e.ramp = Some(1.0);
        assert!(err(e).contains("faults[0].ramp = 1: applies to type = \"supply_pressure\" only"));
    }
}
