//! The sweep file: `[sweep]`, `[[sweep.param]]` (grid axes and distributions) and
//! `[[sweep.metric]]`, validated into a [`Sweep`] whose cases can be enumerated.

use crate::SweepError;
use crate::draw::Dist;
use hydrohil_config::{ConfigError, Experiment, Override, load_experiment_with};
use hydrohil_model::StabilityEstimate;
use hydrohil_suite::metrics::Metric;
use serde::Deserialize;
use std::path::{Path, PathBuf};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepFile {
    sweep: SweepHead,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepHead {
    scenario: String,
    #[serde(default)]
    valve_input: Option<String>,
    #[serde(default)]
    samples: Option<u64>,
    #[serde(default)]
    seed: Option<u64>,
    #[serde(default)]
    force: bool,
    #[serde(default)]
    set: toml::Table,
    #[serde(default)]
    param: Vec<ParamFile>,
    #[serde(default)]
    metric: Vec<MetricFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ParamFile {
    key: String,
    #[serde(default)]
    values: Option<Vec<toml::Value>>,
    #[serde(default)]
    dist: Option<String>,
    #[serde(default)]
    mean: Option<f64>,
    #[serde(default)]
    sd: Option<f64>,
    #[serde(default)]
    min: Option<f64>,
    #[serde(default)]
    max: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct MetricFile {
    name: String,
    signal: String,
    metric: String,
    window: [f64; 2],
    #[serde(default)]
    band: Option<f64>,
}

/// How a swept key gets its values.
#[derive(Debug, Clone, PartialEq)]
pub enum Axis {
    /// A grid axis: these values (TOML numbers, integers kept as such).
    Grid(Vec<toml::Value>),
    /// A distribution, drawn per Monte Carlo sample.
    Draw(Dist),
}

/// One swept key.
#[derive(Debug, Clone, PartialEq)]
pub struct Param {
    /// The key, as `--set` takes it (`arm.m2`, `supply.pressure`, `loads.f_ext`).
    pub key: String,
    /// Grid values or distribution.
    pub axis: Axis,
    /// The key routed to its file (value filled in per case).
    over: Override,
}

/// One figure computed for every case (the metric of `hydrohil test`, same code).
#[derive(Debug, Clone, PartialEq)]
pub struct SweepMetric {
    /// Its column name in the results.
    pub name: String,
    /// The `run.csv` signal.
    pub signal: String,
    /// The metric.
    pub metric: Metric,
    /// `[from, to]` [s].
    pub window: [f64; 2],
    /// Settling band (settling_time only) [SI].
    pub band: Option<f64>,
}

/// A sweep, loaded and validated.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The sweep file.
    pub path: PathBuf,
    /// Its text (the shards' fingerprint is taken over it).
    pub text: String,
    /// The scenario file (resolved against the sweep file's folder).
    pub scenario: PathBuf,
    /// A valve-command table that drives the valves instead of the controllers.
    pub valve_input: Option<PathBuf>,
    /// Monte Carlo draws per grid point (1 for a pure grid).
    pub samples: u64,
    /// The seed of the draws.
    pub seed: u64,
    /// Run cases whose step exceeds the stability estimate (as `--force`).
    pub force: bool,
    /// `[sweep] set`: overrides common to every case (before the swept ones).
    pub base: Vec<Override>,
    /// The swept keys, in file order (the results' columns).
    pub params: Vec<Param>,
    /// The metrics, in file order (the results' columns).
    pub metrics: Vec<SweepMetric>,
    /// The experiment with the base overrides only (not checked for stability).
    pub nominal: Experiment,
}

/// Column names that parameters and metrics cannot take.
pub const RESERVED: [&str; 3] = ["index", "status", "message"];

fn value_err(path: &Path, key: String, value: String, allowed: impl Into<String>) -> ConfigError {
    ConfigError::Value {
        path: path.to_path_buf(),
        key,
        value,
        allowed: allowed.into(),
    }
}

/// A stability estimate that accepts any step: key and value checks at load time only
/// (each case is checked with the real estimate when it runs).
pub(crate) fn no_estimate(
    _: &hydrohil_model::Plant,
) -> Result<StabilityEstimate, hydrohil_model::StabilityError> {
    Ok(StabilityEstimate {
        largest_step: f64::INFINITY,
        eigenvalue: (0.0, 0.0),
        at: "(not estimated)".into(),
        points: 0,
    })
}

/// Whether a load error is about keys or syntax (the sweep is refused) rather than a
/// value rule (that case becomes a `refused` row).
fn is_key_error(e: &ConfigError) -> bool {
    match e {
        ConfigError::Value { .. } | ConfigError::SetValue { .. } | ConfigError::Unstable { .. } => false,
        ConfigError::Many(v) => v.iter().any(is_key_error),
        _ => true,
    }
}

impl Param {
    /// The override that sets this key to `value`.
    pub fn with_value(&self, value: toml::Value) -> Override {
        let mut o = self.over.clone();
        o.text = format!("{}={}", self.key, value);
        o.value = value;
        o
    }

    /// Whether it is a grid axis.
    pub fn is_grid(&self) -> bool {
        matches!(self.axis, Axis::Grid(_))
    }
}

impl Sweep {
    /// Reads and validates a sweep file.
    pub fn load(path: &Path) -> Result<Sweep, SweepError> {
        let text = hydrohil_config::read(path)?;
        Sweep::parse(path, &text)
    }

    /// [`Sweep::load`] from text (`path` locates the scenario and names the file in messages).
    pub fn parse(path: &Path, text: &str) -> Result<Sweep, SweepError> {
        let file: SweepFile = hydrohil_config::parse_toml(path, text)?;
        let h = file.sweep;
        let base_dir = path.parent().unwrap_or(Path::new("."));
        let scenario = base_dir.join(&h.scenario);
        if !scenario.is_file() {
            return Err(value_err(
                path,
                "sweep.scenario".into(),
                format!("\"{}\"", h.scenario),
                format!(
                    "must name a scenario file relative to the sweep file ({} does not exist)",
                    scenario.display()
                ),
            )
            .into());
        }
        let valve_input = h.valve_input.as_ref().map(|v| base_dir.join(v));
        if let (Some(v), Some(p)) = (&h.valve_input, &valve_input)
            && !p.is_file()
        {
            return Err(value_err(
                path,
                "sweep.valve_input".into(),
                format!("\"{v}\""),
                format!(
                    "must name a valve-command CSV (t,u1,u2,u3) relative to the sweep file ({} does not exist)",
                    p.display()
                ),
            )
            .into());
        }
        // the common overrides: a bad one refuses the sweep
        let mut base = Vec::new();
        for (k, v) in &h.set {
            let o = Override::parse(&format!("{k}={v}"))
                .map_err(|e| value_err(path, format!("sweep.set.\"{k}\""), v.to_string(), e.to_string()))?;
            base.push(o);
        }
        let nominal =
            load_experiment_with(&scenario, &base, true, no_estimate).map_err(|problem| SweepError::At {
                path: path.to_path_buf(),
                key: "sweep.set".into(),
                problem,
            })?;

        let mut params: Vec<Param> = Vec::new();
        for (i, p) in h.param.iter().enumerate() {
            let at = |k: &str| format!("sweep.param[{i}].{k}");
            let over = Override::parse(&format!("{}=0", p.key))
                .map_err(|e| value_err(path, at("key"), format!("\"{}\"", p.key), e.to_string()))?;
            if params.iter().any(|q| q.key == p.key) || RESERVED.contains(&p.key.as_str()) {
                return Err(value_err(
                    path,
                    at("key"),
                    format!("\"{}\"", p.key),
                    "must be unique in the sweep and not index, status or message",
                )
                .into());
            }
            let axis = match (&p.values, &p.dist) {
                (Some(_), Some(_)) | (None, None) => {
                    return Err(value_err(
                        path,
                        format!("sweep.param[{i}]"),
                        format!("key = \"{}\"", p.key),
                        "needs either values = [..] (a grid axis) or dist = \"uniform\" | \"normal\" | \"lognormal\" (a distribution), not both",
                    )
                    .into());
                }
                (Some(values), None) => {
                    if values.is_empty() || !values.iter().all(|v| v.is_integer() || v.is_float()) {
                        return Err(value_err(
                            path,
                            at("values"),
                            toml::Value::Array(values.clone()).to_string(),
                            "must be a non-empty list of numbers",
                        )
                        .into());
                    }
                    if let Some(k) = [("mean", p.mean), ("sd", p.sd), ("min", p.min), ("max", p.max)]
                        .iter()
                        .find(|(_, v)| v.is_some())
                    {
                        return Err(value_err(
                            path,
                            at(k.0),
                            k.1.unwrap().to_string(),
                            "applies to a distribution (dist = …) only, not to a grid axis",
                        )
                        .into());
                    }
                    Axis::Grid(values.clone())
                }
                (None, Some(d)) => Axis::Draw(Dist::from_fields(path, i, d, p.mean, p.sd, p.min, p.max)?),
            };
            let param = Param {
                key: p.key.clone(),
                axis,
                over,
            };
            // the key must exist and take a number: try it with a representative value
            let probe = match &param.axis {
                Axis::Grid(v) => v[0].clone(),
                Axis::Draw(d) => toml::Value::Float(d.typical()),
            };
            let mut overrides = base.clone();
            overrides.push(param.with_value(probe));
            if let Err(problem) = load_experiment_with(&scenario, &overrides, true, no_estimate)
                && is_key_error(&problem)
            {
                return Err(SweepError::At {
                    path: path.to_path_buf(),
                    key: at("key"),
                    problem,
                });
            }
            params.push(param);
        }
        let any_draw = params.iter().any(|p| !p.is_grid());
        let samples = match (h.samples, any_draw) {
            (Some(0), _) => {
                return Err(value_err(
                    path,
                    "sweep.samples".into(),
                    "0".into(),
                    "must be a whole number ≥ 1",
                )
                .into());
            }
            (Some(n), true) => n,
            (None, false) => 1,
            (Some(n), false) => {
                return Err(value_err(
                    path,
                    "sweep.samples".into(),
                    n.to_string(),
                    "applies only with a distribution ([[sweep.param]] with dist = …); omit it for a pure grid",
                )
                .into());
            }
            (None, true) => {
                return Err(value_err(
                    path,
                    "sweep.samples".into(),
                    "(missing)".into(),
                    "a distribution needs samples = N (Monte Carlo draws per grid point)",
                )
                .into());
            }
        };
        if any_draw && h.seed.is_none() {
            return Err(value_err(
                path,
                "sweep.seed".into(),
                "(missing)".into(),
                "a distribution needs seed = N (the draws are a function of the seed and the case index)",
            )
            .into());
        }
        if h.metric.is_empty() {
            return Err(value_err(
                path,
                "sweep.metric".into(),
                "(none)".into(),
                "a sweep needs at least one [[sweep.metric]]",
            )
            .into());
        }
        let mut metrics: Vec<SweepMetric> = Vec::new();
        for (i, m) in h.metric.iter().enumerate() {
            let key = format!("sweep.metric[{i}]");
            if m.name.is_empty()
                || metrics.iter().any(|q| q.name == m.name)
                || params.iter().any(|p| p.key == m.name)
                || RESERVED.contains(&m.name.as_str())
                || m.name.contains(['/', '\\'])
            {
                return Err(value_err(
                    path,
                    format!("{key}.name"),
                    format!("\"{}\"", m.name),
                    "must be a non-empty name without / that no other metric, swept key, index, status or message takes",
                )
                .into());
            }
            let metric =
                hydrohil_suite::check_metric(path, &key, &m.signal, &m.metric, m.window, m.band, &nominal)?;
            metrics.push(SweepMetric {
                name: m.name.clone(),
                signal: m.signal.clone(),
                metric,
                window: m.window,
                band: m.band,
            });
        }
        let sweep = Sweep {
            path: path.to_path_buf(),
            text: text.to_string(),
            scenario,
            valve_input,
            samples,
            seed: h.seed.unwrap_or(0),
            force: h.force,
            base,
            params,
            metrics,
            nominal,
        };
        if sweep.cases().is_none() {
            return Err(value_err(
                path,
                "sweep.samples".into(),
                samples.to_string(),
                "grid points × samples must be at most 2^53 cases",
            )
            .into());
        }
        Ok(sweep)
    }

    /// Grid points: the product of the grid axes' lengths (1 without grid axes).
    pub fn grid_points(&self) -> u64 {
        self.params
            .iter()
            .filter_map(|p| match &p.axis {
                Axis::Grid(v) => Some(v.len() as u64),
                Axis::Draw(_) => None,
            })
            .product()
    }

    /// Number of cases: grid points × samples (`None` if absurdly many).
    pub fn cases(&self) -> Option<u64> {
        self.grid_points()
            .checked_mul(self.samples)
            .filter(|n| *n <= 1 << 53)
    }

    /// Number of cases.
    pub fn n_cases(&self) -> u64 {
        self.cases().expect("validated at load")
    }

    /// Case `index`: its swept values (in parameter order), its overrides (the base ones,
    /// then the swept ones) and, if a draw failed, why. Case `i` is grid point
    /// `i / samples` (the first grid axis varying slowest) and draw `i % samples`; the
    /// draws are a function of (seed, draw, parameter index) only.
    pub fn case(&self, index: u64) -> CaseSpec {
        let mut g = index / self.samples;
        let draw = index % self.samples;
        let mut grid_pos = vec![0usize; self.params.len()];
        for (j, p) in self.params.iter().enumerate().rev() {
            if let Axis::Grid(v) = &p.axis {
                grid_pos[j] = (g % v.len() as u64) as usize;
                g /= v.len() as u64;
            }
        }
        let mut spec = CaseSpec {
            index,
            values: Vec::with_capacity(self.params.len()),
            overrides: self.base.clone(),
            problem: None,
        };
        for (j, p) in self.params.iter().enumerate() {
            let v = match &p.axis {
                Axis::Grid(vs) => vs[grid_pos[j]].clone(),
                Axis::Draw(d) => match d.sample(self.seed, draw, j as u64) {
                    Ok(x) => toml::Value::Float(x),
                    Err(e) => {
                        spec.problem.get_or_insert(format!("{}: {e}", p.key));
                        toml::Value::Float(f64::NAN)
                    }
                },
            };
            spec.values.push(
                v.as_float()
                    .or(v.as_integer().map(|i| i as f64))
                    .unwrap_or(f64::NAN),
            );
            spec.overrides.push(p.with_value(v));
        }
        spec
    }
}

/// One case of a sweep, before it runs.
#[derive(Debug, Clone)]
pub struct CaseSpec {
    /// Its index.
    pub index: u64,
    /// The swept values, in parameter order.
    pub values: Vec<f64>,
    /// The base overrides, then one per swept key.
    pub overrides: Vec<Override>,
    /// Why its values could not be drawn, if so.
    pub problem: Option<String>,
}
