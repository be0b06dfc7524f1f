//! `forcectl.dynamics`: serial-chain kinematics and dynamics
//! (`forcectl_core::chain`) for Python. Thin: check lengths, convert numpy,
//! call Rust, convert back.

use numpy::ndarray::{Array1, Array2};
use numpy::{AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayLike1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use forcectl::core::chain::Chain;
use forcectl::core::nalgebra::{SVector, Vector3};
use forcectl::sim::{dh, urdf};

/// The largest chain the binding holds.
const CAP: usize = 12;

type Vector = SVector<f64, CAP>;

/// A serial chain: joint order is the chain's movable joints from base to tip.
#[pyclass(module = "forcectl.dynamics", name = "Robot", frozen)]
struct Robot {
    chain: Chain<f64, CAP>,
    joint_names: Vec<String>,
}

fn gravity_vec(g: Option<Vec<f64>>) -> PyResult<Option<Vector3<f64>>> {
    match g {
        None => Ok(None),
        Some(v) if v.len() == 3 && v.iter().all(|x| x.is_finite()) => {
            Ok(Some(Vector3::new(v[0], v[1], v[2])))
        }
        Some(v) => Err(PyValueError::new_err(format!(
            "gravity must be 3 finite numbers (m/s², base frame), got {v:?}"
        ))),
    }
}

impl Robot {
    fn vector(&self, name: &str, x: &PyArrayLike1<'_, f64, AllowTypeChange>) -> PyResult<Vector> {
        let a = x.as_array();
        let dof = self.chain.dof();
        if a.len() != dof {
            return Err(PyValueError::new_err(format!(
                "{name} has {} entries; the robot has {dof} joints",
                a.len()
            )));
        }
        let mut v = Vector::zeros();
        for (slot, x) in v.iter_mut().zip(a.iter()) {
            if !x.is_finite() {
                return Err(PyValueError::new_err(format!(
                    "{name} must hold finite numbers"
                )));
            }
            *slot = *x;
        }
        Ok(v)
    }

    fn out1<'py>(&self, py: Python<'py>, v: &Vector) -> Bound<'py, PyArray1<f64>> {
        Array1::from_iter(v.iter().take(self.chain.dof()).copied()).into_pyarray(py)
    }
}

#[pymethods]
impl Robot {
    /// The chain from link `base` to link `tip` of a URDF file.
    #[staticmethod]
    #[pyo3(signature = (path, base, tip, gravity=None))]
    fn from_urdf(
        path: std::path::PathBuf,
        base: &str,
        tip: &str,
        gravity: Option<Vec<f64>>,
    ) -> PyResult<Self> {
        let g = gravity_vec(gravity)?;
        let u = urdf::load_file::<CAP>(&path, base, tip)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let mut chain = u.chain;
        if let Some(g) = g {
            chain.set_gravity(g);
        }
        Ok(Self {
            chain,
            joint_names: u.joints,
        })
    }

    /// A chain from D-H rows `[a, alpha, d, theta(, sigma)(, m, cx, cy, cz,
    /// Ixx, Iyy, Izz, Ixy, Iyz, Ixz)]`, `convention` "standard" or "modified" (Craig).
    #[staticmethod]
    #[pyo3(signature = (rows, convention="standard", gravity=None))]
    fn from_dh(rows: Vec<Vec<f64>>, convention: &str, gravity: Option<Vec<f64>>) -> PyResult<Self> {
        let g = gravity_vec(gravity)?;
        let conv: dh::DhConvention = convention
            .parse()
            .map_err(|e: dh::DhError| PyValueError::new_err(e.to_string()))?;
        let mut chain = dh::chain_from_rows::<CAP, _>(&rows, conv)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        if let Some(g) = g {
            chain.set_gravity(g);
        }
        let joint_names = (1..=rows.len()).map(|i| format!("joint{i}")).collect();
        Ok(Self { chain, joint_names })
    }

    /// Number of movable joints.
    #[getter]
    fn dof(&self) -> usize {
        self.chain.dof()
    }

