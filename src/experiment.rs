//! Experiments: the TOML schema, deserialised into validated types.
//!
//! Every table rejects unknown keys; every error names its place
//! (`FILE:LINE:COLUMN`). Vectors over the task axes (`[x, y]`) may be given as
//! one number for both axes. See `experiments/seed000_icft.toml` for a
//! documented example of every section.

use std::fmt;
use std::path::{Path, PathBuf};

use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::Deserialize;

use crate::error::ConfigError;
use forcectl_config::Locator;

/// A value per axis (task axes `[x, y]` of a planar arm, `[x, y, z, rx,
/// ry, rz]` of a 6-joint chain, or one per joint); one number sets all.
/// The count is checked against the robot when the run is built.
#[derive(Debug, Clone, PartialEq)]
pub struct Axes(pub Vec<f64>);

impl Axes {
    /// Every axis set to `v`.
    pub fn splat(v: f64) -> Self {
        Axes(vec![v])
    }

    /// One value given for all axes.
    pub fn is_splat(&self) -> bool {
        self.0.len() == 1
    }

    /// The values for `n` axes, or `None` if neither one nor `n` were given.
    pub fn values(&self, n: usize) -> Option<Vec<f64>> {
        match self.0.len() {
            1 => Some(vec![self.0[0]; n]),
            k if k == n => Some(self.0.clone()),
            _ => None,
        }
    }
}

impl Default for Axes {
    fn default() -> Self {
        Axes::splat(0.0)
    }
}

impl<'de> Deserialize<'de> for Axes {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Axes;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number or an array of numbers (one per axis)")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Axes, E> {
                Ok(Axes::splat(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Axes, E> {
                Ok(Axes::splat(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Axes, E> {
                Ok(Axes::splat(v as f64))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Axes, A::Error> {
                let mut v = Vec::new();
                while let Some(x) = seq.next_element::<f64>()? {
                    v.push(x);
                }
                if v.is_empty() {
                    return Err(de::Error::invalid_length(0, &self));
                }
                Ok(Axes(v))
            }
        }
        d.deserialize_any(V)
    }
}

/// A whole experiment.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Experiment {
    /// A short name.
    #[serde(default)]
    pub name: Option<String>,
    /// What the experiment reproduces.
    #[serde(default)]
    pub description: Option<String>,
    /// Duration, period, pacing.
    pub run: RunSpec,
    /// The robot.
    pub robot: RobotSpec,
    /// The surface the robot touches (none: free motion).
    #[serde(default)]
    pub environment: Option<EnvironmentSpec>,
    /// The force sensor.
    #[serde(default)]
    pub sensor: SensorSpec,
    /// Desired force and motion.
    pub reference: ReferenceSpec,
    /// The control law.
    pub controller: ControllerSpec,
    /// How the metrics are computed.
    #[serde(default)]
    pub metrics: MetricsSpec,
    /// The safety supervisor (on by default, with conservative limits).
    #[serde(default)]
    pub safety: SafetySpec,
    /// Faults injected into the simulation (`[[faults]]`).
    #[serde(default)]
    pub faults: Vec<FaultSpec>,
}

/// The supervisor's reaction to a fault.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ReactionKind {
    /// Hold the task position of the moment of the fault.
    Hold,
    /// Retract along the surface normal (away from the surface) by
    /// `distance` at `speed`, then hold.
    #[default]
    Retract,
    /// Joint damping with gravity compensation.
    DampedStop,
}

/// `safety.reaction`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReactionSpec {
    /// The reaction.
    #[serde(default)]
    pub kind: ReactionKind,
    /// `retract`: distance, m (default 0.02).
    #[serde(default = "default_retract_distance")]
    pub distance: f64,
    /// `retract`: speed, m/s (default 0.05).
    #[serde(default = "default_retract_speed")]
    pub speed: f64,
    /// `hold`, `retract`: task stiffness, N/m (default 2000).
    #[serde(default = "default_reaction_stiffness")]
    pub stiffness: f64,
    /// `hold`, `retract`: task damping, N·s/m (default 200); `damped_stop`:
    /// joint damping, N·m·s/rad.
    #[serde(default = "default_reaction_damping")]
    pub damping: f64,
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
        Self {
            kind: ReactionKind::default(),
            distance: default_retract_distance(),
            speed: default_retract_speed(),
            stiffness: default_reaction_stiffness(),
            damping: default_reaction_damping(),
        }
    }
}

