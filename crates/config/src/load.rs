//! Reading, overriding, deserialising and validating plant and scenario files.

use crate::error::ConfigError;
use crate::overrides::{Override, Target};
use crate::scenario::{ProfileSpec, Scenario};
use hydrohil_model::{Plant, PlantParams, StabilityError, StabilityEstimate, largest_stable_step};
use serde::de::DeserializeOwned;
use std::path::{Path, PathBuf};

/// A scenario with its plant, validated and checked for step-size stability.
#[derive(Debug, Clone)]
pub struct Experiment {
    /// The scenario file.
    pub scenario_path: PathBuf,
    /// The plant file (resolved relative to the scenario file).
    pub plant_path: PathBuf,
    /// The scenario, overrides applied.
    pub scenario: Scenario,
    /// The plant parameters, overrides applied.
    pub plant: PlantParams,
    /// The step-size estimate for these parameters.
    pub stability: StabilityEstimate,
}

/// Reads a configuration file's text; a failure is a [`ConfigError::Io`] naming the file.
pub fn read(path: &Path) -> Result<String, ConfigError> {
    std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
        path: path.to_path_buf(),
        source,
    })
}

fn parse_table(path: &Path, text: &str) -> Result<toml::Table, ConfigError> {
    text.parse::<toml::Table>().map_err(|e| ConfigError::Syntax {
        path: path.to_path_buf(),
        message: e.to_string().trim_end().to_string(),
    })
}

/// Parses TOML `text` of the file `path` into `T`: a syntax error is a
/// [`ConfigError::Syntax`], an unknown or mistyped key a [`ConfigError::Key`] naming the file
/// and the key's dotted path (for file formats built on this crate's: suites, sweeps).
pub fn parse_toml<T: DeserializeOwned>(path: &Path, text: &str) -> Result<T, ConfigError> {
    deserialize(path, parse_table(path, text)?, &[], Target::Scenario)
}

fn deserialize<T: DeserializeOwned>(
    path: &Path,
    table: toml::Table,
    overrides: &[Override],
    target: Target,
) -> Result<T, ConfigError> {
    serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(|e| {
        let key = e.path().to_string();
        let mut message = e.into_inner().to_string();
        // the value deserialiser appends "in `table`", which the key already says
        if let Some(i) = message.find("\nin `") {
            message.truncate(i);
        }
        let message = message.trim_end().to_string();
        match overrides
            .iter()
            .rfind(|o| o.target == target && o.path.join(".") == key)
        {
            Some(o) => ConfigError::SetKey {
                text: o.text.clone(),
                path: path.to_path_buf(),
                key,
                message,
            },
            None => ConfigError::Key {
                path: path.to_path_buf(),
                key,
                message,
            },
        }
    })
}

/// Names `--set` as the source of a value error when an override gave that key; a
/// cross-condition (`must be below supply.pressure = …`) that names an overridden key
/// gets that override appended.
fn attribute(e: ConfigError, overrides: &[Override], target: Target) -> ConfigError {
    let ours = || overrides.iter().filter(move |o| o.target == target);
    match e {
        ConfigError::Value {
            path,
            key,
            value,
            allowed,
        } => {
            // the last `--set` of a key wins, as when they are applied
            if let Some(o) = ours().filter(|o| o.path.join(".") == key).last() {
                return ConfigError::SetValue {
                    text: o.text.clone(),
                    path,
                    key,
                    value,
                    allowed: allowed.trim_end().to_string(),
                };
            }
            let with: Vec<String> = ours()
                .filter(|o| mentions(&allowed, &o.path.join(".")))
                .map(|o| format!("--set {}", o.text))
                .collect();
            let allowed = if with.is_empty() {
                allowed
            } else {
                format!("{} (with {})", allowed.trim_end(), with.join(", "))
            };
            ConfigError::Value {
                path,
                key,
                value,
                allowed,
            }
        }
        ConfigError::Many(v) => {
            ConfigError::Many(v.into_iter().map(|e| attribute(e, overrides, target)).collect())
        }
        e => e,
    }
}

/// Whether `text` names the dotted `key` as a whole word (not `arm.m2` in `arm.m21` or
/// `arm.m2.x`; a full stop after it ends the sentence).
fn mentions(text: &str, key: &str) -> bool {
    let word = |c: char| c.is_alphanumeric() || c == '_';
    text.match_indices(key).any(|(i, _)| {
        let mut before = text[..i].chars().rev();
        let mut after = text[i + key.len()..].chars();
        let b = before.next();
        let (a, a2) = (after.next(), after.next());
        !b.is_some_and(|c| word(c) || c == '.')
            && !a.is_some_and(word)
            && !(a == Some('.') && a2.is_some_and(word))
    })
}

