//! The control loop: plant → supervisor → controller → supervisor → plant,
//! logged, measured. One [`Session`] per run, stepped period by period; the
//! same loop whatever the plant (a simulator, a replay, a device) and the
//! controller.

mod log;
mod series;
mod task;
mod timing;

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use forcectl_core::model::Manipulator;
use forcectl_core::plant::{Command, Measurement};
use forcectl_core::record::Visitor;
use forcectl_core::safety::{Supervisor, SupervisorState};
use forcectl_log::topics::{
    Contact, ControllerState, EePose, JointState, ReferenceSample, SafetyEvent, SensorWrench,
    TaskPhase,
};
use forcectl_log::Sink;
use forcectl_sim::faults::FaultInjector;
use nalgebra::{Matrix3, SVector};

use crate::controllers::LoopController;
use crate::error::Error;
use crate::metrics::{
    position_axis, position_error, ForceSource, Metrics, MetricsAccumulator, RunInfo, Sample,
};
use crate::model::Estimate;
use crate::plant::{Kinematics, LoopPlant};
use crate::trajectory::Trajectory;

pub use log::{RunLog, Slot, View};
pub use series::Series;
pub use task::{Approach, LiftOff, Stage, TaskPlan};

/// Most joints a run logs names for without allocating.
const MAX_JOINTS: usize = 8;

/// Everything a session is made of (what [`crate::build::assemble`] hands over).
pub struct SessionParts<const N: usize> {
    /// The plant.
    pub plant: Box<dyn LoopPlant<N>>,
    /// The control law.
    pub controller: Box<dyn LoopController<N>>,
    /// The controller's model of the robot (also the supervisor's).
    pub model: Estimate<N>,
    /// The tool's pose from joint positions (plants without ground truth).
    pub kinematics: Box<dyn Kinematics<N>>,
    /// The safety supervisor.
    pub supervisor: Option<Supervisor<f64, N>>,
    /// The supervisor's reaction's name.
    pub reaction: &'static str,
    /// How long the reaction runs before the run stops, s.
    pub stop_after: f64,
    /// Desired force and motion.
    pub trajectory: Trajectory,
    /// Injected faults.
    pub faults: FaultInjector<N>,
    /// Some faults act on the environment.
    pub environment_faults: bool,
    /// Control period, s.
    pub dt: f64,
    /// Write the 3D view every this many periods (0: never).
    pub scene_every: usize,
    /// Control steps.
    pub steps: usize,
    /// Pace to the wall clock.
    pub realtime: bool,
    /// The force-controlled task axis.
    pub force_axis: usize,
    /// Metrics window, s.
    pub window: (f64, f64),
    /// A desired force above this requires contact, N.
    pub contact_threshold: f64,
    /// Joint names.
    pub joint_names: Vec<String>,
    /// Position coordinates (2 or 3).
    pub position_dims: usize,
    /// The task frame.
    pub frame: Matrix3<f64>,
    /// The experiment text (stored in the log).
    pub resolved: String,
    /// Its file.
    pub file: Option<PathBuf>,
    /// The plant replays a log.
    pub replayed: bool,
    /// The task's phases (`None`: the law runs the whole run).
    pub task: Option<TaskPlan<N>>,
}

/// A built run, stepped by whoever drives it (the CLI, Python, a test).
pub trait Run: Send {
    /// Control steps planned.
    fn steps(&self) -> usize;
    /// Logs the run to `sink` (before the first step).
    fn attach_log(&mut self, sink: Box<dyn Sink>) -> Result<(), Error>;
    /// Keeps the series (before the first step).
    fn collect_series(&mut self);
    /// One control period; `false` once the run is over (its duration
    /// reached, or stopped by the supervisor or a plant fault).
    fn step(&mut self) -> Result<bool, Error>;
    /// Ends the run (`cancelled`: stopped by the user) and gives its results.
    fn finish(self: Box<Self>, cancelled: bool) -> Result<RunResult, Error>;
    /// Where the tool is before the first step (what `forcectl check` shows).
    fn start_pose(&mut self) -> StartPose;
    /// The loop is paced to the wall clock (`run.realtime`, or hardware).
    fn paced(&self) -> bool {
        false
    }
}