/// A box `{ min = [..], max = [..] }` (one entry per coordinate).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxSpec {
    /// Lower corner.
    pub min: Vec<f64>,
    /// Upper corner.
    pub max: Vec<f64>,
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
    /// Workspace box of the tool in task coordinates (`[x, y]` of a planar
    /// arm, `[x, y, z]` in the task frame of a chain), m (default: none).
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

/// Kinds of injected fault.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FaultKindSpec {
    /// The measurement stops updating.
    SensorDropout,
    /// `value` (N, per axis) added to the force.
    Spike,
    /// Force samples read NaN.
    Nan,
    /// `value` (N, per axis) added to the force from `start` on.
    BiasJump,
    /// Stiffness multiplied by `factor`.
    StiffnessJump,
    /// The surface disappears.
    WallDisappears,
    /// Measurements `delay` seconds late.
    DelaySpike,
}

/// One `[[faults]]` entry.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultSpec {
    /// What goes wrong.
    pub kind: FaultKindSpec,
    /// When, s.
    pub start: f64,
    /// For how long, s (default: to the end).
    #[serde(default)]
    pub duration: Option<f64>,
    /// `spike`, `bias_jump`: force added, N.
    #[serde(default)]
    pub value: Option<Axes>,
    /// `stiffness_jump`: factor on k_e.
    #[serde(default)]
    pub factor: Option<f64>,
    /// `delay_spike`: delay, s.
    #[serde(default)]
    pub delay: Option<f64>,
}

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
    /// RK4 steps per control period in simulation.
    #[serde(default = "default_substeps")]
    pub substeps: u32,
}

fn default_substeps() -> u32 {
    10
}

/// Robot models.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RobotModel {
    /// Two revolute joints in a vertical plane, gravity along −y.
    #[serde(rename = "planar_2link")]
    Planar2Link,
    /// A serial chain from a URDF file (`urdf`, `base`, `tip`).
    Urdf,
    /// A serial chain from Denavit-Hartenberg rows (`dh`, `convention`).
    Dh,
}

/// Named robot parameter sets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RobotPreset {
    /// PUMA 560 links 2 and 3 (seeds 000, 001): 15.91 kg, 11.86 kg, 0.432 m,
    /// 0.432 m; uniform rods assumed.
    #[serde(rename = "puma560_links_2_3")]
    Puma560Links23,
    /// The 6-DOF Mitsubishi PA10 of seed 003, Table 7.2 (Craig D-H;
    /// inertial parameters assumed, see `forcectl_sim::dh::pa10_rows`).
    Pa10,
}

/// Elbow configuration of the initial pose.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Elbow {
    /// `q2 < 0`.
    #[default]
    Up,
    /// `q2 > 0`.
    Down,
}

