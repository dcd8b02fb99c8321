//! `hydrohil.valve.fit`: `hydrohil valve fit` as a function.

use crate::FitError;
use crate::convert::chain;
use hydrohil_valve_id::{DataSheetText, FitInputs, fit_valve};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use std::path::PathBuf;

/// A figure as the command line's text: a str as is, a number in its exact decimal form.
fn text(v: Option<&Bound<'_, PyAny>>) -> PyResult<Option<String>> {
    match v {
        None => Ok(None),
        Some(v) if v.is_none() => Ok(None),
        Some(v) if v.is_instance_of::<PyString>() => Ok(Some(v.extract()?)),
        Some(v) => Ok(Some(format!("{}", v.extract::<f64>()?))),
    }
}

/// Fits k1..k5; returns a dict (see `hydrohil.valve.fit`).
#[pyfunction]
#[pyo3(signature = (
    nominal_flow = None, leakage = None, pressure_gain = None, closed_slope = None,
    closed_ratio = None, points = None, supply = "140bar", transition_pressure = "0.1bar"
))]
pub fn valve_fit<'py>(
    py: Python<'py>,
    nominal_flow: Option<&Bound<'py, PyAny>>,
    leakage: Option<&Bound<'py, PyAny>>,
    pressure_gain: Option<&Bound<'py, PyAny>>,
    closed_slope: Option<&Bound<'py, PyAny>>,
    closed_ratio: Option<&Bound<'py, PyAny>>,
    points: Option<PathBuf>,
    supply: &str,
    transition_pressure: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let inputs = FitInputs {
        datasheet: DataSheetText {
            nominal_flow: text(nominal_flow)?,
            leakage: text(leakage)?,
            pressure_gain: text(pressure_gain)?,
            closed_slope: text(closed_slope)?,
            closed_ratio: text(closed_ratio)?,
        },
        points,
        supply: supply.to_string(),
        transition_pressure: transition_pressure.to_string(),
    };
    let f = py
        .detach(|| fit_valve(&inputs))
        .map_err(|e| FitError::new_err(chain(&e)))?;
    let d = PyDict::new(py);
    let k = f.sections;
    for (name, v) in [
        ("k1", k.k1),
        ("k2", k.k2),
        ("k3", k.k3),
        ("k4", k.k4),
        ("k5", k.k5),
    ] {
        d.set_item(name, v)?;
    }
    d.set_item("n_points", f.n_points)?;
    if let Some(p) = &f.points {
        d.set_item("rms_relative", p.rms_relative)?;
        d.set_item("max_relative", p.max_relative)?;
        d.set_item("r_squared", p.r_squared)?;
    }
    d.set_item("report", f.report)?;
    d.set_item("toml", f.toml)?;
    Ok(d)
}