/// The tool before the run: where it is and how far from the surface.
#[derive(Debug, Clone, PartialEq)]
pub struct StartPose {
    /// Tool position, base frame, m (2 coordinates on the planar arm).
    pub base: Vec<f64>,
    /// The same in the task frame, m.
    pub task: Vec<f64>,
    /// The force axis (0 = x, 1 = y, 2 = z of the task frame).
    pub force_axis: usize,
    /// Signed distance to the surface along its normal, m: positive a gap,
    /// negative inside the material; `None` without a simulated surface.
    pub gap: Option<f64>,
}

/// The outcome of a run.
#[derive(Debug, Clone)]
pub struct RunResult {
    /// The metrics.
    pub metrics: Metrics,
    /// The series (see [`Series`]), empty unless collected.
    pub series: Series,
    /// The log written, if any.
    pub log: Option<PathBuf>,
    /// The run was cancelled before its end.
    pub cancelled: bool,
    /// A safety limit or a plant fault stopped the run (the CLI exits with 3).
    pub stopped_by_safety: bool,
}

/// The task phase, from the measured contact (debounced) and the supervisor.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    Approach,
    Contact,
    LiftOff,
    Reaction,
}

impl Phase {
    fn name(self) -> &'static str {
        match self {
            Phase::Approach => "approach",
            Phase::Contact => "contact",
            Phase::LiftOff => "lift_off",
            Phase::Reaction => "reaction",
        }
    }
}

/// One run over an `N`-D task.
pub struct Session<const N: usize> {
    p: SessionParts<N>,
    sup_state: SupervisorState<f64, N>,
    k: usize,
    stop_at: f64,
    stopped: Option<String>,
    done: bool,
    wall_start: Option<Instant>,
    metrics: MetricsAccumulator,
    log: Option<RunLog>,
    series: Option<Series>,
    phase: Phase,
    phase_votes: usize,
    timing: Option<timing::LoopTiming>,
    stage: Stage,
    landing: task::Landing,
}

/// A sensor reading under this force (N) is no contact, for the task phases.
const CONTACT_FORCE: f64 = 0.2;
/// How long a new contact state must last before the phase switches, s.
const PHASE_DEBOUNCE: f64 = 0.01;

impl<const N: usize> Session<N> {
    /// A session of `p`, at its first period.
    pub fn new(p: SessionParts<N>) -> Self {
        let metrics = MetricsAccumulator::new(p.window, p.dt, p.contact_threshold);
        let (p_realtime, p_steps) = (p.realtime, p.steps);
        Self {
            sup_state: SupervisorState::default(),
            k: 0,
            stop_at: f64::INFINITY,
            stopped: None,
            done: false,
            wall_start: None,
            metrics,
            log: None,
            series: None,
            phase: Phase::Approach,
            phase_votes: 0,
            timing: p_realtime.then(|| timing::LoopTiming::new(p_steps)),
            stage: match p.task.as_ref().and_then(|t| t.approach.as_ref()) {
                Some(_) => Stage::Approach { since: 0.0 },
                None => Stage::Contact { since: 0.0 },
            },
            landing: task::Landing::default(),
            p,
        }
    }

    fn force_source(&self) -> ForceSource {
        if self.p.plant.truth().is_some() {
            ForceSource::True
        } else {
            ForceSource::Measured
        }
    }

    /// The metadata records of the log: the experiment, and what the
    /// report needs to recompute the metrics.
    fn metadata(&self) -> Vec<(&'static str, BTreeMap<String, String>)> {
        let p = &self.p;
        let mut meta = BTreeMap::new();
        meta.insert("toml".to_string(), p.resolved.clone());
        if let Some(f) = &p.file {
            meta.insert("file".to_string(), f.display().to_string());
        }
        meta.insert(
            "forcectl_version".to_string(),
            env!("CARGO_PKG_VERSION").to_string(),
        );
        meta.insert("joints".to_string(), p.joint_names.join(","));
        RunInfo {
            dt: p.dt,
            window: p.window,
            force_axis: p.force_axis,
            position_dims: p.position_dims,
            frame: p.frame,
            contact_threshold: p.contact_threshold,
            force_source: self.force_source(),
        }
        .to_metadata(&mut meta);
        meta.insert("replayed".to_string(), p.replayed.to_string());
        vec![("experiment", meta)]
    }

