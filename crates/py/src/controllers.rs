//! `forcectl.controllers`: every control law, stepped by the caller's own
//! loop (`forcectl::experiment::stepper`). A law is built from the same
//! `[robot]` and `[controller]` keys as in an experiment, validated the same
//! way, with the same messages.

use std::path::PathBuf;

use numpy::{AllowTypeChange, PyArray1, PyArrayLike1};
use pyo3::exceptions::{PyKeyError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use forcectl::experiment::registry::LawSpec;
use forcectl::experiment::stepper::{self, StepCommand, StepInput, Stepper};
use forcectl::{load_file, load_str};

use crate::{json_to_py, overrides, to_err, toml_key, toml_literal};

/// A control law of kind `kind`, stepped by the caller.
///
/// Controller(kind, robot=None, period=0.001, experiment=None, overrides=None, **params)
///
/// Either `experiment` (an experiment file: its `[robot]` and `[controller]`,
/// with `overrides` as `--set` gives them, and `params` as further
/// `controller.*` overrides), or `robot` (the `[robot]` table as a dict) and
/// `params` (the `[controller]` keys but `kind`: `force_axis`,
/// `surface_estimate`, `impedance={...}`, ...) with the control `period` (s);
/// a planar arm also needs `start=[x, y]`, a reachable tool position.
#[pyclass(module = "forcectl.controllers", name = "Controller", subclass)]
pub struct Controller {
    // a Mutex only to be Sync as pyo3 asks: Python's borrow rules already
    // keep one update at a time
    inner: std::sync::Mutex<Box<dyn Stepper>>,
    kind: String,
}

impl Controller {
    fn law(&self) -> std::sync::MutexGuard<'_, Box<dyn Stepper>> {
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }
}

fn table(out: &mut String, d: &Bound<'_, PyDict>) -> PyResult<()> {
    for (k, v) in d.iter() {
        let k: String = k
            .extract()
            .map_err(|_| PyValueError::new_err("table keys must be strings"))?;
        out.push_str(&format!("{} = {}\n", toml_key(&k), toml_literal(&v)?));
    }
    Ok(())
}

fn floats(d: &Bound<'_, PyDict>, name: &str, default: Option<Vec<f64>>) -> PyResult<Vec<f64>> {
    match d.get_item(name)? {
        Some(v) => {
            let a: PyArrayLike1<'_, f64, AllowTypeChange> = v.extract().map_err(|_| {
                PyValueError::new_err(format!("{name} must be a sequence of numbers"))
            })?;
            Ok(a.as_array().iter().copied().collect())
        }
        None => default.ok_or_else(|| PyKeyError::new_err(format!("{name} is required"))),
    }
}

fn three(d: &Bound<'_, PyDict>, name: &str) -> PyResult<[f64; 3]> {
    let v = floats(d, name, Some(vec![0.0; 3]))?;
    v.try_into().map_err(|v: Vec<f64>| {
        PyValueError::new_err(format!(
            "{name} must have 3 values (sensor frame), got {}",
            v.len()
        ))
    })
}

