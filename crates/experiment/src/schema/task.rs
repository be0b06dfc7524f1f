//! The `[task]` table: the phases of a contact task. Without it the
//! control law runs from the first period to the last (the published
//! scenarios start in or at contact). With it the run is
//!
//! ```text
//! approach ──(force > threshold)──▶ contact ──(t ≥ lift_off.start)──▶ unload ──▶ lift_off
//! ```
//!
//! - **approach**: a guarded move (`forcectl_core::law::guarded`) along the
//!   force axis, into the surface, at `speed`, the other task coordinates
//!   held, until the measured force along the force axis crosses
//!   `threshold`; the run stops (exit 3) if it has not after `max_distance`.
//! - **contact**: the control law, started from the state measured at the
//!   switch (its state is made then: a bumpless switch). The reference
//!   starts then too: `[reference]`'s times count from the contact, and the
//!   desired force starts at the force measured at the switch, its offset
//!   from the reference decaying over `ramp` seconds.
//! - **unload**: from `lift_off.start` (run time) the law goes on while its
//!   desired force falls to zero over `lift_off.unload` seconds (leaving a
//!   stiff surface at full force would release it in a millisecond).
//! - **lift_off**: a guarded move away from the surface from where the
//!   tool is, `distance` at `speed`.
//!
//! Each switch is a message on `/task`.

use serde::Deserialize;

/// `[task]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskSpec {
    /// `[task.approach]`: make contact first (default: start in contact).
    #[serde(default)]
    pub approach: Option<ApproachSpec>,
    /// `[task.lift_off]`: leave the surface at the end (default: stay).
    #[serde(default)]
    pub lift_off: Option<LiftOffSpec>,
}

/// `[task.approach]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ApproachSpec {
    /// Approach speed along the force axis, m/s (default 0.005: the impact
    /// force grows with it, about `v·√(k_e·m)` on a stiff surface).
    #[serde(default = "default_approach_speed")]
    pub speed: f64,
    /// Contact is made when the measured force along the force axis
    /// exceeds this, N (default 1; above the sensor's noise).
    #[serde(default = "default_threshold")]
    pub threshold: f64,
    /// Longest travel without contact, m (default 0.05): then the run stops.
    #[serde(default = "default_max_distance")]
    pub max_distance: f64,
    /// Blend from the force at the switch into the reference, s (default 0.2; 0: none).
    #[serde(default = "default_ramp")]
    pub ramp: f64,
    /// Torque interfaces: the bandwidth of the task-space tracking, Hz (default 10).
    #[serde(default = "default_bandwidth")]
    pub bandwidth: f64,
    /// Torque interfaces: its damping ratio (default 1).
    #[serde(default = "crate::schema::one")]
    pub damping_ratio: f64,
}

/// `[task.lift_off]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LiftOffSpec {
    /// When the lift-off starts (the unloading first), s of run time
    /// (default: so that it ends 0.1 s before the run does).
    #[serde(default)]
    pub start: Option<f64>,
    /// How long the desired force takes to fall to zero before the tool
    /// moves away, s (default 0.3; 0: at once).
    #[serde(default = "default_unload")]
    pub unload: f64,
    /// Speed away from the surface, m/s (default 0.01).
    #[serde(default = "default_lift_speed")]
    pub speed: f64,
    /// How far, m (default 0.005).
    #[serde(default = "default_lift_distance")]
    pub distance: f64,
    /// Torque interfaces: the bandwidth of the task-space tracking, Hz (default 10).
    #[serde(default = "default_bandwidth")]
    pub bandwidth: f64,
    /// Torque interfaces: its damping ratio (default 1).
    #[serde(default = "crate::schema::one")]
    pub damping_ratio: f64,
}

fn default_approach_speed() -> f64 {
    0.005
}
fn default_threshold() -> f64 {
    1.0
}
fn default_max_distance() -> f64 {
    0.05
}
fn default_ramp() -> f64 {
    0.2
}
fn default_bandwidth() -> f64 {
    10.0
}
fn default_unload() -> f64 {
    0.3
}
fn default_lift_speed() -> f64 {
    0.01
}
fn default_lift_distance() -> f64 {
    0.005
}
