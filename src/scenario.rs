//! Turns a deserialised [`Experiment`] into the objects of a run (world,
//! controller, reference), checking every value on the way. Every error
//! names the key it concerns and its place in the file.
//!
//! Two kinds of robot: the analytic planar 2-link arm (a 2-D task `[x, y]`)
//! and 6-joint serial chains from URDF or D-H rows (a 6-D task: position and
//! small-angle orientation in the task frame, [`TaskChain`]). The run loop
//! is generic over the task dimension `N`: [`Built`] holds either.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use forcectl_core::chain::{Chain, Pose, TaskChain};
use forcectl_core::filter::{Butterworth2, Filter, LowPass1};
use forcectl_core::fuzzy::{Mf, MfKind};
use forcectl_core::icft::{Icft, IcftReference, IcftState, ImpedanceLoop, LoopOutput};
use forcectl_core::impedance::Impedance;
use forcectl_core::model::{Estimated, Manipulator, Planar2Link};
use forcectl_core::mpa::{
    Alternatives, ForceModel, ForceMpa, ForceMpaState, FuzzyScalingMachine, LowerBound,
    ModelContact, MpaReference, Problem, Status,
};
use forcectl_core::plant::{Command, Measurement, Plant};
use forcectl_core::safety::{Limits, Reaction, Supervisor};
use forcectl_core::virtual_trajectory::{Stiffness, VirtualTrajectory};
use forcectl_core::ParamError;
use forcectl_sim::chain_world::{ChainWorld, Workpiece};
use forcectl_sim::contact::{Friction, NormalLaw};
use forcectl_sim::faults::{FaultInjector, FaultKind, ScheduledFault};
use forcectl_sim::geometry::{Contour2, Shape};
use forcectl_sim::planar::{JointFriction, PlanarArmWorld};
use forcectl_sim::profile::{Piece, Profile, Segment};
use forcectl_sim::sensor::ForceSensor;
use forcectl_sim::sensor_model::SampledParams;
use forcectl_sim::surface::{ContactSpec, Environment, Line};
use forcectl_sim::Never;
use nalgebra::{Matrix3, SVector, UnitQuaternion, Vector2, Vector3};
use serde_json::{json, Map, Value};

use crate::error::ConfigError;
use crate::experiment::*;
use crate::reference::{ForceRef, PositionRef, Reference};
use forcectl_config::Locator;

/// A control law as the run loop drives it, over an `N`-D task.
pub trait LoopController<const N: usize> {
    /// One control period at time `t` (period `dt`): read the measurement
    /// and the reference (predictive laws look ahead in it), return the
    /// command and the controller's internals for `/controller/state`.
    fn update(
        &mut self,
        meas: &Measurement<f64, N>,
        t: f64,
        dt: f64,
        reference: &Reference,
    ) -> ControlStep<N>;

    /// Figures over the whole run, added to the metrics as extra keys.
    fn summary(&self) -> BTreeMap<String, f64> {
        BTreeMap::new()
    }
}

/// What a controller returns each period.
#[derive(Debug, Clone)]
pub struct ControlStep<const N: usize> {
    /// The command to apply.
    pub command: Command<f64, N>,
    /// The virtual position `x_v` on the force axis, m (NaN if the law has none).
    pub x_v: f64,
    /// Everything else worth logging (`/controller/state`).
    pub record: Map<String, Value>,
}

/// The step of a controller whose command comes from the impedance inner
/// loop: its torque, and `x_v` plus the loop's figures added to `record`.
fn inner_loop_step<const N: usize>(
    out: &LoopOutput<f64, N>,
    x_v: f64,
    mut record: Map<String, Value>,
) -> ControlStep<N> {
    record.insert("x_v".into(), json!(x_v));
    record.insert("u_c".into(), json!(out.u_c.as_slice()));
    record.insert("u_q".into(), json!(out.u_q.as_slice()));
    record.insert("singular".into(), json!(out.singular));
    record.insert("invalid_input".into(), json!(out.invalid_input));
    ControlStep {
        command: Command::Torque(out.tau),
        x_v,
        record,
    }
}

/// Impedance control with force tracking.
pub struct IcftController<const N: usize, M> {
    /// Parameters.
    pub params: Icft<f64, N>,
    /// State.
    pub state: IcftState<f64>,
    /// The controller's model of the robot (eq. 16).
    pub model: M,
}

impl<const N: usize, M: Manipulator<f64, N>> LoopController<N> for IcftController<N, M> {
    fn update(
        &mut self,
        meas: &Measurement<f64, N>,
        t: f64,
        _dt: f64,
        reference: &Reference,
    ) -> ControlStep<N> {
        let r = reference.sample(t);
        let (x_d, xd_d) = reference.task_sample::<N>(&r);
        let out = self.params.update(
            &self.model,
            &mut self.state,
            meas,
            &IcftReference {
                f_d: r.f_d,
                x_d,
                xd_d,
            },
        );
        inner_loop_step(&out, self.state.x_v, Map::new())
    }
}

/// Horizon capacity of the MPA in experiments.
pub const MPA_MAX_HORIZON: usize = 8;
/// Alternatives capacity of the MPA in experiments.
pub const MPA_MAX_ALTERNATIVES: usize = 15;

/// Seed 000's predictive force controller.
pub struct MpaController<const N: usize, M> {
    /// Parameters.
    pub params: ForceMpa<f64, N, MPA_MAX_ALTERNATIVES>,
    /// State (with the branch-and-bound workspace).
    pub state: ForceMpaState<f64, MPA_MAX_HORIZON, MPA_MAX_ALTERNATIVES>,
    /// The controller's model of the robot (eq. 16).
    pub model: M,
    totals: MpaTotals,
}

#[derive(Default)]
struct MpaTotals {
    steps: u64,
    nodes: u64,
    nodes_max: u64,
    leaves: u64,
    pruned: u64,
    infeasible: u64,
    budget_exhausted: u64,
    gamma: f64,
    solve_ns: u128,
}

impl<const N: usize, M: Manipulator<f64, N>> LoopController<N> for MpaController<N, M> {
    fn update(
        &mut self,
        meas: &Measurement<f64, N>,
        t: f64,
        dt: f64,
        reference: &Reference,
    ) -> ControlStep<N> {
        let now = reference.sample(t);
        let (x_d, xd_d) = reference.task_sample::<N>(&now);
        let h_p = self.params.problem.horizon();
        let mut f_d = [0.0; MPA_MAX_HORIZON];
        let mut transition = now.force_transition;
        for (i, f) in f_d.iter_mut().enumerate().take(h_p) {
            let r = reference.sample(t + (i + 1) as f64 * dt);
            *f = r.f_d;
            transition |= r.force_transition;
        }
        let started = Instant::now();
        let out = self.params.update(
            &self.model,
            &mut self.state,
            meas,
            &MpaReference {
                f_d,
                x_d,
                xd_d,
                transition,
            },
        );
        let fig = self.state.last;
        let tot = &mut self.totals;
        tot.solve_ns += started.elapsed().as_nanos();
        tot.steps += 1;
        tot.nodes += fig.stats.nodes as u64;
        tot.nodes_max = tot.nodes_max.max(fig.stats.nodes as u64);
        tot.leaves += fig.stats.leaves as u64;
        tot.pruned += fig.stats.pruned as u64;
        tot.infeasible += fig.stats.infeasible as u64;
        tot.budget_exhausted += (fig.status == Status::BudgetExhausted) as u64;
        tot.gamma += fig.gamma;
        let mut record = Map::new();
        record.insert("gamma".into(), json!(fig.gamma));
        record.insert("e_m".into(), json!(fig.e_m));
        record.insert("e_mf".into(), json!(fig.e_mf));
        record.insert("predicted_error".into(), json!(fig.predicted_error));
        record.insert("cost".into(), json!(fig.cost));
        record.insert("nodes".into(), json!(fig.stats.nodes));
        record.insert("leaves".into(), json!(fig.stats.leaves));
        record.insert("pruned".into(), json!(fig.stats.pruned));
        record.insert("status".into(), json!(format!("{:?}", fig.status)));
        record.insert("transition".into(), json!(transition));
        inner_loop_step(&out, self.state.x_v, record)
    }

    fn summary(&self) -> BTreeMap<String, f64> {
        let t = &self.totals;
        let n = t.steps.max(1) as f64;
        let mut m = BTreeMap::new();
        m.insert("bnb_nodes_mean".into(), t.nodes as f64 / n);
        m.insert("bnb_nodes_max".into(), t.nodes_max as f64);
        m.insert("bnb_leaves_mean".into(), t.leaves as f64 / n);
        let considered = (t.nodes + t.infeasible) as f64;
        m.insert(
            "bnb_pruned_fraction".into(),
            if considered > 0.0 {
                t.pruned as f64 / considered
            } else {
                0.0
            },
        );
        m.insert(
            "bnb_budget_exhausted_steps".into(),
            t.budget_exhausted as f64,
        );
        m.insert("gamma_mean".into(), t.gamma / n);
        m.insert("solve_time_mean_us".into(), t.solve_ns as f64 / n / 1e3);
        m
    }
}

