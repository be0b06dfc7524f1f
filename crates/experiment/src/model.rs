//! The robot model a run's controller and supervisor share, whatever the
//! robot: a cheap, cloneable handle to any [`Manipulator`].

use std::sync::Arc;

use forcectl_core::model::{Estimated, Manipulator};
use forcectl_core::plant::Wrench;
use nalgebra::{SMatrix, SVector};

/// Any model of an `N`-joint robot (a planar arm, a task-space chain).
#[derive(Clone)]
pub struct Model<const N: usize>(pub Arc<dyn Manipulator<f64, N> + Send + Sync>);

impl<const N: usize> Model<N> {
    /// Wraps a model.
    pub fn new(m: impl Manipulator<f64, N> + Send + Sync + 'static) -> Self {
        Self(Arc::new(m))
    }
}

impl<const N: usize> Manipulator<f64, N> for Model<N> {
    fn mass_matrix(&self, q: &SVector<f64, N>) -> SMatrix<f64, N, N> {
        self.0.mass_matrix(q)
    }
    fn coriolis(&self, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> SVector<f64, N> {
        self.0.coriolis(q, qd)
    }
    fn gravity(&self, q: &SVector<f64, N>) -> SVector<f64, N> {
        self.0.gravity(q)
    }
    fn position(&self, q: &SVector<f64, N>) -> SVector<f64, N> {
        self.0.position(q)
    }
    fn jacobian(&self, q: &SVector<f64, N>) -> SMatrix<f64, N, N> {
        self.0.jacobian(q)
    }
    fn jdot_qdot(&self, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> SVector<f64, N> {
        self.0.jdot_qdot(q, qd)
    }
    fn task_force(&self, q: &SVector<f64, N>, wrench: &Wrench<f64>) -> SVector<f64, N> {
        self.0.task_force(q, wrench)
    }
}

/// The controller's estimate of the robot: the model with its inertia,
/// gravity and Coriolis terms scaled (`[controller.model]`).
pub type Estimate<const N: usize> = Estimated<Model<N>>;
