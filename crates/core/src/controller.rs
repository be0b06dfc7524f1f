//! The one trait every control law implements.
//!
//! A law is its parameters (the `impl`ementing value, used by `&self`:
//! gains, limits, the robot model it is written against) and a
//! [`State`](Controller::State) it updates each period (`&mut`): gains change
//! without resetting the state, one parameter set can drive several robots,
//! and a reset is `*state = law.init(&measurement)`. The same split as
//! quartiq/idsp's `SplitProcess`.
//!
//! ```
//! use forcectl_core::controller::{Controller, TaskReference};
//! use forcectl_core::presets::baptista_predictive;
//! use forcectl_core::nalgebra::Vector2;
//!
//! let icft = baptista_predictive::icft()?;                       // parameters, validated once
//! let meas = baptista_predictive::measurement_in_contact();
//! let mut state = icft.init(&meas);                  // x_v at the surface estimate
//! let r = TaskReference { f_d: 10.0, x_d: Vector2::new(0.5, -0.3), xd_d: Vector2::zeros() };
//! let out = icft.update(&mut state, &meas, &r);      // never fails, never allocates
//! let tau = out.command.torque().unwrap();           // apply it to the robot
//! assert!(tau.iter().all(|t| t.is_finite()));
//! assert!(out.internals.x_v > 0.5);                  // what it reports about itself
//! # Ok::<(), forcectl_core::ParamError>(())
//! ```

use nalgebra::SVector;

use crate::plant::{Command, Measurement};
use crate::real::Real;
use crate::record::Record;

/// A control law over an `N`-joint robot.
pub trait Controller<T: Real, const N: usize> {
    /// What the law carries from period to period: virtual positions,
    /// adapted parameters, filter memories, solver workspaces.
    type State;
    /// What the law is asked to do in one period (desired force and motion).
    type Reference;
    /// What the law reports about itself each period (a `Copy` value:
    /// logging it allocates nothing).
    type Internals: Copy + Record<T>;

    /// The state to start from, given the first measurement; what a reset restores.
    fn init(&self, meas: &Measurement<T, N>) -> Self::State;

    /// One control period. Never fails and never panics: a measurement
    /// that is not finite gives a safe command (gravity compensation, or
    /// the last position) and says so in the internals.
    fn update(
        &self,
        state: &mut Self::State,
        meas: &Measurement<T, N>,
        reference: &Self::Reference,
    ) -> Output<T, N, Self::Internals>;
}

/// What a control law returns each period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Output<T: Real, const N: usize, I> {
    /// The command for the robot.
    pub command: Command<T, N>,
    /// The law's internals this period.
    pub internals: I,
}

/// The reference of the force-tracking laws: the desired contact force
/// along the force-controlled task axis, and the desired motion along the
/// others.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskReference<T: Real, const N: usize> {
    /// Desired contact force `f_d` along the force axis, N (positive: into the surface).
    pub f_d: T,
    /// Desired task position `x_d` (the force axis's entry is unused), m (rad).
    pub x_d: SVector<T, N>,
    /// Desired task velocity `ẋ_d` (the force axis's entry is unused), m/s (rad/s).
    pub xd_d: SVector<T, N>,
}