/// The ground truth the run loop logs and measures, whatever the robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    /// Tool point, base frame, m (`z = 0` for planar arms).
    pub position: Vector3<f64>,
    /// Tool velocity, base frame, m/s.
    pub velocity: Vector3<f64>,
    /// Tool orientation (chains), base frame.
    pub orientation: Option<UnitQuaternion<f64>>,
    /// Normal contact force, N.
    pub normal_force: f64,
    /// Friction force along the surface, N.
    pub tangential_force: f64,
    /// Penetration, m (negative: distance to the surface).
    pub penetration: f64,
    /// Contact stiffness in force, N/m.
    pub stiffness: f64,
}

/// A simulated robot with its environment, as the run loop drives it.
pub trait World<const N: usize> {
    /// The measurement now.
    fn measure(&mut self) -> Measurement<f64, N>;
    /// Applies a command (held until the next one).
    fn apply(&mut self, command: &Command<f64, N>);
    /// Integrates over `dt`.
    fn advance(&mut self, dt: f64);
    /// Injected environment faults (see `forcectl_sim::faults`).
    fn set_environment_faults(&mut self, stiffness_factor: f64, surface_present: bool);
    /// The ground truth now.
    fn observe(&self) -> Observation;
}

impl World<2> for PlanarArmWorld {
    fn measure(&mut self) -> Measurement<f64, 2> {
        Never::ok(Plant::measure(self))
    }
    fn apply(&mut self, command: &Command<f64, 2>) {
        Never::ok(Plant::apply(self, command))
    }
    fn advance(&mut self, dt: f64) {
        Never::ok(Plant::advance(self, dt))
    }
    fn set_environment_faults(&mut self, stiffness_factor: f64, surface_present: bool) {
        PlanarArmWorld::set_environment_faults(self, stiffness_factor, surface_present);
    }
    fn observe(&self) -> Observation {
        let t = self.truth();
        Observation {
            position: Vector3::new(t.position.x, t.position.y, 0.0),
            velocity: Vector3::new(t.velocity.x, t.velocity.y, 0.0),
            orientation: None,
            normal_force: t.contact.normal_force,
            tangential_force: t.contact.tangential_force,
            penetration: t.contact.penetration,
            stiffness: t.contact.stiffness,
        }
    }
}

/// A simulated chain whose force measurement is turned into the task
/// frame, `[R_fᵀ·f; R_fᵀ·m]` (the sensor reads the base frame), as the
/// task-space controller and the supervisor expect it.
pub struct ChainSim<const N: usize> {
    /// The simulation.
    pub world: ChainWorld<N>,
    /// The task frame `R_f` in the base frame.
    pub frame: Matrix3<f64>,
}

impl<const N: usize> World<N> for ChainSim<N> {
    fn measure(&mut self) -> Measurement<f64, N> {
        let mut m = Never::ok(Plant::measure(&mut self.world));
        // N >= 6 (a chain's task): force, then moment, then held joints (zero)
        let rt = self.frame.transpose();
        let f = rt * Vector3::new(m.force[0], m.force[1], m.force[2]);
        let n = rt * Vector3::new(m.force[3], m.force[4], m.force[5]);
        for i in 0..3 {
            m.force[i] = f[i];
            m.force[3 + i] = n[i];
        }
        m
    }
    fn apply(&mut self, command: &Command<f64, N>) {
        Never::ok(Plant::apply(&mut self.world, command))
    }
    fn advance(&mut self, dt: f64) {
        Never::ok(Plant::advance(&mut self.world, dt))
    }
    fn set_environment_faults(&mut self, stiffness_factor: f64, surface_present: bool) {
        self.world
            .set_environment_faults(stiffness_factor, surface_present);
    }
    fn observe(&self) -> Observation {
        let t = self.world.truth();
        let rot = nalgebra::Rotation3::from_matrix_unchecked(t.tool.rot);
        let c = t.contact;
        Observation {
            position: t.tool.pos,
            velocity: Vector3::new(t.twist[0], t.twist[1], t.twist[2]),
            orientation: Some(UnitQuaternion::from_rotation_matrix(&rot)),
            normal_force: c.map_or(0.0, |c| c.normal_force),
            tangential_force: c.map_or(0.0, |c| c.friction_force),
            penetration: c.map_or(f64::NEG_INFINITY, |c| c.proximity.depth),
            stiffness: c.map_or(0.0, |c| c.stiffness),
        }
    }
}

/// Everything a run needs, over an `N`-D task with the controller's model `M`.
pub struct Scenario<const N: usize, M> {
    /// The simulated plant.
    pub world: Box<dyn World<N>>,
    /// The control law.
    pub controller: Box<dyn LoopController<N>>,
    /// Desired force and motion (with the task frame).
    pub reference: Reference,
    /// Control period, s.
    pub dt: f64,
    /// Number of control steps.
    pub steps: usize,
    /// Pace to the wall clock.
    pub realtime: bool,
    /// Index of the force-controlled task axis.
    pub force_axis: usize,
    /// Metrics window `[t0, t1]`, s.
    pub window: (f64, f64),
    /// Below this desired force (N), contact is not required (`contact_lost_s`).
    pub contact_threshold: f64,
    /// The safety supervisor.
    pub supervisor: Option<Supervisor<f64, N>>,
    /// The controller's model of the robot, for the supervisor (workspace, reactions).
    pub safety_model: M,
    /// How long the reaction runs before the run stops, s.
    pub stop_after: f64,
    /// Injected faults.
    pub faults: FaultInjector<N>,
    /// Names of the joints, base to tip.
    pub joint_names: Vec<String>,
}

/// A scenario for one of the kinds of robot.
pub enum Built {
    /// The planar 2-link arm (2-D task).
    Planar(Box<Scenario<2, Estimated<Planar2Link<f64>>>>),
    /// A 6-joint chain (6-D task).
    Chain(Box<Scenario<6, Estimated<TaskChain<f64, 6>>>>),
    /// A 7-joint chain (6-D task and one held joint).
    Chain7(Box<Scenario<7, Estimated<TaskChain<f64, 7>>>>),
}

/// A box: lower and upper corners.
type Corners<const N: usize> = (SVector<f64, N>, SVector<f64, N>);

struct Ctx<'a> {
    loc: &'a Locator<'a>,
}

impl Ctx<'_> {
    fn err(&self, path: &str, msg: impl std::fmt::Display) -> ConfigError {
        self.loc.error(path, msg)
    }
    fn finite(&self, path: &str, v: f64) -> Result<f64, ConfigError> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(path, format!("must be a finite number, got {v}")))
        }
    }
    fn positive(&self, path: &str, v: f64) -> Result<f64, ConfigError> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(self.err(path, format!("must be greater than zero, got {v}")))
        }
    }
    fn non_negative(&self, path: &str, v: f64) -> Result<f64, ConfigError> {
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(self.err(path, format!("must not be negative, got {v}")))
        }
    }
    fn each(
        &self,
        path: &str,
        v: &[f64],
        f: fn(&Self, &str, f64) -> Result<f64, ConfigError>,
    ) -> Result<(), ConfigError> {
        for (i, &x) in v.iter().enumerate() {
            // A scalar given for all axes has no element to point at; the
            // locator falls back to the key.
            f(self, &format!("{path}[{i}]"), x)?;
        }
        Ok(())
    }
    /// `a` for `N` axes named `names`, each checked by `f`.
    fn axes<const N: usize>(
        &self,
        path: &str,
        a: &Axes,
        names: &str,
        f: fn(&Self, &str, f64) -> Result<f64, ConfigError>,
    ) -> Result<SVector<f64, N>, ConfigError> {
        Ok(SVector::from_column_slice(
            &self.axes_n(path, a, N, names, f)?,
        ))
    }
    /// [`axes`](Self::axes) for a count `n` known at run time.
    fn axes_n(
        &self,
        path: &str,
        a: &Axes,
        n: usize,
        names: &str,
        f: fn(&Self, &str, f64) -> Result<f64, ConfigError>,
    ) -> Result<Vec<f64>, ConfigError> {
        let v = a.values(n).ok_or_else(|| {
            self.err(
                path,
                format!(
                    "needs {n} values ({names}) or one for all, got {}",
                    a.0.len()
                ),
            )
        })?;
        if a.is_splat() {
            f(self, path, v[0])?;
        } else {
            self.each(path, &v, f)?;
        }
        Ok(v)
    }
    /// A vector of exactly `n` values.
    fn exactly(&self, path: &str, v: &[f64], n: usize, what: &str) -> Result<(), ConfigError> {
        if v.len() != n {
            return Err(self.err(path, format!("needs {n} values ({what}), got {}", v.len())));
        }
        self.each(path, v, Ctx::finite)
    }
    fn required<T: Clone>(&self, path: &str, v: Option<T>, why: &str) -> Result<T, ConfigError> {
        v.ok_or_else(|| self.err(path, format!("is required {why}")))
    }
    fn param(&self, prefix: &str, e: ParamError) -> ConfigError {
        self.err(&format!("{prefix}.{}", e.field()), e)
    }
    /// The directory relative paths in the experiment are resolved against.
    fn base_dir(&self) -> PathBuf {
        self.loc
            .file()
            .and_then(|f| f.parent())
            .map(Path::to_path_buf)
            .unwrap_or_default()
    }
}