    fn stop(&mut self, t: f64, reason: String) -> Result<(), Error> {
        if let Some(log) = &mut self.log {
            let fault = reason
                .split(" at t = ")
                .next()
                .unwrap_or(&reason)
                .to_string();
            log.write(
                Slot::Safety,
                t,
                &SafetyEvent {
                    t,
                    fault: &fault,
                    reason: &reason,
                    reaction: "none",
                },
            )?;
        }
        self.stopped = Some(reason);
        self.done = true;
        Ok(())
    }

    fn update_phase(&mut self, t: f64, in_contact: bool) -> Result<(), Error> {
        if self.p.task.is_some() && self.sup_state.latched().is_none() {
            // the task's own phases are logged as they switch (switch_stage)
            return Ok(());
        }
        let target = if self.sup_state.latched().is_some() {
            Phase::Reaction
        } else if in_contact {
            Phase::Contact
        } else if self.phase == Phase::Approach {
            Phase::Approach
        } else {
            Phase::LiftOff
        };
        if target == self.phase || self.phase == Phase::Reaction {
            self.phase_votes = 0;
            return Ok(());
        }
        self.phase_votes += 1;
        let needed = (PHASE_DEBOUNCE / self.p.dt).ceil().max(1.0) as usize;
        if target == Phase::Reaction || self.phase_votes >= needed {
            let cause = match target {
                Phase::Reaction => "the safety supervisor latched a fault",
                Phase::Contact => "the measured normal force exceeds 0.2 N",
                _ => "the measured normal force fell below 0.2 N",
            };
            self.phase = target;
            self.phase_votes = 0;
            if let Some(log) = &mut self.log {
                log.write(
                    Slot::Task,
                    t,
                    &TaskPhase {
                        t,
                        phase: target.name(),
                        cause,
                    },
                )?;
            }
        }
        Ok(())
    }
}

impl<const N: usize> Session<N> {
    /// The task's phase switches at run time `t`, with the measured force
    /// `f_axis` along the force axis (N). `false`: the run stops (an
    /// approach that found no surface).
    fn switch_stage(&mut self, t: f64, f_axis: f64) -> Result<bool, Error> {
        let Some(plan) = &self.p.task else {
            return Ok(true);
        };
        let axis = ["x", "y", "z", "rx", "ry", "rz"]
            .get(self.p.force_axis)
            .copied()
            .unwrap_or("?");
        let mut next = None;
        if let (Stage::Approach { since }, Some(a)) = (self.stage, &plan.approach) {
            if f_axis > a.threshold {
                let cause = format!(
                    "the measured force along {axis} reached {f_axis:.3} N (> {} N, task.approach.threshold) after {:.3} s of approach",
                    a.threshold,
                    t - since
                );
                self.p.trajectory.blend = (a.ramp > 0.0).then_some(crate::trajectory::Blend {
                    from: f_axis,
                    ramp: a.ramp,
                });
                self.landing.at = Some(t);
                next = Some((Stage::Contact { since: t }, cause));
            } else if t - since > a.travel_time + APPROACH_GRACE {
                let reason = format!(
                    "approach: no contact within {} m (task.approach.max_distance): the force along {axis} is {f_axis:.3} N, below task.approach.threshold = {} N, at t = {t:.3} s",
                    a.max_distance, a.threshold
                );
                self.stop(t, reason)?;
                return Ok(false);
            }
        }
        if let Some(l) = &plan.lift_off {
            let stage = next.as_ref().map_or(self.stage, |n| n.0);
            let (t_ref, _) = stage.reference_time(t);
            let lift = (
                Stage::LiftOff { since: t, t_ref },
                format!("the tool moves away from the surface at t = {t:.3} s"),
            );
            match stage {
                Stage::Contact { since } if t >= l.start - 1e-9 * self.p.dt => {
                    next = Some(if l.unload > 0.0 {
                        self.p.trajectory.unload = Some(crate::trajectory::Unload {
                            start: t - since,
                            length: l.unload,
                        });
                        (
                            Stage::Unload { since: t, contact: since },
                            format!(
                                "the lift-off starts at t = {} s (task.lift_off.start): the desired force falls to 0 N over {} s",
                                l.start, l.unload
                            ),
                        )
                    } else {
                        lift
                    });
                }
                Stage::Unload { since, .. } if t >= since + l.unload - 1e-9 * self.p.dt => {
                    next = Some(lift);
                }
                Stage::Approach { .. } if t >= l.start - 1e-9 * self.p.dt => {
                    next = Some((
                        Stage::LiftOff { since: t, t_ref },
                        format!(
                            "the lift-off starts at t = {} s (task.lift_off.start), before any contact",
                            l.start
                        ),
                    ));
                }
                _ => {}
            }
        }
        if let Some((stage, cause)) = next {
            self.stage = stage;
            if let Some(log) = &mut self.log {
                log.write(
                    Slot::Task,
                    t,
                    &TaskPhase {
                        t,
                        phase: stage.name(),
                        cause: &cause,
                    },
                )?;
            }
        }
        Ok(true)
    }
}

