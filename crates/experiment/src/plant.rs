//! What the run loop drives: any core [`Plant`], seen through one
//! object-safe trait, with the simulator's extras (ground truth,
//! environment faults) when it has them.
//!
//! - [`Simulated`] wraps a simulator (a [`Plant`] with [`GroundTruth`] and
//!   [`EnvironmentFaults`]): the metrics then score the true contact force.
//! - [`Measured`] wraps any other plant (a device, a replay): the metrics
//!   score what the sensor measured, and say so (`force_source = "measured"`).
//! - [`Replay`] is a plant that plays back the measurements of a log.

use std::fmt::Display;
use std::path::Path;

use forcectl_core::plant::{Command, GroundTruth, Measurement, Plant, Truth, Wrench};
use forcectl_log::ReadLog;
use forcectl_sim::{EnvironmentFaults, Never};
use nalgebra::{SVector, UnitQuaternion, Vector3};

/// Where the tool is and how it moves, from joint positions and velocities:
/// the observation of plants without ground truth.
pub trait Kinematics<const N: usize>: Send {
    /// Tool point (base frame, m), its velocity (m/s) and orientation.
    fn tool(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
    ) -> (Vector3<f64>, Vector3<f64>, Option<UnitQuaternion<f64>>);

    /// Each joint's frame in the base frame, base to tip, as (origin, m;
    /// orientation `[x, y, z, w]`): what the log's 3D view draws. `None`
    /// when the robot has no links to show.
    fn links(&self, _q: &SVector<f64, N>) -> Option<[([f64; 3], [f64; 4]); N]> {
        None
    }

    /// The surface the robot works on, as a box for the 3D view (`None`:
    /// none, or a shape the view does not draw).
    fn surface(&self) -> Option<SurfaceBox> {
        None
    }
}

/// A surface drawn as a thin box whose face towards the robot is the
/// surface, base frame (the 3D view's: see [`forcectl_log::view`]).
pub use forcectl_log::view::SurfaceBox;

/// A plant fault: the run stops with this reason (exit code 3).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct PlantError(pub String);

/// A plant as the run loop drives it.
pub trait LoopPlant<const N: usize>: Send {
    /// The latest measurement.
    fn measure(&mut self) -> Result<Measurement<f64, N>, PlantError>;
    /// Applies a command until the next one.
    fn apply(&mut self, command: &Command<f64, N>) -> Result<(), PlantError>;
    /// Advances one control period of `dt` seconds.
    fn advance(&mut self, dt: f64) -> Result<(), PlantError>;
    /// The ground truth, when the plant knows it (simulators).
    fn truth(&self) -> Option<Truth<f64>>;
    /// Environment faults, when the plant simulates an environment;
    /// `false` if it cannot.
    fn set_environment_faults(&mut self, stiffness_factor: f64, surface_present: bool) -> bool;
}

/// A simulator: truth and environment faults available.
pub struct Simulated<W>(pub W);

impl<W, const N: usize> LoopPlant<N> for Simulated<W>
where
    W: Plant<f64, N, Error = Never> + GroundTruth<f64> + EnvironmentFaults + Send,
{
    fn measure(&mut self) -> Result<Measurement<f64, N>, PlantError> {
        Ok(Never::ok(self.0.measure()))
    }
    fn apply(&mut self, command: &Command<f64, N>) -> Result<(), PlantError> {
        Never::ok(self.0.apply(command));
        Ok(())
    }
    fn advance(&mut self, dt: f64) -> Result<(), PlantError> {
        Never::ok(self.0.advance(dt));
        Ok(())
    }
    fn truth(&self) -> Option<Truth<f64>> {
        Some(self.0.truth())
    }
    fn set_environment_faults(&mut self, stiffness_factor: f64, surface_present: bool) -> bool {
        self.0
            .set_environment_faults(stiffness_factor, surface_present);
        true
    }
}

/// Any plant, known only by what it measures.
pub struct Measured<P>(pub P);

impl<P, const N: usize> LoopPlant<N> for Measured<P>
where
    P: Plant<f64, N> + Send,
    P::Error: Display,
{
    fn measure(&mut self) -> Result<Measurement<f64, N>, PlantError> {
        self.0.measure().map_err(|e| PlantError(e.to_string()))
    }
    fn apply(&mut self, command: &Command<f64, N>) -> Result<(), PlantError> {
        self.0.apply(command).map_err(|e| PlantError(e.to_string()))
    }
    fn advance(&mut self, dt: f64) -> Result<(), PlantError> {
        self.0.advance(dt).map_err(|e| PlantError(e.to_string()))
    }
    fn truth(&self) -> Option<Truth<f64>> {
        None
    }
    fn set_environment_faults(&mut self, _: f64, _: bool) -> bool {
        false
    }
}

