//! Running cases: each case's experiment is loaded with its overrides (the stability
//! estimate from a cache), simulated offline, and scored with `hydrohil test`'s metrics.
//! [`Engine::run_chunk`] runs a chunk of cases and returns their rows in case order: the
//! unit a batch engine (many plants per instruction) can take over.

use crate::spec::{CaseSpec, Sweep};
use hydrohil_config::load_experiment_with;
use hydrohil_model::{Plant, PlantParams, StabilityError, StabilityEstimate, largest_stable_step};
use hydrohil_sim::{CsvSink, Drive, Row, Run, ValveTable};
use hydrohil_suite::metrics::compute;
use std::collections::HashMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, OnceLock};

/// How a case ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// It ran to the end and every metric has a value.
    Ok,
    /// Its parameters were refused by validation (or could not be drawn), or its step
    /// exceeds the stability estimate: it did not run.
    Refused,
    /// The simulation diverged (a numerical fault).
    Diverged,
    /// It ran, but a metric has no value (NaN in its column; the message says why).
    MetricError,
    /// Its `run.csv` (`--keep-runs`) could not be written.
    WriteError,
}

impl Status {
    /// Every status.
    pub const ALL: [Status; 5] = [
        Status::Ok,
        Status::Refused,
        Status::Diverged,
        Status::MetricError,
        Status::WriteError,
    ];

    /// Its name in the results.
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Refused => "refused",
            Status::Diverged => "diverged",
            Status::MetricError => "metric_error",
            Status::WriteError => "write_error",
        }
    }

    /// The status of a name.
    pub fn from_name(s: &str) -> Option<Status> {
        Status::ALL.into_iter().find(|x| x.name() == s)
    }
}

/// One row of the results: a case's index, swept values, metrics and status.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseRow {
    /// The case's index.
    pub index: u64,
    /// The swept values, in parameter order.
    pub values: Vec<f64>,
    /// The metrics, in metric order (NaN where there is none).
    pub metrics: Vec<f64>,
    /// How it ended.
    pub status: Status,
    /// Why, if not `ok` (empty for `ok`).
    pub message: String,
}

/// Stability estimates shared by the cases of a sweep, computed once per distinct key.
///
/// [`largest_stable_step`] linearises the state derivative at operating points built from
/// the plant's coefficients, which are a function of the plant parameters without the
/// initial state; it does not read the step `h`, the initial state or anything of the
/// scenario. The key is therefore exactly the plant parameters with `initial` reset: a
/// sweep over scenario keys (loads, gains, references, step, duration) or over the
/// initial state pays one estimate, a grid over plant keys one per grid point. Two
/// threads asking for the same key wait for one computation.
#[derive(Default)]
pub struct StabilityCache {
    map: Mutex<HashMap<String, Arc<OnceLock<Result<StabilityEstimate, StabilityError>>>>>,
    computed: AtomicU64,
}

impl StabilityCache {
    /// The cache key of a plant: its parameters without the initial state, in the exact
    /// (shortest round-trip) form of `Debug`.
    pub fn key(params: &PlantParams) -> String {
        let mut p = *params;
        p.initial = Default::default();
        format!("{p:?}")
    }

    /// The estimate for `plant` (or why there is none), computed on first use of its key.
    pub fn get(&self, plant: &Plant) -> Result<StabilityEstimate, StabilityError> {
        let cell = {
            let mut map = self.map.lock().unwrap();
            Arc::clone(map.entry(StabilityCache::key(plant.params())).or_default())
        };
        cell.get_or_init(|| {
            self.computed.fetch_add(1, Ordering::Relaxed);
            largest_stable_step(plant)
        })
        .clone()
    }

    /// How many estimates were computed (distinct keys seen).
    pub fn computed(&self) -> u64 {
        self.computed.load(Ordering::Relaxed)
    }
}

/// What runs the cases of one sweep.
pub struct Engine<'a> {
    sweep: &'a Sweep,
    table: Option<ValveTable>,
    /// The stability estimates.
    pub cache: StabilityCache,
    keep_runs: Option<PathBuf>,
    steps: AtomicU64,
}

/// The folder of case `index`'s `run.csv` under `--keep-runs`: `DIR/runs/000042`.
pub fn run_dir(out: &Path, index: u64) -> PathBuf {
    out.join("runs").join(format!("{index:06}"))
}

