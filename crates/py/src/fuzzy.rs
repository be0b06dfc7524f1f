//! `forcectl.fuzzy`: the fuzzy systems of INTERFACE.md ("Fuzzy systems").
//! Thin: converts dicts and numpy arrays, calls [`forcectl::fuzzy::System`].

use std::path::PathBuf;

use numpy::{PyArray1, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use serde_json::{Map, Number, Value};

use forcectl::core::fuzzy::Kind;
use forcectl::fuzzy::{FuzzySpec, Lite, System};
use forcectl::ConfigError;

fn value_error(e: ConfigError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A Python value as JSON, exactly: floats stay the same f64, ints become
/// i64 (or u64), never through a printed decimal. `path` names the key in errors.
fn py_to_json(v: &Bound<'_, PyAny>, path: &str) -> PyResult<Value> {
    let bad = |what: &str| {
        PyValueError::new_err(if path.is_empty() {
            format!("invalid fuzzy system: {what}")
        } else {
            format!("`{path}`: {what}")
        })
    };
    if v.is_none() {
        return Ok(Value::Null);
    }
    if v.is_instance_of::<PyBool>() {
        return Ok(Value::Bool(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        if let Ok(i) = v.extract::<i64>() {
            return Ok(Value::from(i));
        }
        if let Ok(u) = v.extract::<u64>() {
            return Ok(Value::from(u));
        }
        return Err(bad("integer out of range"));
    }
    if v.is_instance_of::<PyFloat>() {
        let f: f64 = v.extract()?;
        return Number::from_f64(f)
            .map(Value::Number)
            .ok_or_else(|| bad(&format!("{f} is not a finite number")));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(Value::String(v.extract()?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut map = Map::new();
        for (k, x) in d.iter() {
            let Ok(key) = k.extract::<String>() else {
                return Err(bad(&format!("key {} is not a string", k.repr()?)));
            };
            let sub = if path.is_empty() {
                key.clone()
            } else {
                format!("{path}.{key}")
            };
            map.insert(key, py_to_json(&x, &sub)?);
        }
        return Ok(Value::Object(map));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items: PyResult<Vec<Value>> = v
            .try_iter()?
            .enumerate()
            .map(|(i, x)| py_to_json(&x?, &format!("{path}[{i}]")))
            .collect();
        return Ok(Value::Array(items?));
    }
    // numpy arrays and scalars: their Python equivalents (exact).
    if v.hasattr("tolist")? {
        let plain = v.call_method0("tolist")?;
        if !plain.is(v) {
            return py_to_json(&plain, path);
        }
    }
    Err(bad(&format!(
        "{} is not a dict, list, string, number or bool",
        v.repr()?
    )))
}

/// A fuzzy system (Mamdani or zero-order Sugeno), from the schema of
/// INTERFACE.md as a dict or TOML text, or from a .toml, .fll (fuzzylite) or
/// .fis (MATLAB) file.
///
///     fis = System.from_file("tests/fuzzy/position_interface_fuzzy_pi.toml")
///     fis.eval([0.1, -0.2])         # -> float (the first output)
///     fis.eval_many(x)              # x: ndarray (n, k) -> ndarray (n,)
///     fis.fired()                   # [(rule index, strength), ...] of the last evaluation
///
/// Invalid input raises ValueError with the message the CLI prints.
#[pyclass(module = "forcectl.fuzzy", name = "System")]
pub struct PySystem {
    inner: System,
}

#[pymethods]
impl PySystem {
    /// System.from_dict(spec) -> System: the schema of INTERFACE.md as a dict.
    #[staticmethod]
    fn from_dict(spec: &Bound<'_, PyAny>) -> PyResult<Self> {
        if !spec.is_instance_of::<PyDict>() {
            return Err(PyValueError::new_err(format!(
                "invalid fuzzy system: expected a dict, got {}",
                spec.get_type().name()?
            )));
        }
        let value = py_to_json(spec, "")?;
        let spec: FuzzySpec = serde_json::from_value(value)
            .map_err(|e| PyValueError::new_err(format!("invalid fuzzy system: {e}")))?;
        let inner = System::from_spec(&spec).map_err(value_error)?;
        Ok(Self { inner })
    }

    /// System.from_toml(text) -> System: the schema as TOML text; errors give line and column.
    #[staticmethod]
    fn from_toml(text: &str) -> PyResult<Self> {
        let inner = System::from_toml(text).map_err(value_error)?;
        Ok(Self { inner })
    }

    /// System.from_fll(text) -> System: a fuzzylite FLL text.
    #[staticmethod]
    fn from_fll(text: &str) -> PyResult<Self> {
        let inner = System::from_fll(text, None).map_err(value_error)?;
        Ok(Self { inner })
    }

    /// System.from_fis(text) -> System: a MATLAB Fuzzy Logic Toolbox .fis text.
    #[staticmethod]
    fn from_fis(text: &str) -> PyResult<Self> {
        let inner = System::from_fis(text, None).map_err(value_error)?;
        Ok(Self { inner })
    }

    /// System.from_file(path) -> System: .toml, .fll or .fis, by extension.
    #[staticmethod]
    fn from_file(path: PathBuf) -> PyResult<Self> {
        let inner = System::from_file(&path).map_err(value_error)?;
        Ok(Self { inner })
    }

    /// eval(inputs) -> float: one value per input, in order; returns the first output.
    fn eval(&mut self, inputs: Vec<f64>) -> PyResult<f64> {
        self.inner.eval(&inputs).map_err(value_error)
    }

    /// eval_outputs(inputs) -> list[float]: every output.
    fn eval_outputs(&mut self, inputs: Vec<f64>) -> PyResult<Vec<f64>> {
        self.inner.eval_outputs(&inputs).map_err(value_error)
    }

    /// eval_many(x) -> ndarray (n,): x of shape (n, k), k = number of inputs
    /// (any array-like; converted to C-contiguous float64 if it is not).
    /// The first output of each row; the GIL is released while it runs.
    fn eval_many<'py>(
        &mut self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let np = py.import("numpy")?;
        let arr = np.call_method1("ascontiguousarray", (x, np.getattr("float64")?))?;
        let arr = arr
            .cast_into::<numpy::PyArrayDyn<f64>>()
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let k = self.inner.names().inputs.len();
        let cols = match arr.shape() {
            [_, c] => *c,
            [_] if k == 1 => 1,
            s => {
                return Err(PyValueError::new_err(format!(
                    "eval_many takes an array of shape (n, {k}), got shape {s:?}"
                )))
            }
        };
        let ro = arr.readonly();
        let rows = ro
            .as_slice()
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let inner = &mut self.inner;
        let out = py
            .detach(|| inner.eval_many(rows, cols))
            .map_err(value_error)?;
        Ok(PyArray1::from_vec(py, out))
    }

    /// fired() -> list[(int, float)]: (rule index, strength) of every rule
    /// that fired in the last evaluation (the last row of eval_many).
    fn fired(&self) -> Vec<(usize, f64)> {
        self.inner.fired().to_vec()
    }

    /// rule_text(i) -> str: rule i as text ("if e is N and de is Z then u is NM").
    fn rule_text(&self, i: usize) -> PyResult<String> {
        self.inner.rule_text(i).ok_or_else(|| {
            PyValueError::new_err(format!(
                "no rule number {i} (the system has {})",
                self.inner.core().n_rules()
            ))
        })
    }

    /// shift_output_set(output, set, delta): moves an output set (by names)
    /// by delta, in place ([MarquesFuzzyAdaptive] eq. (10)).
    fn shift_output_set(&mut self, output: &str, set: &str, delta: f64) -> PyResult<()> {
        self.inner
            .shift_output_set(output, set, delta)
            .map_err(value_error)
    }

    /// The input names, in the order eval takes them.
    #[getter]
    fn inputs(&self) -> Vec<String> {
        self.inner.names().inputs.clone()
    }

    /// The output names.
    #[getter]
    fn outputs(&self) -> Vec<String> {
        self.inner.names().outputs.clone()
    }

    /// The number of rules.
    #[getter]
    fn n_rules(&self) -> usize {
        self.inner.core().n_rules()
    }

    /// "mamdani" or "sugeno".
    #[getter]
    fn kind(&self) -> &'static str {
        match self.inner.core().kind() {
            Kind::Sugeno => "sugeno",
            Kind::Mamdani => "mamdani",
        }
    }

    fn __repr__(&self) -> String {
        format!(
            "forcectl.fuzzy.System({}, inputs={:?}, outputs={:?}, rules={})",
            self.kind(),
            self.inner.names().inputs,
            self.inner.names().outputs,
            self.inner.core().n_rules()
        )
    }
}

/// A fuzzy system with fuzzylite's semantics (or MATLAB's, from a .fis):
/// every FLL term, hedge, norm, activation, several rule blocks, first-order
/// Sugeno, Tsukamoto, `default: nan`, `lock-previous`, `lock-range`.
///
///     lite = Lite.from_file("examples/mamdani/simple_dimmer.fll")  # .fll or .fis
///     lite.eval([0.3])          # -> list[float], every output (NaN as fuzzylite gives it)
///     lite.to_fll(), lite.to_fis()
///
/// Texts are named `<string>` in errors (ValueError, FILE:LINE:COL: message).
#[pyclass(module = "forcectl.fuzzy", name = "Lite")]
pub struct PyLite {
    inner: Lite,
}

#[pymethods]
impl PyLite {
    /// Lite.from_fll(text) -> Lite: a fuzzylite FLL text.
    #[staticmethod]
    fn from_fll(text: &str) -> PyResult<Self> {
        let inner = Lite::from_fll(text, None).map_err(value_error)?;
        Ok(Self { inner })
    }

    /// Lite.from_fis(text) -> Lite: a MATLAB .fis text (linear outputs too).
    #[staticmethod]
    fn from_fis(text: &str) -> PyResult<Self> {
        let inner = Lite::from_fis(text, None).map_err(value_error)?;
        Ok(Self { inner })
    }

    /// Lite.from_file(path) -> Lite: .fll or .fis, by extension.
    #[staticmethod]
    fn from_file(path: PathBuf) -> PyResult<Self> {
        let inner = Lite::from_file(&path).map_err(value_error)?;
        Ok(Self { inner })
    }

    /// eval(inputs) -> list[float]: one value per input; every output. The
    /// previous values stay for `lock-previous` (see `restart`).
    fn eval(&mut self, inputs: Vec<f64>) -> Vec<f64> {
        self.inner.eval(&inputs)
    }

    /// restart(): forget the previous output values.
    fn restart(&mut self) {
        self.inner.restart();
    }

    /// to_fll() -> str (ValueError when FLL cannot express the system).
    fn to_fll(&self) -> PyResult<String> {
        self.inner.to_fll().map_err(PyValueError::new_err)
    }

    /// to_fis() -> str (ValueError when .fis cannot express the system).
    fn to_fis(&self) -> PyResult<String> {
        self.inner.to_fis().map_err(PyValueError::new_err)
    }

    /// Input names.
    #[getter]
    fn inputs(&self) -> Vec<String> {
        self.inner.names().inputs.clone()
    }

    /// Output names.
    #[getter]
    fn outputs(&self) -> Vec<String> {
        self.inner.names().outputs.clone()
    }
}

/// Adds the fuzzy classes to the extension module (`FuzzySystem` and
/// `FuzzyLite`, which python/forcectl/fuzzy.py re-exports as
/// `forcectl.fuzzy.System` and `forcectl.fuzzy.Lite`).
pub fn register(parent: &Bound<'_, PyModule>) -> PyResult<()> {
    parent.add("FuzzySystem", parent.py().get_type::<PySystem>())?;
    parent.add("FuzzyLite", parent.py().get_type::<PyLite>())?;
    Ok(())
}