/// A plant that plays back the measurements of a recorded log (its
/// `/robot/joint_state` and `/sensor/wrench`, as the recorded controller saw
/// them: faults included, with their time stamps), one per period, whatever
/// it is commanded: the controller runs open loop on recorded data. What it
/// was commanded is kept ([`commands`](Self::commands)).
#[derive(Debug, Clone)]
pub struct Replay<const N: usize> {
    samples: Vec<Measurement<f64, N>>,
    next: usize,
    commands: Vec<Command<f64, N>>,
}

/// The replay has no more samples.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("the replayed log ends after {samples} samples (t = {end} s)")]
pub struct ReplayEnded {
    /// Samples in the log.
    pub samples: usize,
    /// The time of the last.
    pub end: f64,
}

impl<const N: usize> Replay<N> {
    /// The measurements of `log` (read from `path`, named in errors),
    /// which must hold `N` joints.
    pub fn from_log(log: &ReadLog, path: &Path) -> Result<Self, String> {
        let empty = Vec::new();
        let get = |t: &str| log.messages.get(t).unwrap_or(&empty);
        let (joints, wrenches) = (get("/robot/joint_state"), get("/sensor/wrench"));
        if joints.is_empty() {
            return Err(format!(
                "{}: no /robot/joint_state messages to replay",
                path.display()
            ));
        }
        if joints.len() != wrenches.len() {
            return Err(format!(
                "{}: {} /robot/joint_state messages but {} /sensor/wrench ones",
                path.display(),
                joints.len(),
                wrenches.len()
            ));
        }
        let mut samples = Vec::with_capacity(joints.len());
        for (i, ((tj, js), (tw, w))) in joints.iter().zip(wrenches).enumerate() {
            if tj != tw {
                return Err(format!(
                    "{}: message {i} of /robot/joint_state (t = {} ns) and of /sensor/wrench (t = {} ns) are not of one period",
                    path.display(),
                    tj,
                    tw
                ));
            }
            let nums = |v: &serde_json::Value, k: &str| -> Vec<f64> {
                v.get(k)
                    .and_then(|a| a.as_array())
                    .map(|a| a.iter().map(|x| x.as_f64().unwrap_or(f64::NAN)).collect())
                    .unwrap_or_default()
            };
            let (q, qd) = (nums(js, "position"), nums(js, "velocity"));
            if q.len() != N || qd.len() != N {
                return Err(format!(
                    "{}: the log's robot has {} joints, the experiment's {N}",
                    path.display(),
                    q.len()
                ));
            }
            let (f, m) = (nums(w, "force"), nums(w, "torque"));
            if f.len() != 3 || m.len() != 3 {
                return Err(format!(
                    "{}: /sensor/wrench message {i} has no 3-D force and torque",
                    path.display()
                ));
            }
            let time = |k: &str| js.get(k).and_then(|t| t.as_f64());
            samples.push(Measurement {
                // the sample's own stamp (late under a recorded delay), else the period's time
                time: time("stamp").or_else(|| time("t")).unwrap_or(f64::NAN),
                q: SVector::from_column_slice(&q),
                qd: SVector::from_column_slice(&qd),
                wrench: Wrench {
                    force: Vector3::new(f[0], f[1], f[2]),
                    torque: Vector3::new(m[0], m[1], m[2]),
                },
            });
        }
        Ok(Self::new(samples))
    }

    /// A replay of `samples`, in order.
    pub fn new(samples: Vec<Measurement<f64, N>>) -> Self {
        let commands = Vec::with_capacity(samples.len());
        Self {
            samples,
            next: 0,
            commands,
        }
    }

    /// How many samples there are.
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// No samples.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// The commands applied so far.
    pub fn commands(&self) -> &[Command<f64, N>] {
        &self.commands
    }

    fn ended(&self) -> ReplayEnded {
        ReplayEnded {
            samples: self.samples.len(),
            end: self.samples.last().map_or(0.0, |m| m.time),
        }
    }
}

impl<const N: usize> Plant<f64, N> for Replay<N> {
    type Error = ReplayEnded;

    fn measure(&mut self) -> Result<Measurement<f64, N>, ReplayEnded> {
        self.samples
            .get(self.next)
            .copied()
            .ok_or_else(|| self.ended())
    }

    fn apply(&mut self, command: &Command<f64, N>) -> Result<(), ReplayEnded> {
        self.commands.push(*command);
        Ok(())
    }

    fn advance(&mut self, _: f64) -> Result<(), ReplayEnded> {
        self.next += 1;
        Ok(())
    }
}
