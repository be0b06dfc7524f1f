//! # forcectl-core
//!
//! `#![no_std]`, allocation-free force/position control laws over nalgebra
//! fixed-size types. Every law follows one pattern (see `DESIGN.md`): a
//! `Params` value validated once (`new` returns [`ParamError`] on bad input),
//! a `State` value mutated by `update`, and an `update` that never fails or
//! panics: it saturates and reports status values instead.
//!
//! What is here:
//!
//! - [`controller`]: the [`Controller`](controller::Controller) trait every law implements.
//! - [`law`]: the control laws, one file each: [`impedance`], [`virtual_trajectory`],
//!   [`icft`] (impedance control with force tracking), [`mpa`] (model predictive force
//!   control by branch-and-bound with the fuzzy scaling machine), [`force_p`]
//!   (proportional force control through a position interface).
//! - [`model`]: the manipulator-model trait the laws are written against, and
//!   the analytic planar 2-link arm.
//! - [`record`]: how laws report their internals (and log messages their
//!   fields) without allocation.
//! - [`ft`]: force/torque sensor calibration, tool gravity compensation and tare.
//! - [`chain`]: serial chains up to a const capacity: kinematics, Jacobian, RNEA, CRBA,
//!   forward dynamics, allocation-free.
//! - [`safety`]: the safety supervisor: limits, NaN guard, watchdog, contact loss, latched reactions.
//! - [`presets`]: the papers' controllers with their published parameters.
//! - [`filter`]: first-order and second-order Butterworth low-pass filters.
//! - [`fuzzy`]: Mamdani and zero-order Sugeno fuzzy inference, const-generic capacities.
//! - [`plant`]: the [`Measurement`](plant::Measurement) a controller reads, the
//!   [`Command`](plant::Command) it writes and the [`Plant`](plant::Plant) between them.
//!
//! The crate builds for `thumbv7em-none-eabihf`; nothing in it allocates.
//! Comments cite the papers by the keys of `docs/references.md`
//! (`[BaptistaPredictive] eq. (13)`).
#![no_std]
// `!(a > b)` is how NaN-safe checks read here: NaN fails them on purpose.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
#![forbid(unsafe_code)]
#![warn(missing_docs)]
// A controller in its loop must not panic: no index or slice that can be out
// of range, no unwrap, expect or panic outside the tests (issue 18). Per-axis
// loops use iterators, or `linalg::Elem` (a defined value outside the vector)
// where the index is a validated axis; see `linalg`.
#![cfg_attr(
    not(test),
    deny(
        clippy::indexing_slicing,
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic
    )
)]

#[cfg(feature = "std")]
extern crate std;

pub mod chain;
pub mod controller;
pub mod error;
pub mod filter;
pub mod ft;
pub mod fuzzy;
pub mod law;
pub mod linalg;
pub mod model;
pub mod plant;
pub mod presets;
pub mod real;
pub mod record;
pub mod safety;

pub use controller::{Controller, Output};
pub use error::{ParamError, ParamErrorKind};
pub use real::Real;

/// Re-export of the nalgebra version the core is built against.
pub use nalgebra;