/// The `[robot]` table: a planar arm (`model = "planar_2link"`), a URDF
/// robot (`urdf = "..."`, `base`, `tip`) or D-H rows (`dh = [[...]]`); the
/// model is inferred from the keys when `model` is omitted.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    /// The kinematic structure (default: from the keys given).
    #[serde(default)]
    pub model: Option<RobotModel>,
    /// A named parameter set; explicit keys below override it.
    #[serde(default)]
    pub preset: Option<RobotPreset>,
    /// URDF file, relative to the experiment file.
    #[serde(default)]
    pub urdf: Option<String>,
    /// URDF: the base link (default: the tree's root).
    #[serde(default)]
    pub base: Option<String>,
    /// URDF: the tip link.
    #[serde(default)]
    pub tip: Option<String>,
    /// D-H rows of 4, 5, 14 or 15 values: `a, α, d, θ`, optionally `σ`
    /// (0 revolute, 1 prismatic), optionally `m, cx, cy, cz, Ixx, Iyy, Izz,
    /// Ixy, Iyz, Ixz` (see `forcectl_sim::dh`).
    #[serde(default)]
    pub dh: Option<Vec<Vec<f64>>>,
    /// D-H convention: `"standard"` or `"modified"` (Craig; default).
    #[serde(default)]
    pub convention: Option<String>,
    /// Chains: the tool point in the tip frame, m (default: its origin).
    #[serde(default)]
    pub tool: Option<[f64; 3]>,
    /// Chains: joint positions at the start, rad or m (one per joint).
    #[serde(default)]
    pub q0: Option<Vec<f64>>,
    /// 7-joint chains: the joint (by name) whose angle is held at its start
    /// value as a seventh task coordinate (the augmented task space that
    /// resolves the redundancy; e.g. `"joint3"`, the PA10-7CE's S3 as seed 003
    /// locks it, or a Panda's `"panda_joint3"`).
    #[serde(default)]
    pub hold_joint: Option<String>,
    /// Link lengths, m (planar arm).
    #[serde(default)]
    pub length: Option<[f64; 2]>,
    /// Link masses, kg (planar arm).
    #[serde(default)]
    pub mass: Option<[f64; 2]>,
    /// Centre-of-mass distance from each proximal joint, m (default: mid-link).
    #[serde(default)]
    pub com: Option<[f64; 2]>,
    /// Link inertia about the centre of mass, kg·m² (default: uniform rod).
    #[serde(default)]
    pub inertia: Option<[f64; 2]>,
    /// Gravitational acceleration, m/s² (default 9.81): along −y for the
    /// planar arm, along the base's −z for chains.
    #[serde(default)]
    pub gravity: Option<f64>,
    /// Elbow configuration at the start (planar arm).
    #[serde(default)]
    pub elbow: Elbow,
    /// Start position of the tool, m (planar arm; default: the position
    /// reference at t = 0).
    #[serde(default)]
    pub start: Option<[f64; 2]>,
    /// Joint friction (simulated, never modelled by the controller).
    #[serde(default)]
    pub joint_friction: JointFrictionSpec,
}

/// `[robot.joint_friction]`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct JointFrictionSpec {
    /// Viscous coefficient per joint, N·m·s/rad (default: 0, or the URDF's
    /// `damping`).
    #[serde(default)]
    pub viscous: Option<Axes>,
    /// Coulomb torque per joint, N·m (default: 0, or the URDF's `friction`).
    #[serde(default)]
    pub coulomb: Option<Axes>,
    /// Joint speed below which the Coulomb sign is smoothed, rad/s.
    #[serde(default)]
    pub smoothing: Option<f64>,
}

/// Normal-force laws.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LawKind {
    /// Seed 000 eq. (3): `k_e·δ + ρ_e·δ·δ̇`.
    MarhefkaOrin,
    /// `k_e·δⁿ + λ·δⁿ·δ̇`.
    HuntCrossley,
    /// `k_e·δ + b·δ̇`, clamped at zero.
    Linear,
}

/// The `[environment]` table.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvironmentSpec {
    /// The surface: for the planar arm a line through two points, material
    /// on the `inward` side; for chains a shape (`kind`).
    pub surface: SurfaceSpec,
    /// A material preset (`forcectl_sim::material`): law, stiffness,
    /// damping and friction; the keys below override it.
    #[serde(default)]
    pub material: Option<String>,
    /// The normal-force law (required without `material`).
    #[serde(default)]
    pub law: Option<LawKind>,
    /// `ρ_e` of the Marhefka-Orin law, N·s/m².
    #[serde(default)]
    pub rho: Option<f64>,
    /// Exponent `n` of Hunt-Crossley (default 1.5).
    #[serde(default)]
    pub exponent: Option<f64>,
    /// `λ` of Hunt-Crossley, N·s/m^(n+1).
    #[serde(default)]
    pub lambda: Option<f64>,
    /// `b` of the linear law, N·s/m.
    #[serde(default)]
    pub damping: Option<f64>,
    /// Stiffness `k_e(t)`: a number or a list of pieces (required without `material`).
    #[serde(default)]
    pub stiffness: Option<ProfileSpec>,
    /// Motion of the surface along its normal over time, m.
    #[serde(default)]
    pub offset: Option<ProfileSpec>,
    /// Friction along the surface (default: none, or the material's).
    #[serde(default)]
    pub friction: Option<FrictionSpec>,
}

