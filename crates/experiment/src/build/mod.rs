//! Building an experiment into a run: the robot kind builds its plant and
//! model (see [`crate::robots`]), then what every kind shares is built
//! around them here: the controller, the supervisor, the faults, a replay
//! in place of the simulator, the session. Every value is validated on the
//! way, once; each error names its key and its place in the file.

mod safety;

use forcectl_config::ConfigError;
use forcectl_core::model::Estimated;

use crate::context::Ctx;
use crate::controllers::Context;
use crate::experiment::{Experiment, Loaded};
use crate::model::Model;
use crate::plant::{Measured, Replay};
use crate::robot::{Assembler, Inputs, Robot};
use crate::runner::{Run, Session, SessionParts};
use crate::schema::InnerModelSpec;

/// What every run shares: its length, period and evaluation window.
struct Common {
    duration: f64,
    dt: f64,
    steps: usize,
    window: (f64, f64),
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
            // a sample falls on t = k·dt, k < steps: the window must hold one,
            // and may not reach past the run (it would score nothing there)
            let last = (steps.max(1) - 1) as f64 * dt;
            if a > last + 1e-9 * dt {
                return Err(cx.err(
                    "metrics.window",
                    format!(
                        "starts at {a} s, after the run's last sample (t = {last} s of a {duration} s run)"
                    ),
                ));
            }
            if b > duration * (1.0 + 1e-12) {
                return Err(cx.err(
                    "metrics.window",
                    format!("ends at {b} s, after the run ({duration} s)"),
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
    let built = (|| {
        let common = common(&cx, exp)?;
        let inputs = Inputs {
            environment: exp.environment.as_ref(),
            sensor: &exp.sensor,
            reference: &exp.reference,
            force_axis: exp.controller.force_axis,
            task_frame: exp.controller.task_frame,
            substeps: exp.run.substeps as usize,
            dt: common.dt,
            duration: common.duration,
        };
        exp.robot.build(
            &cx,
            &inputs,
            Assembly {
                cx: &cx,
                exp,
                common: &common,
                loaded,
            },
        )
    })();
    built.map_err(|e| loaded.attribute(e))
}

/// What a law of `exp` is built from on `robot` at period `dt` (s): the
/// force axis, checked against the robot's position axes, and the
/// controller's estimate of the robot. A run and a stepped law
/// ([`crate::stepper`]) build their law from it alike.
pub(crate) fn law_context<'a, const N: usize>(
    cx: &'a Ctx<'a>,
    exp: &Experiment,
    robot: &Robot<N>,
    dt: f64,
) -> Result<Context<'a, N>, ConfigError> {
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
    Ok(Context {
        cx,
        force_axis: axis,
        axis_names: robot.axis_names,
        dt,
        model: estimate(cx, &exp.controller.model, robot.model.clone())?,
    })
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

/// Builds the run around the robot.
struct Assembly<'a> {
    cx: &'a Ctx<'a>,
    exp: &'a Experiment,
    common: &'a Common,
    loaded: &'a Loaded,
}

impl Assembler for Assembly<'_> {
    type Output = Box<dyn Run>;

    fn assemble<const N: usize>(self, mut robot: Robot<N>) -> Result<Box<dyn Run>, ConfigError> {
        let Assembly {
            cx,
            exp,
            common,
            loaded,
        } = self;
        let ctx = law_context(cx, exp, &robot, common.dt)?;
        let axis = ctx.force_axis;
        if let Some(n) = robot.normal {
            // the laws push along +force_axis: it must point into the material
            if !(n[axis] >= 0.5) {
                let names = ["x", "y", "z"];
                return Err(cx.err(
                    "controller.force_axis",
                    format!(
                        "must point into the material: the surface's normal into it is [{:.3}, {:.3}, {:.3}] in task coordinates at the start, {:.3} along {}; choose the axis along it{}",
                        n.x + 0.0,
                        n.y + 0.0,
                        n.z + 0.0,
                        n[axis] + 0.0,
                        names[axis],
                        if robot.position_dims == 3 {
                            ", or turn controller.task_frame"
                        } else {
                            ""
                        }
                    ),
                ));
            }
        }
        let model = ctx.model.clone();
        let controller = exp.controller.law.build(&ctx)?;
        let task = match &exp.task {
            Some(t) => Some(task_plan(cx, t, &ctx, controller.interface(), common)?),
            None => None,
        };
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
            let recorded = log
                .metadata
                .get("experiment")
                .and_then(|m| m.get("control_period"))
                .and_then(|p| p.parse::<f64>().ok());
            if let Some(p) = recorded.filter(|p| (p - common.dt).abs() > 1e-12 * common.dt) {
                return Err(cx.err(
                    "replay.log",
                    format!(
                        "{} was recorded at a control period of {p} s; the experiment runs at {} s",
                        path.display(),
                        common.dt
                    ),
                ));
            }
            let replay = Replay::<N>::from_log(&log, &path).map_err(|e| cx.err("replay.log", e))?;
            robot.plant = Box::new(Measured(replay));
            replayed = true;
        }
        if let Some(h) = &exp.hardware {
            if exp.replay.is_some() {
                return Err(cx.err(
                    "hardware",
                    "a replay drives no devices: remove [replay] or [hardware]",
                ));
            }
            (robot.plant, robot.kinematics) = crate::hardware::plant(
                cx,
                h,
                robot.plant,
                robot.kinematics,
                common.dt,
                controller.interface(),
            )?;
        }
        if let Some(p) = exp.run.priority {
            // the thread that builds the run is the one that runs it
            set_priority(cx, p)?;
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
            scene_every: match cx.non_negative("run.scene_rate", exp.run.scene_rate)? {
                0.0 => 0,
                hz => ((1.0 / (hz * common.dt)).round() as usize).max(1),
            },
            steps: common.steps,
            // devices run in real time
            realtime: exp.run.realtime || exp.hardware.is_some(),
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
            task,
        })))
    }
}

