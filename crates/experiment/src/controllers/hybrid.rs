//! `kind = "hybrid"`: hybrid force/position control in joint space,
//! [LlamaPA10] eqs (7.18)-(7.25), with fixed gains (`gains = "fixed"`,
//! section 7.3) or with the fuzzy supervisor of `K_pf` (`gains = "fuzzy"`,
//! eqs (7.26)-(7.27), section 7.4) (`forcectl_core::law::hybrid`). Torque
//! interface.
//!
//! ```toml
//! [controller]
//! kind = "hybrid"
//! force_axis = "z"
//! gains = "fuzzy"                 # or "fixed" (then k_pf is required)
//! kp = [1250, 1750, 2750, 500, 500, 2500]  # K_pp per joint, 1/s² (Table 7.3)
//! kv = [100, 15, 12.5, 10, 200, 9000]      # K_vp per joint, 1/s (Table 7.3)
//! k_vf = 0.1                      # active damping K_vf, 1/s (Table 7.4)
//! k_if = 3.0                      # integral gain K_if, 1/s (Table 7.4)
//! # k_pf = 0.15                   # gains = "fixed" only: K_pf per joint (one or N)
//! coupling = true                 # the compensation term of eq. (7.18) (default)
//! projection = "printed"          # S_q·f_c* as printed (default), or "dual": S_qᵀ·f_c*
//! [controller.supervisor]         # gains = "fuzzy" only; these are the defaults (sec. 7.5.1)
//! centres = [0.5, 2.0, 4.0]       # ρ of FES, FEM, FEB, N
//! widths = [6.0, 0.5, 3.0]        # σ in exp(−((x − ρ)/σ)²), N (printed −6 for FES)
//! outputs = [0.1, 0.15, 0.2]      # θ of KpS, KpM, KpB
//! ```

use forcectl_config::ConfigError;
use forcectl_core::controller::TaskReference;
use forcectl_core::law::hybrid::{
    ForceGain, Hybrid, HybridGains, KpfSupervisor, Projection, CENTRES, OUTPUTS, SETS, WIDTHS,
};
use forcectl_core::model::Manipulator;
use serde::Deserialize;

use super::impedance::default_singular_damping;
use super::{Context, Driven, Kind, LoopController};
use crate::schema::Axes;
use crate::trajectory::Trajectory;

/// The `[controller]` keys of hybrid force/position control.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    /// `"fixed"` (section 7.3: `k_pf` given) or `"fuzzy"` (section 7.4:
    /// `K_pf` from the supervisor).
    pub gains: GainsSpec,
    /// Position gains `K_p` per joint (Table 7.3's `K_pp`), 1/s².
    pub kp: Axes,
    /// Velocity gains `K_v` per joint (Table 7.3's `K_vp`), 1/s.
    pub kv: Axes,
    /// Fixed force gain `K_pf` per joint (`gains = "fixed"` only).
    #[serde(default)]
    pub k_pf: Option<Axes>,
    /// Active damping `K_vf` per joint (Table 7.4), 1/s.
    pub k_vf: Axes,
    /// Integral force gain `K_if` per joint (Table 7.4), 1/s.
    pub k_if: Axes,
    /// The coupling compensation of eq. (7.18) (default on, as the chapter).
    #[serde(default = "yes")]
    pub coupling: bool,
    /// How `f_c*` is projected in eqs (7.22)-(7.23): `"printed"` (`S_q`, the
    /// default) or `"dual"` (`S_qᵀ`).
    #[serde(default)]
    pub projection: ProjectionSpec,
    /// The fuzzy supervisor of `K_pf` (`gains = "fuzzy"` only; default the
    /// chapter's).
    #[serde(default)]
    pub supervisor: Option<SupervisorSpec>,
    /// Damping of the least-squares Jacobian inverse near singularities.
    #[serde(default = "default_singular_damping")]
    pub singular_damping: f64,
}

fn yes() -> bool {
    true
}

/// `controller.gains`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GainsSpec {
    /// Fixed `K_pf` (`controller.k_pf`).
    Fixed,
    /// `K_pf` from the fuzzy supervisor (`controller.supervisor`).
    Fuzzy,
}

/// `controller.projection`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ProjectionSpec {
    /// `S_q·f_c*`, as printed.
    #[default]
    Printed,
    /// `S_qᵀ·f_c*`.
    Dual,
}