/// An error for the first key given (`true`) of `keys`: it does not belong here.
fn refuse(cx: &Ctx, keys: &[(&str, bool)], why: &str) -> Result<(), ConfigError> {
    match keys.iter().find(|(_, given)| *given) {
        Some((key, _)) => Err(cx.err(key, why)),
        None => Ok(()),
    }
}

/// Names of the task axes of an `N`-D task, for messages.
fn task_names(n: usize) -> &'static str {
    match n {
        2 => "x, y",
        6 => "x, y, z, rx, ry, rz",
        _ => "x, y, z, rx, ry, rz, held joint",
    }
}

const JOINTS: &str = "one per joint";

/// What every kind of robot shares: run length, period, window.
struct Common {
    duration: f64,
    dt: f64,
    steps: usize,
    window: (f64, f64),
}

fn build_common(cx: &Ctx, exp: &Experiment) -> Result<Common, ConfigError> {
    let duration = cx.positive("run.duration", exp.run.duration)?;
    let dt = cx.positive("run.control_period", exp.run.control_period)?;
    if dt > duration {
        return Err(cx.err(
            "run.control_period",
            format!("must not exceed run.duration ({duration} s), got {dt} s"),
        ));
    }
    let steps = (duration / dt).round() as usize;
    if steps > 100_000_000 {
        return Err(cx.err("run.control_period", "gives more than 10^8 control steps"));
    }
    if exp.run.substeps == 0 || exp.run.substeps > 10_000 {
        return Err(cx.err("run.substeps", "must be between 1 and 10000"));
    }
    let window = match exp.metrics.window {
        Some([a, b]) => {
            cx.non_negative("metrics.window[0]", a)?;
            cx.finite("metrics.window[1]", b)?;
            if !(b > a) {
                return Err(cx.err(
                    "metrics.window",
                    format!("must be [t0, t1] with t0 < t1, got [{a}, {b}]"),
                ));
            }
            (a, b)
        }
        None => (0.0, f64::INFINITY),
    };
    Ok(Common {
        duration,
        dt,
        steps,
        window,
    })
}

/// The robot model an experiment names (inferred from its keys when
/// `model` is omitted).
pub fn robot_model(r: &RobotSpec) -> Option<RobotModel> {
    r.model.or(if r.urdf.is_some() {
        Some(RobotModel::Urdf)
    } else if r.dh.is_some() || r.preset == Some(RobotPreset::Pa10) {
        Some(RobotModel::Dh)
    } else if r.preset == Some(RobotPreset::Puma560Links23) {
        Some(RobotModel::Planar2Link)
    } else {
        None
    })
}

/// The task frame of an experiment (identity unless `controller.task_frame`).
pub fn task_frame(exp: &Experiment) -> Matrix3<f64> {
    match exp.controller.task_frame {
        Some([r, p, y]) => Pose::from_xyz_rpy([0.0; 3], [r, p, y]).rot,
        None => Matrix3::identity(),
    }
}

/// Coordinates of the position reference: 2 for the planar arm, 3 for chains.
pub fn position_dims(exp: &Experiment) -> usize {
    match robot_model(&exp.robot) {
        Some(RobotModel::Planar2Link) | None => 2,
        Some(_) => 3,
    }
}

impl Built {
    /// Builds and validates a run from an experiment.
    pub fn build(exp: &Experiment, loc: &Locator) -> Result<Built, ConfigError> {
        let cx = Ctx { loc };
        let common = build_common(&cx, exp)?;
        match robot_model(&exp.robot) {
            Some(RobotModel::Planar2Link) => {
                build_planar(&cx, exp, &common).map(|s| Built::Planar(Box::new(s)))
            }
            Some(RobotModel::Urdf | RobotModel::Dh) => {
                let (chain, names) = build_chain_model(&cx, &exp.robot)?;
                match chain.dof() {
                    6 => build_chain::<6>(&cx, exp, &common, &chain, names)
                        .map(|s| Built::Chain(Box::new(s))),
                    7 => build_chain::<7>(&cx, exp, &common, &chain, names)
                        .map(|s| Built::Chain7(Box::new(s))),
                    n => Err(cx.err("robot", chain_size_message(n))),
                }
            }
            None => Err(cx.err(
                "robot",
                "needs `model = \"planar_2link\"`, `urdf = \"...\"` or `dh = [[...]]`",
            )),
        }
    }
}

/// The parts every scenario shares, once the robot-specific ones are built.
#[allow(clippy::too_many_arguments)]
fn assemble<const N: usize, M: Manipulator<f64, N> + Clone + 'static>(
    cx: &Ctx,
    exp: &Experiment,
    common: &Common,
    world: Box<dyn World<N>>,
    reference: Reference,
    safety_model: M,
    retract: SVector<f64, N>,
    joint_box: Corners<N>,
    joint_names: Vec<String>,
    q0: SVector<f64, N>,
) -> Result<Scenario<N, M>, ConfigError> {
    let axis = exp.controller.force_axis.index();
    let controller = build_controller(cx, &exp.controller, safety_model.clone(), common.dt)?;
    // a chain's rotational axes: the reaction's gains act at a 5 cm lever arm
    let weights = SVector::<f64, N>::from_fn(|i, _| if i < 3 || N == 2 { 1.0 } else { 0.0025 });
    let supervisor = build_supervisor(
        cx,
        &exp.safety,
        axis,
        common.dt,
        reference.dims,
        retract,
        joint_box,
    )?
    .map(|s| {
        s.with_reaction_weights(weights)
            .map_err(|e| cx.param("safety", e))
    })
    .transpose()?;
    if let Some(sup) = &supervisor {
        // the reaction holds its torque over a control period: its joint
        // damping must not overshoot the lightest joint
        let d = sup.reaction_damping(&safety_model, &q0);
        let m = safety_model.mass_matrix(&q0);
        for i in 0..N {
            let ratio = common.dt * d[i] / m[(i, i)];
            if ratio > 1.0 {
                return Err(cx.err(
                    "safety.reaction.damping",
                    format!(
                        "{} makes the reaction unstable at this control period: joint `{}` gets {:.3} N·m·s/rad on {:.4} kg·m² (dt·d/M = {:.2} > 1); use at most {:.3}",
                        exp.safety.reaction.damping,
                        joint_names[i],
                        d[i],
                        m[(i, i)],
                        ratio,
                        exp.safety.reaction.damping / ratio
                    ),
                ));
            }
        }
    }
    let faults = build_faults::<N>(cx, &exp.faults, common.duration)?;
    Ok(Scenario {
        world,
        controller,
        reference,
        dt: common.dt,
        steps: common.steps,
        realtime: exp.run.realtime,
        force_axis: axis,
        window: common.window,
        contact_threshold: exp.controller.min_force.max(1e-9),
        supervisor,
        safety_model,
        stop_after: cx.non_negative("safety.stop_after", exp.safety.stop_after)?,
        faults,
        joint_names,
    })
}

fn estimated<M>(cx: &Ctx, m: &InnerModelSpec, model: M) -> Result<Estimated<M>, ConfigError> {
    Ok(Estimated {
        model,
        inertia_scale: cx.positive("controller.model.inertia_scale", m.inertia_scale)?,
        gravity_scale: cx.non_negative("controller.model.gravity_scale", m.gravity_scale)?,
        coriolis_scale: cx.non_negative("controller.model.coriolis_scale", m.coriolis_scale)?,
    })
}

