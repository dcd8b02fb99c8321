//! Running cases: each case's experiment is loaded with its overrides (the stability
//! estimate from a cache), simulated offline, and scored with `hydrohil test`'s metrics.
//! [`Engine::run_chunk`] runs a chunk of cases, [`LANES`] at a time on one
//! [`PlantBatch`] (many plants per instruction), and returns their rows in case order.

use crate::spec::{CaseSpec, Sweep};
use hydrohil_config::load_experiment_with;
use hydrohil_model::{
    Inputs, Plant, PlantBatch, PlantParams, StabilityError, StabilityEstimate, largest_stable_step,
};
use hydrohil_sim::{CsvSink, Drive, Harness, Row, Run, RunError, ValveTable};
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

    /// Runs the cases `indices` and returns their rows in the same order; `done()` is
    /// called after each case. Cases are independent: any partition of a sweep's cases
    /// into chunks gives the same rows.
    ///
    /// The cases run [`LANES`] at a time on one [`PlantBatch`] (a chunk of fewer cases
    /// [`NARROW_LANES`] at a time, so that a short chunk does not step idle lanes): each
    /// lane is one case's plant, stepped with its own parameters, step size, faults and
    /// commands (one [`Harness`] per lane); a lane whose case ends (its duration reached,
    /// or diverged) takes the next case of the chunk. Each lane computes bit for bit what
    /// its scalar plant computes, so every row equals [`Engine::run_case`]'s.
    pub fn run_chunk(&self, indices: &[u64], done: &(dyn Fn() + Sync)) -> Vec<CaseRow> {
        if indices.len() >= LANES {
            self.run_lanes::<LANES>(indices, done)
        } else {
            self.run_lanes::<NARROW_LANES>(indices, done)
        }
    }

    /// [`Engine::run_chunk`] on a batch of `N` lanes.
    fn run_lanes<const N: usize>(&self, indices: &[u64], done: &(dyn Fn() + Sync)) -> Vec<CaseRow> {
        let mut out: Vec<Option<CaseRow>> = vec![None; indices.len()];
        let mut lanes: [Option<Lane>; N] = core::array::from_fn(|_| None);
        let mut batch: Option<PlantBatch<N>> = None;
        let mut next = 0;
        loop {
            // Every free lane takes the next case that runs (refused ones end at once).
            for l in 0..N {
                while lanes[l].is_none() && next < indices.len() {
                    let slot = next;
                    next += 1;
                    match self.start(&self.sweep.case(indices[slot])) {
                        Started::Ended(row) => {
                            out[slot] = Some(row);
                            done();
                        }
                        Started::Running { plant, harness, row } => {
                            match &mut batch {
                                Some(b) => b.set_lane(l, &plant),
                                None => batch = Some(PlantBatch::new(&[plant])),
                            }
                            lanes[l] = Some(Lane {
                                slot,
                                row,
                                harness,
                                rows: Vec::new(),
                            });
                        }
                    }
                }
            }
            let Some(b) = batch.as_mut() else { break };
            if lanes.iter().all(Option::is_none) {
                break;
            }
            // A free lane steps on with zero commands; what it computes is not used.
            let mut inputs = [Inputs::default(); N];
            for (l, lane) in lanes.iter_mut().enumerate() {
                let Some(a) = lane else { continue };
                let t = b.time(l);
                a.harness.update_faults(t, &mut b.lane(l));
                let rows = &mut a.rows;
                let next = a.harness.inputs(t, b.outputs(l), &mut |r| rows.push(*r));
                match next {
                    Some(i) => inputs[l] = i,
                    None => {
                        let a = lane.take().unwrap();
                        out[a.slot] = Some(self.finish(a.row, a.harness.steps_done(), &a.rows, Ok(())));
                        done();
                    }
                }
            }
            let faults = *b.step(&inputs);
            for (l, lane) in lanes.iter_mut().enumerate() {
                let Some(a) = lane else { continue };
                match faults[l] {
                    None => a.harness.stepped(),
                    Some(f) => {
                        let a = lane.take().unwrap();
                        let ran = Err(RunError::Diverged(f));
                        out[a.slot] = Some(self.finish(a.row, a.harness.steps_done(), &a.rows, ran));
                        done();
                    }
                }
            }
        }
        out.into_iter()
            .map(|r| r.expect("every case of the chunk ended"))
            .collect()
    }

    /// Runs one case on its own scalar [`Plant`] (what each lane of
    /// [`Engine::run_chunk`] equals).
    pub fn run_case(&self, spec: &CaseSpec) -> CaseRow {
        let (mut run, row) = match self.start(spec) {
            Started::Ended(row) => return row,
            Started::Running { plant, harness, row } => (Run::from_parts(plant, harness), row),
        };
        let mut rows: Vec<Row> = Vec::new();
        let ran = run.run(|r| rows.push(*r), |_| {}, || false);
        self.finish(row, run.steps_done(), &rows, ran)
    }

    /// Loads case `spec` (the stability estimate from the cache) and builds its plant and
    /// harness, or ends it as refused.
    fn start(&self, spec: &CaseSpec) -> Started {
        let n_metrics = self.sweep.metrics.len();
        let row = CaseRow {
            index: spec.index,
            values: spec.values.clone(),
            metrics: vec![f64::NAN; n_metrics],
            status: Status::Ok,
            message: String::new(),
        };
        let end = |mut row: CaseRow, status: Status, message: String| {
            row.status = status;
            row.message = message;
            Started::Ended(row)
        };
        if let Some(p) = &spec.problem {
            return end(row, Status::Refused, p.clone());
        }
        let exp = match load_experiment_with(&self.sweep.scenario, &spec.overrides, self.sweep.force, |p| {
            self.cache.get(p)
        }) {
            Ok(e) => e,
            Err(e) => return end(row, Status::Refused, e.to_string()),
        };
        let drive = match &self.table {
            Some(t) => Drive::Table(t.clone()),
            None => Drive::Controllers,
        };
        match Run::new(&exp, drive) {
            Ok(run) => {
                let (plant, harness) = run.into_parts();
                Started::Running { plant, harness, row }
            }
            // the plant could not be built: no steps, no rows
            Err(e) => Started::Ended(self.finish(row, 0, &[], Err(e))),
        }
    }

    /// A case that ran `steps` steps (to its end, or until `ran` says why not), with its
    /// output `rows`: its `run.csv` (`--keep-runs`), status and metrics.
    fn finish(&self, mut row: CaseRow, steps: u64, rows: &[Row], ran: Result<(), RunError>) -> CaseRow {
        self.steps.fetch_add(steps, Ordering::Relaxed);
        let mut end = |status: Status, message: String| {
            row.status = status;
            row.message = message;
        };
        if let Some(out) = &self.keep_runs
            && let Err(e) = write_run(&run_dir(out, row.index), rows)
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
            match compute(rows, &m.signal, m.metric, m.window, m.band) {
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

/// Plants per [`PlantBatch`] of [`Engine::run_chunk`]: 16, the fastest width measured on
/// a Zen 5 class VM with AVX-512 (docs/scaling.md, "Wide batches and AVX-512 kernels": the
/// 1000-case Monte Carlo in 4.8–5.8 s against 6.8 s with 4 lanes).
pub const LANES: usize = 16;

/// Plants per [`PlantBatch`] of [`Engine::run_chunk`] for a chunk of fewer than [`LANES`]
/// cases.
pub const NARROW_LANES: usize = 4;

/// A case running on a lane of the batch.
struct Lane {
    /// Its place in the chunk.
    slot: usize,
    row: CaseRow,
    harness: Harness,
    rows: Vec<Row>,
}

/// What [`Engine::start`] made of a case.
enum Started {
    /// It ended before running (refused): its row.
    Ended(CaseRow),
    /// Its plant and harness, and its row so far.
    Running {
        plant: Plant,
        harness: Harness,
        row: CaseRow,
    },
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