/// `environment.surface`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SurfaceSpec {
    /// Planar arm: a point on the surface line, m.
    #[serde(default)]
    pub from: Option<[f64; 2]>,
    /// Planar arm: a second point on the line, m.
    #[serde(default)]
    pub to: Option<[f64; 2]>,
    /// Planar arm: a direction pointing into the material.
    #[serde(default)]
    pub inward: Option<[f64; 2]>,
    /// Chains: `"plane"` (`point`, `normal`), `"inclined_plane"` (`point`,
    /// `angle`: the floor tilted about the base y axis, seed 002), `"box"`
    /// (`center`, `half_extents`, `rpy`) or `"contour"` (a closed 2-D
    /// contour of segments and arcs, `start` and `path`, in the plane at
    /// `center`/`rpy`, extruded along its z axis: seed 004's workpiece).
    #[serde(default)]
    pub kind: Option<ShapeKind>,
    /// `plane`, `inclined_plane`: a point on the surface, m (base frame).
    #[serde(default)]
    pub point: Option<[f64; 3]>,
    /// `plane`: the normal pointing into the material.
    #[serde(default)]
    pub normal: Option<[f64; 3]>,
    /// `inclined_plane`: tilt, rad.
    #[serde(default)]
    pub angle: Option<f64>,
    /// `box`: centre, m; `contour`: the origin of its plane (default 0).
    #[serde(default)]
    pub center: Option<[f64; 3]>,
    /// `box`: half the side lengths, m.
    #[serde(default)]
    pub half_extents: Option<[f64; 3]>,
    /// `box`, `contour`: orientation (roll, pitch, yaw), rad (default 0).
    #[serde(default)]
    pub rpy: Option<[f64; 3]>,
    /// `contour`: the first point `[u, v]` in the contour's plane, m.
    #[serde(default)]
    pub start: Option<[f64; 2]>,
    /// `contour`: the pieces in order: `{ to = [u, v] }` a segment,
    /// `{ to, center = [u, v], ccw = true }` an arc about `center`; closed
    /// back to `start` with a segment; the material is inside.
    #[serde(default)]
    pub path: Option<Vec<ContourStepSpec>>,
}

/// One piece of a contour.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContourStepSpec {
    /// Where the piece ends, m.
    pub to: [f64; 2],
    /// An arc's centre, m (omit for a segment).
    #[serde(default)]
    pub center: Option<[f64; 2]>,
    /// An arc's direction: counter-clockwise (default true).
    #[serde(default)]
    pub ccw: Option<bool>,
}

/// Workpiece shapes for chains.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ShapeKind {
    /// A half-space.
    Plane,
    /// The floor tilted about the base y axis.
    InclinedPlane,
    /// A solid box.
    Box,
    /// A prism over a closed 2-D contour.
    Contour,
}

/// `environment.friction`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct FrictionSpec {
    /// Dry friction coefficient `μ` (seed 000 eq. 4).
    #[serde(default)]
    pub mu: f64,
    /// Viscous friction, N·s/m.
    #[serde(default)]
    pub viscous: f64,
    /// Sliding speed below which the sign is smoothed, m/s (default 1e-3).
    #[serde(default)]
    pub smoothing_speed: Option<f64>,
}

/// A time profile: one number, or a list of pieces `{ until, kind, ... }`.
#[derive(Debug, Clone, PartialEq)]
pub enum ProfileSpec {
    /// A constant.
    Constant(f64),
    /// Pieces in time order.
    Pieces(Vec<PieceSpec>),
}