fn build_planar(
    cx: &Ctx,
    exp: &Experiment,
    common: &Common,
) -> Result<Scenario<2, Estimated<Planar2Link<f64>>>, ConfigError> {
    let r = &exp.robot;
    refuse(
        cx,
        &[
            ("robot.urdf", r.urdf.is_some()),
            ("robot.base", r.base.is_some()),
            ("robot.tip", r.tip.is_some()),
            ("robot.dh", r.dh.is_some()),
            ("robot.convention", r.convention.is_some()),
            ("robot.tool", r.tool.is_some()),
            ("robot.q0", r.q0.is_some()),
            ("robot.hold_joint", r.hold_joint.is_some()),
            ("controller.task_frame", exp.controller.task_frame.is_some()),
        ],
        "is for chains (URDF, D-H), not the planar arm",
    )?;
    let reference = build_reference(cx, exp, 2, None, Matrix3::identity())?;
    let arm = build_arm(cx, r)?;
    let elbow_up = r.elbow == Elbow::Up;
    for (i, p) in reference.position.path_points(50).iter().enumerate() {
        if arm.inverse_kinematics(&p.xy(), elbow_up).is_none() {
            let path = if i == 0 {
                "reference.position.from"
            } else {
                "reference.position.to"
            };
            return Err(cx.err(
                path,
                format!(
                    "the path passes through ({:.4}, {:.4}) m, out of the arm's reach",
                    p.x, p.y
                ),
            ));
        }
    }
    let start = match r.start {
        Some(s) => {
            cx.each("robot.start", &s, Ctx::finite)?;
            Vector2::new(s[0], s[1])
        }
        None => reference.sample(0.0).x_d.xy(),
    };
    let q0 = arm.inverse_kinematics(&start, elbow_up).ok_or_else(|| {
        cx.err(
            "robot.start",
            format!("({}, {}) m is out of the arm's reach", start.x, start.y),
        )
    })?;

    let jf = &r.joint_friction;
    let zero = Axes::splat(0.0);
    let viscous = cx.axes::<2>(
        "robot.joint_friction.viscous",
        jf.viscous.as_ref().unwrap_or(&zero),
        JOINTS,
        Ctx::non_negative,
    )?;
    let coulomb = cx.axes::<2>(
        "robot.joint_friction.coulomb",
        jf.coulomb.as_ref().unwrap_or(&zero),
        JOINTS,
        Ctx::non_negative,
    )?;
    let joint_friction = JointFriction {
        viscous: viscous.into(),
        coulomb: coulomb.into(),
        smoothing: match jf.smoothing {
            Some(s) => cx.positive("robot.joint_friction.smoothing", s)?,
            None => JointFriction::default_smoothing(),
        },
    };

    // `Axis` goes up to z; the planar arm has x and y
    let axis = exp.controller.force_axis.index();
    if axis >= 2 {
        return Err(cx.err(
            "controller.force_axis",
            "must be one of the robot's position axes (x, y)",
        ));
    }
    let mut retract = SVector::<f64, 2>::zeros();
    retract[axis] = -1.0;
    let env = match &exp.environment {
        Some(e) => {
            let env = build_environment(cx, e, common.duration)?;
            retract = -env.line.normal;
            Some(env)
        }
        None => None,
    };
    let sensor = build_sensor::<2>(cx, &exp.sensor, common.dt)?;
    let world = PlanarArmWorld::new(
        arm,
        joint_friction,
        env,
        sensor,
        exp.run.substeps as usize,
        q0,
    );
    let model = estimated(cx, &exp.controller.model, arm)?;
    let inf = SVector::repeat(f64::INFINITY);
    assemble(
        cx,
        exp,
        common,
        Box::new(world),
        reference,
        model,
        retract,
        (-inf, inf),
        vec!["joint1".into(), "joint2".into()],
        q0,
    )
}

fn chain_size_message(n: usize) -> String {
    format!(
        "has {n} joints; experiments run chains of 6 joints (a 6-D task: position and orientation) or 7 (plus a held joint, `robot.hold_joint`)"
    )
}

/// The chain an experiment names (up to 8 joints, tool and joint losses
/// applied), with its joint names.
fn build_chain_model(cx: &Ctx, r: &RobotSpec) -> Result<(Chain<f64, 8>, Vec<String>), ConfigError> {
    refuse(
        cx,
        &[
            ("robot.length", r.length.is_some()),
            ("robot.mass", r.mass.is_some()),
            ("robot.com", r.com.is_some()),
            ("robot.inertia", r.inertia.is_some()),
            ("robot.start", r.start.is_some()),
            ("robot.elbow", r.elbow != Elbow::default()),
        ],
        "is for the planar arm; chains start at `robot.q0`",
    )?;
    // load with room to spare, so a chain of the wrong size gets a clear message
    let (chain, names): (Chain<f64, 8>, Vec<String>) = match robot_model(r) {
        Some(RobotModel::Urdf) => {
            refuse(
                cx,
                &[
                    ("robot.dh", r.dh.is_some()),
                    ("robot.convention", r.convention.is_some()),
                    ("robot.preset", r.preset.is_some()),
                ],
                "is for D-H robots, not URDF ones",
            )?;
            let file = cx.required("robot.urdf", r.urdf.clone(), "for a URDF robot")?;
            let base = cx.required(
                "robot.base",
                r.base.clone(),
                "for a URDF robot (the base link)",
            )?;
            let tip = cx.required(
                "robot.tip",
                r.tip.clone(),
                "for a URDF robot (the tip link)",
            )?;
            let path = cx.base_dir().join(&file);
            let u = forcectl_sim::urdf::load_file::<8>(&path, &base, &tip).map_err(|e| {
                let msg = match e {
                    // names the file already
                    forcectl_sim::urdf::UrdfError::Io { .. } => e.to_string(),
                    _ => format!("{}: {e}", path.display()),
                };
                cx.err("robot.urdf", msg)
            })?;
            (u.chain, u.joints)
        }
        _ => {
            refuse(
                cx,
                &[
                    ("robot.base", r.base.is_some()),
                    ("robot.tip", r.tip.is_some()),
                ],
                "is for URDF robots, not D-H ones",
            )?;
            let convention = match &r.convention {
                Some(c) => c
                    .parse::<forcectl_sim::dh::DhConvention>()
                    .map_err(|e| cx.err("robot.convention", e))?,
                None => forcectl_sim::dh::DhConvention::Modified,
            };
            let chain = match (&r.dh, r.preset) {
                (Some(rows), _) => forcectl_sim::dh::chain_from_rows::<8, _>(rows, convention)
                    .map_err(|e| cx.err("robot.dh", e))?,
                (None, Some(RobotPreset::Pa10)) => {
                    if r.convention.is_some() {
                        return Err(cx.err(
                            "robot.convention",
                            "the PA10 preset is Craig's table; give `dh` rows to change it",
                        ));
                    }
                    forcectl_sim::dh::chain_from_rows::<8, _>(
                        &forcectl_sim::dh::pa10_rows(),
                        convention,
                    )
                    .map_err(|e| cx.err("robot.preset", e))?
                }
                (None, _) => return Err(cx.err("robot", "needs `dh` rows or `preset = \"pa10\"`")),
            };
            let names = (1..=chain.dof()).map(|i| format!("joint{i}")).collect();
            (chain, names)
        }
    };
    if !(6..=7).contains(&chain.dof()) {
        return Err(cx.err("robot", chain_size_message(chain.dof())));
    }
    let mut joints: Vec<_> = chain.joints().to_vec();
    let n = joints.len();
    let per_joint = |path: &str, a: &Axes| cx.axes_n(path, a, n, JOINTS, Ctx::non_negative);
    let jf = &r.joint_friction;
    if let Some(a) = &jf.viscous {
        let v = per_joint("robot.joint_friction.viscous", a)?;
        for (j, x) in joints.iter_mut().zip(v.iter()) {
            j.limits.damping = *x;
        }
    }
    if let Some(a) = &jf.coulomb {
        let v = per_joint("robot.joint_friction.coulomb", a)?;
        for (j, x) in joints.iter_mut().zip(v.iter()) {
            j.limits.friction = *x;
        }
    }
    if jf.smoothing.is_some() {
        return Err(cx.err(
            "robot.joint_friction.smoothing",
            "is for the planar arm (chains smooth the Coulomb sign at 0.01 rad/s)",
        ));
    }
    let mut tip = *chain.tip();
    if let Some(t) = r.tool {
        cx.each("robot.tool", &t, Ctx::finite)?;
        tip = tip.compose(&Pose::translation(t[0], t[1], t[2]));
    }
    let mut out = Chain::<f64, 8>::new(&joints, tip).map_err(|e| cx.param("robot", e))?;
    let g = cx.non_negative("robot.gravity", r.gravity.unwrap_or(9.81))?;
    out.set_gravity(Vector3::new(0.0, 0.0, -g));
    Ok((out, names))
}

