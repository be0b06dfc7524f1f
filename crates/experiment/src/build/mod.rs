//! Building an experiment: its sections turned into a plant, a controller,
//! a supervisor and a trajectory, every value validated on the way, once.
//! Each error names the key it concerns and its place in the file.
//!
//! The robot kind (see [`crate::registry`]) builds its plant and model,
//! and hands them to [`assemble`] with its task dimension `N`; what every
//! kind shares (controller, supervisor, faults, the run) is built there.

mod contact;
mod reference;
mod safety;
mod sensor;

use std::path::{Path, PathBuf};

use forcectl_config::{ConfigError, Locator};
use forcectl_core::model::{Estimated, Manipulator};
use forcectl_core::ParamError;
use nalgebra::{Matrix3, SVector, UnitQuaternion, Vector3};

use crate::controllers::Context;
use crate::model::Model;
use crate::plant::{LoopPlant, Measured, Replay};
use crate::runner::{Run, Session, SessionParts};
use crate::schema::{Axes, Experiment, InnerModelSpec, Loaded};
use crate::trajectory::Trajectory;

pub use contact::{contact_parts, profile, ContactParts};
pub use reference::trajectory;
pub use sensor::force_sensor;

/// Places the errors of one experiment text.
pub struct Ctx<'a> {
    loc: &'a Locator<'a>,
}

impl<'a> Ctx<'a> {
    /// Errors placed by `loc`.
    pub fn new(loc: &'a Locator<'a>) -> Self {
        Self { loc }
    }

    /// An error at `path` (a dotted key path of the experiment).
    pub fn err(&self, path: &str, msg: impl std::fmt::Display) -> ConfigError {
        self.loc.error(path, msg)
    }

    /// A core [`ParamError`] placed at the key it concerns: `fields` maps
    /// the core's field names (`m_d`) to key paths (`controller.impedance.mass`);
    /// an unmapped field is reported at `fallback`.
    pub fn param(&self, e: ParamError, fields: &[(&str, &str)], fallback: &str) -> ConfigError {
        match fields.iter().find(|(f, _)| *f == e.field()) {
            Some((_, path)) => {
                // an element of an array as written; a number given for every
                // axis is reported at its key
                let path = match e.index() {
                    Some(i) if self.loc.has(&format!("{path}[{i}]")) => format!("{path}[{i}]"),
                    _ => path.to_string(),
                };
                self.err(&path, e.reason())
            }
            None => self.err(fallback, e),
        }
    }

    /// A finite number.
    pub fn finite(&self, path: &str, v: f64) -> Result<f64, ConfigError> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(path, format!("must be a finite number, got {v}")))
        }
    }

    /// A finite number `> 0`.
    pub fn positive(&self, path: &str, v: f64) -> Result<f64, ConfigError> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(self.err(path, format!("must be greater than zero, got {v}")))
        }
    }

    /// A finite number `>= 0`.
    pub fn non_negative(&self, path: &str, v: f64) -> Result<f64, ConfigError> {
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(self.err(path, format!("must not be negative, got {v}")))
        }
    }

    /// `a` for `N` axes named `names` (one value, or `N`).
    pub fn axes<const N: usize>(
        &self,
        path: &str,
        a: &Axes,
        names: &str,
    ) -> Result<SVector<f64, N>, ConfigError> {
        Ok(SVector::from_column_slice(&self.axes_n(path, a, N, names)?))
    }

    /// [`axes`](Self::axes) for a count known at run time.
    pub fn axes_n(
        &self,
        path: &str,
        a: &Axes,
        n: usize,
        names: &str,
    ) -> Result<Vec<f64>, ConfigError> {
        a.values(n).ok_or_else(|| {
            self.err(
                path,
                format!(
                    "needs {n} values ({names}) or one for all, got {}",
                    a.0.len()
                ),
            )
        })
    }

    /// Exactly `n` finite values.
    pub fn exactly(&self, path: &str, v: &[f64], n: usize, what: &str) -> Result<(), ConfigError> {
        if v.len() != n {
            return Err(self.err(path, format!("needs {n} values ({what}), got {}", v.len())));
        }
        self.each(path, v, Ctx::finite)
    }

    /// Every element by `f`, placed at its index.
    pub fn each(
        &self,
        path: &str,
        v: &[f64],
        f: fn(&Self, &str, f64) -> Result<f64, ConfigError>,
    ) -> Result<(), ConfigError> {
        for (i, &x) in v.iter().enumerate() {
            f(self, &format!("{path}[{i}]"), x)?;
        }
        Ok(())
    }

    /// The directory relative paths in the experiment are resolved against.
    pub fn base_dir(&self) -> PathBuf {
        self.loc
            .file()
            .and_then(|f| f.parent())
            .map(Path::to_path_buf)
            .unwrap_or_default()
    }
}

/// What every run shares: its length, period and evaluation window.
pub struct Common {
    /// s.
    pub duration: f64,
    /// Control period, s.
    pub dt: f64,
    /// Control steps.
    pub steps: usize,
    /// `[t0, t1]`, s.
    pub window: (f64, f64),
}

