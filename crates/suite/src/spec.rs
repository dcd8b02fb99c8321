//! The suite file: `[suite]`, `[[case]]` with `set`, `[[case.faults]]` and
//! `[[case.assert]]`, validated into runnable cases.

use crate::metrics::{AXES, Metric, axis_columns, column};
use hydrohil_config::{ConfigError, Experiment, FaultEntry, Override, load_experiment_with, resolve_faults};
use hydrohil_model::{FaultSpec, PlantParams, StabilityError, StabilityEstimate, largest_stable_step};
use serde::Deserialize;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Why a suite could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum SuiteError {
    /// The suite file itself (syntax, keys, values).
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A case's scenario, overrides or faults.
    #[error("{}: case[{index}] \"{name}\": {problem}", path.display())]
    Case {
        /// The suite file.
        path: PathBuf,
        /// The case's index.
        index: usize,
        /// The case's name.
        name: String,
        /// What is wrong.
        problem: ConfigError,
    },
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SuiteFile {
    suite: SuiteHead,
    #[serde(default)]
    case: Vec<CaseFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SuiteHead {
    name: String,
    scenario: String,
    #[serde(default)]
    controller: Option<Vec<String>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CaseFile {
    name: String,
    #[serde(default)]
    set: toml::Table,
    #[serde(default)]
    expect: Expect,
    #[serde(default)]
    faults: Vec<FaultEntry>,
    #[serde(default)]
    assert: Vec<AssertFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct AssertFile {
    signal: String,
    metric: String,
    window: [f64; 2],
    #[serde(default)]
    min: Option<f64>,
    #[serde(default)]
    max: Option<f64>,
    #[serde(default)]
    band: Option<f64>,
}

/// What a case expects of its assertions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Expect {
    /// Every assertion holds (default).
    #[default]
    Pass,
    /// At least one assertion fails (a test that the fault is detectable).
    Fail,
}

/// One assertion, validated.
#[derive(Debug, Clone, PartialEq)]
pub struct Assertion {
    /// The `run.csv` signal.
    pub signal: String,
    /// The metric.
    pub metric: Metric,
    /// `[from, to]` [s].
    pub window: [f64; 2],
    /// Lower limit.
    pub min: Option<f64>,
    /// Upper limit.
    pub max: Option<f64>,
    /// Settling band (settling_time only) [SI].
    pub band: Option<f64>,
}

/// One case, ready to run.
#[derive(Debug, Clone)]
pub struct Case {
    /// Its name (the JUnit test case's name).
    pub name: String,
    /// What it expects.
    pub expect: Expect,
    /// The experiment with the case's overrides.
    pub experiment: Experiment,
    /// The scenario's faults and the case's, in that order.
    pub faults: Vec<FaultSpec>,
    /// Its assertions.
    pub asserts: Vec<Assertion>,
    /// Its `set` overrides as `key=value` texts (for a target run as a process).
    pub overrides: Vec<String>,
    /// The scenario's `[[faults]]` and the case's, as written (for a target run as a
    /// process: `--set faults=[…]`).
    pub fault_entries: Vec<FaultEntry>,
}

/// A suite, loaded and validated.
#[derive(Debug, Clone)]
pub struct Suite {
    /// The suite file.
    pub path: PathBuf,
    /// `[suite] name`.
    pub name: String,
    /// The scenario file (resolved against the suite file's folder).
    pub scenario: PathBuf,
    /// An external controller command (`{port}` is replaced), if any.
    pub controller: Option<Vec<String>>,
    /// The cases, in file order.
    pub cases: Vec<Case>,
}

/// Stability estimates by plant parameters and step: the estimate (~65 ms) is paid once
/// per distinct plant, not per case.
#[derive(Default)]
struct StabilityCache(Mutex<Vec<(PlantParams, f64, StabilityEstimate)>>);

impl StabilityCache {
    fn get(&self, plant: &hydrohil_model::Plant) -> Result<StabilityEstimate, StabilityError> {
        let key = (*plant.params(), plant.step_size());
        if let Some(e) = self
            .0
            .lock()
            .unwrap()
            .iter()
            .find(|(p, h, _)| *p == key.0 && *h == key.1)
        {
            return Ok(e.2.clone());
        }
        let e = largest_stable_step(plant)?;
        self.0.lock().unwrap().push((key.0, key.1, e.clone()));
        Ok(e)
    }
}

fn value_err(path: &Path, key: String, value: String, allowed: String) -> ConfigError {
    ConfigError::Value {
        path: path.to_path_buf(),
        key,
        value,
        allowed,
    }
}

impl Suite {
    /// Reads and validates a suite file: every case's experiment is loaded (with its
    /// `set` overrides) and its faults and assertions checked against it.
    pub fn load(path: &Path) -> Result<Suite, SuiteError> {
        let text = hydrohil_config::read(path)?;
        Suite::parse(path, &text)
    }

    /// [`Suite::load`] from text (`path` locates the scenario and names the file in messages).
    pub fn parse(path: &Path, text: &str) -> Result<Suite, SuiteError> {
        let file: SuiteFile = hydrohil_config::parse_toml(path, text)?;
        let base = path.parent().unwrap_or(Path::new("."));
        let scenario = base.join(&file.suite.scenario);
        if !scenario.is_file() {
            return Err(value_err(
                path,
                "suite.scenario".into(),
                format!("\"{}\"", file.suite.scenario),
                format!(
                    "must name a scenario file relative to the suite file ({} does not exist)",
                    scenario.display()
                ),
            )
            .into());
        }
        if let Some(c) = &file.suite.controller
            && c.is_empty()
        {
            return Err(value_err(
                path,
                "suite.controller".into(),
                "[]".into(),
                "must be a command and its arguments, e.g. [\"hydrohil\", \"controller\", \"pd\", \"{scenario}\", \"--port\", \"{port}\"]".into(),
            )
            .into());
        }
        if file.case.is_empty() {
            return Err(value_err(
                path,
                "case".into(),
                "(none)".into(),
                "a suite needs at least one [[case]]".into(),
            )
            .into());
        }
        let cache = StabilityCache::default();
        let mut cases = Vec::new();
        let mut names = std::collections::HashSet::new();
        for (i, c) in file.case.iter().enumerate() {
            let case_err = |problem: ConfigError| SuiteError::Case {
                path: path.to_path_buf(),
                index: i,
                name: c.name.clone(),
                problem,
            };
            if !names.insert(c.name.clone()) {
                return Err(value_err(
                    path,
                    format!("case[{i}].name"),
                    format!("\"{}\"", c.name),
                    "must be unique in the suite (it names the JUnit test case)".into(),
                )
                .into());
            }
            let mut overrides = Vec::new();
            let mut override_texts = Vec::new();
            for (k, v) in &c.set {
                override_texts.push(format!("{k}={v}"));
                let o = Override::parse(&format!("{k}={v}")).map_err(|e| {
                    case_err(value_err(
                        path,
                        format!("case[{i}].set.\"{k}\""),
                        v.to_string(),
                        e.to_string(),
                    ))
                })?;
                overrides.push(o);
            }
            let exp =
                load_experiment_with(&scenario, &overrides, false, |p| cache.get(p)).map_err(case_err)?;
            let mut faults = exp.scenario.fault_specs();
            faults.extend(
                resolve_faults(
                    path,
                    &format!("case[{i}].faults"),
                    &c.faults,
                    exp.scenario.duration,
                )
                .map_err(case_err)?,
            );
            if faults.len() > hydrohil_model::fault::MAX_FAULTS {
                return Err(case_err(value_err(
                    path,
                    format!("case[{i}].faults"),
                    format!("{} faults with the scenario's", faults.len()),
                    format!("at most {} per run", hydrohil_model::fault::MAX_FAULTS),
                )));
            }
            let asserts = c
                .assert
                .iter()
                .enumerate()
                .map(|(j, a)| check_assert(path, &format!("case[{i}].assert[{j}]"), a, &exp))
                .collect::<Result<Vec<_>, _>>()?;
            if asserts.is_empty() {
                return Err(value_err(
                    path,
                    format!("case[{i}].assert"),
                    "(none)".into(),
                    "a case needs at least one [[case.assert]]".into(),
                )
                .into());
            }
            if file.suite.controller.is_some() && exp.scenario.io.is_none() {
                return Err(value_err(
                    path,
                    "suite.controller".into(),
                    format!("{:?}", file.suite.controller.as_ref().unwrap()),
                    format!(
                        "an external controller needs a scenario with an [io] channel map (e.g. scenarios/fig9-hil.toml); {} has none",
                        scenario.display()
                    ),
                )
                .into());
            }
            let mut fault_entries = exp.scenario.faults.clone();
            fault_entries.extend(c.faults.iter().cloned());
            cases.push(Case {
                name: c.name.clone(),
                expect: c.expect,
                experiment: exp,
                faults,
                asserts,
                overrides: override_texts,
                fault_entries,
            });
        }
        Ok(Suite {
            path: path.to_path_buf(),
            name: file.suite.name,
            scenario,
            controller: file.suite.controller,
            cases,
        })
    }
}

/// Validates the metric fields of an assertion (or of a sweep's `[[sweep.metric]]`) at
/// `key` of the file `path` against the experiment `exp`: the metric's name, the signal
/// (a `run.csv` column; an axis with a reference where the metric needs one), the window
/// (inside the run's duration) and the settling band. Errors name the file and the key.
pub fn check_metric(
    path: &Path,
    key: &str,
    signal: &str,
    metric_name: &str,
    window: [f64; 2],
    band: Option<f64>,
    exp: &Experiment,
) -> Result<Metric, ConfigError> {
    let bad = |k: &str, value: String, allowed: String| value_err(path, format!("{key}.{k}"), value, allowed);
    let Some(metric) = Metric::from_name(metric_name) else {
        let all: Vec<String> = Metric::ALL.iter().map(|m| format!("\"{}\"", m.name())).collect();
        return Err(bad(
            "metric",
            format!("\"{}\"", metric_name),
            format!("must be one of {}", all.join(", ")),
        ));
    };
    if signal == "t" || column(signal).is_none() {
        return Err(bad(
            "signal",
            format!("\"{}\"", signal),
            format!(
                "must be a run.csv column other than t: {}",
                hydrohil_sim::COLUMNS[1..].join(", ")
            ),
        ));
    }
    if (metric.needs_reference() || metric.needs_axis()) && axis_columns(signal).is_none() {
        return Err(bad(
            "signal",
            format!("\"{}\"", signal),
            format!(
                "{} needs an axis with a reference: one of {}",
                metric.name(),
                AXES.join(", ")
            ),
        ));
    }
    if metric.needs_reference() {
        let axis = AXES.iter().position(|s| *s == signal).unwrap();
        if exp.scenario.axis.as_array()[axis].is_none() {
            return Err(bad(
                "signal",
                format!("\"{}\"", signal),
                format!(
                    "{} compares with {}_ref, but the scenario gives axis {} no reference",
                    metric.name(),
                    signal,
                    signal
                ),
            ));
        }
    }
    let d = exp.scenario.duration;
    let [w0, w1] = window;
    if !(w0.is_finite() && w1.is_finite() && 0.0 <= w0 && w0 <= w1 && w1 <= d) {
        return Err(bad(
            "window",
            format!("[{w0}, {w1}]"),
            format!("must be [from, to] with 0 ≤ from ≤ to ≤ {d} s (the run's duration)"),
        ));
    }
    if let Some(b) = band {
        if metric != Metric::SettlingTime {
            return Err(bad(
                "band",
                b.to_string(),
                "applies to metric = \"settling_time\" only".into(),
            ));
        }
        if !(b.is_finite() && b > 0.0) {
            return Err(bad(
                "band",
                b.to_string(),
                "must be a positive number in the signal's SI unit".into(),
            ));
        }
    }
    Ok(metric)
}

fn check_assert(path: &Path, key: &str, a: &AssertFile, exp: &Experiment) -> Result<Assertion, ConfigError> {
    let bad = |k: &str, value: String, allowed: String| value_err(path, format!("{key}.{k}"), value, allowed);
    let metric = check_metric(path, key, &a.signal, &a.metric, a.window, a.band, exp)?;
    if a.min.is_none() && a.max.is_none() {
        return Err(bad(
            "max",
            "(missing)".into(),
            "an assertion needs min, max or both".into(),
        ));
    }
    for (k, v) in [("min", a.min), ("max", a.max)] {
        if let Some(v) = v.filter(|v| !v.is_finite()) {
            return Err(bad(k, v.to_string(), "must be a finite number".into()));
        }
    }
    if let (Some(lo), Some(hi)) = (a.min, a.max)
        && lo > hi
    {
        return Err(bad("min", lo.to_string(), format!("must not exceed max = {hi}")));
    }
    Ok(Assertion {
        signal: a.signal.clone(),
        metric,
        window: a.window,
        min: a.min,
        max: a.max,
        band: a.band,
    })
}