fn build_chain<const N: usize>(
    cx: &Ctx,
    exp: &Experiment,
    common: &Common,
    loaded: &Chain<f64, 8>,
    names: Vec<String>,
) -> Result<Scenario<N, Estimated<TaskChain<f64, N>>>, ConfigError> {
    let r = &exp.robot;
    let mut chain =
        Chain::<f64, N>::new(loaded.joints(), *loaded.tip()).map_err(|e| cx.param("robot", e))?;
    chain.set_gravity(loaded.gravity());
    let q0 = cx.required(
        "robot.q0",
        r.q0.clone(),
        "for chains (joint positions at the start, rad)",
    )?;
    cx.exactly("robot.q0", &q0, N, JOINTS)?;
    let q0 = SVector::<f64, N>::from_column_slice(&q0);
    // a redundant chain holds one joint as its seventh task coordinate
    let held = match (&r.hold_joint, N) {
        (None, 6) => vec![],
        (Some(_), 6) => {
            return Err(cx.err("robot.hold_joint", "is for 7-joint chains (this one has 6)"))
        }
        (None, _) => {
            return Err(cx.err(
                "robot.hold_joint",
                format!(
                    "is required for a {N}-joint chain: the joint whose angle is held (one of {})",
                    names.join(", ")
                ),
            ))
        }
        (Some(j), _) => vec![names.iter().position(|n| n == j).ok_or_else(|| {
            cx.err(
                "robot.hold_joint",
                format!("no joint `{j}` in the chain; it has {}", names.join(", ")),
            )
        })?],
    };
    let tool0 = chain.forward_kinematics(&q0);
    if let Some(f) = exp.controller.task_frame {
        cx.each("controller.task_frame", &f, Ctx::finite)?;
    }
    let frame = task_frame(exp);
    let reference = build_reference(cx, exp, 3, Some(tool0.pos), frame)?;
    let start: Vec<f64> = held.iter().map(|&j| q0[j]).collect();
    let task = TaskChain::redundant(chain, frame, tool0.rot, &held, &start)
        .map_err(|e| cx.param("robot", e))?;
    let model = estimated(cx, &exp.controller.model, task)?;

    let axis = exp.controller.force_axis.index();
    // a chain's force axis is one of x, y, z: `Axis` has no other
    let mut retract = SVector::<f64, N>::zeros();
    retract[axis] = -1.0;
    let mut world = ChainWorld::new(chain, q0)
        .with_substeps(exp.run.substeps as usize)
        .with_joint_losses(true)
        .with_sensor(build_sensor::<N>(cx, &exp.sensor, common.dt)?);
    if let Some(e) = &exp.environment {
        let w = build_workpiece(cx, e, common.duration)?;
        // away from the surface at the start: minus its normal, in task coordinates
        let n = frame.transpose() * w.shape.query(&tool0.pos).normal;
        retract = SVector::<f64, N>::zeros();
        for i in 0..3 {
            retract[i] = -n[i];
        }
        world = world.with_workpiece(w);
    }
    let lower = SVector::<f64, N>::from_fn(|i, _| chain.joints()[i].limits.lower);
    let upper = SVector::<f64, N>::from_fn(|i, _| chain.joints()[i].limits.upper);
    for i in 0..N {
        if !(lower[i] <= q0[i] && q0[i] <= upper[i]) {
            return Err(cx.err(
                &format!("robot.q0[{i}]"),
                format!(
                    "{} is outside joint `{}`'s limits [{}, {}]",
                    q0[i], names[i], lower[i], upper[i]
                ),
            ));
        }
    }
    assemble(
        cx,
        exp,
        common,
        Box::new(ChainSim { world, frame }),
        reference,
        model,
        retract,
        (lower, upper),
        names,
        q0,
    )
}

fn build_arm(cx: &Ctx, r: &RobotSpec) -> Result<Planar2Link<f64>, ConfigError> {
    let base = match r.preset {
        Some(RobotPreset::Puma560Links23) => Some(Planar2Link::<f64>::puma_560_links_2_3()),
        Some(RobotPreset::Pa10) => {
            return Err(cx.err(
                "robot.preset",
                "`pa10` is a 6-joint chain, not a planar arm",
            ))
        }
        None => None,
    };
    let length = match (r.length, base) {
        (Some(l), _) => l,
        (None, Some(b)) => b.length,
        (None, None) => return Err(cx.err("robot", "needs `preset` or `length` and `mass`")),
    };
    let mass = match (r.mass, base) {
        (Some(m), _) => m,
        (None, Some(b)) => b.mass,
        (None, None) => return Err(cx.err("robot", "needs `preset` or `length` and `mass`")),
    };
    cx.each("robot.length", &length, Ctx::positive)?;
    cx.each("robot.mass", &mass, Ctx::positive)?;
    let gravity = cx.non_negative("robot.gravity", r.gravity.unwrap_or(9.81))?;
    let rods = Planar2Link::uniform_rods(length, mass, gravity);
    let com = r.com.unwrap_or(rods.com);
    let inertia = r.inertia.unwrap_or(rods.inertia);
    cx.each("robot.com", &com, Ctx::non_negative)?;
    cx.each("robot.inertia", &inertia, Ctx::non_negative)?;
    Planar2Link::new(length, mass, com, inertia, gravity).map_err(|e| cx.param("robot", e))
}

fn build_profile(cx: &Ctx, path: &str, p: &ProfileSpec) -> Result<Profile, ConfigError> {
    match p {
        ProfileSpec::Constant(v) => Ok(Profile::Constant(cx.finite(path, *v)?)),
        ProfileSpec::Pieces(pieces) => {
            if pieces.is_empty() {
                return Err(cx.err(path, "needs at least one piece"));
            }
            let mut out = Vec::with_capacity(pieces.len());
            let mut last_until = f64::NEG_INFINITY;
            for (i, s) in pieces.iter().enumerate() {
                let at = format!("{path}[{i}]");
                let req = |name: &str, v: Option<f64>| -> Result<f64, ConfigError> {
                    match v {
                        Some(v) => cx.finite(&format!("{at}.{name}"), v),
                        None => Err(cx.err(
                            &at,
                            format!("a `{}` piece needs `{name}`", kind_name(s.kind)),
                        )),
                    }
                };
                let piece = match s.kind {
                    PieceKind::Constant => Piece::Constant {
                        value: req("value", s.value)?,
                    },
                    PieceKind::Sine => Piece::Sine {
                        offset: req("offset", s.offset)?,
                        amplitude: req("amplitude", s.amplitude)?,
                        omega: req("omega", s.omega)?,
                        phase: s.phase.unwrap_or(0.0),
                    },
                    PieceKind::Exp => Piece::Exp {
                        scale: req("scale", s.scale)?,
                        rate: req("rate", s.rate)?,
                        t0: s.t0.unwrap_or(0.0),
                    },
                    PieceKind::Ramp => Piece::Ramp {
                        from: req("from", s.from)?,
                        to: req("to", s.to)?,
                        t0: req("t0", s.t0)?,
                        t1: req("t1", s.t1)?,
                    },
                };
                if let Some(u) = s.until {
                    cx.finite(&format!("{at}.until"), u)?;
                    if u <= last_until {
                        return Err(
                            cx.err(&format!("{at}.until"), "must increase from piece to piece")
                        );
                    }
                    last_until = u;
                } else if i + 1 != pieces.len() {
                    return Err(cx.err(&at, "every piece but the last needs `until`"));
                }
                out.push(Segment {
                    until: s.until,
                    piece,
                });
            }
            Ok(Profile::Piecewise(out))
        }
    }
}

fn kind_name(k: PieceKind) -> &'static str {
    match k {
        PieceKind::Constant => "constant",
        PieceKind::Sine => "sine",
        PieceKind::Exp => "exp",
        PieceKind::Ramp => "ramp",
    }
}

/// The contact behaviour of `[environment]`: law, stiffness `k_e(t)`,
/// friction and surface motion, from the material preset and the keys
/// that override it.
struct ContactParts {
    law: NormalLaw,
    stiffness: Profile,
    friction: Friction,
    offset: Profile,
}

fn build_contact(
    cx: &Ctx,
    e: &EnvironmentSpec,
    duration: f64,
) -> Result<ContactParts, ConfigError> {
    let material = match &e.material {
        Some(name) => Some(forcectl_sim::material::material(name).ok_or_else(|| {
            cx.err(
                "environment.material",
                format!(
                    "unknown material `{name}`; the presets are {}",
                    forcectl_sim::material::names().join(", ")
                ),
            )
        })?),
        None => None,
    };
    let law = match (e.law, material) {
        (Some(LawKind::MarhefkaOrin), _) => NormalLaw::MarhefkaOrin {
            rho: cx.non_negative(
                "environment.rho",
                cx.required("environment.rho", e.rho, "for law = \"marhefka_orin\"")?,
            )?,
        },
        (Some(LawKind::HuntCrossley), _) => NormalLaw::HuntCrossley {
            exponent: cx.positive("environment.exponent", e.exponent.unwrap_or(1.5))?,
            lambda: cx.non_negative(
                "environment.lambda",
                cx.required(
                    "environment.lambda",
                    e.lambda,
                    "for law = \"hunt_crossley\"",
                )?,
            )?,
        },
        (Some(LawKind::Linear), _) => NormalLaw::Linear {
            damping: cx.non_negative("environment.damping", e.damping.unwrap_or(0.0))?,
        },
        (None, Some(m)) => match e.rho {
            Some(rho) => NormalLaw::MarhefkaOrin {
                rho: cx.non_negative("environment.rho", rho)?,
            },
            None => m.law(),
        },
        (None, None) => return Err(cx.err("environment", "needs `law` (or a `material` preset)")),
    };
    let stiffness = match (&e.stiffness, material) {
        (Some(p), _) => build_profile(cx, "environment.stiffness", p)?,
        (None, Some(m)) => Profile::Constant(m.stiffness),
        (None, None) => {
            return Err(cx.err("environment", "needs `stiffness` (or a `material` preset)"))
        }
    };
    let k_min = stiffness.min_over(0.0, duration, 1e-3);
    if !(k_min >= 0.0) {
        return Err(cx.err(
            "environment.stiffness",
            format!("must not be negative during the run, reaches {k_min} N/m"),
        ));
    }
    let offset = match &e.offset {
        Some(o) => build_profile(cx, "environment.offset", o)?,
        None => Profile::Constant(0.0),
    };
    let friction = match (&e.friction, material) {
        (Some(f), _) => Friction {
            mu: cx.non_negative("environment.friction.mu", f.mu)?,
            viscous: cx.non_negative("environment.friction.viscous", f.viscous)?,
            smoothing_speed: match f.smoothing_speed {
                Some(s) => cx.positive("environment.friction.smoothing_speed", s)?,
                None => Friction::default_smoothing(),
            },
        },
        (None, Some(m)) => m.friction(),
        (None, None) => Friction {
            mu: 0.0,
            viscous: 0.0,
            smoothing_speed: Friction::default_smoothing(),
        },
    };
    Ok(ContactParts {
        law,
        stiffness,
        friction,
        offset,
    })
}

