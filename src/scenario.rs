//! Turns a deserialised [`Experiment`] into the objects of a run (world,
//! controller, reference), checking every value on the way. Every error
//! names the key it concerns and its place in the file.

use forcectl_core::filter::{Butterworth2, Filter, LowPass1};
use forcectl_core::fuzzy::{Mf, MfKind};
use forcectl_core::icft::{Icft, IcftReference, IcftState, ImpedanceLoop, LoopOutput};
use forcectl_core::impedance::Impedance;
use forcectl_core::model::{Estimated, Planar2Link};
use forcectl_core::mpa::{
    Alternatives, ForceModel, ForceMpa, ForceMpaState, FuzzyScalingMachine, LowerBound,
    ModelContact, MpaReference, Problem, Status,
};
use forcectl_core::plant::{Command, Measurement};
use forcectl_core::safety::{Limits, Reaction, Supervisor};
use forcectl_core::virtual_trajectory::{Stiffness, VirtualTrajectory};
use forcectl_core::ParamError;
use forcectl_sim::contact::{Friction, NormalLaw};
use forcectl_sim::faults::{FaultInjector, FaultKind, ScheduledFault};
use forcectl_sim::planar::{JointFriction, PlanarArmWorld};
use forcectl_sim::profile::{Piece, Profile, Segment};
use forcectl_sim::sensor::ForceSensor;
use forcectl_sim::surface::{ContactSpec, Environment, Line};
use nalgebra::Vector2;
use serde_json::{json, Map, Value};
use std::collections::BTreeMap;
use std::time::Instant;

use crate::error::ConfigError;
use crate::experiment::*;
use crate::locate::Locator;
use crate::reference::{ForceRef, PositionRef, Reference};

/// A control law as the run loop drives it.
pub trait LoopController {
    /// One control period at time `t` (period `dt`): read the measurement
    /// and the reference (predictive laws look ahead in it), return the
    /// command and the controller's internals for `/controller/state`.
    fn update(
        &mut self,
        meas: &Measurement<f64, 2>,
        t: f64,
        dt: f64,
        reference: &Reference,
    ) -> ControlStep;

    /// Figures over the whole run, added to the metrics as extra keys.
    fn summary(&self) -> BTreeMap<String, f64> {
        BTreeMap::new()
    }
}

/// What a controller returns each period.
#[derive(Debug, Clone)]
pub struct ControlStep {
    /// The command to apply.
    pub command: Command<f64, 2>,
    /// The virtual position `x_v` on the force axis, m (NaN if the law has none).
    pub x_v: f64,
    /// Everything else worth logging (`/controller/state`).
    pub record: Map<String, Value>,
}

/// The step of a controller whose command comes from the impedance inner
/// loop: its torque, and `x_v` plus the loop's figures added to `record`.
fn inner_loop_step(
    out: &LoopOutput<f64, 2>,
    x_v: f64,
    mut record: Map<String, Value>,
) -> ControlStep {
    record.insert("x_v".into(), json!(x_v));
    record.insert("u_c".into(), json!([out.u_c[0], out.u_c[1]]));
    record.insert("u_q".into(), json!([out.u_q[0], out.u_q[1]]));
    record.insert("singular".into(), json!(out.singular));
    record.insert("invalid_input".into(), json!(out.invalid_input));
    ControlStep {
        command: Command::Torque(out.tau),
        x_v,
        record,
    }
}

/// Impedance control with force tracking over the planar arm.
pub struct IcftController {
    /// Parameters.
    pub params: Icft<f64, 2>,
    /// State.
    pub state: IcftState<f64>,
    /// The controller's model of the arm (eq. 16).
    pub model: Estimated<Planar2Link<f64>>,
}

