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
//! - [`impedance`]: the second-order impedance law of seed 000, eqs (5)-(7).
//! - [`virtual_trajectory`]: the virtual position for force tracking, eqs (12)-(13).
//! - [`icft`]: impedance control with force tracking, eqs (7), (14)-(16).
//! - [`model`]: the manipulator-model trait the inverse-dynamics inner loop is
//!   written against, and the analytic planar 2-link arm.
//! - [`mpa`]: model predictive force control by branch-and-bound with the fuzzy scaling machine (seed 000 section 4).
//! - [`chain`]: serial chains up to a const capacity: kinematics, Jacobian, RNEA, CRBA,
//!   forward dynamics, allocation-free.
//! - [`safety`]: the safety supervisor: limits, NaN guard, watchdog, contact loss, latched reactions.
//! - [`presets`]: the papers' controllers with their published parameters (seed 000).
//! - [`filter`]: first-order and second-order Butterworth low-pass filters.
//! - [`fuzzy`]: Mamdani and zero-order Sugeno fuzzy inference (seeds 001-003), const-generic capacities.
//! - [`plant`]: the [`Measurement`](plant::Measurement) a controller reads, the
//!   [`Command`](plant::Command) it writes and the [`Plant`](plant::Plant) between them.
//!
//! The crate builds for `thumbv7em-none-eabihf`; nothing in it allocates.
#![no_std]
// `!(a > b)` is how NaN-safe checks read here: NaN fails them on purpose.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

#[cfg(feature = "std")]
extern crate std;

pub mod chain;
pub mod error;
pub mod filter;
pub mod fuzzy;
pub mod icft;
pub mod impedance;
pub mod linalg;
pub mod model;
pub mod mpa;
pub mod plant;
pub mod presets;
pub mod real;
pub mod safety;
pub mod virtual_trajectory;

pub use error::ParamError;
pub use real::Real;

/// Re-export of the nalgebra version the core is built against.
pub use nalgebra;
