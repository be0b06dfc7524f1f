//! # forcectl-sim
//!
//! A simulator to test forcectl controllers in: manipulator dynamics,
//! nonlinear contact with friction, time-varying environments and a force
//! sensor model, integrated with fixed-step RK4.
//!
//! - [`profile`]: piecewise time profiles (stiffness `k_e(t)`, wall location).
//! - [`contact`]: normal-force laws (seed 000 eq. 3, Hunt-Crossley, linear) and
//!   dry friction (eq. 4) with a smooth sign.
//! - [`surface`]: a planar surface (a line in the arm's plane) with penetration,
//!   normal and sliding direction.
//! - [`sensor`]: force-sensor model (seeded noise, bias, filter).
//! - [`integrate`]: the RK4 step.
//! - [`planar`]: the planar 2-link arm world, a [`Plant`](forcectl_core::plant::Plant).

// `!(a > b)` is how NaN-safe checks read here: NaN fails them on purpose.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod contact;
pub mod integrate;
pub mod planar;
pub mod profile;
pub mod sensor;
pub mod surface;

pub use forcectl_core as core;