impl<'de> Deserialize<'de> for ProfileSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = ProfileSpec;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number or an array of profile pieces")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<ProfileSpec, E> {
                Ok(ProfileSpec::Constant(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<ProfileSpec, E> {
                Ok(ProfileSpec::Constant(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<ProfileSpec, E> {
                Ok(ProfileSpec::Constant(v as f64))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<ProfileSpec, A::Error> {
                let mut v = Vec::new();
                while let Some(p) = seq.next_element()? {
                    v.push(p);
                }
                Ok(ProfileSpec::Pieces(v))
            }
        }
        d.deserialize_any(V)
    }
}

/// Kinds of profile piece.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PieceKind {
    /// `value`.
    Constant,
    /// `offset + amplitude·sin(omega·t + phase)`.
    Sine,
    /// `scale·exp(−rate·(t − t0))`.
    Exp,
    /// Linear from `from` at `t0` to `to` at `t1`.
    Ramp,
}

/// One piece of a profile.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PieceSpec {
    /// End of the piece (exclusive), s; omit on the last.
    #[serde(default)]
    pub until: Option<f64>,
    /// The kind of piece.
    pub kind: PieceKind,
    /// `constant`: the value.
    #[serde(default)]
    pub value: Option<f64>,
    /// `sine`: mean.
    #[serde(default)]
    pub offset: Option<f64>,
    /// `sine`: amplitude.
    #[serde(default)]
    pub amplitude: Option<f64>,
    /// `sine`: angular frequency, rad/s.
    #[serde(default)]
    pub omega: Option<f64>,
    /// `sine`: phase, rad.
    #[serde(default)]
    pub phase: Option<f64>,
    /// `exp`: value at `t0`.
    #[serde(default)]
    pub scale: Option<f64>,
    /// `exp`: decay rate, 1/s.
    #[serde(default)]
    pub rate: Option<f64>,
    /// `exp`, `ramp`: reference (start) time, s.
    #[serde(default)]
    pub t0: Option<f64>,
    /// `ramp`: end time, s.
    #[serde(default)]
    pub t1: Option<f64>,
    /// `ramp`: start value.
    #[serde(default)]
    pub from: Option<f64>,
    /// `ramp`: end value.
    #[serde(default)]
    pub to: Option<f64>,
}

/// The `[sensor]` table.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct SensorSpec {
    /// Standard deviation of white noise per axis, N.
    #[serde(default)]
    pub noise_std: Axes,
    /// Constant bias per axis, N.
    #[serde(default)]
    pub bias: Axes,
    /// Quantisation step (1 LSB) per axis, N (default 0: none).
    #[serde(default)]
    pub resolution: Axes,
    /// Sample rate, Hz (default: a new sample every control period).
    #[serde(default)]
    pub rate: Option<f64>,
    /// Transport delay, s (default 0; rounded up to the sample period).
    #[serde(default)]
    pub delay: f64,
    /// Seed of the noise generator.
    #[serde(default)]
    pub seed: u64,
    /// Low-pass filter applied to the measurement.
    #[serde(default)]
    pub filter: FilterSpec,
}

/// Filter kinds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum FilterKind {
    /// No filter.
    #[default]
    None,
    /// First-order low-pass.
    FirstOrder,
    /// Second-order Butterworth.
    Butterworth2,
}

/// A filter: `{ kind = "butterworth2", cutoff = 50.0 }`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct FilterSpec {
    /// The kind.
    #[serde(default)]
    pub kind: FilterKind,
    /// Cut-off frequency, Hz (sample rate = 1/control_period).
    #[serde(default)]
    pub cutoff: Option<f64>,
}

/// The `[reference]` table.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceSpec {
    /// Desired normal force `f_d(t)`.
    pub force: ForceRefSpec,
    /// Desired tool position `x_d(t)` (the force axis entry is unused by force control).
    pub position: PositionRefSpec,
}

/// Force reference kinds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ForceRefKind {
    /// `value` throughout.
    Constant,
    /// From `from` to `to`, starting at `start`, over `rise` seconds, with
    /// the quintic smoothstep `10s³ − 15s⁴ + 6s⁵` (zero slope and curvature
    /// at both ends).
    SmoothStep,
}

