//! `hydrohil.sweep`: a sweep file's cases, locally on threads or chunk by chunk (Dask).

use crate::convert::{config_err, to_toml};
use hydrohil_sweep::{CaseRow, Engine, Options, Sweep, layout, run_on, run_sweep};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

/// One results row: `(index, values, metrics, status, message)`.
type PyRow = (u64, Vec<f64>, Vec<f64>, &'static str, String);

fn py_rows(rows: Vec<CaseRow>) -> Vec<PyRow> {
    rows.into_iter()
        .map(|r| (r.index, r.values, r.metrics, r.status.name(), r.message))
        .collect()
}

fn parse(path: &str, text: &str) -> PyResult<Sweep> {
    Sweep::parse(Path::new(path), text).map_err(config_err)
}

/// The sweep `spec` (a path of a sweep file, or a dict of its tables with paths relative
/// to the working directory), validated: `(path, text, header, cases)`, `path` absolute.
#[pyfunction]
pub fn sweep_info(spec: &Bound<'_, PyAny>) -> PyResult<(String, String, Vec<String>, u64)> {
    let (path, text) = if let Ok(d) = spec.cast::<PyDict>() {
        let toml::Value::Table(t) = to_toml(d.as_any(), "sweep")? else {
            unreachable!("a dict is a table")
        };
        let text = toml::to_string(&t).map_err(config_err)?;
        let cwd = std::env::current_dir().map_err(config_err)?;
        (cwd.join("<dict>"), text)
    } else {
        let p: PathBuf = spec.extract()?;
        let p = std::path::absolute(&p).unwrap_or(p);
        let text = hydrohil_config::read(&p).map_err(config_err)?;
        (p, text)
    };
    let path = path.display().to_string();
    let s = parse(&path, &text)?;
    Ok((path, text, layout(&s).header(), s.n_cases()))
}

/// Runs every case on one thread per core (0) or `jobs`, without the GIL; rows in case order.
#[pyfunction]
#[pyo3(signature = (path, text, jobs = 0))]
pub fn sweep_local(py: Python<'_>, path: &str, text: &str, jobs: usize) -> PyResult<Vec<PyRow>> {
    let s = parse(path, text)?;
    let stop = AtomicBool::new(false);
    let out = py
        .detach(|| run_sweep(&s, &Options::new(jobs, &stop)))
        .map_err(config_err)?;
    Ok(py_rows(out.rows))
}

/// Runs the cases `indices` (a chunk, as a Dask task does), without the GIL; rows in the
/// order of `indices`.
#[pyfunction]
#[pyo3(signature = (path, text, indices, jobs = 1))]
pub fn sweep_chunk(
    py: Python<'_>,
    path: &str,
    text: &str,
    indices: Vec<u64>,
    jobs: usize,
) -> PyResult<Vec<PyRow>> {
    let s = parse(path, text)?;
    let n = s.n_cases();
    if let Some(i) = indices.iter().find(|&&i| i >= n) {
        return Err(pyo3::exceptions::PyIndexError::new_err(format!(
            "case {i}: the sweep has {n} cases"
        )));
    }
    let engine = Engine::new(&s, None).map_err(config_err)?;
    let stop = AtomicBool::new(false);
    let rows = py.detach(|| run_on(&engine, &indices, jobs, &stop, &|| {}));
    Ok(py_rows(rows))
}
