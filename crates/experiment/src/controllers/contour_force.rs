//! `kind = "contour_force"`: force control along an unknown 2-D contour
//! through a position (or velocity) interface, in a task frame that follows
//! the contour ([RobustAdaptiveImpedance] sections 5-7,
//! `forcectl_core::law::adaptive_force`). `gains = "fixed"` is the paper's
//! fixed-gain P controller (force gain `k_pf`, tracking gain `k_t`);
//! `gains = "adaptive"` its position-based adaptive force controller
//! (eqs 22, 31-40) for both the force and the tracking direction.
//!
//! The tool presses `reference.force` along the frame's normal and moves
//! along its tangent at `speed`: from rest at `start`, up to speed over
//! `ramp` seconds (quintic), and, with `distance`, back to rest once it has
//! travelled that far. The frame starts at `normal` and turns towards the
//! direction of the measured (low-passed) contact force.

use forcectl_config::ConfigError;
use forcectl_core::controller::{Controller, Output};
use forcectl_core::law::adaptive_force::{
    ContourForce, ContourForceInternals, ContourForceState, ContourReference, ContourSetup,
    Estimate, Gains, Mrac, TargetImpedance,
};
use forcectl_core::model::Manipulator;
use forcectl_core::plant::Measurement;
use serde::Deserialize;

use super::impedance::default_singular_damping;
use super::{Context, Driven, Kind, LoopController};
use crate::schema::Axes;
use crate::trajectory::{smoothstep5, Trajectory};

/// `gains`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GainsKind {
    /// Fixed proportional gains (section 7's existing controller).
    Fixed,
    /// The adaptive law (section 5), `[controller.adaptation]`.
    Adaptive,
}

/// `estimate`: what the frame's orientation error is taken from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum EstimateKind {
    /// The measured force's direction (default).
    #[default]
    Force,
    /// The measured tool velocity's direction (the paper's, after its ref. [6]).
    Velocity,
}

/// Which side of the path the material is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    /// On the left of the path: the tangent is the normal turned by −90°
    /// (a counter-clockwise contour traversed counter-clockwise).
    Left,
    /// On the right: turned by +90°.
    Right,
}

fn left() -> Side {
    Side::Left
}
fn default_plane() -> [String; 2] {
    ["x".into(), "y".into()]
}
fn default_cutoff() -> f64 {
    5.0
}
fn default_min_force() -> f64 {
    2.0
}
fn default_start() -> f64 {
    0.5
}
fn default_ramp() -> f64 {
    0.5
}

/// One direction's adaptation constants (eqs 32, 38, 40).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MracSpec {
    /// `Γ` of the gains `θ` (eq. 38a).
    pub gamma: f64,
    /// `Γ_α` of the bound estimate (eq. 38b; default `gamma`).
    #[serde(default)]
    pub gamma_alpha: Option<f64>,
    /// Sigma modification `σ` of the gains (eq. 38a).
    pub sigma: f64,
    /// Sigma modification of the bound estimate (eq. 38b; default `sigma`).
    #[serde(default)]
    pub sigma_alpha: Option<f64>,
    /// Boundary layer `ε` of the auxiliary signal (eq. 32).
    pub epsilon: f64,
    /// The reference model's damping ratio `ζ` (eq. 40).
    pub zeta: f64,
    /// The reference model's natural frequency `ω`, rad/s (eq. 40).
    pub omega: f64,
    /// `θ_v(0)`, the derivative gain at the start (default 0; `θ_p(0)` is
    /// the fixed gain).
    #[serde(default)]
    pub derivative_gain: f64,
    /// `α̂(0)` (default 0).
    #[serde(default)]
    pub alpha0: f64,
}

/// `[controller.adaptation]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AdaptationSpec {
    /// The force direction.
    pub force: MracSpec,
    /// The tracking direction (the frame's orientation).
    pub tracking: MracSpec,
}

/// `controller.impedance`: the target impedance of eq. (22).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImpedanceSpec {
    /// `m_f`, N·s²/m.
    pub mass: f64,
    /// `b_f`, N·s/m.
    pub damping: f64,
}

