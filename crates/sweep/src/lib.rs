//! Parameter sweeps and Monte Carlo studies (`hydrohil sweep`): a sweep file names a
//! scenario, grid axes and distributions over any key `--set` accepts, and the metrics of
//! `hydrohil test` to compute for each case. Cases run offline in parallel, or a shard of
//! them (`index % N == I`) on one node of a cluster; shards merge into exactly the result
//! of one machine. Formats: `docs/sweep.md`; clusters: `docs/scaling.md`.
//!
//! - [`Sweep`]: the sweep file, validated ([`Sweep::load`]); [`Sweep::case`]: case `i`'s
//!   values, a function of the seed and `i` only ([`draw`]).
//! - [`Engine`]: runs chunks of cases ([`Engine::run_chunk`]) with one stability estimate
//!   per distinct plant ([`StabilityCache`]).
//! - [`run_sweep`]: a whole sweep or one shard on a thread pool; [`write_outputs`]:
//!   `results.csv`, `results.parquet`, `shard.toml`, plots; [`results::merge`]: shards.
#![deny(missing_docs)]

pub mod draw;
mod engine;
pub mod plots;
pub mod results;
mod spec;

pub use engine::{CaseRow, Engine, LANES, NARROW_LANES, StabilityCache, Status, run_dir};
pub use spec::{Axis, CaseSpec, Param, RESERVED, Sweep, SweepMetric};

use hydrohil_config::ConfigError;
use rayon::prelude::*;
use results::{Layout, Manifest};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

/// Why a sweep could not be loaded, run or merged.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// The sweep file itself (syntax, keys, values).
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A key of the sweep file whose value the scenario or plant refuses.
    #[error("{}: {key}: {problem}", path.display())]
    At {
        /// The sweep file.
        path: PathBuf,
        /// The sweep file's key.
        key: String,
        /// What the scenario or plant says.
        problem: ConfigError,
    },
    /// An output file could not be written or read.
    #[error("{}: {message}", path.display())]
    Output {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// Shards that do not merge.
    #[error("sweep merge: {0}")]
    Merge(String),
    /// A malformed `--shard`.
    #[error("--shard {0}: must be I/N with 0 ≤ I < N, e.g. --shard 3/64")]
    Shard(String),
}

/// Cases per chunk handed to a worker thread: one batch's worth ([`LANES`]), so that no
/// lane of a chunk's batch idles while the chunk has cases left.
pub const CHUNK: usize = engine::LANES;

/// `I/N` of `--shard`.
pub fn parse_shard(s: &str) -> Result<[u64; 2], SweepError> {
    let bad = || SweepError::Shard(s.to_string());
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let (i, n) = (
        i.trim().parse::<u64>().map_err(|_| bad())?,
        n.trim().parse::<u64>().map_err(|_| bad())?,
    );
    if n == 0 || i >= n {
        return Err(bad());
    }
    Ok([i, n])
}

/// What a sweep run produced.
pub struct Outcome {
    /// The rows, in case order.
    pub rows: Vec<CaseRow>,
    /// Whether every case of the shard ran.
    pub complete: bool,
    /// Plant steps simulated.
    pub steps: u64,
    /// Stability estimates computed.
    pub estimates: u64,
}

/// How to run a sweep.
pub struct Options<'a> {
    /// Worker threads (0: one per core).
    pub jobs: usize,
    /// `[I, N]`: run the cases with `index % N == I`.
    pub shard: [u64; 2],
    /// Write each case's `run.csv` under `DIR/runs/` of this folder.
    pub keep_runs: Option<&'a Path>,
    /// Stop starting cases when set (Ctrl-C/SIGTERM).
    pub stop: &'a AtomicBool,
    /// Called after each case.
    pub progress: &'a (dyn Fn() + Sync),
}

impl<'a> Options<'a> {
    /// All cases on `jobs` threads (0: one per core), no runs kept, no progress report;
    /// `stop` stops starting cases when set.
    pub fn new(jobs: usize, stop: &'a AtomicBool) -> Self {
        fn no_progress() {}
        Options {
            jobs,
            shard: [0, 1],
            keep_runs: None,
            stop,
            progress: &no_progress,
        }
    }
}

