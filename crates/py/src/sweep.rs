//! The sweep engine (`forcectl_experiment::sweep`) for `forcectl.sweep`
//! (python/forcectl/sweeps.py): a plan made here from Python's grid or
//! sample, and runs of some of its points (all of them locally, a batch in
//! a Ray task), returned as columns.

use std::path::PathBuf;

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};

use forcectl::experiment::sweep::{self, Cell, GridAxis, Plan, SampleAxis, Sweep};

fn config_err(e: forcectl::ConfigError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// The plan as plain Python data (picklable, for Ray): `{"keys": [...],
/// "points": [[TOML text, ...], ...], "grid": [(key, [values], log), ...] or None}`.
fn plan_to_py<'py>(py: Python<'py>, p: &Plan) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("keys", p.keys.clone())?;
    d.set_item("points", p.points.clone())?;
    match &p.grid {
        Some(g) => {
            let axes: Vec<(String, Vec<String>, bool)> = g
                .iter()
                .map(|a| (a.key.clone(), a.values.clone(), a.log))
                .collect();
            d.set_item("grid", axes)?;
        }
        None => d.set_item("grid", py.None())?,
    }
    Ok(d)
}

fn plan_from_py(d: &Bound<'_, PyDict>) -> PyResult<Plan> {
    let get = |k: &str| {
        d.get_item(k)?
            .ok_or_else(|| PyValueError::new_err(format!("plan: no `{k}`")))
    };
    let keys: Vec<String> = get("keys")?.extract()?;
    let points: Vec<Vec<String>> = get("points")?.extract()?;
    if let Some(p) = points.iter().find(|p| p.len() != keys.len()) {
        return Err(PyValueError::new_err(format!(
            "plan: a point has {} values for {} keys",
            p.len(),
            keys.len()
        )));
    }
    let grid = get("grid")?;
    let grid = if grid.is_none() {
        None
    } else {
        let axes: Vec<(String, Vec<String>, bool)> = grid.extract()?;
        Some(
            axes.into_iter()
                .map(|(key, values, log)| GridAxis { key, values, log })
                .collect(),
        )
    };
    Ok(Plan { keys, points, grid })
}

/// _sweep_plan(grid=None, sample=None, samples=None, seed=0) -> plan
///
/// `grid`: {key: [values] or "START:STOP:N[:log]" / "a,b,c"}; `sample`:
/// {key: "uniform:A:B" | "loguniform:A:B" | "normal:MEAN:STD" |
/// "randint:A:B" | "choice:a,b,c"} with `samples` runs drawn with `seed`.
#[pyfunction]
#[pyo3(signature = (grid=None, sample=None, samples=None, seed=0))]
fn _sweep_plan<'py>(
    py: Python<'py>,
    grid: Option<&Bound<'py, PyDict>>,
    sample: Option<&Bound<'py, PyDict>>,
    samples: Option<usize>,
    seed: u64,
) -> PyResult<Bound<'py, PyDict>> {
    let plan = match (
        grid.filter(|g| !g.is_empty()),
        sample.filter(|s| !s.is_empty()),
    ) {
        (Some(g), None) => {
            if samples.is_some() {
                return Err(PyValueError::new_err(
                    "samples= goes with sample=, not grid=",
                ));
            }
            let mut axes = Vec::new();
            for (k, v) in g.iter() {
                let key: String = k.extract()?;
                if v.is_instance_of::<PyString>() {
                    let spec: String = v.extract()?;
                    axes.push(GridAxis::parse(&format!("{key}={spec}")).map_err(config_err)?);
                } else {
                    let values: PyResult<Vec<String>> = v
                        .try_iter()
                        .map_err(|_| {
                            PyValueError::new_err(format!(
                                "grid[{key:?}]: expected a list of values or a \"START:STOP:N[:log]\" string"
                            ))
                        })?
                        .map(|x| crate::toml_literal(&x?))
                        .collect();
                    let values = values?;
                    if values.is_empty() {
                        return Err(PyValueError::new_err(format!("grid[{key:?}]: no values")));
                    }
                    axes.push(GridAxis {
                        key,
                        values,
                        log: false,
                    });
                }
            }
            Plan::grid(&axes).map_err(config_err)?
        }
        (None, Some(s)) => {
            let mut axes = Vec::new();
            for (k, v) in s.iter() {
                let key: String = k.extract()?;
                let spec: String = v.extract().map_err(|_| {
                    PyValueError::new_err(format!(
                        "sample[{key:?}]: expected a string such as \"uniform:300:700\""
                    ))
                })?;
                axes.push(SampleAxis::parse(&format!("{key}={spec}")).map_err(config_err)?);
            }
            let n = samples.ok_or_else(|| {
                PyValueError::new_err("sample= needs samples=N (the number of runs)")
            })?;
            Plan::sample(&axes, n, seed).map_err(config_err)?
        }
        (Some(_), Some(_)) => return Err(PyValueError::new_err("give grid= or sample=, not both")),
        (None, None) => {
            return Err(PyValueError::new_err(
                "a sweep needs grid={key: values} or sample={key: dist} with samples=N",
            ))
        }
    };
    plan_to_py(py, &plan)
}