/// How long an approach may take beyond its target's travel (the tool lags), s.
const APPROACH_GRACE: f64 = 0.25;

/// Visits `r` for its real-valued fields (the metrics' extra keys).
pub(crate) struct Reals(pub(crate) BTreeMap<String, f64>);

impl Visitor<f64> for Reals {
    fn real(&mut self, name: &str, _: &str, value: f64) {
        self.0.insert(name.to_string(), value);
    }
    fn reals(&mut self, _: &str, _: &str, _: &[f64]) {}
    fn flag(&mut self, _: &str, _: &str, _: bool) {}
    fn count(&mut self, name: &str, _: &str, value: u64) {
        self.0.insert(name.to_string(), value as f64);
    }
    fn label(&mut self, _: &str, _: &str, _: &str, _: &[&str]) {}
    fn labels(&mut self, _: &str, _: &str, _: &[&str]) {}
    fn text(&mut self, _: &str, _: &str, _: Option<&str>) {}
}

impl<const N: usize> Run for Session<N> {
    fn start_pose(&mut self) -> StartPose {
        let dims = self.p.position_dims;
        let truth = self.p.plant.truth();
        let (position, gap) = match &truth {
            Some(tr) => (
                tr.position,
                (tr.penetration > f64::NEG_INFINITY).then_some(-tr.penetration),
            ),
            None => match self.p.plant.measure() {
                Ok(m) => (self.p.kinematics.tool(&m.q, &m.qd).0, None),
                Err(_) => (nalgebra::Vector3::from_element(f64::NAN), None),
            },
        };
        let task = self.p.trajectory.task::<3>(&position);
        StartPose {
            base: position.as_slice()[..dims].to_vec(),
            task: task.as_slice()[..dims].to_vec(),
            force_axis: self.p.force_axis,
            gap,
        }
    }

    fn steps(&self) -> usize {
        self.p.steps
    }

    fn paced(&self) -> bool {
        self.p.realtime
    }

    fn attach_log(&mut self, sink: Box<dyn Sink>) -> Result<(), Error> {
        let mut log = RunLog::new(sink, &self.metadata())?;
        // announced with samples, so that a run without a fault still shows their schemas
        log.announce(
            Slot::Safety,
            &SafetyEvent {
                t: 0.0,
                fault: "",
                reason: "",
                reaction: "none",
            },
        )?;
        log.announce(
            Slot::Task,
            &TaskPhase {
                t: 0.0,
                phase: "approach",
                cause: "",
            },
        )?;
        let mut sample = self.metrics.finish(None, self.force_source());
        let mut extra = Reals(BTreeMap::new());
        self.p.controller.summary().visit(&mut extra);
        sample.extra = extra.0;
        log.announce(Slot::Metrics, &sample)?;
        log.write(
            Slot::Task,
            0.0,
            &TaskPhase {
                t: 0.0,
                phase: if self.p.task.is_some() {
                    self.stage.name()
                } else {
                    "approach"
                },
                cause: "the run starts",
            },
        )?;
        self.log = Some(log);
        Ok(())
    }

    fn collect_series(&mut self) {
        self.series = Some(Series::new(self.p.steps, N));
    }

