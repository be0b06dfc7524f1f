//! The control loop: plant → controller → plant, logged to MCAP, measured.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use forcectl_core::model::Manipulator;
use forcectl_core::plant::Command;
use forcectl_core::safety::SupervisorState;
use nalgebra::SVector;
use serde::Serialize;
use serde_json::{json, Map, Value};

use crate::error::Error;
use crate::experiment::{self, Loaded};
use crate::metrics::{position_axis, position_error, Metrics, MetricsAccumulator, Sample};
use crate::scenario::{Built, Scenario};
use forcectl_config::Locator;
use forcectl_log::{LogWriter, TopicId};

/// Options of one run.
#[derive(Default)]
pub struct RunOptions<'a> {
    /// Where to write the MCAP log (`None`: no log).
    pub log: Option<PathBuf>,
    /// Called every few steps with `(steps done, steps in all)`.
    pub progress: Option<&'a mut dyn FnMut(usize, usize)>,
    /// Set to stop the run early (Ctrl-C); the log is still finished.
    pub cancel: Option<&'a AtomicBool>,
}

/// Time series at the control rate, for Python and plots.
#[derive(Debug, Clone, Default)]
pub struct Series {
    /// Column names in order, and their values.
    pub columns: BTreeMap<&'static str, Vec<f64>>,
}

impl Series {
    fn push(&mut self, name: &'static str, v: f64) {
        self.columns.entry(name).or_default().push(v);
    }
}

/// The outcome of a run.
#[derive(Debug, Clone)]
pub struct RunResult {
    /// The metrics.
    pub metrics: Metrics,
    /// The series (see [`Series`]): `t`, `force`, `force_ref`, `force_measured`,
    /// `friction`, `position`, `position_ref` (the first position-controlled
    /// task axis), `position_error`, `x` (the force axis), `x_v`, `tau1` …
    /// `tauN` (one per joint), `penetration`, `supervised`.
    pub series: Series,
    /// The log written, if any.
    pub log: Option<PathBuf>,
    /// The run was cancelled before its end.
    pub cancelled: bool,
    /// The safety supervisor stopped the run (the CLI exits with 3).
    pub stopped_by_safety: bool,
}

/// Loads an experiment file and runs it.
pub fn run_file(
    path: &Path,
    overrides: &[(String, String)],
    opts: RunOptions,
) -> Result<RunResult, Error> {
    let loaded = experiment::load_file(path, overrides)?;
    run(&loaded, opts)
}

/// Runs a loaded experiment.
pub fn run(loaded: &Loaded, opts: RunOptions) -> Result<RunResult, Error> {
    let locator = Locator::new(&loaded.resolved, loaded.file.clone());
    match Built::build(&loaded.experiment, &locator)? {
        Built::Planar(sc) => run_scenario(*sc, loaded, opts),
        Built::Chain(sc) => run_scenario(*sc, loaded, opts),
        Built::Chain7(sc) => run_scenario(*sc, loaded, opts),
    }
}

const TAU: [&str; 8] = [
    "tau1", "tau2", "tau3", "tau4", "tau5", "tau6", "tau7", "tau8",
];