/// `reference.force`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ForceRefSpec {
    /// The kind.
    pub kind: ForceRefKind,
    /// `constant`: the force, N.
    #[serde(default)]
    pub value: Option<f64>,
    /// `smooth_step`: initial force, N.
    #[serde(default)]
    pub from: Option<f64>,
    /// `smooth_step`: final force, N.
    #[serde(default)]
    pub to: Option<f64>,
    /// `smooth_step`: start time, s.
    #[serde(default)]
    pub start: Option<f64>,
    /// `smooth_step`: rise time, s.
    #[serde(default)]
    pub rise: Option<f64>,
}

/// Position reference kinds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PositionRefKind {
    /// `from` throughout.
    Constant,
    /// From `from` to `to` with a quintic time law starting at `start`,
    /// lasting `duration` (zero velocity and acceleration at both ends).
    Quintic,
}

/// `reference.position`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PositionRefSpec {
    /// The kind.
    pub kind: PositionRefKind,
    /// Start (or constant) position, m: `[x, y]` for the planar arm,
    /// `[x, y, z]` (base frame) for chains, where it defaults to the tool
    /// at `robot.q0`.
    #[serde(default)]
    pub from: Option<Vec<f64>>,
    /// `quintic`: end position, m.
    #[serde(default)]
    pub to: Option<Vec<f64>>,
    /// `quintic`: start time, s (default 0).
    #[serde(default)]
    pub start: Option<f64>,
    /// `quintic`: duration, s.
    #[serde(default)]
    pub duration: Option<f64>,
}

/// Controllers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControllerKind {
    /// Impedance control with force tracking (seed 000, section 3.2).
    Icft,
    /// Model predictive force control with branch-and-bound and the fuzzy
    /// scaling machine (seed 000, section 4); needs `[controller.mpa]`.
    Mpa,
}

/// Task axes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Axis {
    /// x (index 0).
    #[default]
    X,
    /// y (index 1).
    Y,
    /// z (index 2; chains).
    Z,
}

impl Axis {
    /// Index in task space.
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }
}

/// Target damping: `"critical"`, or values per axis.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum DampingSpec {
    /// `b_d = 2·sqrt(m_d·k_d)`.
    #[default]
    Critical,
    /// Explicit `b_d`, N·s/m.
    Values(Axes),
}

impl<'de> Deserialize<'de> for DampingSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = DampingSpec;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("\"critical\", a number or an array of numbers (one per axis)")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<DampingSpec, E> {
                if v == "critical" {
                    Ok(DampingSpec::Critical)
                } else {
                    Err(E::invalid_value(de::Unexpected::Str(v), &self))
                }
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<DampingSpec, E> {
                Ok(DampingSpec::Values(Axes::splat(v)))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<DampingSpec, E> {
                self.visit_f64(v as f64)
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<DampingSpec, E> {
                self.visit_f64(v as f64)
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<DampingSpec, A::Error> {
                Axes::deserialize(de::value::SeqAccessDeserializer::new(seq))
                    .map(DampingSpec::Values)
            }
        }
        d.deserialize_any(V)
    }
}

/// `controller.impedance`: the target impedance of eq. (5).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImpedanceSpec {
    /// `M_d` diagonal, kg.
    pub mass: Axes,
    /// `K_d` diagonal, N/m.
    pub stiffness: Axes,
    /// `B_d` diagonal, N·s/m, or `"critical"`.
    #[serde(default)]
    pub damping: DampingSpec,
}

/// `controller.pd`: the PD compensation of eq. (14) on the position axes.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct PdSpec {
    /// `K_P`, 1/s².
    #[serde(default)]
    pub kp: Axes,
    /// `K_D`, 1/s.
    #[serde(default)]
    pub kd: Axes,
}

/// `controller.model`: the controller's estimate of the robot (eq. 16).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InnerModelSpec {
    /// Factor on the mass matrix (seed 000: 0.8).
    #[serde(default = "one")]
    pub inertia_scale: f64,
    /// Factor on gravity (seed 000: 0.8).
    #[serde(default = "one")]
    pub gravity_scale: f64,
    /// Factor on Coriolis terms (seed 000: 0, neglected).
    #[serde(default = "one")]
    pub coriolis_scale: f64,
}

