//! What a robot kind reads of an experiment and what it builds: its plant
//! and model over its own task dimension `N`, handed to an [`Assembler`]
//! that builds the rest of the run around them (the robot kinds know
//! nothing of controllers, supervisors or the run loop).

use forcectl_config::ConfigError;
use nalgebra::{Matrix3, SVector, Vector3};

use crate::model::Model;
use crate::plant::{Kinematics, LoopPlant};
use crate::schema::{Axis, EnvironmentSpec, ReferenceSpec, SensorSpec};
use crate::trajectory::Trajectory;

/// The sections of an experiment a robot kind builds its plant from.
pub struct Inputs<'a> {
    /// `[environment]`.
    pub environment: Option<&'a EnvironmentSpec>,
    /// `[sensor]`.
    pub sensor: &'a SensorSpec,
    /// `[reference]`.
    pub reference: &'a ReferenceSpec,
    /// `controller.force_axis`.
    pub force_axis: Axis,
    /// `controller.task_frame`.
    pub task_frame: Option<[f64; 3]>,
    /// RK4 steps per control period.
    pub substeps: usize,
    /// The control period, s.
    pub dt: f64,
    /// The run's length, s.
    pub duration: f64,
}

/// What a robot kind builds.
pub struct Robot<const N: usize> {
    /// The simulated plant.
    pub plant: Box<dyn LoopPlant<N>>,
    /// The exact model (kinematics, dynamics) the controller's estimate starts from.
    pub model: Model<N>,
    /// The tool's pose from joint positions (plants without ground truth).
    pub kinematics: Box<dyn Kinematics<N>>,
    /// Joint names, base to tip.
    pub joint_names: Vec<String>,
    /// Task axes, for messages (`"x, y"`).
    pub axis_names: &'static str,
    /// Coordinates of the position reference: 2 (planar) or 3.
    pub position_dims: usize,
    /// The task frame in the base frame.
    pub frame: Matrix3<f64>,
    /// Desired force and motion.
    pub trajectory: Trajectory,
    /// Joint positions at the start.
    pub q0: SVector<f64, N>,
    /// The joint limits (the supervisor's default joint box).
    pub joint_box: (SVector<f64, N>, SVector<f64, N>),
    /// Away from the surface, in task coordinates (the retract reaction).
    pub retract: SVector<f64, N>,
    /// The surface's normal into the material at the start, task
    /// coordinates (`None` without a surface).
    pub normal: Option<Vector3<f64>>,
    /// Factors on the supervisor's reaction gains per task axis.
    pub reaction_weights: SVector<f64, N>,
}

/// Builds a run around a robot, whatever its task dimension.
pub trait Assembler {
    /// What it builds.
    type Output;
    /// Builds it around `robot`.
    fn assemble<const N: usize>(self, robot: Robot<N>) -> Result<Self::Output, ConfigError>;
}