    fn step(&mut self) -> Result<bool, Error> {
        if self.done || self.k >= self.p.steps {
            self.done = true;
            return Ok(false);
        }
        let (fa, dt) = (self.p.force_axis, self.p.dt);
        let pa = position_axis(fa);
        let t = self.k as f64 * dt;
        if t >= self.stop_at - 1e-12 {
            self.done = true;
            return Ok(false);
        }
        if self.p.realtime {
            let start = *self.wall_start.get_or_insert_with(Instant::now);
            let due = start + Duration::from_secs_f64(t);
            // an absolute deadline: sleep until this period's start
            let now = Instant::now();
            if due > now {
                std::thread::sleep(due - now);
            }
            if let Some(t) = &mut self.timing {
                // late: the previous period's work ran past this deadline
                t.tick(self.k > 0 && now > due);
            }
        }
        let env = self.p.faults.environment(t);
        self.p
            .plant
            .set_environment_faults(env.stiffness_factor, env.surface_present);
        let raw = match self.p.plant.measure() {
            Ok(m) => m,
            Err(e) => {
                self.stop(t, format!("plant fault at t = {t:.3} s: {e}"))?;
                return Ok(false);
            }
        };
        if let Some(what) = non_finite_measurement(&raw) {
            self.stop(t, format!("non-finite plant state at t = {t:.3} s: {what}"))?;
            return Ok(false);
        }
        let meas: Measurement<f64, N> = self.p.faults.measurement(t, raw);
        let x_task = self.p.model.position(&meas.q);
        let f_task = self.p.model.task_force(&meas.q, &meas.wrench);
        if !self.switch_stage(t, f_task.get(fa).copied().unwrap_or(f64::NAN))? {
            return Ok(false);
        }
        let (t_ref, pushing) = self.stage.reference_time(t);
        let mut r = self.p.trajectory.sample(t_ref);
        if !pushing {
            // approach and lift-off: no force wanted, the path held
            r.f_d = 0.0;
            r.xd_d = nalgebra::Vector3::zeros();
            r.force_transition = false;
        }
        let model = &self.p.model;
        // supervisor before the controller, then on its command
        let mut fault = None;
        if let Some(sup) = &self.p.supervisor {
            fault = sup.check_measurement(
                &mut self.sup_state,
                t,
                &meas,
                &x_task,
                &f_task,
                r.f_d > self.p.contact_threshold,
            );
        }
        let unlatched = self.sup_state.latched().is_none();
        // the law's internals are logged while it runs (not the guarded moves')
        let ran = unlatched && matches!(self.stage, Stage::Contact { .. } | Stage::Unload { .. });
        let command = if unlatched {
            let traj = &self.p.trajectory;
            let c = match (self.stage, &mut self.p.task) {
                (
                    Stage::Approach { since },
                    Some(TaskPlan {
                        approach: Some(a), ..
                    }),
                ) => a.law.update(&meas, traj, t - since, dt),
                (
                    Stage::LiftOff { since, .. },
                    Some(TaskPlan {
                        lift_off: Some(l), ..
                    }),
                ) => l.law.update(&meas, traj, t - since, dt),
                _ => self.p.controller.update(&meas, traj, t_ref, dt),
            };
            if let Some(sup) = &self.p.supervisor {
                fault = sup.check_command(&mut self.sup_state, t, &c, &x_task);
            }
            c
        } else {
            Command::Torque(SVector::zeros())
        };
        let command = match (self.sup_state.latched(), &self.p.supervisor) {
            (Some(_), Some(sup)) => sup.reaction(&self.sup_state, model, &meas, t),
            _ => command,
        };
        if let Some(f) = fault {
            let reason = format!("{f} at t = {t:.3} s");
            self.stop_at = t + self.p.stop_after;
            if let Some(log) = &mut self.log {
                log.write(
                    Slot::Safety,
                    t,
                    &SafetyEvent {
                        t,
                        fault: &f.to_string(),
                        reason: &reason,
                        reaction: self.p.reaction,
                    },
                )?;
            }
            self.stopped = Some(reason);
        }
        if let Some(what) = non_finite_command(&command) {
            self.stop(t, format!("non-finite command at t = {t:.3} s: {what}"))?;
            return Ok(false);
        }
        if let Err(e) = self.p.plant.apply(&command) {
            self.stop(t, format!("plant fault at t = {t:.3} s: {e}"))?;
            return Ok(false);
        }
        let truth = self.p.plant.truth();
        if let Some(what) = truth.as_ref().and_then(non_finite_truth) {
            self.stop(t, format!("non-finite plant state at t = {t:.3} s: {what}"))?;
            return Ok(false);
        }
        let (position, velocity, orientation) = match &truth {
            Some(tr) => (tr.position, tr.velocity, tr.orientation),
            None => self.p.kinematics.tool(&meas.q, &meas.qd),
        };
        let f_measured = f_task.get(fa).copied().unwrap_or(f64::NAN);
        let f_n = truth.map_or(f_measured, |tr| tr.normal_force);
        let dims = self.p.position_dims;
        let (x_base, xd_base) = (&position.as_slice()[..dims], &r.x_d.as_slice()[..dims]);
        let e_p = position_error(&self.p.frame, fa, xd_base, x_base);
        self.metrics.push(&Sample {
            t,
            f_d: r.f_d,
            f_n,
            f_m: f_measured,
            e_p,
        });
        if let Stage::Contact { .. } = self.stage {
            self.landing.push(t, f_n, r.f_d);
        }
        let zero = SVector::<f64, N>::zeros();
        let tau = match &command {
            Command::Torque(tau) => tau,
            Command::Position(_) => &zero,
        };
        let latched = self.sup_state.latched().is_some();
        if let Some(series) = &mut self.series {
            let tool = self.p.trajectory.task::<3>(&position);
            let xd_task = self.p.trajectory.task::<3>(&r.x_d);
            series.push(&series::Row {
                t,
                force: f_n,
                force_ref: r.f_d,
                force_measured: f_measured,
                friction: truth.map_or(f64::NAN, |tr| tr.friction_force),
                position: tool[pa],
                position_ref: xd_task[pa],
                position_error: e_p,
                x: tool[fa],
                position_task: [tool[0], tool[1], tool[2]],
                orientation_error: if N >= 6 {
                    // the rotational task coordinates, already computed above
                    x_task.fixed_rows::<3>(3).norm()
                } else {
                    f64::NAN
                },
                tau: tau.as_slice(),
                penetration: truth.map_or(f64::NAN, |tr| tr.penetration),
                supervised: latched,
                internals: if ran {
                    self.p.controller.internals()
                } else {
                    None
                },
            });
        }
        if let Some(log) = &mut self.log {
            let mut names = [""; MAX_JOINTS];
            for (n, s) in names.iter_mut().zip(&self.p.joint_names) {
                *n = s;
            }
            let joints = self.p.joint_names.len().min(MAX_JOINTS);
            log.write(
                Slot::JointState,
                t,
                &JointState {
                    t,
                    stamp: meas.time,
                    names: &names[..joints],
                    position: meas.q.as_slice(),
                    velocity: meas.qd.as_slice(),
                    effort: tau.as_slice(),
                },
            )?;
            log.write(
                Slot::EePose,
                t,
                &EePose {
                    t,
                    position: x_base,
                    velocity: &velocity.as_slice()[..dims],
                    orientation: orientation.map(|o| [o.i, o.j, o.k, o.w]),
                },
            )?;
            let w = &meas.wrench;
            log.write(
                Slot::Wrench,
                t,
                &SensorWrench {
                    t,
                    force: [w.force.x, w.force.y, w.force.z],
                    torque: [w.torque.x, w.torque.y, w.torque.z],
                    normal: f_measured,
                    tangential: f_task.get(pa).copied().unwrap_or(f64::NAN),
                },
            )?;
            log.write(
                Slot::Reference,
                t,
                &ReferenceSample {
                    t,
                    force: r.f_d,
                    position: xd_base,
                    velocity: &r.xd_d.as_slice()[..dims],
                },
            )?;
            if let (true, Some(internals)) = (ran, self.p.controller.internals()) {
                log.write(Slot::Controller, t, &ControllerState { t, internals })?;
            }
            if let Some(tr) = &truth {
                log.write(
                    Slot::Contact,
                    t,
                    &Contact {
                        t,
                        normal_force: tr.normal_force,
                        tangential_force: tr.friction_force,
                        penetration: tr.penetration,
                        stiffness: tr.stiffness,
                    },
                )?;
            }
        }
        if let Some(log) = &mut self.log {
            if self.p.scene_every > 0 && self.k % self.p.scene_every == 0 {
                let mut names = [""; MAX_JOINTS];
                for (n, s) in names.iter_mut().zip(&self.p.joint_names) {
                    *n = s;
                }
                let links = self.p.kinematics.links(&meas.q);
                log.write_view(&View {
                    t,
                    joints: &names[..self.p.joint_names.len().min(MAX_JOINTS)],
                    links: links.as_ref().map_or(&[], |l| &l[..]),
                    tool: [position.x, position.y, position.z],
                    tool_orientation: orientation.map(|o| [o.i, o.j, o.k, o.w]),
                    surface: self.p.kinematics.surface(),
                    normal_force: f_n,
                })?;
            }
        }
        self.update_phase(t, f_measured > CONTACT_FORCE)?;
        if let Err(e) = self.p.plant.advance(dt) {
            self.k += 1;
            self.stop(t, format!("plant fault at t = {t:.3} s: {e}"))?;
            return Ok(false);
        }
        self.k += 1;
        Ok(true)
    }