fn build_environment(
    cx: &Ctx,
    e: &EnvironmentSpec,
    duration: f64,
) -> Result<Environment, ConfigError> {
    let s = &e.surface;
    if s.kind.is_some() {
        return Err(cx.err(
            "environment.surface.kind",
            "is for chains; the planar arm's surface is a line `{ from, to, inward }`",
        ));
    }
    let why = "for the planar arm's surface line";
    let from = cx.required("environment.surface.from", s.from, why)?;
    let to = cx.required("environment.surface.to", s.to, why)?;
    let inward = cx.required("environment.surface.inward", s.inward, why)?;
    cx.each("environment.surface.from", &from, Ctx::finite)?;
    cx.each("environment.surface.to", &to, Ctx::finite)?;
    cx.each("environment.surface.inward", &inward, Ctx::finite)?;
    let line = Line::through(
        Vector2::from(from),
        Vector2::from(to),
        Vector2::from(inward),
    )
    .ok_or_else(|| {
        cx.err(
            "environment.surface",
            "`from` and `to` must differ and `inward` must not be parallel to the surface",
        )
    })?;
    let c = build_contact(cx, e, duration)?;
    Ok(Environment {
        line,
        offset: c.offset,
        contact: ContactSpec {
            law: c.law,
            stiffness: c.stiffness,
            friction: c.friction,
        },
    })
}

fn build_workpiece(cx: &Ctx, e: &EnvironmentSpec, duration: f64) -> Result<Workpiece, ConfigError> {
    let s = &e.surface;
    let p = "environment.surface";
    for (key, given) in [
        ("from", s.from.is_some()),
        ("to", s.to.is_some()),
        ("inward", s.inward.is_some()),
    ] {
        if given {
            return Err(cx.err(
                &format!("{p}.{key}"),
                "is for the planar arm's surface line; chains take a shape (`kind`)",
            ));
        }
    }
    let v3 = |key: &str, v: Option<[f64; 3]>, why: &str| -> Result<Vector3<f64>, ConfigError> {
        let path = format!("{p}.{key}");
        let v = cx.required(&path, v, why)?;
        cx.each(&path, &v, Ctx::finite)?;
        Ok(Vector3::from(v))
    };
    let kind = cx.required(
        &format!("{p}.kind"),
        s.kind,
        "for chains: \"plane\", \"inclined_plane\", \"box\" or \"contour\"",
    )?;
    let rpy = match s.rpy {
        Some(r) => {
            cx.each(&format!("{p}.rpy"), &r, Ctx::finite)?;
            r
        }
        None => [0.0; 3],
    };
    let shape = match kind {
        ShapeKind::Plane => Shape::plane(
            v3("point", s.point, "for a plane")?,
            v3("normal", s.normal, "for a plane (into the material)")?,
        )
        .map_err(|e| cx.err(&format!("{p}.normal"), e))?,
        ShapeKind::InclinedPlane => Shape::inclined_plane(
            v3("point", s.point, "for an inclined plane")?,
            cx.finite(
                &format!("{p}.angle"),
                cx.required(
                    &format!("{p}.angle"),
                    s.angle,
                    "for an inclined plane (rad)",
                )?,
            )?,
        ),
        ShapeKind::Box => {
            let c = v3("center", s.center, "for a box")?;
            let h = v3("half_extents", s.half_extents, "for a box")?;
            Shape::cuboid(Pose::from_xyz_rpy(c.into(), rpy), h)
                .map_err(|e| cx.err(&format!("{p}.half_extents"), e))?
        }
        ShapeKind::Contour => {
            let origin = v3("center", Some(s.center.unwrap_or([0.0; 3])), "")?;
            let start = cx.required(&format!("{p}.start"), s.start, "for a contour ([u, v], m)")?;
            cx.each(&format!("{p}.start"), &start, Ctx::finite)?;
            let steps = cx.required(
                &format!("{p}.path"),
                s.path.as_ref(),
                "for a contour: pieces { to = [u, v] } and { to, center, ccw }",
            )?;
            let mut b = Contour2::start(start);
            for (i, st) in steps.iter().enumerate() {
                let at = format!("{p}.path[{i}]");
                cx.each(&format!("{at}.to"), &st.to, Ctx::finite)?;
                b = match st.center {
                    Some(c) => {
                        cx.each(&format!("{at}.center"), &c, Ctx::finite)?;
                        b.arc_to(st.to, c, st.ccw.unwrap_or(true))
                    }
                    None if st.ccw.is_some() => {
                        return Err(cx.err(&format!("{at}.ccw"), "is for arcs (give `center`)"))
                    }
                    None => b.line_to(st.to),
                };
            }
            let contour = b.close().map_err(|e| cx.err(&format!("{p}.path"), e))?;
            Shape::Contour {
                pose: Pose::from_xyz_rpy(origin.into(), rpy),
                contour,
            }
        }
    };
    let (point, normal, angle) = (s.point.is_some(), s.normal.is_some(), s.angle.is_some());
    let (center, half, rpy_given) = (
        s.center.is_some(),
        s.half_extents.is_some(),
        s.rpy.is_some(),
    );
    let (start, path) = (s.start.is_some(), s.path.is_some());
    let misplaced: &[(&str, bool)] = match kind {
        ShapeKind::Plane => &[
            ("angle", angle),
            ("center", center),
            ("half_extents", half),
            ("rpy", rpy_given),
            ("start", start),
            ("path", path),
        ],
        ShapeKind::InclinedPlane => &[
            ("normal", normal),
            ("center", center),
            ("half_extents", half),
            ("rpy", rpy_given),
            ("start", start),
            ("path", path),
        ],
        ShapeKind::Box => &[
            ("point", point),
            ("normal", normal),
            ("angle", angle),
            ("start", start),
            ("path", path),
        ],
        ShapeKind::Contour => &[
            ("point", point),
            ("normal", normal),
            ("angle", angle),
            ("half_extents", half),
        ],
    };
    if let Some((key, _)) = misplaced.iter().find(|(_, g)| *g) {
        return Err(cx.err(
            &format!("{p}.{key}"),
            "does not belong to this kind of surface",
        ));
    }
    let c = build_contact(cx, e, duration)?;
    let motion = match (&e.offset, &shape) {
        (None, _) => None,
        (Some(_), Shape::Plane { normal, .. }) => Some((*normal, c.offset)),
        (Some(_), _) => {
            return Err(cx.err(
                "environment.offset",
                "moves planes only (along their normal)",
            ))
        }
    };
    let (stiffness, profile) = match c.stiffness {
        Profile::Constant(k) => (k, None),
        p => (p.eval(0.0), Some(p)),
    };
    Ok(Workpiece {
        shape,
        law: c.law,
        stiffness,
        friction: c.friction,
        stiffness_profile: profile,
        motion,
    })
}

fn build_sensor<const N: usize>(
    cx: &Ctx,
    s: &SensorSpec,
    dt: f64,
) -> Result<ForceSensor<N>, ConfigError> {
    let noise = cx.axes::<N>(
        "sensor.noise_std",
        &s.noise_std,
        task_names(N),
        Ctx::non_negative,
    )?;
    let bias = cx.axes::<N>("sensor.bias", &s.bias, task_names(N), Ctx::finite)?;
    let fs = 1.0 / dt;
    let cutoff = |why: &str| -> Result<f64, ConfigError> {
        let c = cx.required("sensor.filter.cutoff", s.filter.cutoff, why)?;
        cx.positive("sensor.filter.cutoff", c)?;
        if c >= fs / 2.0 {
            return Err(cx.err(
                "sensor.filter.cutoff",
                format!(
                    "must be below half the control rate ({} Hz), got {c} Hz",
                    fs / 2.0
                ),
            ));
        }
        Ok(c)
    };
    let filter = match s.filter.kind {
        FilterKind::None => Filter::None,
        FilterKind::FirstOrder => Filter::FirstOrder(
            LowPass1::new(cutoff("for a first_order filter")?, fs)
                .map_err(|e| cx.param("sensor.filter", e))?,
        ),
        FilterKind::Butterworth2 => Filter::Butterworth2(
            Butterworth2::new(cutoff("for a butterworth2 filter")?, fs)
                .map_err(|e| cx.param("sensor.filter", e))?,
        ),
    };
    let resolution = cx.axes::<N>(
        "sensor.resolution",
        &s.resolution,
        task_names(N),
        Ctx::non_negative,
    )?;
    let rate = match s.rate {
        Some(r) => cx.positive("sensor.rate", r)?,
        None => f64::INFINITY,
    };
    let params = SampledParams {
        noise_std: noise,
        bias,
        resolution,
        rate,
        delay: cx.non_negative("sensor.delay", s.delay)?,
        seed: s.seed,
    };
    ForceSensor::sampled(params, filter).map_err(|e| cx.err("sensor", e))
}