fn apply(table: &mut toml::Table, overrides: &[Override], target: Target) -> Result<(), ConfigError> {
    for o in overrides.iter().filter(|o| o.target == target) {
        o.apply(table)?;
    }
    Ok(())
}

/// Parses and validates plant-file text (`path` is used in messages only).
pub fn parse_plant(path: &Path, text: &str, overrides: &[Override]) -> Result<PlantParams, ConfigError> {
    let mut table = parse_table(path, text)?;
    apply(&mut table, overrides, Target::Plant)?;
    let params: PlantParams = deserialize(path, table, overrides, Target::Plant)?;
    params.validate().map_err(|v| {
        let errs = ConfigError::Many(
            v.into_iter()
                .map(|e| ConfigError::Value {
                    path: path.to_path_buf(),
                    key: e.key,
                    value: e.value,
                    allowed: e.allowed,
                })
                .collect(),
        );
        attribute(errs, overrides, Target::Plant)
    })?;
    Ok(params)
}

/// Reads and validates a plant file, with plant-targeted overrides applied.
pub fn load_plant(path: &Path, overrides: &[Override]) -> Result<PlantParams, ConfigError> {
    parse_plant(path, &read(path)?, overrides)
}

/// Parses and validates scenario-file text (`path` is used in messages only). `rotary`
/// tells which axes are vanes (θ1, θ2) for unit checks.
pub fn parse_scenario(path: &Path, text: &str, overrides: &[Override]) -> Result<Scenario, ConfigError> {
    let mut table = parse_table(path, text)?;
    apply(&mut table, overrides, Target::Scenario)?;
    let s: Scenario = deserialize(path, table, overrides, Target::Scenario)?;
    let mut errs = Vec::new();
    let mut bad = |key: String, value: String, allowed: &str| {
        errs.push(ConfigError::Value {
            path: path.to_path_buf(),
            key,
            value,
            allowed: allowed.to_string(),
        })
    };
    if !(s.duration.is_finite() && s.duration > 0.0 && s.duration <= 1e6) {
        bad(
            "duration".into(),
            s.duration.to_string(),
            "must be a time in (0, 1e6] s",
        );
    }
    if !(s.solver.step.is_finite() && (1e-6..=0.1).contains(&s.solver.step)) {
        bad(
            "solver.step".into(),
            s.solver.step.to_string(),
            "must be a step in [1e-6, 0.1] s",
        );
    }
    if s.output.decimation == 0 {
        bad(
            "output.decimation".into(),
            "0".into(),
            "must be a whole number ≥ 1",
        );
    }
    for (k, v) in [
        ("loads.tau_ext1", s.loads.tau_ext1),
        ("loads.tau_ext2", s.loads.tau_ext2),
        ("loads.f_ext", s.loads.f_ext),
    ] {
        if !v.is_finite() {
            bad(k.into(), v.to_string(), "must be a finite number");
        }
    }
    for (i, (name, axis)) in ["theta1", "theta2", "xp"]
        .iter()
        .zip(s.axis.as_array())
        .enumerate()
    {
        let Some(a) = axis else { continue };
        let key = |k: &str| format!("axis.{name}.{k}");
        let g = &a.controller;
        for (k, v) in [
            ("controller.kp", g.kp),
            ("controller.kd", g.kd),
            ("controller.filter", g.filter),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                bad(key(k), v.to_string(), "must be a finite number ≥ 0");
            }
        }
        if !(g.limit > 0.0 && g.limit <= 1.0) {
            bad(
                key("controller.limit"),
                g.limit.to_string(),
                "must be in (0, 1] (1 = full spool stroke)",
            );
        }
        let rotary = i < 2;
        let r = &a.reference;
        if !r.unit.fits(rotary) {
            bad(
                key("reference.unit"),
                format!("{:?}", r.unit).to_lowercase(),
                if rotary {
                    "must be \"si\", \"rad\" or \"deg\" for a vane axis"
                } else {
                    "must be \"si\", \"m\" or \"mm\" for the linear axis"
                },
            );
        }
        if let Some(v) = r.initial.filter(|v| !v.is_finite()) {
            bad(key("reference.initial"), v.to_string(), "must be a finite number");
        }
        for (j, seg) in r.segments.iter().enumerate() {
            if let (ProfileSpec::Quintic, Some(f)) = (seg.profile, seg.accel_fraction) {
                bad(
                    key(&format!("reference.segments[{j}].accel_fraction")),
                    f.to_string(),
                    "applies to profile = \"trapezoid\" only",
                );
            }
        }
        if let Err(e) = a.reference(0.0) {
            bad(
                key(&format!("reference.segments[{}].{}", e.segment, e.field)),
                e.value.to_string(),
                &e.allowed,
            );
        }
    }
    if let Err(e) = crate::faults::resolve_faults(path, "faults", &s.faults, s.duration) {
        match e {
            ConfigError::Many(v) => errs.extend(v),
            e => errs.push(e),
        }
    }
    let errs = match errs.len() {
        0 => return Ok(s),
        1 => errs.pop().unwrap(),
        _ => ConfigError::Many(errs),
    };
    Err(attribute(errs, overrides, Target::Scenario))
}