impl LoopController for IcftController {
    fn update(
        &mut self,
        meas: &Measurement<f64, 2>,
        t: f64,
        _dt: f64,
        reference: &Reference,
    ) -> ControlStep {
        let r = reference.sample(t);
        let out = self.params.update(
            &self.model,
            &mut self.state,
            meas,
            &IcftReference {
                f_d: r.f_d,
                x_d: r.x_d,
                xd_d: r.xd_d,
            },
        );
        inner_loop_step(&out, self.state.x_v, Map::new())
    }
}

/// Horizon capacity of the MPA in experiments.
pub const MPA_MAX_HORIZON: usize = 8;
/// Alternatives capacity of the MPA in experiments.
pub const MPA_MAX_ALTERNATIVES: usize = 15;

/// Seed 000's predictive force controller over the planar arm.
pub struct MpaController {
    /// Parameters.
    pub params: ForceMpa<f64, 2, MPA_MAX_ALTERNATIVES>,
    /// State (with the branch-and-bound workspace).
    pub state: ForceMpaState<f64, MPA_MAX_HORIZON, MPA_MAX_ALTERNATIVES>,
    /// The controller's model of the arm (eq. 16).
    pub model: Estimated<Planar2Link<f64>>,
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

impl LoopController for MpaController {
    fn update(
        &mut self,
        meas: &Measurement<f64, 2>,
        t: f64,
        dt: f64,
        reference: &Reference,
    ) -> ControlStep {
        let now = reference.sample(t);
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
                x_d: now.x_d,
                xd_d: now.xd_d,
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

/// Everything a run needs.
pub struct Scenario {
    /// The simulated plant.
    pub world: PlanarArmWorld,
    /// The control law.
    pub controller: Box<dyn LoopController>,
    /// Desired force and motion.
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
    /// The safety supervisor, with the model its reactions use.
    pub supervisor: Option<Supervisor<f64, 2>>,
    /// The controller's model of the arm, for the supervisor (workspace, reactions).
    pub safety_model: Estimated<Planar2Link<f64>>,
    /// How long the reaction runs before the run stops, s.
    pub stop_after: f64,
    /// Injected faults.
    pub faults: FaultInjector<2>,
}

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
            // A scalar given for both axes has no element to point at; the
            // locator falls back to the key.
            f(self, &format!("{path}[{i}]"), x)?;
        }
        Ok(())
    }
    fn required<T: Copy>(&self, path: &str, v: Option<T>, why: &str) -> Result<T, ConfigError> {
        v.ok_or_else(|| self.err(path, format!("is required {why}")))
    }
    fn param(&self, prefix: &str, e: ParamError) -> ConfigError {
        self.err(&format!("{prefix}.{}", e.field()), e)
    }
}