/// The `[controller]` keys of contour force control.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    /// `"fixed"` or `"adaptive"`.
    pub gains: GainsKind,
    /// Force gain `k_pf`, m/(N·s) (the paper's 8 mm/(N·s)); the adaptive
    /// law's `θ_p(0)`.
    pub force_gain: f64,
    /// Tracking gain `k_t` turning the frame, 1/s (the paper's 3.25); the
    /// adaptive law's `θ_p(0)` of the tracking direction.
    pub tracking_gain: f64,
    /// The adaptive law's constants (with `gains = "adaptive"`).
    #[serde(default)]
    pub adaptation: Option<AdaptationSpec>,
    /// The target impedance of eq. (22) (default none: the velocity of eq. 31 as it is).
    #[serde(default)]
    pub impedance: Option<ImpedanceSpec>,
    /// Tangential speed, m/s.
    pub speed: f64,
    /// When the tangential motion starts, s (default 0.5).
    #[serde(default = "default_start")]
    pub start: f64,
    /// Time to reach `speed` (and to stop), s (default 0.5).
    #[serde(default = "default_ramp")]
    pub ramp: f64,
    /// Stop after this distance along the contour, m (default: never).
    #[serde(default)]
    pub distance: Option<f64>,
    /// The two task axes of the contour's plane (default `["x", "y"]`).
    #[serde(default = "default_plane")]
    pub plane: [String; 2],
    /// The contour normal at the start, in the plane's coordinates: the
    /// direction the tool presses in.
    pub normal: [f64; 2],
    /// The material's side of the path (default `"left"`).
    #[serde(default = "left")]
    pub material: Side,
    /// Cut-off of the force low-pass, Hz (default 5, the paper's).
    #[serde(default = "default_cutoff")]
    pub filter_cutoff: f64,
    /// In-plane force below which the frame is not turned, N (default 2).
    #[serde(default = "default_min_force")]
    pub min_force: f64,
    /// The frame's orientation error from `"force"` (default) or `"velocity"`.
    #[serde(default)]
    pub estimate: EstimateKind,
    /// Position gains on the other task axes, 1/s.
    #[serde(default)]
    pub position_gain: Axes,
    /// The largest task speed, m/s.
    pub max_speed: f64,
    /// Damping of the least-squares Jacobian inverse near singularities, m.
    #[serde(default = "default_singular_damping")]
    pub singular_damping: f64,
}

/// The tangential speed over time: a quintic ramp up, a hold, a ramp down.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedProfile {
    /// Top speed, m/s.
    pub speed: f64,
    /// Start, s.
    pub start: f64,
    /// Ramp time, s.
    pub ramp: f64,
    /// When the ramp down starts, s (`∞`: never).
    pub stop: f64,
}

impl SpeedProfile {
    /// The speed at `t`.
    pub fn at(&self, t: f64) -> f64 {
        let up = smoothstep5((t - self.start) / self.ramp).0;
        let down = 1.0 - smoothstep5((t - self.stop) / self.ramp).0;
        self.speed * up.min(down)
    }
}

/// The law with its speed profile: what the run loop drives.
pub struct ContourKind<const N: usize, R> {
    law: ContourForce<f64, N, R>,
    profile: SpeedProfile,
}

impl<const N: usize, R: Manipulator<f64, N>> Controller<f64, N> for ContourKind<N, R> {
    type State = ContourForceState<f64, N>;
    type Reference = ContourReference<f64, N>;
    type Internals = ContourForceInternals<f64, N>;

    fn init(&self, meas: &Measurement<f64, N>) -> Self::State {
        self.law.init(meas)
    }

    fn update(
        &self,
        state: &mut Self::State,
        meas: &Measurement<f64, N>,
        r: &Self::Reference,
    ) -> Output<f64, N, Self::Internals> {
        self.law.update(state, meas, r)
    }
}

impl<const N: usize, R: Manipulator<f64, N>> Kind<N> for ContourKind<N, R> {
    const INTERFACE: super::Interface = super::Interface::Position;

    fn reference(&self, trajectory: &Trajectory, t: f64, _: f64) -> ContourReference<f64, N> {
        let r = trajectory.task_reference::<N>(t);
        ContourReference {
            f_d: r.f_d,
            speed: self.profile.at(t),
            x_d: r.x_d,
        }
    }
}

