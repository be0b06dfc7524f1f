//! `kind = "force_p"`: proportional force control through a position
//! interface, the fixed-gain baseline of [RobustAdaptiveImpedance]
//! (`forcectl_core::law::force_p`). The robot follows the joint set-points
//! with its position loop (`[robot.position_interface]`).

use forcectl_config::ConfigError;
use forcectl_core::controller::TaskReference;
use forcectl_core::law::force_p::ForceP;
use forcectl_core::model::Manipulator;
use serde::Deserialize;

use super::impedance::default_singular_damping;
use super::{Context, Driven, Interface, Kind, LoopController};
use crate::schema::Axes;
use crate::trajectory::Trajectory;

/// The `[controller]` keys of proportional force control.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    /// Force gain `k_pf`: task speed per newton of force error, m/(N·s)
    /// ([RobustAdaptiveImpedance]'s robot: 8 mm/(N·s)).
    pub force_gain: f64,
    /// Position gains on the other task axes, 1/s (the force axis's entry unused).
    #[serde(default)]
    pub position_gain: Axes,
    /// The largest task speed commanded per axis, m/s (rad/s on rotational axes).
    pub max_speed: f64,
    /// Damping of the least-squares Jacobian inverse near singularities, m.
    #[serde(default = "default_singular_damping")]
    pub singular_damping: f64,
}

/// Builds proportional force control.
pub fn build<const N: usize>(
    s: &Spec,
    c: &Context<N>,
) -> Result<Box<dyn LoopController<N>>, ConfigError> {
    let k_p =
        c.cx.axes::<N>("controller.position_gain", &s.position_gain, c.axis_names)?;
    let law = ForceP::new(
        c.force_axis,
        s.force_gain,
        k_p,
        s.max_speed,
        c.dt,
        s.singular_damping,
        c.model.clone(),
    )
    .map_err(|e| {
        c.cx.param(
            e,
            &[
                ("k_pf", "controller.force_gain"),
                ("k_p", "controller.position_gain"),
                ("max_speed", "controller.max_speed"),
                ("singular_damping", "controller.singular_damping"),
            ],
            "controller",
        )
    })?;
    Ok(Driven::<_, (), N>::boxed(law))
}

impl<const N: usize, R: Manipulator<f64, N>> Kind<N> for ForceP<f64, N, R> {
    const INTERFACE: Interface = Interface::Position;

    fn reference(&self, trajectory: &Trajectory, t: f64, _: f64) -> TaskReference<f64, N> {
        trajectory.task_reference(t)
    }
}
