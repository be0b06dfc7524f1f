//! The `[safety]` table and `[[faults]]`.

use serde::Deserialize;

use super::values::{Axes, BoxSpec};

/// The `[safety]` table. Every limit has a conservative default; set a
/// limit to `inf` to disable it, or `enabled = false` for no supervisor.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SafetySpec {
    /// Supervise the loop (default true).
    #[serde(default = "yes")]
    pub enabled: bool,
    /// `|f_i|` per task axis, N (default 100).
    #[serde(default = "default_force_max")]
    pub force_max: Axes,
    /// `‖f‖`, N (default 100).
    #[serde(default = "default_force_norm_max")]
    pub force_norm_max: f64,
    /// `‖Δf‖/Δt`, N/s (default 20000).
    #[serde(default = "default_force_rate_max")]
    pub force_rate_max: f64,
    /// Workspace box of the tool in task coordinates, m (default: none).
    #[serde(default)]
    pub workspace: Option<BoxSpec>,
    /// Joint position limits, rad (default: none for planar arms, the
    /// URDF's limits for URDF robots).
    #[serde(default)]
    pub joint_position: Option<BoxSpec>,
    /// `|q̇_i|`, rad/s (default 5).
    #[serde(default = "default_joint_velocity_max")]
    pub joint_velocity_max: Axes,
    /// `|τ_i|`, N·m (default 500).
    #[serde(default = "default_torque_max")]
    pub torque_max: Axes,
    /// Position-command step per period, rad (default 0.05).
    #[serde(default = "default_command_step_max")]
    pub command_step_max: Axes,
    /// Watchdog on the measurement's age, s (default: 5 control periods).
    #[serde(default)]
    pub measurement_timeout: Option<f64>,
    /// Contact-loss detection (default on: 0.2 N, 0.2 s).
    #[serde(default)]
    pub contact_loss: ContactLossSpec,
    /// The reaction (default: retract 2 cm at 5 cm/s).
    #[serde(default)]
    pub reaction: ReactionSpec,
    /// How long the reaction runs before the run stops, s (default 0.5).
    #[serde(default = "default_stop_after")]
    pub stop_after: f64,
}

fn yes() -> bool {
    true
}
fn default_force_max() -> Axes {
    Axes::splat(100.0)
}
fn default_force_norm_max() -> f64 {
    100.0
}
fn default_force_rate_max() -> f64 {
    20000.0
}
fn default_joint_velocity_max() -> Axes {
    Axes::splat(5.0)
}
fn default_torque_max() -> Axes {
    Axes::splat(500.0)
}
fn default_command_step_max() -> Axes {
    Axes::splat(0.05)
}
fn default_stop_after() -> f64 {
    0.5
}

impl Default for SafetySpec {
    fn default() -> Self {
        Self {
            enabled: true,
            force_max: default_force_max(),
            force_norm_max: default_force_norm_max(),
            force_rate_max: default_force_rate_max(),
            workspace: None,
            joint_position: None,
            joint_velocity_max: default_joint_velocity_max(),
            torque_max: default_torque_max(),
            command_step_max: default_command_step_max(),
            measurement_timeout: None,
            contact_loss: ContactLossSpec::default(),
            reaction: ReactionSpec::default(),
            stop_after: default_stop_after(),
        }
    }
}

/// `safety.contact_loss`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactLossSpec {
    /// Below this normal force there is no contact, N (default 0.2).
    #[serde(default = "default_contact_force")]
    pub force: f64,
    /// How long a loss may last, s (default 0.2).
    #[serde(default = "default_contact_loss_time")]
    pub duration: f64,
}

fn default_contact_force() -> f64 {
    0.2
}
fn default_contact_loss_time() -> f64 {
    0.2
}

impl Default for ContactLossSpec {
    fn default() -> Self {
        Self {
            force: default_contact_force(),
            duration: default_contact_loss_time(),
        }
    }
}