impl Scenario {
    /// Builds and validates a run from an experiment.
    pub fn build(exp: &Experiment, loc: &Locator) -> Result<Scenario, ConfigError> {
        let cx = Ctx { loc };
        // [run]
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

        let reference = build_reference(&cx, exp, duration)?;
        let arm = build_arm(&cx, &exp.robot)?;
        let elbow_up = exp.robot.elbow == Elbow::Up;
        for (i, p) in reference.position.path_points(50).iter().enumerate() {
            if arm.inverse_kinematics(p, elbow_up).is_none() {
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
        let start = match exp.robot.start {
            Some(s) => {
                cx.each("robot.start", &s, Ctx::finite)?;
                Vector2::new(s[0], s[1])
            }
            None => reference.sample(0.0).x_d,
        };
        let q0 = arm.inverse_kinematics(&start, elbow_up).ok_or_else(|| {
            cx.err(
                "robot.start",
                format!("({}, {}) m is out of the arm's reach", start.x, start.y),
            )
        })?;

        let jf = &exp.robot.joint_friction;
        cx.each(
            "robot.joint_friction.viscous",
            &jf.viscous.0,
            Ctx::non_negative,
        )?;
        cx.each(
            "robot.joint_friction.coulomb",
            &jf.coulomb.0,
            Ctx::non_negative,
        )?;
        let joint_friction = JointFriction {
            viscous: jf.viscous.0,
            coulomb: jf.coulomb.0,
            smoothing: match jf.smoothing {
                Some(s) => cx.positive("robot.joint_friction.smoothing", s)?,
                None => JointFriction::default_smoothing(),
            },
        };

        let env = match &exp.environment {
            Some(e) => Some(build_environment(&cx, e, duration)?),
            None => None,
        };
        let sensor = build_sensor(&cx, &exp.sensor, dt)?;
        let world = PlanarArmWorld::new(
            arm,
            joint_friction,
            env,
            sensor,
            exp.run.substeps as usize,
            q0,
        );

        // the controller's model of the arm (eq. 16), shared with the supervisor
        let m = &exp.controller.model;
        let safety_model = Estimated {
            model: arm,
            inertia_scale: cx.positive("controller.model.inertia_scale", m.inertia_scale)?,
            gravity_scale: cx.non_negative("controller.model.gravity_scale", m.gravity_scale)?,
            coriolis_scale: cx.non_negative("controller.model.coriolis_scale", m.coriolis_scale)?,
        };
        let controller = build_controller(&cx, &exp.controller, safety_model, dt)?;
        let supervisor = build_supervisor(&cx, &exp.safety, exp, dt)?;
        let faults = build_faults(&cx, &exp.faults, duration)?;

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
        Ok(Scenario {
            world,
            controller,
            reference,
            dt,
            steps,
            realtime: exp.run.realtime,
            force_axis: exp.controller.force_axis.index(),
            window,
            contact_threshold: exp.controller.min_force.max(1e-9),
            supervisor,
            safety_model,
            stop_after: cx.non_negative("safety.stop_after", exp.safety.stop_after)?,
            faults,
        })
    }
}

fn build_arm(cx: &Ctx, r: &RobotSpec) -> Result<Planar2Link<f64>, ConfigError> {
    match r.model {
        RobotModel::Planar2Link => {}
    }
    let base = r.preset.map(|p| match p {
        RobotPreset::Puma560Links23 => Planar2Link::<f64>::puma_560_links_2_3(),
    });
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

fn build_environment(
    cx: &Ctx,
    e: &EnvironmentSpec,
    duration: f64,
) -> Result<Environment, ConfigError> {
    cx.each("environment.surface.from", &e.surface.from, Ctx::finite)?;
    cx.each("environment.surface.to", &e.surface.to, Ctx::finite)?;
    cx.each("environment.surface.inward", &e.surface.inward, Ctx::finite)?;
    let line = Line::through(
        Vector2::from(e.surface.from),
        Vector2::from(e.surface.to),
        Vector2::from(e.surface.inward),
    )
    .ok_or_else(|| {
        cx.err(
            "environment.surface",
            "`from` and `to` must differ and `inward` must not be parallel to the surface",
        )
    })?;
    let law = match e.law {
        LawKind::MarhefkaOrin => NormalLaw::MarhefkaOrin {
            rho: cx.non_negative(
                "environment.rho",
                cx.required("environment.rho", e.rho, "for law = \"marhefka_orin\"")?,
            )?,
        },
        LawKind::HuntCrossley => NormalLaw::HuntCrossley {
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
        LawKind::Linear => NormalLaw::Linear {
            damping: cx.non_negative("environment.damping", e.damping.unwrap_or(0.0))?,
        },
    };
    let stiffness = build_profile(cx, "environment.stiffness", &e.stiffness)?;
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
    let friction = Friction {
        mu: cx.non_negative("environment.friction.mu", e.friction.mu)?,
        viscous: cx.non_negative("environment.friction.viscous", e.friction.viscous)?,
        smoothing_speed: match e.friction.smoothing_speed {
            Some(s) => cx.positive("environment.friction.smoothing_speed", s)?,
            None => Friction::default_smoothing(),
        },
    };
    Ok(Environment {
        line,
        offset,
        contact: ContactSpec {
            law,
            stiffness,
            friction,
        },
    })
}

fn build_sensor(cx: &Ctx, s: &SensorSpec, dt: f64) -> Result<ForceSensor<2>, ConfigError> {
    cx.each("sensor.noise_std", &s.noise_std.0, Ctx::non_negative)?;
    cx.each("sensor.bias", &s.bias.0, Ctx::finite)?;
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
    ForceSensor::new(s.noise_std.0.into(), s.bias.0.into(), filter, s.seed)
        .map_err(|e| cx.err("sensor.noise_std", e))
}

fn build_reference(cx: &Ctx, exp: &Experiment, _duration: f64) -> Result<Reference, ConfigError> {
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
    cx.each("reference.position.from", &p.from, Ctx::finite)?;
    let position = match p.kind {
        PositionRefKind::Constant => PositionRef::Constant(Vector2::from(p.from)),
        PositionRefKind::Quintic => {
            let why = "for kind = \"quintic\"";
            let to = cx.required("reference.position.to", p.to, why)?;
            cx.each("reference.position.to", &to, Ctx::finite)?;
            PositionRef::Quintic {
                from: Vector2::from(p.from),
                to: Vector2::from(to),
                start: cx.non_negative("reference.position.start", p.start.unwrap_or(0.0))?,
                duration: cx.positive(
                    "reference.position.duration",
                    cx.required("reference.position.duration", p.duration, why)?,
                )?,
            }
        }
    };
    Ok(Reference { force, position })
}

fn build_controller(
    cx: &Ctx,
    c: &ControllerSpec,
    model: Estimated<Planar2Link<f64>>,
    dt: f64,
) -> Result<Box<dyn LoopController>, ConfigError> {
    let imp = &c.impedance;
    cx.each("controller.impedance.mass", &imp.mass.0, Ctx::positive)?;
    cx.each(
        "controller.impedance.stiffness",
        &imp.stiffness.0,
        Ctx::non_negative,
    )?;
    let m_d = Vector2::from(imp.mass.0);
    let k_d = Vector2::from(imp.stiffness.0);
    let impedance = match imp.damping {
        DampingSpec::Critical => Impedance::critically_damped(m_d, k_d),
        DampingSpec::Values(b) => {
            cx.each("controller.impedance.damping", &b.0, Ctx::non_negative)?;
            Impedance::new(m_d, Vector2::from(b.0), k_d)
        }
    }
    .map_err(|e| cx.param("controller.impedance", e))?;
    cx.each("controller.pd.kp", &c.pd.kp.0, Ctx::non_negative)?;
    cx.each("controller.pd.kd", &c.pd.kd.0, Ctx::non_negative)?;
    let axis = c.force_axis.index();
    cx.positive(
        &format!("controller.impedance.stiffness[{axis}]"),
        imp.stiffness.0[axis],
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
        Vector2::from(c.pd.kp.0),
        Vector2::from(c.pd.kd.0),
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

fn build_mpa(
    cx: &Ctx,
    spec: &MpaSpec,
    inner: ImpedanceLoop<f64, 2>,
    c: &ControllerSpec,
    dt: f64,
) -> Result<ForceMpa<f64, 2, MPA_MAX_ALTERNATIVES>, ConfigError> {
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

fn limit_axes(cx: &Ctx, path: &str, a: &Axes) -> Result<Vector2<f64>, ConfigError> {
    Ok(Vector2::new(
        limit(cx, &format!("{path}[0]"), a.0[0])?,
        limit(cx, &format!("{path}[1]"), a.0[1])?,
    ))
}

fn build_box(
    cx: &Ctx,
    path: &str,
    b: &Option<BoxSpec>,
) -> Result<(Vector2<f64>, Vector2<f64>), ConfigError> {
    match b {
        None => Ok((
            Vector2::repeat(f64::NEG_INFINITY),
            Vector2::repeat(f64::INFINITY),
        )),
        Some(b) => {
            for i in 0..2 {
                cx.finite(&format!("{path}.min[{i}]"), b.min[i])?;
                cx.finite(&format!("{path}.max[{i}]"), b.max[i])?;
                if !(b.min[i] < b.max[i]) {
                    return Err(cx.err(
                        &format!("{path}.max[{i}]"),
                        format!("must exceed min[{i}] = {}", b.min[i]),
                    ));
                }
            }
            Ok((Vector2::from(b.min), Vector2::from(b.max)))
        }
    }
}

fn build_supervisor(
    cx: &Ctx,
    s: &SafetySpec,
    exp: &Experiment,
    dt: f64,
) -> Result<Option<Supervisor<f64, 2>>, ConfigError> {
    if !s.enabled {
        return Ok(None);
    }
    let (workspace_min, workspace_max) = build_box(cx, "safety.workspace", &s.workspace)?;
    let (joint_min, joint_max) = build_box(cx, "safety.joint_position", &s.joint_position)?;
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
    let limits = Limits {
        force: limit_axes(cx, "safety.force_max", &s.force_max)?,
        force_norm: limit(cx, "safety.force_norm_max", s.force_norm_max)?,
        force_rate: limit(cx, "safety.force_rate_max", s.force_rate_max)?,
        workspace_min,
        workspace_max,
        joint_min,
        joint_max,
        joint_velocity: limit_axes(cx, "safety.joint_velocity_max", &s.joint_velocity_max)?,
        torque: limit_axes(cx, "safety.torque_max", &s.torque_max)?,
        command_step: limit_axes(cx, "safety.command_step_max", &s.command_step_max)?,
        measurement_timeout: timeout,
        contact_force: cx.non_negative("safety.contact_loss.force", s.contact_loss.force)?,
        contact_loss_time: limit(cx, "safety.contact_loss.duration", s.contact_loss.duration)?,
    };
    let axis = exp.controller.force_axis.index();
    let r = &s.reaction;
    let reaction = match r.kind {
        ReactionKind::Hold => Reaction::Hold {
            stiffness: cx.non_negative("safety.reaction.stiffness", r.stiffness)?,
            damping: cx.non_negative("safety.reaction.damping", r.damping)?,
        },
        ReactionKind::Retract => {
            // away from the surface: minus its inward normal, or minus the force axis
            let mut dir = Vector2::zeros();
            dir[axis] = -1.0;
            if let Some(env) = &exp.environment {
                let inward = Vector2::from(env.surface.inward);
                if inward.norm() > 0.0 {
                    dir = -inward / inward.norm();
                }
            }
            Reaction::Retract {
                direction: dir,
                distance: cx.non_negative("safety.reaction.distance", r.distance)?,
                speed: cx.positive("safety.reaction.speed", r.speed)?,
                stiffness: cx.non_negative("safety.reaction.stiffness", r.stiffness)?,
                damping: cx.non_negative("safety.reaction.damping", r.damping)?,
            }
        }
        ReactionKind::DampedStop => Reaction::DampedStop {
            damping: cx.non_negative("safety.reaction.damping", r.damping)?,
        },
    };
    Supervisor::new(limits, reaction, axis)
        .map(Some)
        .map_err(|e| cx.param("safety", e))
}

fn build_faults(
    cx: &Ctx,
    faults: &[FaultSpec],
    duration: f64,
) -> Result<FaultInjector<2>, ConfigError> {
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
        let value = |what: &str| -> Result<Vector2<f64>, ConfigError> {
            let v = f
                .value
                .ok_or_else(|| cx.err(&at, format!("a `{what}` fault needs `value` (N)")))?;
            cx.each(&format!("{at}.value"), &v.0, Ctx::finite)?;
            Ok(Vector2::from(v.0))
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