/// Builds contour force control.
pub fn build<const N: usize>(
    s: &Spec,
    c: &Context<N>,
) -> Result<Box<dyn LoopController<N>>, ConfigError> {
    let names: Vec<&str> = c.axis_names.split(", ").collect();
    let mut plane = [0usize; 2];
    for (i, name) in s.plane.iter().enumerate() {
        plane[i] = names.iter().position(|n| n == name).ok_or_else(|| {
            c.err(
                &format!("plane[{i}]"),
                format!("no task axis `{name}`; the axes are {}", c.axis_names),
            )
        })?;
    }
    if plane[0] == plane[1] || plane.iter().any(|&i| i >= 3.min(N)) {
        return Err(c.err("plane", "two different translational task axes (x, y or z)"));
    }
    let k_p =
        c.cx.axes::<N>("controller.position_gain", &s.position_gain, c.axis_names)?;
    c.cx.non_negative("controller.force_gain", s.force_gain)?;
    c.cx.non_negative("controller.tracking_gain", s.tracking_gain)?;
    c.cx.positive("controller.speed", s.speed)?;
    c.cx.non_negative("controller.start", s.start)?;
    c.cx.positive("controller.ramp", s.ramp)?;
    let stop = match s.distance {
        Some(d) => {
            c.cx.positive("controller.distance", d)?;
            let stop = s.start + d / s.speed;
            if stop < s.start + s.ramp {
                return Err(c.err(
                    "distance",
                    format!(
                        "{d} m is covered before the ramp ends ({} m at {} m/s over {} s): make it longer or the ramp shorter",
                        s.speed * s.ramp,
                        s.speed,
                        s.ramp
                    ),
                ));
            }
            stop
        }
        None => f64::INFINITY,
    };
    let (force, tracking) = match (s.gains, &s.adaptation) {
        (GainsKind::Fixed, None) => (Gains::Fixed(s.force_gain), Gains::Fixed(s.tracking_gain)),
        (GainsKind::Fixed, Some(_)) => {
            return Err(c.err("adaptation", "is for `gains = \"adaptive\"`"))
        }
        (GainsKind::Adaptive, None) => {
            return Err(c.err(
                "adaptation",
                "is required with `gains = \"adaptive\"`: `[controller.adaptation.force]` and `[controller.adaptation.tracking]` (gamma, sigma, epsilon, zeta, omega)",
            ))
        }
        (GainsKind::Adaptive, Some(a)) => {
            let one = |which: &str, m: &MracSpec, k: f64| {
                Mrac::new(
                    m.gamma,
                    m.gamma_alpha.unwrap_or(m.gamma),
                    m.sigma,
                    m.sigma_alpha.unwrap_or(m.sigma),
                    m.epsilon,
                    [k, m.derivative_gain],
                    m.alpha0,
                    m.zeta,
                    m.omega,
                )
                .map_err(|e| {
                    let p = format!("controller.adaptation.{which}");
                    c.cx.param(
                        e,
                        &[
                            ("gamma", &format!("{p}.gamma")),
                            ("gamma_alpha", &format!("{p}.gamma_alpha")),
                            ("sigma", &format!("{p}.sigma")),
                            ("sigma_alpha", &format!("{p}.sigma_alpha")),
                            ("epsilon", &format!("{p}.epsilon")),
                            ("theta0", &format!("{p}.derivative_gain")),
                            ("alpha0", &format!("{p}.alpha0")),
                            ("zeta", &format!("{p}.zeta")),
                            ("omega", &format!("{p}.omega")),
                        ],
                        &p,
                    )
                })
            };
            (
                Gains::Adaptive(one("force", &a.force, s.force_gain)?),
                Gains::Adaptive(one("tracking", &a.tracking, s.tracking_gain)?),
            )
        }
    };
    let setup = ContourSetup {
        plane,
        initial_normal: s.normal,
        travel: if s.material == Side::Left { 1.0 } else { -1.0 },
        filter_cutoff: s.filter_cutoff,
        min_force: s.min_force,
        estimate: match s.estimate {
            EstimateKind::Force => Estimate::Force,
            EstimateKind::Velocity => Estimate::Velocity,
        },
        k_p,
        max_speed: s.max_speed,
        period: c.dt,
        singular_damping: s.singular_damping,
    };
    let impedance = s.impedance.as_ref().map(|z| TargetImpedance {
        mass: z.mass,
        damping: z.damping,
    });
    let law =
        ContourForce::new(setup, force, tracking, impedance, c.model.clone()).map_err(|e| {
            c.cx.param(
                e,
                &[
                    ("plane", "controller.plane"),
                    ("initial_normal", "controller.normal"),
                    ("filter_cutoff", "controller.filter_cutoff"),
                    ("min_force", "controller.min_force"),
                    ("k_p", "controller.position_gain"),
                    ("k", "controller.force_gain"),
                    ("max_speed", "controller.max_speed"),
                    ("singular_damping", "controller.singular_damping"),
                    ("impedance_mass", "controller.impedance.mass"),
                    ("impedance_damping", "controller.impedance.damping"),
                    ("period", "run.control_period"),
                ],
                "controller",
            )
        })?;
    let profile = SpeedProfile {
        speed: s.speed,
        start: s.start,
        ramp: s.ramp,
        stop,
    };
    Ok(Driven::<_, (), N>::boxed(ContourKind { law, profile }))
}
