//! The sections of an experiment file that do not depend on a robot or a
//! controller kind: TOML deserialised into typed values. Every table
//! rejects keys that do not belong to it; a section that has kinds (a
//! surface, a reference, a fault, the supervisor's reaction) is a tagged
//! enum, so a key of another kind is refused at its place. What the types
//! cannot say (counts per axis, ranges, relations between keys) is checked
//! once, when the experiment is built ([`crate::build`]). The whole file is
//! [`crate::experiment::Experiment`].

mod environment;
mod safety;
mod task;
mod values;

use serde::Deserialize;

pub use environment::*;
pub use safety::*;
pub use task::*;
pub use values::*;

/// The `[run]` table.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSpec {
    /// Length of the run, s.
    pub duration: f64,
    /// Control period, s.
    pub control_period: f64,
    /// Pace the loop to the wall clock (needed with real devices).
    #[serde(default)]
    pub realtime: bool,
    /// Run the loop's thread at this SCHED_FIFO real-time priority, 1..99
    /// (Linux and other POSIX systems; refused by the OS without the
    /// right, e.g. CAP_SYS_NICE or an rtprio limit).
    #[serde(default)]
    pub priority: Option<i64>,
    /// RK4 steps per control period in simulation.
    #[serde(default = "default_substeps")]
    pub substeps: u32,
    /// How often the log carries the 3D view (`/tf` link frames, `/scene`
    /// arm, surface and contact force for Foxglove), Hz; 0: never. At most
    /// once per control period.
    #[serde(default = "default_scene_rate")]
    pub scene_rate: f64,
}

fn default_scene_rate() -> f64 {
    50.0
}

fn default_substeps() -> u32 {
    10
}

/// `controller.model`: the controller's estimate of the robot (the inner
/// loop of [BaptistaPredictive] eq. (16)).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InnerModelSpec {
    /// Factor on the mass matrix ([BaptistaPredictive]: 0.8).
    #[serde(default = "one")]
    pub inertia_scale: f64,
    /// Factor on gravity ([BaptistaPredictive]: 0.8).
    #[serde(default = "one")]
    pub gravity_scale: f64,
    /// Factor on Coriolis terms ([BaptistaPredictive]: 0, neglected).
    #[serde(default = "one")]
    pub coriolis_scale: f64,
}

pub(crate) fn one() -> f64 {
    1.0
}

impl Default for InnerModelSpec {
    fn default() -> Self {
        Self {
            inertia_scale: 1.0,
            gravity_scale: 1.0,
            coriolis_scale: 1.0,
        }
    }
}

/// The `[metrics]` table.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MetricsSpec {
    /// Evaluation window `[t0, t1]`, s (default: the whole run).
    #[serde(default)]
    pub window: Option<[f64; 2]>,
    /// A desired force above this (N) requires contact: `contact_lost_s`
    /// counts the time without it, and the supervisor watches for its loss
    /// (default 0.001 N).
    #[serde(default = "default_contact_force")]
    pub contact_force: f64,
}

fn default_contact_force() -> f64 {
    1e-3
}

impl Default for MetricsSpec {
    fn default() -> Self {
        Self {
            window: None,
            contact_force: default_contact_force(),
        }
    }
}

/// The `[replay]` table: the measurements of a recorded log drive the loop.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReplaySpec {
    /// The MCAP log (written by `forcectl run`), relative to the experiment file.
    pub log: String,
}