/// Runs a built scenario (any robot).
pub fn run_scenario<const N: usize, M: Manipulator<f64, N>>(
    mut sc: Scenario<N, M>,
    loaded: &Loaded,
    mut opts: RunOptions,
) -> Result<RunResult, Error> {
    let mut log = match &opts.log {
        Some(p) => Some(Log::create(p, loaded, sc.reference.dims, &sc.joint_names)?),
        None => None,
    };
    let mut acc = MetricsAccumulator::new(sc.window, sc.dt, sc.contact_threshold);
    let mut series = Series::default();
    let fa = sc.force_axis;
    let pa = position_axis(fa);
    let dims = sc.reference.dims;
    let frame = sc.reference.frame;
    let wall_start = Instant::now();
    let mut cancelled = false;
    let progress_every = (sc.steps / 200).max(1);

    let mut sup_state = SupervisorState::<f64, N>::default();
    let mut stopped: Option<String> = None;
    let mut stop_at = f64::INFINITY;

    for k in 0..sc.steps {
        if opts.cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
            cancelled = true;
            break;
        }
        let t = k as f64 * sc.dt;
        if t >= stop_at - 1e-12 {
            break;
        }
        if sc.realtime {
            let due = wall_start + Duration::from_secs_f64(t);
            let now = Instant::now();
            if due > now {
                std::thread::sleep(due - now);
            }
        }
        let env = sc.faults.environment(t);
        sc.world
            .set_environment_faults(env.stiffness_factor, env.surface_present);
        let raw = sc.world.measure();
        let meas = sc.faults.measurement(t, raw);
        let r = sc.reference.sample(t);
        let x_task = sc.safety_model.position(&meas.q);
        // supervisor before the controller, then on its command
        let mut fault = None;
        if let Some(sup) = &sc.supervisor {
            fault = sup.check_measurement(
                &mut sup_state,
                t,
                &meas,
                &x_task,
                r.f_d > sc.contact_threshold,
            );
        }
        let (command, x_v, record) = if sup_state.latched().is_some() {
            (None, f64::NAN, None)
        } else {
            let step = sc.controller.update(&meas, t, sc.dt, &sc.reference);
            if let Some(sup) = &sc.supervisor {
                fault = sup.check_command(&mut sup_state, t, &step.command, &x_task);
            }
            (Some(step.command), step.x_v, Some(step.record))
        };
        let command = match (sup_state.latched(), &sc.supervisor, command) {
            (Some(_), Some(sup), _) => sup.reaction(&sup_state, &sc.safety_model, &meas, t),
            (_, _, Some(c)) => c,
            // unreachable in practice: latched implies a supervisor
            (_, _, None) => Command::Torque(SVector::zeros()),
        };
        if let Some(f) = fault {
            let reason = format!("{f} at t = {t:.3} s");
            stop_at = t + sc.stop_after;
            if let Some(log) = &mut log {
                let ns = (t * 1e9).round() as u64;
                log.write(
                    log.safety,
                    ns,
                    &json!({
                        "t": t,
                        "fault": f.to_string(),
                        "reason": reason,
                        "reaction": "latched",
                    }),
                )?;
            }
            stopped = Some(reason);
        }
        sc.world.apply(&command);
        let truth = sc.world.observe();
        let tau = match command {
            Command::Torque(t) => t,
            Command::Position(_) => SVector::zeros(),
        };
        let x_base = &truth.position.as_slice()[..dims];
        let xd_base = &r.x_d.as_slice()[..dims];
        let e_p = position_error(&frame, fa, xd_base, x_base);
        acc.push(&Sample {
            t,
            f_d: r.f_d,
            f_n: truth.normal_force,
            e_p,
        });
        let x_task = sc.reference.task::<3>(&truth.position);
        let xd_task = sc.reference.task::<3>(&r.x_d);
        series.push("t", t);
        series.push("force", truth.normal_force);
        series.push("force_ref", r.f_d);
        series.push("force_measured", meas.force[fa]);
        series.push("friction", truth.tangential_force);
        series.push("position", x_task[pa]);
        series.push("position_ref", xd_task[pa]);
        series.push("position_error", e_p);
        series.push("x", x_task[fa]);
        series.push("x_v", x_v);
        for (name, v) in TAU.iter().zip(tau.iter()) {
            series.push(name, *v);
        }
        series.push("penetration", truth.penetration);
        series.push(
            "supervised",
            if sup_state.latched().is_some() {
                1.0
            } else {
                0.0
            },
        );
        if let Some(log) = &mut log {
            let ns = (t * 1e9).round() as u64;
            log.write(
                log.joint_state,
                ns,
                &json!({
                    "t": t,
                    "name": &sc.joint_names,
                    "position": meas.q.as_slice(),
                    "velocity": meas.qd.as_slice(),
                    "effort": tau.as_slice(),
                }),
            )?;
            let mut pose = json!({
                "t": t,
                "position": x_base,
                "velocity": &truth.velocity.as_slice()[..dims],
            });
            if let Some(o) = truth.orientation {
                pose["orientation"] = json!([o.i, o.j, o.k, o.w]);
            }
            log.write(log.ee_pose, ns, &pose)?;
            // the force in task coordinates: the planar arm's two axes, or a
            // chain's force (3) and moment (3)
            let f = meas.force.as_slice();
            let (force, torque) = if N == 2 {
                (json!(f), json!(0.0))
            } else {
                (json!(&f[..3]), json!(&f[3..6]))
            };
            log.write(
                log.wrench,
                ns,
                &json!({
                    "t": t,
                    "force": force,
                    "normal": meas.force[fa],
                    "tangential": meas.force[pa],
                    "torque": torque,
                }),
            )?;
            log.write(
                log.reference,
                ns,
                &json!({
                    "t": t,
                    "force": r.f_d,
                    "position": xd_base,
                    "velocity": &r.xd_d.as_slice()[..dims],
                }),
            )?;
            let mut state: Map<String, Value> = record.unwrap_or_default();
            state.insert("t".into(), json!(t));
            state.insert(
                "supervisor_reaction".into(),
                json!(sup_state.latched().is_some()),
            );
            log.write(log.controller, ns, &Value::Object(state))?;
            log.write(
                log.contact,
                ns,
                &json!({
                    "t": t,
                    "normal_force": truth.normal_force,
                    "tangential_force": truth.tangential_force,
                    "penetration": truth.penetration,
                    "stiffness": truth.stiffness,
                }),
            )?;
        }
        sc.world.advance(sc.dt);
        if let Some(p) = opts.progress.as_mut() {
            if k % progress_every == 0 || k + 1 == sc.steps {
                p(k + 1, sc.steps);
            }
        }
    }

    if cancelled && stopped.is_none() {
        stopped = Some("interrupted".to_string());
    }
    let mut metrics = acc.finish(stopped.clone());
    metrics.extra = sc.controller.summary();
    let log_path = match log {
        Some(mut log) => {
            let end_ns = (sc.steps as f64 * sc.dt * 1e9).round() as u64;
            log.write(log.metrics, end_ns, &metrics)?;
            log.finish()?;
            opts.log.clone()
        }
        None => None,
    };
    Ok(RunResult {
        metrics,
        series,
        log: log_path,
        cancelled,
        stopped_by_safety: stopped.is_some() && !cancelled,
    })
}