    fn finish(mut self: Box<Self>, cancelled: bool) -> Result<RunResult, Error> {
        if cancelled && self.stopped.is_none() {
            self.stopped = Some("interrupted".to_string());
        }
        let mut metrics = self
            .metrics
            .finish(self.stopped.clone(), self.force_source());
        let mut extra = Reals(BTreeMap::new());
        self.p.controller.summary().visit(&mut extra);
        metrics.extra = extra.0;
        if let Some(t) = &self.timing {
            t.report(&mut metrics.extra);
        }
        if self.p.task.as_ref().is_some_and(|p| p.approach.is_some()) {
            self.landing.report(self.p.dt, &mut metrics.extra);
        }
        if let Some(mut log) = self.log.take() {
            let end = self.p.steps as f64 * self.p.dt;
            log.write(Slot::Metrics, end, &metrics)?;
            log.finish()?;
        }
        Ok(RunResult {
            metrics,
            series: self.series.take().map(Series::seal).unwrap_or_default(),
            log: None,
            cancelled,
            stopped_by_safety: self.stopped.is_some() && !cancelled,
        })
    }
}

/// The first non-finite value of a measurement, named (`q[1] = NaN`).
fn non_finite_measurement<const N: usize>(m: &Measurement<f64, N>) -> Option<String> {
    let w = &m.wrench;
    std::iter::once(("time", 0, m.time))
        .chain(m.q.iter().enumerate().map(|(i, x)| ("q", i, *x)))
        .chain(m.qd.iter().enumerate().map(|(i, x)| ("qd", i, *x)))
        .chain(w.force.iter().enumerate().map(|(i, x)| ("force", i, *x)))
        .chain(w.torque.iter().enumerate().map(|(i, x)| ("torque", i, *x)))
        .find(|(_, _, x)| !x.is_finite())
        .map(|(name, i, x)| {
            if name == "time" {
                format!("time = {x}")
            } else {
                format!("{name}[{i}] = {x}")
            }
        })
}