fn one() -> f64 {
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

/// The `[controller]` table.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSpec {
    /// The control law.
    pub kind: ControllerKind,
    /// The force-controlled task axis (the surface normal, positive into
    /// the material).
    #[serde(default)]
    pub force_axis: Axis,
    /// Chains: the task frame's orientation in the base frame (roll, pitch,
    /// yaw), rad (default 0: the base axes). Task coordinates, gains,
    /// forces and the workspace box are in this frame: e.g. `[3.14159265, 0,
    /// 0]` points task z down, into a table.
    #[serde(default)]
    pub task_frame: Option<[f64; 3]>,
    /// Target impedance.
    pub impedance: ImpedanceSpec,
    /// PD compensation of eq. (14).
    #[serde(default)]
    pub pd: PdSpec,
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
    /// The inner-loop model.
    #[serde(default)]
    pub model: InnerModelSpec,
    /// The predictive algorithm (`kind = "mpa"`).
    #[serde(default)]
    pub mpa: Option<MpaSpec>,
}

/// Solvers of the predictive problem.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum SolverKind {
    /// Branch-and-bound (seed 000 section 4.1).
    #[default]
    Bnb,
    /// Exhaustive enumeration (the reference).
    Exhaustive,
}

/// How the MPA's prediction model treats the tool off the surface.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ModelContactKind {
    /// Eq. (3) for every penetration, negative ones included.
    #[default]
    Bilateral,
    /// Zero force without penetration.
    Unilateral,
}

/// Lower bounds of branch-and-bound.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum BoundKind {
    /// Interval enclosure of the reachable forces (tighter, proven valid).
    #[default]
    Interval,
    /// Zero.
    Zero,
}

/// A membership function: `{ mf = "trapezoid", params = [a, b, c, d] }`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MfSpec {
    /// Its kind (the names of the fuzzy-system schema).
    pub mf: String,
    /// Its parameters, in the schema's order.
    pub params: Vec<f64>,
}

/// `[controller.mpa.scaling]`: the fuzzy scaling machine, eqs (24)-(28).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScalingSpec {
    /// μ_e, "small predicted error", over the error in N.
    pub small_error: MfSpec,
    /// μ_Δe, "small change in error", over N per control period.
    pub small_change: MfSpec,
}

/// `[controller.mpa]`: the predictive algorithm of seed 000 section 4.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MpaSpec {
    /// Prediction horizon `H_p` (1-8).
    pub horizon: usize,
    /// Control horizon `H_c` (1..=H_p).
    pub control_horizon: usize,
    /// `Ω*`: the increments Δx_v to choose from, m (eq. 30); or give `lambdas`.
    #[serde(default)]
    pub alternatives: Option<Vec<f64>>,
    /// `λ_l` of eq. (23): alternatives `{0, λ_l·x_k⁺, λ_l·x_k⁻}` from the domain.
    #[serde(default)]
    pub lambdas: Option<Vec<f64>>,
    /// The domain `[X⁻, X⁺]` of `x_v`, m (the input constraint).
    pub xv_bounds: [f64; 2],
    /// Rate constraint `|Δx_v|` per period, m (default: none).
    #[serde(default)]
    pub rate_max: Option<f64>,
    /// The environment model's stiffness `k_e`, N/m (seed 000: 1000, constant).
    pub stiffness: f64,
    /// The environment model's damping `ρ_e`, N·s/m².
    pub damping: f64,
    /// The model off the surface: `"bilateral"` (eq. 3 extended to δx < 0,
    /// keeps a gradient towards contact; default) or `"unilateral"` (zero
    /// force off the surface, as the plant).
    #[serde(default)]
    pub model_contact: ModelContactKind,
    /// Cut-off of the IMC filter on `e_m`, Hz (omit: no filter).
    #[serde(default)]
    pub imc_cutoff: Option<f64>,
    /// Semi-implicit Euler sub-steps per period in the prediction model.
    #[serde(default = "one_u32")]
    pub substeps: u32,
    /// Node budget per solve (0: unlimited).
    #[serde(default)]
    pub node_budget: u32,
    /// Branch-and-bound lower bound.
    #[serde(default)]
    pub bound: BoundKind,
    /// Solver.
    #[serde(default)]
    pub solver: SolverKind,
    /// The fuzzy scaling machine (omit: γ = 1).
    #[serde(default)]
    pub scaling: Option<ScalingSpec>,
}

