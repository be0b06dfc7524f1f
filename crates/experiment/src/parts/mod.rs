//! Builders of what robot kinds have in common: the contact of
//! `[environment]`, the simulated sensor, the trajectory of `[reference]`,
//! time profiles. Each validates its values and places its errors.

mod contact;
mod reference;
mod sensor;

use forcectl_core::model::Manipulator;
use nalgebra::SVector;

pub use contact::{contact_parts, profile, ContactParts};
pub use reference::trajectory;
pub use sensor::force_sensor;

/// The diagonal of the mass matrix at `q`: what a joint's position loop sees.
pub fn joint_inertia<const N: usize, M: Manipulator<f64, N>>(
    model: &M,
    q: &SVector<f64, N>,
) -> SVector<f64, N> {
    let m = model.mass_matrix(q);
    SVector::from_fn(|i, _| m[(i, i)])
}
