//! What a controller reads and writes, and the plant trait that joins a
//! controller to a simulated or a real robot.
//!
//! The control loop talks to a [`Plant`] and never asks whether it is
//! simulated. A simulator can offer more, the ground truth the metrics of a
//! study want (the true contact force, the true tool pose), through a trait
//! of its own, [`GroundTruth`]: an extra, not part of the loop's contract.

use nalgebra::{SVector, UnitQuaternion, Vector3};

use crate::real::{is_finite, Real};

/// A force and a torque, as a 6-axis force/torque sensor reports them, in
/// the sensor's own frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wrench<T: Real> {
    /// Force `[f_x, f_y, f_z]`, N: the force the robot exerts on the
    /// environment (`f_e` of [BaptistaPredictive]).
    pub force: Vector3<T>,
    /// Torque `[m_x, m_y, m_z]` about the sensor frame's origin, N·m.
    pub torque: Vector3<T>,
}

impl<T: Real> Wrench<T> {
    /// No force, no torque.
    pub fn zero() -> Self {
        Self {
            force: Vector3::zeros(),
            torque: Vector3::zeros(),
        }
    }

    /// A pure force.
    pub fn from_force(force: Vector3<T>) -> Self {
        Self {
            force,
            torque: Vector3::zeros(),
        }
    }

    /// `[f_x, f_y, f_z, m_x, m_y, m_z]`.
    pub fn to_array(&self) -> [T; 6] {
        let (f, m) = (&self.force, &self.torque);
        [f.x, f.y, f.z, m.x, m.y, m.z]
    }

    /// From `[f_x, f_y, f_z, m_x, m_y, m_z]`.
    pub fn from_array(a: [T; 6]) -> Self {
        Self {
            force: Vector3::new(a[0], a[1], a[2]),
            torque: Vector3::new(a[3], a[4], a[5]),
        }
    }

    /// Every component finite.
    pub fn is_finite(&self) -> bool {
        self.force
            .iter()
            .chain(self.torque.iter())
            .all(|v| is_finite(*v))
    }
}

impl<T: Real> Default for Wrench<T> {
    fn default() -> Self {
        Self::zero()
    }
}

/// One sample of everything a controller of an `N`-joint robot reads.
///
/// The wrench is in the sensor's frame. Where that frame is (fixed to the
/// tool, or aligned with the base, as for robots that report a base-frame
/// wrench like a UR's `actual_TCP_force`, and forcectl's simulator) is the
/// robot model's knowledge: [`Manipulator::task_force`](crate::model::Manipulator::task_force)
/// turns it into the task-space force a control law works with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement<T: Real, const N: usize> {
    /// Time of the sample, s.
    pub time: T,
    /// Joint positions `q`, rad (m for prismatic joints).
    pub q: SVector<T, N>,
    /// Joint velocities `q̇`, rad/s.
    pub qd: SVector<T, N>,
    /// The force/torque sensor's reading, sensor frame.
    pub wrench: Wrench<T>,
}

impl<T: Real, const N: usize> Measurement<T, N> {
    /// Every value finite.
    pub fn is_finite(&self) -> bool {
        is_finite(self.time)
            && self.q.iter().chain(self.qd.iter()).all(|v| is_finite(*v))
            && self.wrench.is_finite()
    }
}

/// What a controller asks of the robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Command<T: Real, const N: usize> {
    /// Joint torques `τ`, N·m (torque-interface robots).
    Torque(SVector<T, N>),
    /// Joint position set-points, rad (position-interface robots).
    Position(SVector<T, N>),
}

impl<T: Real, const N: usize> Command<T, N> {
    /// The torques, or `None` for a position command.
    pub fn torque(&self) -> Option<&SVector<T, N>> {
        match self {
            Command::Torque(t) => Some(t),
            Command::Position(_) => None,
        }
    }

    /// The position set-points, or `None` for a torque command.
    pub fn position(&self) -> Option<&SVector<T, N>> {
        match self {
            Command::Position(q) => Some(q),
            Command::Torque(_) => None,
        }
    }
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

/// What a simulator knows and a controller does not, at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Truth<T: Real> {
    /// Time, s.
    pub time: T,
    /// Tool point, base frame, m (`z = 0` for planar arms).
    pub position: Vector3<T>,
    /// Tool velocity, base frame, m/s.
    pub velocity: Vector3<T>,
    /// Tool orientation, base frame (robots that have one).
    pub orientation: Option<UnitQuaternion<T>>,
    /// Normal contact force, N (0 without contact).
    pub normal_force: T,
    /// Friction force along the surface, N.
    pub friction_force: T,
    /// Penetration, m (negative: the distance to the surface; `-∞` without one).
    pub penetration: T,
    /// Contact stiffness in effect, N/m.
    pub stiffness: T,
}

/// A plant that can tell the truth: simulators.
pub trait GroundTruth<T: Real> {
    /// The ground truth now.
    fn truth(&self) -> Truth<T>;
}