/// The task's phases (`[task]`), built around the law's interface.
fn task_plan<const N: usize>(
    cx: &Ctx,
    t: &crate::schema::TaskSpec,
    ctx: &Context<N>,
    interface: crate::controllers::Interface,
    common: &Common,
) -> Result<crate::runner::TaskPlan<N>, ConfigError> {
    use forcectl_core::law::guarded::GuardedMove;
    type Boxed<const N: usize> = Box<dyn crate::controllers::LoopController<N>>;
    let guarded = |p: &str, towards: bool, speed: f64, distance: f64, bw: f64, zeta: f64| {
        let law = GuardedMove::new(
            ctx.force_axis,
            towards,
            speed,
            distance,
            bw,
            zeta,
            interface,
            crate::controllers::impedance::default_singular_damping(),
            ctx.model.clone(),
        )
        .map_err(|e| {
            let key = match e.field() {
                "distance" if towards => "max_distance",
                f => f,
            };
            cx.err(&format!("{p}.{key}"), e)
        })?;
        Ok::<Boxed<N>, ConfigError>(crate::controllers::Driven::<_, (), N>::boxed(law))
    };
    let approach = match &t.approach {
        Some(a) => {
            let p = "task.approach";
            let threshold = cx.positive(&format!("{p}.threshold"), a.threshold)?;
            let ramp = cx.non_negative(&format!("{p}.ramp"), a.ramp)?;
            let law = guarded(
                p,
                true,
                a.speed,
                a.max_distance,
                a.bandwidth,
                a.damping_ratio,
            )?;
            Some(crate::runner::Approach {
                law,
                threshold,
                max_distance: a.max_distance,
                travel_time: a.max_distance / a.speed,
                ramp,
            })
        }
        None => None,
    };
    let lift_off = match &t.lift_off {
        Some(l) => {
            let p = "task.lift_off";
            let law = guarded(p, false, l.speed, l.distance, l.bandwidth, l.damping_ratio)?;
            let start = match l.start {
                Some(s) => {
                    let s = cx.non_negative(&format!("{p}.start"), s)?;
                    if s >= common.duration {
                        return Err(cx.err(
                            &format!("{p}.start"),
                            format!(
                                "must be before the run's end ({} s), got {s} s",
                                common.duration
                            ),
                        ));
                    }
                    s
                }
                None => {
                    let s = common.duration - l.unload - l.distance / l.speed - 0.1;
                    if !(s > 0.0) {
                        return Err(cx.err(
                            &format!("{p}.distance"),
                            format!(
                                "a lift-off of {} m at {} m/s after {} s of unloading takes {} s and does not fit in the {} s run; give task.lift_off.start, or a shorter distance or unloading, or a higher speed",
                                l.distance,
                                l.speed,
                                l.unload,
                                l.unload + l.distance / l.speed,
                                common.duration
                            ),
                        ));
                    }
                    s
                }
            };
            let unload = cx.non_negative(&format!("{p}.unload"), l.unload)?;
            Some(crate::runner::LiftOff { law, start, unload })
        }
        None => None,
    };
    Ok(crate::runner::TaskPlan { approach, lift_off })
}

/// The calling thread at SCHED_FIFO priority `p` (`run.priority`).
fn set_priority(cx: &Ctx, p: i64) -> Result<(), ConfigError> {
    use thread_priority::{
        set_thread_priority_and_policy, thread_native_id, RealtimeThreadSchedulePolicy,
        ThreadPriority, ThreadPriorityValue, ThreadSchedulePolicy,
    };
    let value = u8::try_from(p)
        .ok()
        .filter(|p| (1..=99).contains(p))
        .and_then(|p| ThreadPriorityValue::try_from(p).ok())
        .ok_or_else(|| {
            cx.err(
                "run.priority",
                format!("{p}: a SCHED_FIFO priority is 1..99"),
            )
        })?;
    set_thread_priority_and_policy(
        thread_native_id(),
        ThreadPriority::Crossplatform(value),
        ThreadSchedulePolicy::Realtime(RealtimeThreadSchedulePolicy::Fifo),
    )
    .map_err(|e| {
        cx.err(
            "run.priority",
            format!("SCHED_FIFO priority {p} refused by the operating system ({e:?}): run as root, give the binary CAP_SYS_NICE (setcap cap_sys_nice+ep), or raise the rtprio limit in /etc/security/limits.conf; or remove run.priority"),
        )
    })
}