#[pymethods]
impl Controller {
    #[new]
    #[pyo3(signature = (kind, robot=None, period=0.001, experiment=None, overrides=None, start=None, **params))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        kind: &str,
        robot: Option<&Bound<'_, PyDict>>,
        period: f64,
        experiment: Option<PathBuf>,
        overrides: Option<&Bound<'_, PyDict>>,
        start: Option<Vec<f64>>,
        params: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        if !LawSpec::NAMES.contains(&kind) {
            return Err(PyValueError::new_err(format!(
                "unknown controller kind {kind:?}: expected one of {}",
                LawSpec::NAMES.join(", ")
            )));
        }
        let loaded = match experiment {
            Some(path) => {
                if robot.is_some() {
                    return Err(PyValueError::new_err(
                        "give either experiment= (its [robot] is used) or robot=, not both",
                    ));
                }
                let mut ov = self::overrides(overrides)?;
                if let Some(p) = params {
                    for (k, v) in p.iter() {
                        let k: String = k.extract()?;
                        ov.push((format!("controller.{k}"), toml_literal(&v)?));
                    }
                }
                let loaded = load_file(&path, &ov).map_err(|e| to_err(e.into()))?;
                let found = loaded.experiment.controller.law.name();
                if found != kind {
                    return Err(PyValueError::new_err(format!(
                        "{}: its controller is kind = {found:?}, not {kind:?}",
                        path.display()
                    )));
                }
                loaded
            }
            None => {
                let robot = robot.ok_or_else(|| {
                    PyValueError::new_err(
                        "robot= (the [robot] table as a dict, e.g. {\"preset\": \"puma560_links_2_3\"}) or experiment= is required",
                    )
                })?;
                if !(period.is_finite() && period > 0.0) {
                    return Err(PyValueError::new_err(format!(
                        "period must be a positive number of seconds, got {period}"
                    )));
                }
                let mut text = format!(
                    "[run]\nduration = {}\ncontrol_period = {period:?}\n\n[robot]\n",
                    period.max(1.0)
                );
                table(&mut text, robot)?;
                let from = match &start {
                    Some(p) => format!(", from = {p:?}"),
                    None => String::new(),
                };
                text.push_str(&format!(
                    "\n[reference]\nforce = {{ kind = \"constant\", value = 0.0 }}\nposition = {{ kind = \"constant\"{from} }}\n\n[controller]\n"
                ));
                text.push_str(&format!(
                    "kind = {}\n",
                    serde_json::to_string(kind).unwrap_or_default()
                ));
                if let Some(p) = params {
                    table(&mut text, p)?;
                }
                let ov = self::overrides(overrides)?;
                load_str(&text, None, &ov).map_err(|e| to_err(e.into()))?
            }
        };
        let inner = stepper::build(&loaded).map_err(|e| {
            let planar = e.to_string().contains("reference.position.from");
            if planar && start.is_none() && robot.is_some() {
                PyValueError::new_err(
                    "a planar arm needs start=[x, y]: a reachable tool position, m (where its joint positions are found; the law does not use it)",
                )
            } else {
                to_err(e.into())
            }
        })?;
        Ok(Self {
            inner: std::sync::Mutex::new(inner),
            kind: kind.to_string(),
        })
    }

    /// update(measurement, reference) -> dict
    ///
    /// One control period. `measurement`: `q`, `qd` (one value per joint),
    /// `force`, `torque` (the F/T sensor's, sensor frame; default 0),
    /// `time` (s, default 0). `reference`: `force` (the desired force along
    /// the force axis, N), `position` (the desired tool position, base
    /// frame, m: [x, y] on a planar arm), `velocity` (m/s, default 0).
    /// Returns `{"torque": array}` or `{"position": array}` (joint set-points).
    fn update<'py>(
        &mut self,
        py: Python<'py>,
        measurement: &Bound<'py, PyDict>,
        reference: &Bound<'py, PyDict>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let time = match measurement.get_item("time")? {
            Some(t) => t.extract::<f64>()?,
            None => 0.0,
        };
        let f_d = match reference.get_item("force")? {
            Some(f) => f.extract::<f64>()?,
            None => return Err(PyKeyError::new_err("reference: force is required (N)")),
        };
        let input = StepInput {
            time,
            q: floats(measurement, "q", None)?,
            qd: floats(measurement, "qd", None)?,
            force: three(measurement, "force")?,
            torque: three(measurement, "torque")?,
            f_d,
            x_d: floats(reference, "position", None)?,
            xd_d: floats(reference, "velocity", Some(Vec::new()))?,
        };
        let out = self.law().step(&input).map_err(PyValueError::new_err)?;
        let d = PyDict::new(py);
        match out {
            StepCommand::Torque(t) => d.set_item("torque", PyArray1::from_vec(py, t))?,
            StepCommand::Position(q) => d.set_item("position", PyArray1::from_vec(py, q))?,
        }
        Ok(d)
    }

    /// Back to before the first update (the state is made again from the
    /// next measurement).
    fn reset(&mut self) {
        self.law().reset();
    }

    /// The law's internals of the last update, by name (empty before the first).
    #[getter]
    fn internals(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        json_to_py(py, &serde_json::Value::Object(self.law().internals()))
    }

    /// The law's state as text (`None` before the first update): virtual
    /// positions, integrators, learned or adapted parameters, as Rust
    /// prints them. Read-only; `reset()` clears it.
    #[getter]
    fn state(&self) -> Option<String> {
        self.law().state()
    }

    /// Figures accumulated over the updates (the MPA's solver statistics).
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, v) in self.law().summary() {
            d.set_item(k, v)?;
        }
        Ok(d)
    }

    /// The tool's task coordinates at joint positions `q` (the law's model).
    fn task_position<'py>(
        &self,
        py: Python<'py>,
        q: PyArrayLike1<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q: Vec<f64> = q.as_array().iter().copied().collect();
        let x = self
            .law()
            .task_position(&q)
            .map_err(PyValueError::new_err)?;
        Ok(PyArray1::from_vec(py, x))
    }

    /// Joints.
    #[getter]
    fn dof(&self) -> usize {
        self.law().dof()
    }

    /// The control period, s.
    #[getter]
    fn period(&self) -> f64 {
        self.law().period()
    }

    /// `"torque"` or `"position"`: what `update` returns.
    #[getter]
    fn interface(&self) -> &'static str {
        match self.law().interface() {
            forcectl::experiment::controllers::Interface::Torque => "torque",
            forcectl::experiment::controllers::Interface::Position => "position",
        }
    }

    /// The law's kind (`"icft"`, `"mpa"`, ...).
    #[getter]
    fn kind(&self) -> &str {
        &self.kind
    }

    fn __repr__(&self) -> String {
        format!(
            "forcectl.controllers.Controller(kind={:?}, dof={}, period={})",
            self.kind,
            self.law().dof(),
            self.law().period()
        )
    }
}

/// The kinds, in the registry's order.
#[pyfunction]
fn controller_kinds(py: Python<'_>) -> PyResult<Bound<'_, PyList>> {
    PyList::new(py, LawSpec::NAMES)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Controller>()?;
    m.add_function(wrap_pyfunction!(controller_kinds, m)?)?;
    Ok(())
}