impl<'a> Engine<'a> {
    /// An engine for `sweep`; with `keep_runs`, each case's `run.csv` goes to
    /// [`run_dir`]`(keep_runs, index)`.
    pub fn new(sweep: &'a Sweep, keep_runs: Option<&Path>) -> Result<Engine<'a>, crate::SweepError> {
        let table = match &sweep.valve_input {
            Some(p) => Some(ValveTable::from_csv_path(p).map_err(|e| crate::SweepError::At {
                path: sweep.path.clone(),
                key: "sweep.valve_input".into(),
                problem: hydrohil_config::ConfigError::Key {
                    path: p.clone(),
                    key: "(table)".into(),
                    message: e.to_string(),
                },
            })?),
            None => None,
        };
        Ok(Engine {
            sweep,
            table,
            cache: StabilityCache::default(),
            keep_runs: keep_runs.map(Path::to_path_buf),
            steps: AtomicU64::new(0),
        })
    }

    /// Plant steps simulated so far (all cases).
    pub fn steps(&self) -> u64 {
        self.steps.load(Ordering::Relaxed)
    }

    /// Runs the cases `indices` (in that order) and returns their rows in the same order;
    /// `done()` is called after each case. Cases are independent: any partition of a
    /// sweep's cases into chunks gives the same rows.
    pub fn run_chunk(&self, indices: &[u64], done: &(dyn Fn() + Sync)) -> Vec<CaseRow> {
        indices
            .iter()
            .map(|&i| {
                let row = self.run_case(&self.sweep.case(i));
                done();
                row
            })
            .collect()
    }

    /// Runs one case.
    pub fn run_case(&self, spec: &CaseSpec) -> CaseRow {
        let n_metrics = self.sweep.metrics.len();
        let mut row = CaseRow {
            index: spec.index,
            values: spec.values.clone(),
            metrics: vec![f64::NAN; n_metrics],
            status: Status::Ok,
            message: String::new(),
        };
        let mut end = |status: Status, message: String| {
            row.status = status;
            row.message = message;
        };
        if let Some(p) = &spec.problem {
            end(Status::Refused, p.clone());
            return row;
        }
        let exp = match load_experiment_with(&self.sweep.scenario, &spec.overrides, self.sweep.force, |p| {
            self.cache.get(p)
        }) {
            Ok(e) => e,
            Err(e) => {
                end(Status::Refused, e.to_string());
                return row;
            }
        };
        let drive = match &self.table {
            Some(t) => Drive::Table(t.clone()),
            None => Drive::Controllers,
        };
        let mut rows: Vec<Row> = Vec::new();
        let ran = Run::new(&exp, drive).and_then(|mut run| {
            let r = run.run(|r| rows.push(*r), |_| {}, || false);
            self.steps.fetch_add(run.steps_done(), Ordering::Relaxed);
            r
        });
        if let Some(out) = &self.keep_runs
            && let Err(e) = write_run(&run_dir(out, spec.index), &rows)
        {
            end(Status::WriteError, e);
            return row;
        }
        if let Err(e) = ran {
            end(Status::Diverged, e.to_string().replace('\n', " "));
            return row;
        }
        let mut problems = Vec::new();
        for (slot, m) in row.metrics.iter_mut().zip(&self.sweep.metrics) {
            match compute(&rows, &m.signal, m.metric, m.window, m.band) {
                Ok(v) => *slot = v,
                Err(e) => problems.push(format!("{}: {e}", m.name)),
            }
        }
        if !problems.is_empty() {
            row.status = Status::MetricError;
            row.message = problems.join("; ");
        }
        row
    }
}

fn write_run(dir: &Path, rows: &[Row]) -> Result<(), String> {
    let ctx = |p: &Path, e: &dyn std::fmt::Display| format!("{}: {e}", p.display());
    std::fs::create_dir_all(dir).map_err(|e| ctx(dir, &e))?;
    let p = dir.join("run.csv");
    let f = File::create(&p).map_err(|e| ctx(&p, &e))?;
    let mut sink = CsvSink::new(BufWriter::new(f)).map_err(|e| ctx(&p, &e))?;
    for r in rows {
        sink.write(r).map_err(|e| ctx(&p, &e))?;
    }
    sink.finish().map_err(|e| ctx(&p, &e))?;
    Ok(())
}