    /// Names of the joints, base to tip.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.joint_names.clone()
    }

    /// Gravity in the base frame, m/s².
    #[getter]
    fn gravity_vector(&self) -> [f64; 3] {
        let g = self.chain.gravity();
        [g.x, g.y, g.z]
    }

    /// Joint-space inertia matrix M(q), dof × dof.
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: PyArrayLike1<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = self.vector("q", &q)?;
        let m = self.chain.mass_matrix(&q);
        let n = self.chain.dof();
        Ok(Array2::from_shape_fn((n, n), |(i, j)| m[(i, j)]).into_pyarray(py))
    }

    /// Inverse dynamics τ = M q̈ + C q̇ + g (RNEA), with the robot's gravity.
    fn rnea<'py>(
        &self,
        py: Python<'py>,
        q: PyArrayLike1<'py, f64, AllowTypeChange>,
        qd: PyArrayLike1<'py, f64, AllowTypeChange>,
        qdd: PyArrayLike1<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (q, qd, qdd) = (
            self.vector("q", &q)?,
            self.vector("qd", &qd)?,
            self.vector("qdd", &qdd)?,
        );
        Ok(self.out1(py, &self.chain.rnea(&q, &qd, &qdd)))
    }

    /// Gravity torques g(q).
    fn gravity<'py>(
        &self,
        py: Python<'py>,
        q: PyArrayLike1<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = self.vector("q", &q)?;
        Ok(self.out1(py, &self.chain.gravity_torques(&q)))
    }

    /// Coriolis and centripetal torques C(q, q̇) q̇.
    fn coriolis<'py>(
        &self,
        py: Python<'py>,
        q: PyArrayLike1<'py, f64, AllowTypeChange>,
        qd: PyArrayLike1<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (q, qd) = (self.vector("q", &q)?, self.vector("qd", &qd)?);
        Ok(self.out1(py, &self.chain.coriolis(&q, &qd)))
    }

    /// Forward dynamics q̈ = M⁻¹ (τ − C q̇ − g).
    fn forward_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: PyArrayLike1<'py, f64, AllowTypeChange>,
        qd: PyArrayLike1<'py, f64, AllowTypeChange>,
        tau: PyArrayLike1<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (q, qd, tau) = (
            self.vector("q", &q)?,
            self.vector("qd", &qd)?,
            self.vector("tau", &tau)?,
        );
        let qdd = self
            .chain
            .forward_dynamics(&q, &qd, &tau)
            .ok_or_else(|| PyValueError::new_err("the mass matrix is not positive definite"))?;
        Ok(self.out1(py, &qdd))
    }

    /// The tip frame in the base frame, 4 × 4 homogeneous.
    fn forward_kinematics<'py>(
        &self,
        py: Python<'py>,
        q: PyArrayLike1<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = self.vector("q", &q)?;
        let t = self.chain.forward_kinematics(&q).to_homogeneous();
        Ok(Array2::from_shape_fn((4, 4), |(i, j)| t[(i, j)]).into_pyarray(py))
    }

    /// Geometric Jacobian, 6 × dof: rows 0-2 linear velocity of the tip
    /// origin, rows 3-5 angular velocity, base frame.
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        q: PyArrayLike1<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = self.vector("q", &q)?;
        let j = self.chain.jacobian(&q);
        Ok(Array2::from_shape_fn((6, self.chain.dof()), |(i, k)| j[(i, k)]).into_pyarray(py))
    }

    /// J̇(q, q̇) q̇ at the tip (rows as in `jacobian`).
    fn jdot_qdot<'py>(
        &self,
        py: Python<'py>,
        q: PyArrayLike1<'py, f64, AllowTypeChange>,
        qd: PyArrayLike1<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (q, qd) = (self.vector("q", &q)?, self.vector("qd", &qd)?);
        let a = self.chain.jdot_qdot(&q, &qd);
        Ok(Array1::from_iter(a.iter().copied()).into_pyarray(py))
    }

    fn __repr__(&self) -> String {
        format!(
            "forcectl.dynamics.Robot(dof={}, joints={:?})",
            self.chain.dof(),
            self.joint_names
        )
    }
}

/// Adds the `dynamics` submodule to `parent`.
pub fn register(parent: &Bound<'_, PyModule>) -> PyResult<()> {
    let m = PyModule::new(parent.py(), "dynamics")?;
    m.add_class::<Robot>()?;
    parent.add_submodule(&m)?;
    Ok(())
}