/// `safety.reaction`: what drives the robot once a fault is latched.
#[derive(Debug, Clone, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum ReactionSpec {
    /// Hold the task position of the moment of the fault.
    Hold {
        /// Task stiffness, N/m (default 2000).
        #[serde(default = "default_reaction_stiffness")]
        stiffness: f64,
        /// Task damping, N·s/m (default 200).
        #[serde(default = "default_reaction_damping")]
        damping: f64,
    },
    /// Retract along the surface normal (away from it) by `distance` at
    /// `speed`, then hold (the default).
    Retract {
        /// Distance, m (default 0.02).
        #[serde(default = "default_retract_distance")]
        distance: f64,
        /// Speed, m/s (default 0.05).
        #[serde(default = "default_retract_speed")]
        speed: f64,
        /// Task stiffness, N/m (default 2000).
        #[serde(default = "default_reaction_stiffness")]
        stiffness: f64,
        /// Task damping, N·s/m (default 200).
        #[serde(default = "default_reaction_damping")]
        damping: f64,
    },
    /// Joint damping with gravity compensation.
    DampedStop {
        /// Joint damping, N·m·s/rad (default 200).
        #[serde(default = "default_reaction_damping")]
        damping: f64,
    },
}

impl ReactionSpec {
    /// The reaction's name.
    pub fn name(&self) -> &'static str {
        match self {
            ReactionSpec::Hold { .. } => "hold",
            ReactionSpec::Retract { .. } => "retract",
            ReactionSpec::DampedStop { .. } => "damped_stop",
        }
    }

    /// The damping of the reaction's spring (or of the joints), as given.
    pub fn damping(&self) -> f64 {
        match *self {
            ReactionSpec::Hold { damping, .. }
            | ReactionSpec::Retract { damping, .. }
            | ReactionSpec::DampedStop { damping } => damping,
        }
    }
}

fn default_retract_distance() -> f64 {
    0.02
}
fn default_retract_speed() -> f64 {
    0.05
}
fn default_reaction_stiffness() -> f64 {
    2000.0
}
fn default_reaction_damping() -> f64 {
    200.0
}

impl Default for ReactionSpec {
    fn default() -> Self {
        ReactionSpec::Retract {
            distance: default_retract_distance(),
            speed: default_retract_speed(),
            stiffness: default_reaction_stiffness(),
            damping: default_reaction_damping(),
        }
    }
}

/// One `[[faults]]` entry: when, for how long, and what (`kind`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultSpec {
    /// When, s.
    pub start: f64,
    /// For how long, s (default: to the end).
    #[serde(default)]
    pub duration: Option<f64>,
    /// What goes wrong.
    pub fault: FaultKindSpec,
}

/// Kinds of injected fault.
#[derive(Debug, Clone, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum FaultKindSpec {
    /// The measurement stops updating.
    SensorDropout,
    /// `value` added to the sensor's reading (a spike when short).
    Spike {
        /// Added force, N: `[f_x, f_y]` (planar), `[f_x, f_y, f_z]`, the
        /// wrench `[f_x, f_y, f_z, m_x, m_y, m_z]`, or one number for every
        /// force component; sensor frame.
        value: Axes,
    },
    /// Force samples read NaN.
    Nan,
    /// `value` (as for `spike`) added from `start` on.
    BiasJump {
        /// Added force, N (see `spike`).
        value: Axes,
    },
    /// Stiffness multiplied by `factor` (simulation).
    StiffnessJump {
        /// Factor on k_e.
        factor: f64,
    },
    /// The surface disappears (simulation).
    WallDisappears,
    /// Measurements `delay` seconds late.
    DelaySpike {
        /// Delay, s.
        delay: f64,
    },
}

impl FaultKindSpec {
    /// The fault acts on the simulated environment, not on the measurement.
    pub fn is_environmental(&self) -> bool {
        matches!(
            self,
            FaultKindSpec::StiffnessJump { .. } | FaultKindSpec::WallDisappears
        )
    }
}
