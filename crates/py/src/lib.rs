//! Python bindings: `import forcectl`. Thin: convert, call Rust, convert back.
//! The Python package (python/forcectl) re-exports these under their public
//! names (INTERFACE.md, "Python").

mod fuzzy;

use std::path::PathBuf;

use numpy::PyArray1;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use serde_json::Value;

use forcectl::experiment::{self as runner, RunOptions};
use forcectl::{load_file, load_str, Loaded};

mod mpa;

mod controllers;
mod dynamics;

mod sweep;

/// The outcome of a run: `.metrics` (dict), `.series` (dict of numpy arrays),
/// `.log` (the MCAP path or None).
#[pyclass(module = "forcectl", name = "Result", frozen)]
struct RunResult {
    #[pyo3(get)]
    metrics: Py<PyDict>,
    #[pyo3(get)]
    series: Py<PyDict>,
    #[pyo3(get)]
    log: Option<PathBuf>,
}

#[pymethods]
impl RunResult {
    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        Ok(format!(
            "forcectl.Result(metrics={})",
            self.metrics.bind(py).repr()?
        ))
    }
}

fn to_err(e: forcectl::Error) -> PyErr {
    match e {
        forcectl::Error::Config(c) => PyValueError::new_err(c.to_string()),
        other => PyRuntimeError::new_err(other.to_string()),
    }
}

/// A TOML key: bare where TOML allows one, else quoted.
pub(crate) fn toml_key(key: &str) -> String {
    if !key.is_empty()
        && key
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
    {
        key.to_string()
    } else {
        serde_json::to_string(key).unwrap_or_default()
    }
}

/// A Python value as TOML value text (for `overrides`).
pub(crate) fn toml_literal(v: &Bound<'_, PyAny>) -> PyResult<String> {
    if v.is_instance_of::<PyBool>() {
        return Ok(if v.extract::<bool>()? {
            "true"
        } else {
            "false"
        }
        .into());
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(v.extract::<i64>()?.to_string());
    }
    if v.is_instance_of::<PyFloat>() {
        let f: f64 = v.extract()?;
        return Ok(if f.is_finite() {
            format!("{f:?}")
        } else if f.is_nan() {
            "nan".into()
        } else if f > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        });
    }
    if v.is_instance_of::<PyString>() {
        let s: String = v.extract()?;
        return Ok(serde_json::to_string(&s).unwrap_or_default());
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items: PyResult<Vec<String>> = v.try_iter()?.map(|x| toml_literal(&x?)).collect();
        return Ok(format!("[{}]", items?.join(", ")));
    }
    // a dict is a TOML inline table: `{"faults": [{"kind": "spike", ...}]}`
    if let Ok(d) = v.cast::<PyDict>() {
        let mut items = Vec::new();
        for (k, x) in d.iter() {
            let key: String = k.extract().map_err(|_| {
                PyValueError::new_err(format!(
                    "override table key {} is not a string",
                    k.repr().map(|r| r.to_string()).unwrap_or_default()
                ))
            })?;
            items.push(format!("{} = {}", toml_key(&key), toml_literal(&x)?));
        }
        return Ok(format!("{{ {} }}", items.join(", ")));
    }
    // numpy scalars and anything else float-like
    if let Ok(f) = v.extract::<f64>() {
        return Ok(format!("{f:?}"));
    }
    Err(PyValueError::new_err(format!(
        "override value {} is not a bool, number, string, list or dict",
        v.repr()?
    )))
}

pub(crate) fn overrides(d: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<(String, String)>> {
    let mut out = Vec::new();
    if let Some(d) = d {
        for (k, v) in d.iter() {
            out.push((k.extract::<String>()?, toml_literal(&v)?));
        }
    }
    Ok(out)
}

pub(crate) fn json_to_py(py: Python<'_>, v: &Value) -> PyResult<Py<PyAny>> {
    Ok(match v {
        Value::Null => py.None(),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any().unbind(),
        Value::Number(n) => match n.as_i64() {
            Some(i) if n.is_i64() || n.is_u64() => i.into_pyobject(py)?.into_any().unbind(),
            _ => n
                .as_f64()
                .unwrap_or(f64::NAN)
                .into_pyobject(py)?
                .into_any()
                .unbind(),
        },
        Value::String(s) => s.into_pyobject(py)?.into_any().unbind(),
        Value::Array(a) => {
            let items: PyResult<Vec<Py<PyAny>>> = a.iter().map(|x| json_to_py(py, x)).collect();
            PyList::new(py, items?)?.into_any().unbind()
        }
        Value::Object(o) => {
            let d = PyDict::new(py);
            for (k, x) in o {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any().unbind()
        }
    })
}

fn run_loaded(py: Python<'_>, loaded: Loaded, output: Option<PathBuf>) -> PyResult<RunResult> {
    let result = py
        .detach(|| {
            runner::run(
                &loaded,
                RunOptions {
                    log: output,
                    ..Default::default()
                },
            )
        })
        .map_err(to_err)?;
    let metrics_json = serde_json::to_value(&result.metrics)
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    let metrics = json_to_py(py, &metrics_json)?
        .into_bound(py)
        .cast_into::<PyDict>()
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?
        .unbind();
    let series = PyDict::new(py);
    for (name, values) in result.series.columns {
        series.set_item(name, PyArray1::from_vec(py, values))?;
    }
    Ok(RunResult {
        metrics,
        series: series.unbind(),
        log: result.log,
    })
}

/// run(path, overrides=None, output=None) -> Result
///
/// Runs an experiment file. `overrides` maps dotted keys to values, as
/// `--set` does (`{"controller.pd.kd": 300}`); `output` is the MCAP log to
/// write (None: no log). Invalid input raises ValueError with the CLI's message.
#[pyfunction]
#[pyo3(signature = (path, overrides=None, output=None))]
fn run(
    py: Python<'_>,
    path: PathBuf,
    overrides: Option<&Bound<'_, PyDict>>,
    output: Option<PathBuf>,
) -> PyResult<RunResult> {
    let ov = self::overrides(overrides)?;
    let loaded = load_file(&path, &ov).map_err(|e| to_err(e.into()))?;
    run_loaded(py, loaded, output)
}

/// run_toml(text, overrides=None, output=None) -> Result
///
/// Runs an experiment given as TOML text.
#[pyfunction]
#[pyo3(signature = (text, overrides=None, output=None))]
fn run_toml(
    py: Python<'_>,
    text: &str,
    overrides: Option<&Bound<'_, PyDict>>,
    output: Option<PathBuf>,
) -> PyResult<RunResult> {
    let ov = self::overrides(overrides)?;
    let loaded = load_str(text, None, &ov).map_err(|e| to_err(e.into()))?;
    run_loaded(py, loaded, output)
}

/// check(path, overrides=None) -> None
///
/// Validates an experiment file (builds it without running: every value,
/// every file it names); raises ValueError if it is invalid.
#[pyfunction]
#[pyo3(signature = (path, overrides=None))]
fn check(path: PathBuf, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<()> {
    let ov = self::overrides(overrides)?;
    let loaded = load_file(&path, &ov).map_err(|e| to_err(e.into()))?;
    forcectl::check(&loaded).map_err(|e| to_err(e.into()))
}

#[pymodule]
fn _forcectl(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<RunResult>()?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(run_toml, m)?)?;
    m.add_function(wrap_pyfunction!(check, m)?)?;
    fuzzy::register(m)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    mpa::register(m)?;
    controllers::register(m)?;
    dynamics::register(m)?;
    sweep::register(m)?;
    Ok(())
}
