//! `hydrohil._native`: the Rust side of the Python package (python/hydrohil). A thin layer
//! over the crates: the model ([`plant`]), offline runs ([`run`]), sweeps ([`sweep`]) and
//! the valve fit ([`valve`]); no physics here. Python-facing conversions are in [`convert`].

mod convert;
mod plant;
mod run;
mod sweep;
mod valve;

use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

create_exception!(
    hydrohil,
    ConfigError,
    PyValueError,
    "A plant, scenario, sweep or valve-input file, a `set` override or a fault was refused: \
     the message names the file, the key, the value and what is allowed (the same text \
     as the `hydrohil` command line prints)."
);
create_exception!(
    hydrohil,
    SimulationError,
    PyRuntimeError,
    "The simulation diverged (a non-finite state): reduce the step."
);
create_exception!(
    hydrohil,
    FitError,
    PyValueError,
    "The valve fit was refused or failed: bad figures or points (the message says which)."
);

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("ConfigError", py.get_type::<ConfigError>())?;
    m.add("SimulationError", py.get_type::<SimulationError>())?;
    m.add("FitError", py.get_type::<FitError>())?;
    m.add("COLUMNS", hydrohil_sim::COLUMNS.to_vec())?;
    m.add("STATE_NAMES", hydrohil_model::STATE_NAMES.to_vec())?;
    m.add("SWEEP_CHUNK", hydrohil_sweep::CHUNK)?;
    m.add_class::<plant::Plant>()?;
    m.add_function(wrap_pyfunction!(run::run_rows, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_info, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_local, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_chunk, m)?)?;
    m.add_function(wrap_pyfunction!(valve::valve_fit, m)?)?;
    Ok(())
}