fn build_reference(
    cx: &Ctx,
    exp: &Experiment,
    dims: usize,
    default_from: Option<Vector3<f64>>,
    frame: Matrix3<f64>,
) -> Result<Reference, ConfigError> {
    let f = &exp.reference.force;
    let force = match f.kind {
        ForceRefKind::Constant => ForceRef::Constant(cx.finite(
            "reference.force.value",
            cx.required("reference.force.value", f.value, "for kind = \"constant\"")?,
        )?),
        ForceRefKind::SmoothStep => {
            let why = "for kind = \"smooth_step\"";
            ForceRef::SmoothStep {
                from: cx.finite("reference.force.from", f.from.unwrap_or(0.0))?,
                to: cx.finite(
                    "reference.force.to",
                    cx.required("reference.force.to", f.to, why)?,
                )?,
                start: cx.non_negative("reference.force.start", f.start.unwrap_or(0.0))?,
                rise: cx.positive(
                    "reference.force.rise",
                    cx.required("reference.force.rise", f.rise, why)?,
                )?,
            }
        }
    };
    let p = &exp.reference.position;
    let what = if dims == 2 { "x, y" } else { "x, y, z" };
    let point = |path: &str, v: &[f64]| -> Result<Vector3<f64>, ConfigError> {
        cx.exactly(path, v, dims, what)?;
        Ok(Vector3::new(v[0], v[1], if dims == 3 { v[2] } else { 0.0 }))
    };
    let from = match (&p.from, default_from) {
        (Some(v), _) => point("reference.position.from", v)?,
        (None, Some(d)) => d,
        (None, None) => {
            return Err(cx.err("reference.position.from", "is required for the planar arm"))
        }
    };
    let position = match p.kind {
        PositionRefKind::Constant => PositionRef::Constant(from),
        PositionRefKind::Quintic => {
            let why = "for kind = \"quintic\"";
            let to = cx.required("reference.position.to", p.to.clone(), why)?;
            PositionRef::Quintic {
                from,
                to: point("reference.position.to", &to)?,
                start: cx.non_negative("reference.position.start", p.start.unwrap_or(0.0))?,
                duration: cx.positive(
                    "reference.position.duration",
                    cx.required("reference.position.duration", p.duration, why)?,
                )?,
            }
        }
    };
    Ok(Reference {
        force,
        position,
        dims,
        frame,
    })
}

fn build_controller<const N: usize, M: Manipulator<f64, N> + 'static>(
    cx: &Ctx,
    c: &ControllerSpec,
    model: M,
    dt: f64,
) -> Result<Box<dyn LoopController<N>>, ConfigError> {
    let names = task_names(N);
    let imp = &c.impedance;
    let m_d = cx.axes::<N>("controller.impedance.mass", &imp.mass, names, Ctx::positive)?;
    let k_d = cx.axes::<N>(
        "controller.impedance.stiffness",
        &imp.stiffness,
        names,
        Ctx::non_negative,
    )?;
    let impedance = match &imp.damping {
        DampingSpec::Critical => Impedance::critically_damped(m_d, k_d),
        DampingSpec::Values(b) => {
            let b = cx.axes::<N>("controller.impedance.damping", b, names, Ctx::non_negative)?;
            Impedance::new(m_d, b, k_d)
        }
    }
    .map_err(|e| cx.param("controller.impedance", e))?;
    let kp = cx.axes::<N>("controller.pd.kp", &c.pd.kp, names, Ctx::non_negative)?;
    let kd = cx.axes::<N>("controller.pd.kd", &c.pd.kd, names, Ctx::non_negative)?;
    let axis = c.force_axis.index();
    cx.positive(
        &format!("controller.impedance.stiffness[{axis}]"),
        k_d[axis],
    )
    .map_err(|_| {
        cx.err(
            "controller.impedance.stiffness",
            "must be greater than zero on the force axis (eqs 12-13 divide by k_d)",
        )
    })?;
    let inner = ImpedanceLoop::new(
        impedance,
        axis,
        kp,
        kd,
        cx.positive("controller.singular_damping", c.singular_damping)?,
    )
    .map_err(|e| cx.param("controller", e))?;
    let stiffness = match c.stiffness_estimate {
        Some(k) => Stiffness::Known(cx.positive("controller.stiffness_estimate", k)?),
        None => Stiffness::Unknown,
    };
    let trajectory = VirtualTrajectory::new(
        k_d[axis],
        cx.finite("controller.surface_estimate", c.surface_estimate)?,
        stiffness,
        cx.non_negative("controller.min_force", c.min_force)?,
    )
    .map_err(|e| cx.param("controller", e))?;
    if c.kind != ControllerKind::Mpa && c.mpa.is_some() {
        return Err(cx.err("controller.mpa", "is only for kind = \"mpa\""));
    }
    match c.kind {
        ControllerKind::Icft => Ok(Box::new(IcftController {
            params: Icft { inner, trajectory },
            state: IcftState {
                x_v: c.surface_estimate,
            },
            model,
        })),
        ControllerKind::Mpa => {
            let spec = c.mpa.as_ref().ok_or_else(|| {
                cx.err(
                    "controller",
                    "kind = \"mpa\" needs a [controller.mpa] table",
                )
            })?;
            let params = build_mpa(cx, spec, inner, c, dt)?;
            Ok(Box::new(MpaController {
                params,
                state: ForceMpaState::new(c.surface_estimate),
                model,
                totals: MpaTotals::default(),
            }))
        }
    }
}

fn build_mf(cx: &Ctx, path: &str, m: &MfSpec) -> Result<Mf<f64>, ConfigError> {
    let kind = MfKind::from_name(&m.mf).ok_or_else(|| {
        cx.err(
            &format!("{path}.mf"),
            format!("unknown membership function `{}`", m.mf),
        )
    })?;
    Mf::new(kind, &m.params).map_err(|e| cx.err(&format!("{path}.params"), e))
}

fn build_mpa<const N: usize>(
    cx: &Ctx,
    spec: &MpaSpec,
    inner: ImpedanceLoop<f64, N>,
    c: &ControllerSpec,
    dt: f64,
) -> Result<ForceMpa<f64, N, MPA_MAX_ALTERNATIVES>, ConfigError> {
    let p = "controller.mpa";
    let axis = inner.force_axis();
    let imp = inner.impedance();
    if spec.horizon == 0 || spec.horizon > MPA_MAX_HORIZON {
        return Err(cx.err(
            &format!("{p}.horizon"),
            format!("must be between 1 and {MPA_MAX_HORIZON}"),
        ));
    }
    if spec.control_horizon == 0 || spec.control_horizon > spec.horizon {
        return Err(cx.err(
            &format!("{p}.control_horizon"),
            "must be between 1 and `horizon`",
        ));
    }
    let model = ForceModel::new(
        imp.m_d()[axis],
        imp.b_d()[axis],
        imp.k_d()[axis],
        cx.non_negative(&format!("{p}.stiffness"), spec.stiffness)?,
        cx.non_negative(&format!("{p}.damping"), spec.damping)?,
        c.surface_estimate,
        dt,
        spec.substeps,
    )
    .map_err(|e| cx.param(p, e))?
    .with_contact(match spec.model_contact {
        ModelContactKind::Bilateral => ModelContact::Bilateral,
        ModelContactKind::Unilateral => ModelContact::Unilateral,
    });
    let [lo, hi] = spec.xv_bounds;
    cx.finite(&format!("{p}.xv_bounds[0]"), lo)?;
    cx.finite(&format!("{p}.xv_bounds[1]"), hi)?;
    if !(lo < hi) {
        return Err(cx.err(
            &format!("{p}.xv_bounds"),
            format!("must be [X⁻, X⁺] with X⁻ < X⁺, got [{lo}, {hi}]"),
        ));
    }
    if !(lo <= c.surface_estimate && c.surface_estimate <= hi) {
        return Err(cx.err(
            &format!("{p}.xv_bounds"),
            format!(
                "must contain the initial virtual position controller.surface_estimate = {}",
                c.surface_estimate
            ),
        ));
    }
    let rate = match spec.rate_max {
        Some(r) => cx.positive(&format!("{p}.rate_max"), r)?,
        None => f64::INFINITY,
    };
    let bound = match spec.bound {
        BoundKind::Interval => LowerBound::Interval,
        BoundKind::Zero => LowerBound::Zero,
    };
    let problem = Problem::new(
        model,
        spec.horizon,
        spec.control_horizon,
        lo,
        hi,
        rate,
        spec.node_budget,
        bound,
    )
    .map_err(|e| cx.param(p, e))?;
    let alternatives = match (&spec.alternatives, &spec.lambdas) {
        (Some(a), None) => {
            cx.each(&format!("{p}.alternatives"), a, Ctx::finite)?;
            if a.is_empty() || a.len() > MPA_MAX_ALTERNATIVES {
                return Err(cx.err(
                    &format!("{p}.alternatives"),
                    format!("needs 1 to {MPA_MAX_ALTERNATIVES} values, got {}", a.len()),
                ));
            }
            Alternatives::fixed(a).map_err(|e| cx.err(&format!("{p}.alternatives"), e))?
        }
        (None, Some(l)) => {
            if l.is_empty() || 2 * l.len() + 1 > MPA_MAX_ALTERNATIVES {
                return Err(cx.err(
                    &format!("{p}.lambdas"),
                    format!("needs 1 to {} values", (MPA_MAX_ALTERNATIVES - 1) / 2),
                ));
            }
            for (i, &x) in l.iter().enumerate() {
                if !(x > 0.0 && x <= 1.0) {
                    return Err(cx.err(
                        &format!("{p}.lambdas[{i}]"),
                        format!("must be in (0, 1], got {x}"),
                    ));
                }
            }
            Alternatives::domain(l).map_err(|e| cx.err(&format!("{p}.lambdas"), e))?
        }
        (Some(_), Some(_)) => {
            return Err(cx.err(p, "give either `alternatives` or `lambdas`, not both"))
        }
        (None, None) => {
            return Err(cx.err(p, "needs `alternatives` (eq. 30) or `lambdas` (eq. 23)"))
        }
    };
    let scaling = match &spec.scaling {
        Some(s) => Some(FuzzyScalingMachine {
            small_error: build_mf(cx, &format!("{p}.scaling.small_error"), &s.small_error)?,
            small_change: build_mf(cx, &format!("{p}.scaling.small_change"), &s.small_change)?,
        }),
        None => None,
    };
    let imc_filter = match spec.imc_cutoff {
        Some(fc) => {
            let fs = 1.0 / dt;
            if !(fc > 0.0 && fc < fs / 2.0) {
                return Err(cx.err(
                    &format!("{p}.imc_cutoff"),
                    format!(
                        "must be in (0, {}) Hz (half the control rate), got {fc}",
                        fs / 2.0
                    ),
                ));
            }
            Some(LowPass1::new(fc, fs).map_err(|e| cx.param(p, e))?)
        }
        None => None,
    };
    Ok(ForceMpa {
        inner,
        problem,
        alternatives,
        scaling,
        imc_filter,
        exhaustive: spec.solver == SolverKind::Exhaustive,
    })
}