/// The MCAP log of a run with its topics.
struct Log {
    w: LogWriter<std::io::BufWriter<std::fs::File>>,
    joint_state: TopicId,
    ee_pose: TopicId,
    wrench: TopicId,
    reference: TopicId,
    controller: TopicId,
    contact: TopicId,
    safety: TopicId,
    metrics: TopicId,
}

fn schema(title: &str, props: Value) -> Value {
    json!({ "type": "object", "title": title, "properties": props })
}

fn num() -> Value {
    json!({ "type": "number" })
}

fn arr() -> Value {
    json!({ "type": "array", "items": { "type": "number" } })
}

impl Log {
    fn create(path: &Path, loaded: &Loaded, dims: usize, joints: &[String]) -> Result<Self, Error> {
        let mut w = LogWriter::create(path)?;
        let joint_state = w.add_topic(
            "/robot/joint_state",
            "forcectl.JointState",
            &schema(
                "JointState: joint names, rad (m), rad/s (m/s), N·m (N)",
                json!({"t": num(), "name": {"type": "array", "items": {"type": "string"}}, "position": arr(), "velocity": arr(), "effort": arr()}),
            ),
        )?;
        let ee_pose = w.add_topic(
            "/robot/ee_pose",
            "forcectl.EePose",
            &schema(
                "Tool point in the base frame: m, m/s; orientation (chains) as a quaternion [x, y, z, w]",
                json!({"t": num(), "position": arr(), "velocity": arr(), "orientation": arr()}),
            ),
        )?;
        let wrench = w.add_topic(
            "/sensor/wrench",
            "forcectl.Wrench",
            &schema("Measured force in task coordinates as the controller sees it: N; torque N·m (a number for the planar arm, [mx, my, mz] for chains)", json!({"t": num(), "force": arr(), "normal": num(), "tangential": num(), "torque": {"type": ["number", "array"], "items": { "type": "number" }}})),
        )?;
        let reference = w.add_topic(
            "/reference",
            "forcectl.Reference",
            &schema(
                "Desired force (N) and position (m)",
                json!({"t": num(), "force": num(), "position": arr(), "velocity": arr()}),
            ),
        )?;
        let controller = w.add_topic(
            "/controller/state",
            "forcectl.ControllerState",
            &schema("Controller internals: x_v (m), u_c (m/s²), u_q (rad/s²)", json!({"t": num(), "x_v": num(), "u_c": arr(), "u_q": arr(), "singular": {"type": "boolean"}, "invalid_input": {"type": "boolean"}})),
        )?;
        let contact = w.add_topic(
            "/sim/contact",
            "forcectl.Contact",
            &schema("Simulated ground truth: N, m, N/m", json!({"t": num(), "normal_force": num(), "tangential_force": num(), "penetration": num(), "stiffness": num()})),
        )?;
        let safety = w.add_topic(
            "/safety",
            "forcectl.SafetyEvent",
            &schema("A fault latched by the safety supervisor", json!({"t": num(), "fault": {"type": "string"}, "reason": {"type": "string"}, "reaction": {"type": "string"}})),
        )?;
        let metrics = w.add_topic(
            "/metrics",
            "forcectl.Metrics",
            &schema("Run metrics (INTERFACE.md)", json!({
                "force_error_norm": num(), "force_error_max": num(), "force_sse": num(),
                "position_error_norm": num(), "position_error_max": num(), "contact_lost_s": num(),
                "steps": {"type": "integer"}, "stopped": {"type": ["string", "null"]}
            })),
        )?;
        let mut meta = BTreeMap::new();
        meta.insert("toml".to_string(), loaded.resolved.clone());
        if let Some(f) = &loaded.file {
            meta.insert("file".to_string(), f.display().to_string());
        }
        meta.insert(
            "forcectl_version".to_string(),
            env!("CARGO_PKG_VERSION").to_string(),
        );
        meta.insert("position_dims".to_string(), dims.to_string());
        meta.insert("joints".to_string(), joints.join(","));
        w.write_metadata("experiment", &meta)?;
        Ok(Self {
            w,
            joint_state,
            ee_pose,
            wrench,
            reference,
            controller,
            contact,
            safety,
            metrics,
        })
    }

    fn write<M: Serialize>(&mut self, topic: TopicId, ns: u64, msg: &M) -> Result<(), Error> {
        self.w.write(topic, ns, msg)?;
        Ok(())
    }

    fn finish(self) -> Result<(), Error> {
        self.w.finish()?;
        Ok(())
    }
}