fn common(cx: &Ctx, exp: &Experiment) -> Result<Common, ConfigError> {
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

/// Builds an experiment into a run (validating it): what `forcectl run`
/// then steps and `forcectl check` stops at.
pub fn build(loaded: &Loaded) -> Result<Box<dyn Run>, ConfigError> {
    let loc = loaded.locator();
    let cx = Ctx::new(&loc);
    let exp = &loaded.experiment;
    let common = common(&cx, exp).map_err(|e| loaded.attribute(e))?;
    exp.robot
        .build(&cx, exp, &common, loaded)
        .map_err(|e| loaded.attribute(e))
}

/// Where the tool is and how it moves, from joint positions and velocities:
/// the observation of plants without ground truth.
pub trait Kinematics<const N: usize>: Send {
    /// Tool point (base frame, m), its velocity (m/s) and orientation.
    fn tool(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
    ) -> (Vector3<f64>, Vector3<f64>, Option<UnitQuaternion<f64>>);
}

/// What a robot kind builds: its plant and what the rest needs to know of it.
pub struct Robot<const N: usize> {
    /// The simulated plant.
    pub plant: Box<dyn LoopPlant<N>>,
    /// The exact model (kinematics, dynamics) the controller's estimate starts from.
    pub model: Model<N>,
    /// The tool's pose from joint positions (plants without ground truth).
    pub kinematics: Box<dyn Kinematics<N>>,
    /// Joint names, base to tip.
    pub joint_names: Vec<String>,
    /// Task axes, for messages (`"x, y"`).
    pub axis_names: &'static str,
    /// Sensor channels' names, for messages.
    pub channel_names: &'static str,
    /// Coordinates of the position reference: 2 (planar) or 3.
    pub position_dims: usize,
    /// The task frame in the base frame.
    pub frame: Matrix3<f64>,
    /// Desired force and motion.
    pub trajectory: Trajectory,
    /// Joint positions at the start.
    pub q0: SVector<f64, N>,
    /// The joint limits (the supervisor's default joint box).
    pub joint_box: (SVector<f64, N>, SVector<f64, N>),
    /// Away from the surface, in task coordinates (the retract reaction).
    pub retract: SVector<f64, N>,
    /// Factors on the supervisor's reaction gains per task axis.
    pub reaction_weights: SVector<f64, N>,
}

/// The controller's estimate of the robot (`[controller.model]`).
fn estimate<const N: usize>(
    cx: &Ctx,
    m: &InnerModelSpec,
    model: Model<N>,
) -> Result<Estimated<Model<N>>, ConfigError> {
    Ok(Estimated {
        model,
        inertia_scale: cx.positive("controller.model.inertia_scale", m.inertia_scale)?,
        gravity_scale: cx.non_negative("controller.model.gravity_scale", m.gravity_scale)?,
        coriolis_scale: cx.non_negative("controller.model.coriolis_scale", m.coriolis_scale)?,
    })
}

/// What every kind of robot shares, built once the robot is: the
/// controller, the supervisor, the faults, and the run.
pub fn assemble<const N: usize>(
    cx: &Ctx,
    exp: &Experiment,
    common: &Common,
    loaded: &Loaded,
    mut robot: Robot<N>,
) -> Result<Box<dyn Run>, ConfigError> {
    let axis = exp.controller.force_axis.index();
    if axis >= robot.position_dims {
        return Err(cx.err(
            "controller.force_axis",
            format!(
                "must be one of the robot's position axes ({})",
                ["x", "y", "z"][..robot.position_dims].join(", ")
            ),
        ));
    }
    let model = estimate(cx, &exp.controller.model, robot.model.clone())?;
    let ctx = Context {
        cx,
        force_axis: axis,
        axis_names: robot.axis_names,
        dt: common.dt,
        model: model.clone(),
    };
    let controller = exp.controller.law.build(&ctx)?;
    let supervisor = safety::supervisor(cx, exp, common.dt, &robot, &model)?;
    let (faults, environment_faults) = safety::faults::<N>(cx, &exp.faults, common.duration)?;
    let mut replayed = false;
    if let Some(r) = &exp.replay {
        if let Some(i) = exp.faults.iter().position(|f| f.fault.is_environmental()) {
            return Err(cx.err(
                &format!("faults[{i}].kind"),
                "acts on the simulated environment, which a replay does not have",
            ));
        }
        let path = cx.base_dir().join(&r.log);
        let log = forcectl_log::read_log(&path).map_err(|e| cx.err("replay.log", e))?;
        let replay = Replay::<N>::from_log(&log, &path).map_err(|e| cx.err("replay.log", e))?;
        robot.plant = Box::new(Measured(replay));
        replayed = true;
    }
    Ok(Box::new(Session::new(SessionParts {
        plant: robot.plant,
        controller,
        model,
        kinematics: robot.kinematics,
        supervisor,
        reaction: exp.safety.reaction.name(),
        stop_after: cx.non_negative("safety.stop_after", exp.safety.stop_after)?,
        trajectory: robot.trajectory,
        faults,
        environment_faults,
        dt: common.dt,
        steps: common.steps,
        realtime: exp.run.realtime,
        force_axis: axis,
        window: common.window,
        contact_threshold: cx
            .non_negative("metrics.contact_force", exp.metrics.contact_force)?
            .max(1e-9),
        joint_names: robot.joint_names,
        position_dims: robot.position_dims,
        frame: robot.frame,
        resolved: loaded.resolved.clone(),
        file: loaded.file.clone(),
        replayed,
    })))
}

/// The diagonal of the mass matrix at `q`: what a joint's position loop sees.
pub fn joint_inertia<const N: usize, M: Manipulator<f64, N>>(
    model: &M,
    q: &SVector<f64, N>,
) -> SVector<f64, N> {
    let m = model.mass_matrix(q);
    SVector::from_fn(|i, _| m[(i, i)])
}
