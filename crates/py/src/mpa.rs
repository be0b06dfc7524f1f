//! `forcectl.mpa.ForceMpa`: the predictive force problem of
//! [BaptistaPredictive] (`forcectl::experiment::mpa_solver`), converted to and from Python.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use serde_json::Value;

use forcectl::experiment::mpa_solver::{ForceMpaSolver, Method, MpaParams, MpaState};

/// A Python value as JSON, floats exact (no printing and re-parsing).
pub(crate) fn py_to_json(v: &Bound<'_, PyAny>) -> PyResult<Value> {
    if v.is_none() {
        return Ok(Value::Null);
    }
    if v.is_instance_of::<PyBool>() {
        return Ok(Value::Bool(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(Value::from(v.extract::<i64>()?));
    }
    if v.is_instance_of::<PyFloat>() {
        let f: f64 = v.extract()?;
        return serde_json::Number::from_f64(f)
            .map(Value::Number)
            .ok_or_else(|| PyValueError::new_err(format!("{f} is not a finite number")));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(Value::String(v.extract()?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut m = serde_json::Map::new();
        for (k, x) in d.iter() {
            m.insert(k.extract::<String>()?, py_to_json(&x)?);
        }
        return Ok(Value::Object(m));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items: PyResult<Vec<Value>> = v.try_iter()?.map(|x| py_to_json(&x?)).collect();
        return Ok(Value::Array(items?));
    }
    // numpy arrays and scalars
    if let Ok(list) = v.call_method0("tolist") {
        return py_to_json(&list);
    }
    Err(PyValueError::new_err(format!(
        "cannot use {} here",
        v.repr()?
    )))
}

fn state_of(state: &Bound<'_, PyDict>) -> PyResult<MpaState> {
    let json = py_to_json(state.as_any())?;
    serde_json::from_value(json).map_err(|e| PyValueError::new_err(format!("state: {e}")))
}

/// ForceMpa(**params): the predictive force problem of Baptista, Sousa and Sá da Costa (eq. 20).
///
/// Keywords (defaults are the paper's): horizon (H_p, 2), control_horizon
/// (H_c, 2), alternatives (the increments Δx_v to choose from, already
/// scaled, m; [-0.05, 0, 0.05]), m_d (2.5 kg), k_d (250 N/m), b_d (critical),
/// k_e (1000 N/m), rho_e (45 N·s/m²), x_e (0.5 m), period (0.001 s),
/// substeps (1), model_contact ("bilateral" | "unilateral"), xv_bounds
/// ([0.4, 0.7] m), rate_max (None), node_budget (0 = none), bound
/// ("interval" | "zero").
///
/// solve(state, method="bnb"|"exhaustive") -> {"sequence", "cost", "nodes",
/// "leaves", "pruned", "status"}; cost(state, sequence) -> float. state: a
/// dict with "x", "xdot" (measured position and velocity along the
/// constrained direction, m, m/s), "xv_prev" (the last virtual position, m),
/// "f_ref" (the corrected reference f_dc over the horizon, H_p values, N) and
/// optionally "warm_start" (H_c increments).
#[pyclass(module = "forcectl.mpa", name = "ForceMpa")]
pub struct PyForceMpa {
    solver: ForceMpaSolver,
}

#[pymethods]
impl PyForceMpa {
    #[new]
    #[pyo3(signature = (**params))]
    fn new(params: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let p: MpaParams = match params {
            Some(d) => serde_json::from_value(py_to_json(d.as_any())?)
                .map_err(|e| PyValueError::new_err(e.to_string()))?,
            None => MpaParams::default(),
        };
        let solver = ForceMpaSolver::new(p).map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(Self { solver })
    }

    /// The parameters in use, as a dict.
    #[getter]
    fn params(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let v = serde_json::to_value(self.solver.params())
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        crate::json_to_py(py, &v)
    }

    /// solve(state, method="bnb") -> dict
    #[pyo3(signature = (state, method = "bnb"))]
    fn solve(
        &mut self,
        py: Python<'_>,
        state: &Bound<'_, PyDict>,
        method: &str,
    ) -> PyResult<Py<PyAny>> {
        let m = match method {
            "bnb" => Method::Bnb,
            "exhaustive" => Method::Exhaustive,
            other => {
                return Err(PyValueError::new_err(format!(
                    "method must be \"bnb\" or \"exhaustive\", got {other:?}"
                )))
            }
        };
        let s = state_of(state)?;
        let sol = self
            .solver
            .solve(&s, m)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let d = PyDict::new(py);
        d.set_item("sequence", sol.sequence)?;
        d.set_item("cost", sol.cost)?;
        d.set_item("nodes", sol.nodes)?;
        d.set_item("leaves", sol.leaves)?;
        d.set_item("pruned", sol.pruned)?;
        d.set_item("status", sol.status)?;
        Ok(d.into_any().unbind())
    }

    /// cost(state, sequence) -> float: eq. (20) for H_c increments.
    fn cost(&self, state: &Bound<'_, PyDict>, sequence: Vec<f64>) -> PyResult<f64> {
        let s = state_of(state)?;
        self.solver
            .cost(&s, &sequence)
            .map_err(|e| PyValueError::new_err(e.to_string()))
    }

    fn __repr__(&self) -> String {
        let p = self.solver.params();
        format!(
            "forcectl.mpa.ForceMpa(horizon={}, control_horizon={}, alternatives={:?})",
            p.horizon, p.control_horizon, p.alternatives
        )
    }
}

/// Registers `ForceMpa`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyForceMpa>()
}