/// Loads a scenario and its plant, applies `overrides`, validates both, and checks the
/// step against the stability estimate (refused unless `force`).
pub fn load_experiment(path: &Path, overrides: &[Override], force: bool) -> Result<Experiment, ConfigError> {
    load_experiment_with(path, overrides, force, largest_stable_step)
}

/// [`load_experiment`] with the stability estimate from `stability` (e.g. a cache keyed
/// by the plant parameters and step: a test suite's cases mostly share them).
pub fn load_experiment_with(
    path: &Path,
    overrides: &[Override],
    force: bool,
    stability: impl FnOnce(&Plant) -> Result<StabilityEstimate, StabilityError>,
) -> Result<Experiment, ConfigError> {
    let scenario = parse_scenario(path, &read(path)?, overrides)?;
    let base = path.parent().unwrap_or(Path::new("."));
    let plant_path = normalize(&base.join(&scenario.plant));
    let plant = load_plant(&plant_path, overrides)?;
    let h = scenario.solver.step;
    let model = Plant::new(&plant, h).map_err(|e| ConfigError::Key {
        path: plant_path.clone(),
        key: "(plant)".into(),
        message: e.to_string(),
    })?;
    let stability = stability(&model).map_err(|e| ConfigError::Key {
        path: plant_path.clone(),
        key: "(plant)".into(),
        message: e.to_string(),
    })?;
    if h > stability.largest_step && !force {
        let origin = match overrides
            .iter()
            .rfind(|o| o.target == Target::Scenario && o.path.join(".") == "solver.step")
        {
            Some(o) => format!("--set {}", o.text),
            None => path.display().to_string(),
        };
        return Err(ConfigError::Unstable {
            path: path.to_path_buf(),
            origin,
            step: h,
            estimate: stability.to_string(),
            suggest: nice_floor(0.9 * stability.largest_step),
        });
    }
    Ok(Experiment {
        scenario_path: path.to_path_buf(),
        plant_path,
        scenario,
        plant,
        stability,
    })
}

/// Removes `dir/..` pairs and `.` lexically, so messages name `plants/scara.toml` rather
/// than `scenarios/../plants/scara.toml`.
fn normalize(p: &Path) -> PathBuf {
    use std::path::Component;
    let mut out: Vec<Component> = Vec::new();
    for c in p.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir if matches!(out.last(), Some(Component::Normal(_))) => {
                out.pop();
            }
            c => out.push(c),
        }
    }
    if out.is_empty() {
        PathBuf::from(".")
    } else {
        out.iter().collect()
    }
}

/// Rounds down to two significant digits.
fn nice_floor(x: f64) -> f64 {
    let e = 10f64.powf(x.log10().floor() - 1.0);
    (x / e).floor() * e
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_are_normalised_lexically() {
        assert_eq!(
            normalize(Path::new("scenarios/../plants/scara.toml")),
            PathBuf::from("plants/scara.toml")
        );
        assert_eq!(normalize(Path::new("./a/./b")), PathBuf::from("a/b"));
        assert_eq!(normalize(Path::new("../x")), PathBuf::from("../x"));
    }

    #[test]
    fn nice_floor_rounds_down_to_two_digits() {
        assert!((nice_floor(7.78e-4) - 7.7e-4).abs() < 1e-12);
        assert!((nice_floor(0.0123) - 0.012).abs() < 1e-12);
    }
}
