//! `kind = "admittance"`: discrete admittance force control with
//! feed-forward through a position interface, [PositionInterface] eqs (2)-(6)
//! (`forcectl_core::law::admittance`). The robot follows the joint
//! set-points with its position loop (`[robot.position_interface]`), and
//! the force loop runs at `run.control_period`, no faster than that loop.

use forcectl_config::ConfigError;
use forcectl_core::controller::TaskReference;
use forcectl_core::law::admittance::{Admittance, PositionTask};
use forcectl_core::model::Manipulator;
use serde::Deserialize;

use super::impedance::default_singular_damping;
use super::{Context, Driven, Interface, Kind, LoopController};
use crate::schema::Axes;
use crate::trajectory::Trajectory;

/// The keys every position-interface force loop shares (each kind's `Spec`
/// has them): how the set-point moves along the other task axes, the
/// feed-forward, the step limit.
#[derive(Debug, Clone, Copy)]
pub struct TaskSpec<'a> {
    /// `position_gain`.
    pub position_gain: &'a Axes,
    /// `max_speed`.
    pub max_speed: f64,
    /// `max_step`.
    pub max_step: f64,
    /// `feed_forward`.
    pub feed_forward: bool,
    /// `min_force`.
    pub min_force: f64,
    /// `forgetting`.
    pub forgetting: f64,
    /// `singular_damping`.
    pub singular_damping: f64,
}

/// Default on.
pub fn yes() -> bool {
    true
}
/// Default 1.
pub fn one() -> f64 {
    1.0
}
/// The default `forgetting`.
pub fn default_forgetting() -> f64 {
    0.95
}

/// The `[controller]` keys of the admittance controller.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    /// Virtual mass `M_d`, kg (= N·s²/m).
    pub mass: f64,
    /// Virtual damping `D_d`, N·s/m.
    pub damping: f64,
    /// Virtual stiffness `K_d`, N/m.
    pub stiffness: f64,
    /// Gains towards the target on the other task axes, 1/s (the force
    /// axis's entry unused).
    #[serde(default)]
    pub position_gain: Axes,
    /// The largest set-point speed along each other task axis, m/s
    /// ([PositionInterface]: 10 mm/s).
    pub max_speed: f64,
    /// The largest set-point step along the force axis per period, m.
    pub max_step: f64,
    /// The slope feed-forward of eq. (6) (default on).
    #[serde(default = "yes")]
    pub feed_forward: bool,
    /// The slope is learnt only above this contact force, N (default 1).
    #[serde(default = "one")]
    pub min_force: f64,
    /// Forgetting factor per period of the slope estimate, in (0, 1]
    /// (default 0.95).
    #[serde(default = "default_forgetting")]
    pub forgetting: f64,
    /// Damping of the least-squares Jacobian inverse near singularities, m.
    #[serde(default = "default_singular_damping")]
    pub singular_damping: f64,
}

impl Spec {
    fn task(&self) -> TaskSpec<'_> {
        TaskSpec {
            position_gain: &self.position_gain,
            max_speed: self.max_speed,
            max_step: self.max_step,
            feed_forward: self.feed_forward,
            min_force: self.min_force,
            forgetting: self.forgetting,
            singular_damping: self.singular_damping,
        }
    }
}

/// The task part of `s`, every value placed.
pub fn position_task<const N: usize>(
    s: TaskSpec,
    c: &Context<N>,
) -> Result<PositionTask<f64, N>, ConfigError> {
    let k_p =
        c.cx.axes::<N>("controller.position_gain", s.position_gain, c.axis_names)?;
    PositionTask::new(
        c.force_axis,
        k_p,
        s.max_speed,
        s.max_step,
        c.dt,
        s.feed_forward,
        s.min_force,
        s.forgetting,
        s.singular_damping,
    )
    .map_err(|e| {
        c.cx.param(
            e,
            &[
                ("k_p", "controller.position_gain"),
                ("max_speed", "controller.max_speed"),
                ("max_step", "controller.max_step"),
                ("min_force", "controller.min_force"),
                ("forgetting", "controller.forgetting"),
                ("singular_damping", "controller.singular_damping"),
                ("period", "run.control_period"),
            ],
            "controller",
        )
    })
}

/// Builds the admittance controller.
pub fn build<const N: usize>(
    s: &Spec,
    c: &Context<N>,
) -> Result<Box<dyn LoopController<N>>, ConfigError> {
    let task = position_task(s.task(), c)?;
    let law =
        Admittance::new(task, s.mass, s.damping, s.stiffness, c.model.clone()).map_err(|e| {
            c.cx.param(
                e,
                &[
                    ("m_d", "controller.mass"),
                    ("d_d", "controller.damping"),
                    ("k_d", "controller.stiffness"),
                ],
                "controller",
            )
        })?;
    Ok(Driven::<_, (), N>::boxed(law))
}

impl<const N: usize, R: Manipulator<f64, N>> Kind<N> for Admittance<f64, N, R> {
    const INTERFACE: Interface = Interface::Position;

    fn reference(&self, trajectory: &Trajectory, t: f64, _: f64) -> TaskReference<f64, N> {
        trajectory.task_reference(t)
    }
}
