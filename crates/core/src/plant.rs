//! What a controller reads and writes, and the plant trait that joins a
//! controller to a simulated or a real robot.

use nalgebra::SVector;

use crate::real::Real;

/// One sample of everything a controller of an `N`-joint robot reads.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement<T: Real, const N: usize> {
    /// Time of the sample, s.
    pub time: T,
    /// Joint positions `q`, rad (m for prismatic joints).
    pub q: SVector<T, N>,
    /// Joint velocities `q̇`, rad/s.
    pub qd: SVector<T, N>,
    /// Contact force in task space as the force sensor reports it: the force
    /// the robot exerts on the environment (`f_e` of seed 000), N.
    pub force: SVector<T, N>,
}

/// What a controller asks of the robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Command<T: Real, const N: usize> {
    /// Joint torques `τ`, N·m (torque-interface robots).
    Torque(SVector<T, N>),
    /// Joint position set-points, rad (position-interface robots).
    Position(SVector<T, N>),
}

/// A robot (simulated or real) seen from the control loop: read a
/// measurement, apply a command, advance one control period.
pub trait Plant<T: Real, const N: usize> {
    /// A device or simulation fault.
    type Error;
    /// The latest measurement.
    fn measure(&mut self) -> Result<Measurement<T, N>, Self::Error>;
    /// Applies a command, held until the next one (zero-order hold).
    fn apply(&mut self, command: &Command<T, N>) -> Result<(), Self::Error>;
    /// Advances by `dt` seconds (simulates, or waits for the next cycle).
    fn advance(&mut self, dt: T) -> Result<(), Self::Error>;
}
