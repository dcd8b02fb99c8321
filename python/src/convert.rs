//! Python values in (overrides, tables, arrays) and errors out, the same text as the CLI.

use crate::ConfigError;
use hydrohil_config::{Override, Target};
use numpy::{IntoPyArray, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

/// A configuration error as `hydrohil.ConfigError`, with the CLI's message.
pub fn config_err(e: impl std::fmt::Display) -> PyErr {
    ConfigError::new_err(e.to_string())
}

/// An `anyhow` error's message as the CLI prints it (without `error: `): the message, then
/// one `caused by:` line per cause whose text is not already shown.
pub fn chain(e: &anyhow::Error) -> String {
    let mut shown = e.to_string();
    let mut out = shown.clone();
    for cause in e.chain().skip(1) {
        let c = cause.to_string();
        if !shown.contains(&c) {
            out.push_str(&format!("\n  caused by: {c}"));
            shown.push('\n');
            shown.push_str(&c);
        }
    }
    out
}

/// A Python value as a TOML value: bool, int, float, str, list/tuple, dict with str keys.
pub fn to_toml(v: &Bound<'_, PyAny>, what: &str) -> PyResult<toml::Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(v.extract()?));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let mut a = Vec::new();
        for x in v.try_iter()? {
            a.push(to_toml(&x?, what)?);
        }
        return Ok(toml::Value::Array(a));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, x) in d.iter() {
            let k: String = k
                .extract()
                .map_err(|_| PyValueError::new_err(format!("{what}: table keys must be str, got {k:?}")))?;
            let x = to_toml(&x, &format!("{what}.{k}"))?;
            t.insert(k, x);
        }
        return Ok(toml::Value::Table(t));
    }
    // NumPy scalars and other numbers: as float if they convert
    if let Ok(x) = v.extract::<f64>() {
        return Ok(toml::Value::Float(x));
    }
    Err(PyValueError::new_err(format!(
        "{what}: {} cannot be a configuration value (give bool, int, float, str, list or dict)",
        v.get_type().name()?
    )))
}

/// `set=`: a dict `{"solver.step": 1e-4}` or a list of `"key=value"` strings, as
/// `--set key=value` overrides. A str value reads as on the command line (`"1e-4"` is a
/// number); other values keep their Python type.
pub fn overrides(set: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<Override>> {
    let Some(set) = set else { return Ok(Vec::new()) };
    if set.is_none() {
        return Ok(Vec::new());
    }
    let mut out = Vec::new();
    if let Ok(d) = set.cast::<PyDict>() {
        for (k, v) in d.iter() {
            let k: String = k
                .extract()
                .map_err(|_| PyValueError::new_err("set: keys must be str, e.g. {\"solver.step\": 1e-4}"))?;
            let text = if v.is_instance_of::<PyString>() {
                format!("{k}={}", v.extract::<String>()?)
            } else {
                format!("{k}={}", to_toml(&v, &format!("set[{k:?}]"))?)
            };
            out.push(Override::parse(&text).map_err(config_err)?);
        }
        return Ok(out);
    }
    if set.is_instance_of::<PyString>() {
        return Err(PyValueError::new_err(
            "set: give a dict {\"key\": value} or a list of \"key=value\" strings, not one str",
        ));
    }
    for item in set.try_iter().map_err(|_| {
        PyValueError::new_err("set: give a dict {\"key\": value} or a list of \"key=value\" strings")
    })? {
        let text: String = item?
            .extract()
            .map_err(|_| PyValueError::new_err("set: list items must be \"key=value\" strings"))?;
        out.push(Override::parse(&text).map_err(config_err)?);
    }
    Ok(out)
}

/// `faults=`: a list of dicts, each a `[[faults]]` table, as the override
/// `faults=[{...}, ...]` (replacing the scenario's faults; validated with the scenario).
pub fn faults_override(faults: &Bound<'_, PyAny>) -> PyResult<Override> {
    let value = to_toml(faults, "faults")?;
    let ok = match &value {
        toml::Value::Array(a) => a.iter().all(|x| x.is_table()),
        _ => false,
    };
    if !ok {
        return Err(PyValueError::new_err(
            "faults: give a list of dicts, each a [[faults]] table, e.g. \
             [{\"type\": \"sensor_stuck\", \"signal\": \"theta1\", \"start\": 1.0, \"value\": 0.5}]",
        ));
    }
    Ok(Override {
        text: format!("faults={value}"),
        target: Target::Scenario,
        path: vec!["faults".into()],
        value,
    })
}

/// `u` as a C-contiguous `(n, cols)` float64 array copied into a vector (row-major).
pub fn matrix(py: Python<'_>, u: &Bound<'_, PyAny>, cols: usize, what: &str) -> PyResult<(usize, Vec<f64>)> {
    static ASARRAY: PyOnceLock<Py<PyAny>> = PyOnceLock::new();
    let asarray = ASARRAY.import(py, "numpy", "ascontiguousarray")?;
    let kwargs = PyDict::new(py);
    kwargs.set_item("dtype", "float64")?;
    let a = asarray
        .call((u,), Some(&kwargs))
        .map_err(|e| PyValueError::new_err(format!("{what}: not an array of numbers: {e}")))?;
    let a = a.cast_into::<PyArrayDyn<f64>>()?;
    let shape = a.shape().to_vec();
    if shape.len() != 2 || shape[1] != cols {
        return Err(PyValueError::new_err(format!(
            "{what}: must have shape (n, {cols}); got {shape:?}"
        )));
    }
    Ok((
        shape[0],
        a.to_vec().map_err(|e| PyValueError::new_err(e.to_string()))?,
    ))
}

/// The structured dtype of `run.csv`'s columns, float64 each.
pub static COLUMNS_DTYPE: PyOnceLock<Py<PyAny>> = PyOnceLock::new();
/// The structured dtype of the state's names, float64 each.
pub static STATE_DTYPE: PyOnceLock<Py<PyAny>> = PyOnceLock::new();

/// Row-major `data` of `names.len()` columns as a NumPy structured array with float64
/// fields `names` (a zero-copy view of the `(n, cols)` array); `cache` keeps the dtype.
pub fn records<'py>(
    py: Python<'py>,
    data: Vec<f64>,
    names: &[&str],
    cache: &'static PyOnceLock<Py<PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let cols = names.len();
    let rows = data.len() / cols;
    let dtype = cache.get_or_try_init(py, || -> PyResult<Py<PyAny>> {
        let fields: Vec<(&str, &str)> = names.iter().map(|n| (*n, "<f8")).collect();
        Ok(py.import("numpy")?.getattr("dtype")?.call1((fields,))?.unbind())
    })?;
    let a = data.into_pyarray(py).reshape([rows, cols])?;
    a.call_method1("view", (dtype.bind(py),))?
        .call_method1("reshape", (rows,))
}
