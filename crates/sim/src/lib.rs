//! # forcectl-sim
//!
//! A simulator to test forcectl controllers in: manipulator dynamics,
//! nonlinear contact with friction, time-varying environments and a force
//! sensor model, integrated with fixed-step RK4.
//!
//! - [`profile`]: piecewise time profiles (stiffness `k_e(t)`, wall location).
//! - [`contact`]: normal-force laws ([BaptistaPredictive] eq. 3, Hunt-Crossley, linear) and
//!   dry friction (eq. 4) with a smooth sign.
//! - [`surface`]: a planar surface (a line in the arm's plane) with penetration,
//!   normal and sliding direction.
//! - [`sensor`]: force-sensor model (seeded noise, bias, filter).
//! - [`integrate`]: the RK4 step.
//! - [`planar`]: the planar 2-link arm world, a [`Plant`](forcectl_core::plant::Plant).
//! - [`servo`]: the joint position loop behind a position interface (rate-limited set-point, PD).
//! - [`urdf`]: serial chains ([`forcectl_core::chain::Chain`]) from URDF, base and tip by name.
//! - [`geometry`]: workpieces through parry: plane, inclined plane, box, 2-D contour of
//!   segments and arcs; penetration depth, normal, sliding direction.
//! - [`material`]: named contact material presets (stiffness, damping, friction).
//! - [`chain_world`]: a serial chain with a workpiece and sensor, a [`Plant`](forcectl_core::plant::Plant).
//! - [`sensor_model`]: sampled sensors (noise, bias, quantisation, rate, delay); the F/T
//!   calibration map, tool gravity compensation and tare are `forcectl_core::ft`.
//! - [`dh`]: serial chains from D-H tables (standard and modified/Craig); [LlamaPA10]'s PA10.
//!
//! Both worlds are [`Plant`](forcectl_core::plant::Plant)s with
//! [`GroundTruth`](forcectl_core::plant::GroundTruth) and [`EnvironmentFaults`].

// `!(a > b)` is how NaN-safe checks read here: NaN fails them on purpose.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod chain_world;
pub mod contact;
pub mod dh;
pub mod faults;
pub mod geometry;
pub mod integrate;
pub mod material;
pub mod planar;
pub mod profile;
pub mod sensor;
pub mod sensor_model;
pub mod servo;
pub mod surface;
pub mod urdf;

/// A simulated world whose environment can be made to fail (see [`faults`]).
pub trait EnvironmentFaults {
    /// A factor on the contact stiffness, and whether the surface exists at all.
    fn set_environment_faults(&mut self, stiffness_factor: f64, surface_present: bool);
}

/// The error of the simulated plants: they never fail.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("simulation fault")]
pub enum Never {}

impl Never {
    /// The value of a result that cannot be an error.
    pub fn ok<T>(r: Result<T, Never>) -> T {
        match r {
            Ok(v) => v,
            Err(never) => match never {},
        }
    }
}

pub use forcectl_core as core;