/// The first non-finite value of a command, named (`tau[0] = inf`).
fn non_finite_command<const N: usize>(c: &Command<f64, N>) -> Option<String> {
    let (name, v) = match c {
        Command::Torque(v) => ("tau", v),
        Command::Position(v) => ("q_cmd", v),
    };
    v.iter()
        .position(|x| !x.is_finite())
        .map(|i| format!("{name}[{i}] = {}", v[i]))
}

/// The first non-finite value of the simulator's ground truth, named.
fn non_finite_truth(tr: &forcectl_core::plant::Truth<f64>) -> Option<String> {
    tr.position
        .iter()
        .enumerate()
        .map(|(i, x)| ("tool position", i, *x))
        .chain(
            tr.velocity
                .iter()
                .enumerate()
                .map(|(i, x)| ("tool velocity", i, *x)),
        )
        .chain([
            ("normal force", 0, tr.normal_force),
            ("friction force", 0, tr.friction_force),
            // −∞: no surface (it is infinitely far)
            (
                "penetration",
                0,
                if tr.penetration == f64::NEG_INFINITY {
                    0.0
                } else {
                    tr.penetration
                },
            ),
        ])
        .find(|(_, _, x)| !x.is_finite())
        .map(|(name, i, x)| {
            if name.starts_with("tool") {
                format!("{name}[{i}] = {x}")
            } else {
                format!("{name} = {x}")
            }
        })
}
