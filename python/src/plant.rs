//! `hydrohil.Plant`: the model stepped from Python.

use crate::SimulationError;
use crate::convert::{COLUMNS_DTYPE, STATE_DTYPE, config_err, matrix, overrides, records};
use hydrohil_config::{ConfigError, Target};
use hydrohil_model::{Inputs, N_STATES, STATE_NAMES};
use hydrohil_sim::{COLUMNS, N_COLUMNS, make_row};
use pyo3::prelude::*;
use std::path::PathBuf;

/// The plant of a plant file, stepped with RK4 at a fixed step (the model of MODEL.md,
/// the same code as `hydrohil run` and the real-time target).
///
/// ``Plant(plant="plants/scara.toml", step=5e-4, set=None)``: ``set`` overrides keys of
/// the plant file, as ``hydrohil run --set`` does (a dict ``{"arm.m2": 40}`` or a list of
/// ``"key=value"`` strings). The step's stability is not checked here (see
/// ``hydrohil check``). Outputs and states are NumPy records with the names of
/// ``run.csv`` (``hydrohil.COLUMNS``) and ``hydrohil.STATE_NAMES``.
#[pyclass(module = "hydrohil", name = "Plant")]
pub struct Plant {
    plant: hydrohil_model::Plant,
    path: PathBuf,
}

/// Raises if `tau_ext` is not two numbers.
fn loads(u: [f64; 3], tau_ext: (f64, f64), f_ext: f64) -> Inputs {
    Inputs {
        u,
        tau_ext: [tau_ext.0, tau_ext.1],
        f_ext,
    }
}

/// A `run.csv` row from the plant's outputs (no reference: NaN), `u` as applied.
fn row(p: &hydrohil_model::Plant) -> [f64; N_COLUMNS] {
    let o = p.outputs();
    make_row(p.time(), [f64::NAN; 3], o.u, o)
}

#[pymethods]
impl Plant {
    #[new]
    #[pyo3(signature = (plant = PathBuf::from("plants/scara.toml"), step = 5e-4, set = None))]
    fn new(plant: PathBuf, step: f64, set: Option<&Bound<'_, PyAny>>) -> PyResult<Plant> {
        let ov = overrides(set)?;
        if let Some(o) = ov.iter().find(|o| o.target == Target::Scenario) {
            return Err(config_err(ConfigError::Override {
                text: o.text.clone(),
                message: format!(
                    "`{}` is a scenario key; a Plant takes plant-file keys only (give the step as step=)",
                    o.path.join(".")
                ),
            }));
        }
        let params = hydrohil_config::load_plant(&plant, &ov).map_err(config_err)?;
        let p = hydrohil_model::Plant::new(&params, step)
            .map_err(|e| config_err(format!("{}: {e}", plant.display())))?;
        Ok(Plant {
            plant: p,
            path: plant,
        })
    }

    /// One RK4 step of ``step`` seconds with valve commands ``u1, u2, u3`` (in [-1, 1],
    /// clamped), external torques ``tau_ext = (τ1, τ2)`` [N m] and cylinder force
    /// ``f_ext`` [N]. Returns the outputs after the step as a NumPy record with the
    /// ``run.csv`` columns (``*_ref`` are NaN; ``u*`` the commands applied).
    #[pyo3(signature = (u1, u2, u3, tau_ext = (0.0, 0.0), f_ext = 0.0))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        u1: f64,
        u2: f64,
        u3: f64,
        tau_ext: (f64, f64),
        f_ext: f64,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.plant
            .step(&loads([u1, u2, u3], tau_ext, f_ext))
            .map_err(|e| SimulationError::new_err(e.to_string()))?;
        records(py, row(&self.plant).to_vec(), &COLUMNS, &COLUMNS_DTYPE)?.get_item(0)
    }

    /// Steps once per row of ``u`` (an ``(n, 3)`` array of valve commands), with constant
    /// ``tau_ext`` and ``f_ext``, without the GIL. Returns a structured NumPy array of ``n``
    /// rows with the ``run.csv`` columns: row ``k`` is the outputs after step ``k`` —
    /// exactly what ``n`` calls of :meth:`step` return.
    #[pyo3(signature = (u, tau_ext = (0.0, 0.0), f_ext = 0.0))]
    fn simulate<'py>(
        &mut self,
        py: Python<'py>,
        u: &Bound<'py, PyAny>,
        tau_ext: (f64, f64),
        f_ext: f64,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (n, u) = matrix(py, u, 3, "u")?;
        let plant = &mut self.plant;
        let out = py.detach(move || {
            let mut out = vec![0.0; n * N_COLUMNS];
            for (k, (uk, rk)) in u.chunks_exact(3).zip(out.chunks_exact_mut(N_COLUMNS)).enumerate() {
                let inputs = loads([uk[0], uk[1], uk[2]], tau_ext, f_ext);
                if let Err(e) = plant.step(&inputs) {
                    return Err(format!("{e} (at row {k} of u)"));
                }
                rk.copy_from_slice(&row(plant));
            }
            Ok(out)
        });
        let out = out.map_err(SimulationError::new_err)?;
        records(py, out, &COLUMNS, &COLUMNS_DTYPE)
    }

    /// Back to the initial state of the plant file, at t = 0.
    fn reset(&mut self) {
        self.plant.reset();
    }

    /// The continuous state as a NumPy record with the fields ``hydrohil.STATE_NAMES``
    /// (θ1, ω1, p1a, p1b, θ2, …, xp, vp, p3a, p3b, xs1, vs1, …; SI units).
    #[getter]
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let x: [f64; N_STATES] = *self.plant.state();
        records(py, x.to_vec(), &STATE_NAMES, &STATE_DTYPE)?.get_item(0)
    }

    /// The outputs now (after the last step, or at the initial state) as a NumPy record
    /// with the ``run.csv`` columns.
    #[getter]
    fn outputs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        records(py, row(&self.plant).to_vec(), &COLUMNS, &COLUMNS_DTYPE)?.get_item(0)
    }

    /// Simulation time [s]: steps done × step.
    #[getter]
    fn time(&self) -> f64 {
        self.plant.time()
    }

    /// The RK4 step [s].
    #[getter]
    fn step_size(&self) -> f64 {
        self.plant.step_size()
    }

    /// The pseudo-sections k1..k5 in use (given or fitted from the data sheet), a dict.
    #[getter]
    fn pseudo_sections(&self) -> std::collections::BTreeMap<&'static str, f64> {
        let k = self.plant.pseudo_sections();
        [
            ("k1", k.k1),
            ("k2", k.k2),
            ("k3", k.k3),
            ("k4", k.k4),
            ("k5", k.k5),
        ]
        .into_iter()
        .collect()
    }

    fn __repr__(&self) -> String {
        format!(
            "Plant({:?}, step={}, t={})",
            self.path.display().to_string(),
            self.plant.step_size(),
            self.plant.time()
        )
    }
}