fn cell_to_py(py: Python<'_>, c: &Cell) -> PyResult<Py<PyAny>> {
    Ok(match c {
        Cell::Real(x) => x.into_pyobject(py)?.into_any().unbind(),
        Cell::Int(i) => i.into_pyobject(py)?.into_any().unbind(),
        Cell::Text(s) => s.into_pyobject(py)?.into_any().unbind(),
        Cell::Empty => py.None(),
    })
}

/// _sweep_run(text, file, plan, overrides=None, indices=None, jobs=0, logs=None, check=True)
///     -> {"columns": [...], "rows": [[...], ...], "interrupted": bool}
///
/// Runs the plan's points `indices` (all: None) of the experiment `text`
/// (`file` names it and is where the files it names are found) on `jobs`
/// threads (0: one per core), the GIL released. `check`: build the first
/// point first (the plan's first with no indices) and raise ValueError if it
/// is invalid: a key wrong at every point is bad input, not a table of failures.
#[pyfunction]
#[pyo3(signature = (text, file, plan, overrides=None, indices=None, jobs=0, logs=None, check=true))]
#[allow(clippy::too_many_arguments)]
fn _sweep_run<'py>(
    py: Python<'py>,
    text: String,
    file: Option<PathBuf>,
    plan: &Bound<'py, PyDict>,
    overrides: Option<&Bound<'py, PyDict>>,
    indices: Option<Vec<usize>>,
    jobs: usize,
    logs: Option<PathBuf>,
    check: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let plan = plan_from_py(plan)?;
    let n = plan.points.len();
    let indices = indices.unwrap_or_else(|| (0..n).collect());
    if let Some(i) = indices.iter().find(|&&i| i >= n) {
        return Err(PyValueError::new_err(format!(
            "indices: {i} is past the plan's {n} points"
        )));
    }
    let s = Sweep {
        text,
        file,
        fixed: crate::overrides(overrides)?,
        plan,
    };
    if check && n > 0 {
        s.check(indices.first().copied().unwrap_or(0))
            .map_err(config_err)?;
    }
    if let Some(d) = &logs {
        std::fs::create_dir_all(d).map_err(|e| {
            PyValueError::new_err(format!(
                "cannot create the logs folder {}: {e}",
                d.display()
            ))
        })?;
    }
    let out = py.detach(|| {
        sweep::run_indices(
            &s,
            &indices,
            &sweep::Options {
                jobs,
                logs,
                ..Default::default()
            },
        )
    });
    let t = sweep::table(&s, &out.rows);
    let d = PyDict::new(py);
    d.set_item("columns", t.columns.clone())?;
    let rows = PyList::empty(py);
    for r in &t.rows {
        let cells: PyResult<Vec<Py<PyAny>>> = r.iter().map(|c| cell_to_py(py, c)).collect();
        rows.append(PyList::new(py, cells?)?)?;
    }
    d.set_item("rows", rows)?;
    d.set_item("interrupted", out.interrupted)?;
    Ok(d)
}

/// _map_cells(plan, x_key, y_key) -> [[run index, ...], ...]  (cells[iy][ix])
#[pyfunction]
fn _map_cells(plan: &Bound<'_, PyDict>, x_key: &str, y_key: &str) -> PyResult<Vec<Vec<usize>>> {
    let plan = plan_from_py(plan)?;
    Ok(sweep::map_grid(&plan, x_key, y_key)
        .map_err(config_err)?
        .cells)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(_sweep_plan, m)?)?;
    m.add_function(wrap_pyfunction!(_sweep_run, m)?)?;
    m.add_function(wrap_pyfunction!(_map_cells, m)?)?;
    Ok(())
}
