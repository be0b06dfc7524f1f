//! `kind = "icft"`: impedance control with force tracking,
//! [BaptistaPredictive] section 3.2 (`forcectl_core::law::icft`).

use forcectl_config::ConfigError;
use forcectl_core::controller::TaskReference;
use forcectl_core::law::icft::Icft;
use forcectl_core::law::virtual_trajectory::{Stiffness, VirtualTrajectory};
use forcectl_core::model::Manipulator;
use serde::Deserialize;

use super::impedance::{default_singular_damping, inner_loop, ImpedanceSpec, PdSpec};
use super::{Context, Driven, Kind, LoopController};
use crate::trajectory::Trajectory;

/// The `[controller]` keys of ICFT.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    /// The controller's estimate `x_e` of the surface location along the
    /// force axis (task coordinates), m.
    pub surface_estimate: f64,
    /// Known stiffness `k_e` (N/m) for eq. (12); omit for eq. (13).
    #[serde(default)]
    pub stiffness_estimate: Option<f64>,
    /// Forces at or below this count as no contact in eq. (13), N.
    #[serde(default = "default_min_force")]
    pub min_force: f64,
    /// Damping of the least-squares Jacobian inverse near singularities, m.
    #[serde(default = "default_singular_damping")]
    pub singular_damping: f64,
    /// Target impedance.
    pub impedance: ImpedanceSpec,
    /// PD compensation of eq. (14).
    #[serde(default)]
    pub pd: PdSpec,
}

/// The default `min_force`, N.
pub fn default_min_force() -> f64 {
    1e-3
}

/// The virtual trajectory of eqs (12)-(13) on the force axis.
pub fn virtual_trajectory<const N: usize>(
    c: &Context<N>,
    k_d: f64,
    surface_estimate: f64,
    stiffness_estimate: Option<f64>,
    min_force: f64,
) -> Result<VirtualTrajectory<f64>, ConfigError> {
    let stiffness = match stiffness_estimate {
        Some(k) => Stiffness::Known(k),
        None => Stiffness::Unknown,
    };
    VirtualTrajectory::new(k_d, surface_estimate, stiffness, min_force).map_err(|e| {
        c.cx.param(
            e,
            &[
                ("k_d", "controller.impedance.stiffness"),
                ("x_e", "controller.surface_estimate"),
                ("k_e", "controller.stiffness_estimate"),
                ("min_force", "controller.min_force"),
            ],
            "controller",
        )
    })
}

/// Builds ICFT.
pub fn build<const N: usize>(
    s: &Spec,
    c: &Context<N>,
) -> Result<Box<dyn LoopController<N>>, ConfigError> {
    let inner = inner_loop(c, &s.impedance, &s.pd, s.singular_damping)?;
    let k_d = inner.impedance().k_d()[c.force_axis];
    let trajectory = virtual_trajectory(
        c,
        k_d,
        s.surface_estimate,
        s.stiffness_estimate,
        s.min_force,
    )?;
    Ok(Driven::<_, (), N>::boxed(Icft {
        inner,
        trajectory,
        model: c.model.clone(),
    }))
}

impl<const N: usize, R: Manipulator<f64, N>> Kind<N> for Icft<f64, N, R> {
    fn reference(&self, trajectory: &Trajectory, t: f64, _: f64) -> TaskReference<f64, N> {
        trajectory.task_reference(t)
    }
}
