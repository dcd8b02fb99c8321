//! `hydrohil.run`: an offline experiment, the same library calls as `hydrohil run`.

use crate::SimulationError;
use crate::convert::{config_err, faults_override, matrix, overrides};
use hydrohil_sim::{Drive, N_COLUMNS, Run, RunError, ValveTable};
use numpy::{IntoPyArray, PyArray2, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyString;
use std::path::PathBuf;
use std::sync::OnceLock;

/// The valve table of `valve_input`: a path of a `t,u1,u2,u3` CSV, or an `(n, 4)` array.
fn valve_table(py: Python<'_>, v: &Bound<'_, PyAny>) -> PyResult<ValveTable> {
    if v.is_instance_of::<PyString>() || v.hasattr("__fspath__")? {
        let p: PathBuf = v.extract()?;
        return ValveTable::from_csv_path(&p).map_err(config_err);
    }
    let (_, data) = matrix(py, v, 4, "valve_input (columns t, u1, u2, u3)")?;
    let rows = data.chunks_exact(4).map(|r| (r[0], [r[1], r[2], r[3]])).collect();
    ValveTable::new(rows).map_err(|e| crate::ConfigError::new_err(format!("valve_input: {e}")))
}

/// Runs `scenario` as `hydrohil run` does; returns the `run.csv` rows as an `(n, 28)`
/// float64 array and the fault events `(t, label, "on"|"off")`.
#[pyfunction]
#[pyo3(signature = (scenario, set = None, valve_input = None, faults = None, force = false))]
pub fn run_rows<'py>(
    py: Python<'py>,
    scenario: PathBuf,
    set: Option<&Bound<'py, PyAny>>,
    valve_input: Option<&Bound<'py, PyAny>>,
    faults: Option<&Bound<'py, PyAny>>,
    force: bool,
) -> PyResult<(Bound<'py, PyArray2<f64>>, Vec<(f64, String, &'static str)>)> {
    let mut ov = overrides(set)?;
    if let Some(f) = faults.filter(|f| !f.is_none()) {
        ov.push(faults_override(f)?);
    }
    let exp = hydrohil_config::load_experiment(&scenario, &ov, force).map_err(config_err)?;
    let drive = match valve_input.filter(|v| !v.is_none()) {
        Some(v) => Drive::Table(valve_table(py, v)?),
        None => Drive::Controllers,
    };
    let mut run =
        Run::new(&exp, drive).map_err(|e| config_err(format!("{}: {e}", exp.plant_path.display())))?;
    // Ctrl-C: checked every 4096 steps (with the GIL taken for a moment), the run stops
    // after the current step and KeyboardInterrupt is raised.
    let interrupt: OnceLock<PyErr> = OnceLock::new();
    let (rows, result) = py.detach(|| {
        let mut rows: Vec<f64> = Vec::with_capacity(
            (run.total_steps() / exp.scenario.output.decimation as u64 + 1) as usize * N_COLUMNS,
        );
        let r = run.run(
            |row| rows.extend_from_slice(row),
            |_| {},
            || {
                Python::attach(|py| match py.check_signals() {
                    Ok(()) => false,
                    Err(e) => {
                        let _ = interrupt.set(e);
                        true
                    }
                })
            },
        );
        (rows, r)
    });
    if let Some(e) = interrupt.into_inner() {
        return Err(e);
    }
    match result {
        Ok(()) => {}
        Err(e @ RunError::Diverged(_)) => return Err(SimulationError::new_err(e.to_string())),
        Err(e) => return Err(PyValueError::new_err(e.to_string())),
    }
    let n = rows.len() / N_COLUMNS;
    let table = rows.into_pyarray(py).reshape([n, N_COLUMNS])?;
    let events = run
        .fault_events()
        .iter()
        .map(|e| (e.t, e.label.to_string(), e.state()))
        .collect();
    Ok((table, events))
}