/// `[controller.supervisor]`: [LlamaPA10] sec. 7.5.1's fuzzy system.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SupervisorSpec {
    /// Centres `ρ` of FES, FEM, FEB, N.
    #[serde(default = "centres")]
    pub centres: [f64; SETS],
    /// Widths `σ` of FES, FEM, FEB in the chapter's `exp(−((x − ρ)/σ)²)`, N, `> 0`.
    #[serde(default = "widths")]
    pub widths: [f64; SETS],
    /// Singleton outputs `θ` of KpS, KpM, KpB.
    #[serde(default = "outputs")]
    pub outputs: [f64; SETS],
}

fn centres() -> [f64; SETS] {
    CENTRES
}
fn widths() -> [f64; SETS] {
    WIDTHS
}
fn outputs() -> [f64; SETS] {
    OUTPUTS
}

impl Default for SupervisorSpec {
    fn default() -> Self {
        Self {
            centres: CENTRES,
            widths: WIDTHS,
            outputs: OUTPUTS,
        }
    }
}

/// Builds the hybrid controller.
pub fn build<const N: usize>(
    s: &Spec,
    c: &Context<N>,
) -> Result<Box<dyn LoopController<N>>, ConfigError> {
    let joints = if N == 1 {
        "one joint".to_string()
    } else {
        format!("joints 1-{N}")
    };
    let axes = |key: &str, a: &Axes| c.cx.axes::<N>(&format!("controller.{key}"), a, &joints);
    let k_pf = match (s.gains, &s.k_pf, &s.supervisor) {
        (GainsSpec::Fixed, Some(k), None) => ForceGain::Fixed(axes("k_pf", k)?),
        (GainsSpec::Fixed, None, _) => {
            return Err(c.err(
                "gains",
                "gains = \"fixed\" needs controller.k_pf (the force gain K_pf per joint)",
            ))
        }
        (GainsSpec::Fixed, Some(_), Some(_)) => {
            return Err(c.err(
                "supervisor",
                "is used only with gains = \"fuzzy\" (here gains = \"fixed\")",
            ))
        }
        (GainsSpec::Fuzzy, Some(_), _) => return Err(c.err(
            "k_pf",
            "is used only with gains = \"fixed\": with gains = \"fuzzy\" the supervisor sets K_pf",
        )),
        (GainsSpec::Fuzzy, None, sup) => {
            let sup = sup.clone().unwrap_or_default();
            let built = KpfSupervisor::new(sup.centres, sup.widths, sup.outputs).map_err(|e| {
                c.cx.param(
                    e,
                    &[
                        ("centres", "controller.supervisor.centres"),
                        ("widths", "controller.supervisor.widths"),
                        ("outputs", "controller.supervisor.outputs"),
                    ],
                    "controller.supervisor",
                )
            })?;
            ForceGain::Fuzzy(built)
        }
    };
    let gains = HybridGains {
        kp: axes("kp", &s.kp)?,
        kv: axes("kv", &s.kv)?,
        k_pf,
        k_vf: axes("k_vf", &s.k_vf)?,
        k_if: axes("k_if", &s.k_if)?,
    };
    let law = Hybrid::new(
        c.force_axis,
        gains,
        s.coupling,
        match s.projection {
            ProjectionSpec::Printed => Projection::Printed,
            ProjectionSpec::Dual => Projection::Dual,
        },
        c.dt,
        s.singular_damping,
        c.model.clone(),
    )
    .map_err(|e| {
        c.cx.param(
            e,
            &[
                ("kp", "controller.kp"),
                ("kv", "controller.kv"),
                ("k_pf", "controller.k_pf"),
                ("k_vf", "controller.k_vf"),
                ("k_if", "controller.k_if"),
                ("period", "run.control_period"),
                ("singular_damping", "controller.singular_damping"),
            ],
            "controller",
        )
    })?;
    Ok(Driven::<_, (), N>::boxed(law))
}

impl<const N: usize, R: Manipulator<f64, N>> Kind<N> for Hybrid<f64, N, R> {
    fn reference(&self, trajectory: &Trajectory, t: f64, _: f64) -> TaskReference<f64, N> {
        trajectory.task_reference(t)
    }
}