/// The indices of shard `[i, n]` of a sweep of `cases` cases.
pub fn shard_indices(cases: u64, [i, n]: [u64; 2]) -> Vec<u64> {
    (i..cases).step_by(n as usize).collect()
}

/// Runs the cases of `opt.shard` on `opt.jobs` threads; rows in case order whatever the
/// scheduling.
pub fn run_sweep(sweep: &Sweep, opt: &Options) -> Result<Outcome, SweepError> {
    let engine = Engine::new(sweep, opt.keep_runs)?;
    let indices = shard_indices(sweep.n_cases(), opt.shard);
    let rows = run_on(&engine, &indices, opt.jobs, opt.stop, opt.progress);
    Ok(Outcome {
        complete: rows.len() == indices.len(),
        rows,
        steps: engine.steps(),
        estimates: engine.cache.computed(),
    })
}

/// Runs the cases `indices` with `engine` on `jobs` threads (0: one per core), in chunks
/// of [`CHUNK`] (smaller when there are too few cases to give every thread a chunk of
/// that size); returns their rows in the order of `indices` (fewer if `stop` was set).
pub fn run_on(
    engine: &Engine,
    indices: &[u64],
    jobs: usize,
    stop: &AtomicBool,
    progress: &(dyn Fn() + Sync),
) -> Vec<CaseRow> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .expect("a thread pool");
    let chunk = CHUNK
        .min(indices.len().div_ceil(pool.current_num_threads()))
        .max(1);
    let chunks: Vec<Vec<CaseRow>> = pool.install(|| {
        indices
            .par_chunks(chunk)
            .map(|c| {
                if stop.load(Ordering::Relaxed) {
                    Vec::new()
                } else {
                    engine.run_chunk(c, progress)
                }
            })
            .collect()
    });
    chunks.into_iter().flatten().collect()
}

/// The column layout of `sweep`.
pub fn layout(sweep: &Sweep) -> Layout {
    Layout {
        params: sweep.params.iter().map(|p| p.key.clone()).collect(),
        metrics: sweep.metrics.iter().map(|m| m.name.clone()).collect(),
    }
}

/// The manifest of a run of `sweep`'s shard `shard` that produced `rows`.
pub fn manifest(sweep: &Sweep, shard: [u64; 2], rows: usize, complete: bool) -> Manifest {
    Manifest {
        sweep: sweep.path.display().to_string(),
        fingerprint: results::fingerprint(&sweep.text),
        cases: sweep.n_cases(),
        shard,
        rows: rows as u64,
        complete,
        layout: layout(sweep),
    }
}

/// Writes `DIR/results.csv`, `DIR/results.parquet`, `DIR/shard.toml` and, with `plot`,
/// `DIR/plots/*.svg`; returns the files written.
pub fn write_outputs(
    dir: &Path,
    m: &Manifest,
    rows: &[CaseRow],
    plot: bool,
) -> Result<Vec<PathBuf>, SweepError> {
    std::fs::create_dir_all(dir).map_err(|e| SweepError::Output {
        path: dir.to_path_buf(),
        message: format!("cannot create the folder: {e}"),
    })?;
    let csv = dir.join("results.csv");
    results::write_csv(&csv, &m.layout, rows)?;
    let pq = dir.join("results.parquet");
    results::write_parquet(&pq, &m.layout, rows)?;
    results::write_manifest(dir, m)?;
    let mut files = vec![csv, pq, dir.join("shard.toml")];
    if plot {
        files.extend(plots::draw_plots(dir, &m.layout, rows)?);
    }
    Ok(files)
}

/// Merges the shard folders `dirs` into `out` (results, manifest `[0, 1]`, plots).
pub fn merge_dirs(dirs: &[PathBuf], out: &Path, plot: bool) -> Result<(Manifest, Vec<PathBuf>), SweepError> {
    let (mut m, rows) = results::merge(dirs)?;
    m.shard = [0, 1];
    m.rows = rows.len() as u64;
    let files = write_outputs(out, &m, &rows, plot)?;
    Ok((m, files))
}