fn one_u32() -> u32 {
    1
}

fn default_min_force() -> f64 {
    1e-3
}

fn default_singular_damping() -> f64 {
    1e-3
}

/// The `[metrics]` table.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct MetricsSpec {
    /// Evaluation window `[t0, t1]`, s (default: the whole run).
    #[serde(default)]
    pub window: Option<[f64; 2]>,
}

/// An experiment with the text it came from.
#[derive(Debug, Clone)]
pub struct Loaded {
    /// The validated experiment.
    pub experiment: Experiment,
    /// The TOML text after `--set` overrides (what the log stores).
    pub resolved: String,
    /// The file it was read from.
    pub file: Option<PathBuf>,
}

/// Reads, overrides, deserialises and validates an experiment file.
pub fn load_file(path: &Path, overrides: &[(String, String)]) -> Result<Loaded, ConfigError> {
    let text = std::fs::read_to_string(path).map_err(|e| ConfigError {
        place: None,
        file: Some(path.to_path_buf()),
        message: format!("cannot read experiment: {e}"),
    })?;
    load_str(&text, Some(path.to_path_buf()), overrides)
}

/// Parses `KEY=VALUE` (as given to `--set`).
pub fn parse_override(s: &str) -> Result<(String, String), ConfigError> {
    forcectl_config::overrides::parse(s)
}

/// Applies `--set` overrides to a TOML text.
pub fn apply_overrides(text: &str, overrides: &[(String, String)]) -> Result<String, ConfigError> {
    forcectl_config::overrides::apply(text, overrides)
}

/// Deserialises an experiment without building it (no file is read, no
/// value past the schema checked).
pub fn parse_str(text: &str) -> Result<Experiment, ConfigError> {
    toml::from_str(text).map_err(|e| match e.span() {
        Some(span) => ConfigError::at(text, None, span.start, e.message().trim().to_string()),
        None => ConfigError::new(e.message().trim().to_string()),
    })
}

/// Overrides, deserialises and validates an experiment given as text.
pub fn load_str(
    text: &str,
    file: Option<PathBuf>,
    overrides: &[(String, String)],
) -> Result<Loaded, ConfigError> {
    let resolved = apply_overrides(text, overrides)?;
    let locator = Locator::new(&resolved, file.clone());
    // An error inside an overridden value is reported against the --set flag.
    let in_override = |offset: usize| -> Option<String> {
        overrides.iter().find_map(|(k, v)| {
            locator
                .span(k)
                .filter(|s| s.start <= offset && offset < s.end.max(s.start + 1))
                .map(|_| format!("--set {k}={v}"))
        })
    };
    let experiment: Experiment = toml::from_str(&resolved).map_err(|e| {
        let message = e.message().trim().to_string();
        match e.span() {
            Some(span) => match in_override(span.start) {
                Some(flag) => ConfigError::new(format!("{flag}: {message}")),
                None => ConfigError::at(&resolved, file.clone(), span.start, message),
            },
            None => ConfigError {
                place: None,
                file: file.clone(),
                message,
            },
        }
    })?;
    crate::scenario::Built::build(&experiment, &locator)
        .map(|_| ())
        .map_err(|mut e| {
            if let Some(place) = &e.place {
                let offset = forcectl_config::offset_of(&resolved, place.line, place.column);
                if let Some(flag) = in_override(offset) {
                    e = ConfigError::new(format!("{flag}: {}", e.message));
                }
            }
            e
        })?;
    Ok(Loaded {
        experiment,
        resolved,
        file,
    })
}