/// A limit: finite and >= 0, or infinity (disabled).
fn limit(cx: &Ctx, path: &str, v: f64) -> Result<f64, ConfigError> {
    if v == f64::INFINITY || (v.is_finite() && v >= 0.0) {
        Ok(v)
    } else {
        Err(cx.err(
            path,
            format!("must be a limit >= 0 (or inf to disable), got {v}"),
        ))
    }
}

fn build_box<const N: usize>(
    cx: &Ctx,
    path: &str,
    b: &Option<BoxSpec>,
    n: usize,
    what: &str,
) -> Result<Option<Corners<N>>, ConfigError> {
    let Some(b) = b else { return Ok(None) };
    cx.exactly(&format!("{path}.min"), &b.min, n, what)?;
    cx.exactly(&format!("{path}.max"), &b.max, n, what)?;
    let mut lo = SVector::repeat(f64::NEG_INFINITY);
    let mut hi = SVector::repeat(f64::INFINITY);
    for i in 0..n {
        if !(b.min[i] < b.max[i]) {
            return Err(cx.err(
                &format!("{path}.max[{i}]"),
                format!("must exceed min[{i}] = {}", b.min[i]),
            ));
        }
        lo[i] = b.min[i];
        hi[i] = b.max[i];
    }
    Ok(Some((lo, hi)))
}

fn build_supervisor<const N: usize>(
    cx: &Ctx,
    s: &SafetySpec,
    axis: usize,
    dt: f64,
    dims: usize,
    retract: SVector<f64, N>,
    joint_default: Corners<N>,
) -> Result<Option<Supervisor<f64, N>>, ConfigError> {
    if !s.enabled {
        return Ok(None);
    }
    let inf = SVector::repeat(f64::INFINITY);
    let what = if dims == 2 {
        "x, y"
    } else {
        "x, y, z, task frame"
    };
    let (workspace_min, workspace_max) =
        build_box::<N>(cx, "safety.workspace", &s.workspace, dims, what)?.unwrap_or((-inf, inf));
    let (joint_min, joint_max) =
        build_box::<N>(cx, "safety.joint_position", &s.joint_position, N, JOINTS)?
            .unwrap_or(joint_default);
    let timeout = match s.measurement_timeout {
        Some(t) => limit(cx, "safety.measurement_timeout", t)?,
        None => 5.0 * dt,
    };
    if timeout < dt && timeout.is_finite() {
        return Err(cx.err(
            "safety.measurement_timeout",
            format!("must be at least one control period ({dt} s), got {timeout}"),
        ));
    }
    let limit_axes = |path: &str, a: &Axes, names: &str| -> Result<SVector<f64, N>, ConfigError> {
        cx.axes::<N>(path, a, names, |cx, p, v| limit(cx, p, v))
    };
    let limits = Limits {
        force: limit_axes("safety.force_max", &s.force_max, task_names(N))?,
        force_norm: limit(cx, "safety.force_norm_max", s.force_norm_max)?,
        force_rate: limit(cx, "safety.force_rate_max", s.force_rate_max)?,
        workspace_min,
        workspace_max,
        joint_min,
        joint_max,
        joint_velocity: limit_axes("safety.joint_velocity_max", &s.joint_velocity_max, JOINTS)?,
        torque: limit_axes("safety.torque_max", &s.torque_max, JOINTS)?,
        command_step: limit_axes("safety.command_step_max", &s.command_step_max, JOINTS)?,
        measurement_timeout: timeout,
        contact_force: cx.non_negative("safety.contact_loss.force", s.contact_loss.force)?,
        contact_loss_time: limit(cx, "safety.contact_loss.duration", s.contact_loss.duration)?,
    };
    let r = &s.reaction;
    let reaction = match r.kind {
        ReactionKind::Hold => Reaction::Hold {
            stiffness: cx.non_negative("safety.reaction.stiffness", r.stiffness)?,
            damping: cx.non_negative("safety.reaction.damping", r.damping)?,
        },
        ReactionKind::Retract => Reaction::Retract {
            direction: retract,
            distance: cx.non_negative("safety.reaction.distance", r.distance)?,
            speed: cx.positive("safety.reaction.speed", r.speed)?,
            stiffness: cx.non_negative("safety.reaction.stiffness", r.stiffness)?,
            damping: cx.non_negative("safety.reaction.damping", r.damping)?,
        },
        ReactionKind::DampedStop => Reaction::DampedStop {
            damping: cx.non_negative("safety.reaction.damping", r.damping)?,
        },
    };
    Supervisor::new(limits, reaction, axis)
        .map(Some)
        .map_err(|e| cx.param("safety", e))
}

fn build_faults<const N: usize>(
    cx: &Ctx,
    faults: &[FaultSpec],
    duration: f64,
) -> Result<FaultInjector<N>, ConfigError> {
    let mut out = Vec::with_capacity(faults.len());
    for (i, f) in faults.iter().enumerate() {
        let at = format!("faults[{i}]");
        let start = cx.non_negative(&format!("{at}.start"), f.start)?;
        if start > duration {
            return Err(cx.err(
                &format!("{at}.start"),
                format!("is after the end of the run ({duration} s)"),
            ));
        }
        let length = match f.duration {
            Some(d) => cx.positive(&format!("{at}.duration"), d)?,
            None => f64::INFINITY,
        };
        let value = |what: &str| -> Result<SVector<f64, N>, ConfigError> {
            let v = f
                .value
                .as_ref()
                .ok_or_else(|| cx.err(&at, format!("a `{what}` fault needs `value` (N)")))?;
            cx.axes::<N>(&format!("{at}.value"), v, task_names(N), Ctx::finite)
        };
        let kind = match f.kind {
            FaultKindSpec::SensorDropout => FaultKind::SensorDropout,
            FaultKindSpec::Spike => FaultKind::Spike {
                magnitude: value("spike")?,
            },
            FaultKindSpec::Nan => FaultKind::NanSamples,
            FaultKindSpec::BiasJump => FaultKind::BiasJump {
                bias: value("bias_jump")?,
            },
            FaultKindSpec::StiffnessJump => FaultKind::StiffnessJump {
                factor: cx.non_negative(
                    &format!("{at}.factor"),
                    f.factor
                        .ok_or_else(|| cx.err(&at, "a `stiffness_jump` fault needs `factor`"))?,
                )?,
            },
            FaultKindSpec::WallDisappears => FaultKind::WallDisappears,
            FaultKindSpec::DelaySpike => FaultKind::DelaySpike {
                delay: cx.positive(
                    &format!("{at}.delay"),
                    f.delay
                        .ok_or_else(|| cx.err(&at, "a `delay_spike` fault needs `delay` (s)"))?,
                )?,
            },
        };
        out.push(ScheduledFault {
            kind,
            start,
            duration: length,
        });
    }
    Ok(FaultInjector::new(out))
}
