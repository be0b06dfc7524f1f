//! `[safety]` into the core supervisor, `[[faults]]` into the injector.

use forcectl_config::ConfigError;
use forcectl_core::model::Manipulator;
use forcectl_core::plant::Wrench;
use forcectl_core::safety::{Limits, Reaction, Supervisor};
use forcectl_sim::faults::{FaultInjector, FaultKind, ScheduledFault};
use nalgebra::{SVector, Vector3};

use crate::context::Ctx;
use crate::experiment::Experiment;
use crate::robot::Robot;
use crate::schema::{Axes, BoxSpec, FaultKindSpec, FaultSpec, ReactionSpec};

/// A box: lower and upper corners.
type Corners<const N: usize> = (SVector<f64, N>, SVector<f64, N>);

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

fn limits<const N: usize>(
    cx: &Ctx,
    path: &str,
    a: &Axes,
    names: &str,
) -> Result<SVector<f64, N>, ConfigError> {
    let v = cx.axes_checked(path, a, N, names, |p, x| limit(cx, p, x))?;
    Ok(SVector::from_column_slice(&v))
}

fn corners<const N: usize>(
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

const JOINTS: &str = "one per joint";

/// The supervisor of `[safety]`, `None` when disabled.
pub fn supervisor<const N: usize, M: Manipulator<f64, N>>(
    cx: &Ctx,
    exp: &Experiment,
    dt: f64,
    robot: &Robot<N>,
    model: &M,
) -> Result<Option<Supervisor<f64, N>>, ConfigError> {
    let s = &exp.safety;
    if !s.enabled {
        return Ok(None);
    }
    let inf = SVector::repeat(f64::INFINITY);
    let what = if robot.position_dims == 2 {
        "x, y"
    } else {
        "x, y, z, task frame"
    };
    let (workspace_min, workspace_max) = corners::<N>(
        cx,
        "safety.workspace",
        &s.workspace,
        robot.position_dims,
        what,
    )?
    .unwrap_or((-inf, inf));
    let (joint_min, joint_max) =
        corners::<N>(cx, "safety.joint_position", &s.joint_position, N, JOINTS)?
            .unwrap_or(robot.joint_box);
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
        force: limits::<N>(cx, "safety.force_max", &s.force_max, robot.axis_names)?,
        force_norm: limit(cx, "safety.force_norm_max", s.force_norm_max)?,
        force_rate: limit(cx, "safety.force_rate_max", s.force_rate_max)?,
        workspace_min,
        workspace_max,
        joint_min,
        joint_max,
        joint_velocity: limits::<N>(
            cx,
            "safety.joint_velocity_max",
            &s.joint_velocity_max,
            JOINTS,
        )?,
        torque: limits::<N>(cx, "safety.torque_max", &s.torque_max, JOINTS)?,
        command_step: limits::<N>(cx, "safety.command_step_max", &s.command_step_max, JOINTS)?,
        measurement_timeout: timeout,
        contact_force: cx.non_negative("safety.contact_loss.force", s.contact_loss.force)?,
        contact_loss_time: limit(cx, "safety.contact_loss.duration", s.contact_loss.duration)?,
    };
    let reaction = match s.reaction {
        ReactionSpec::Hold { stiffness, damping } => Reaction::Hold { stiffness, damping },
        ReactionSpec::Retract {
            distance,
            speed,
            stiffness,
            damping,
        } => Reaction::Retract {
            direction: robot.retract,
            distance,
            speed,
            stiffness,
            damping,
        },
        ReactionSpec::DampedStop { damping } => Reaction::DampedStop { damping },
    };
    let fields = [
        ("stiffness", "safety.reaction.stiffness"),
        ("damping", "safety.reaction.damping"),
        ("distance", "safety.reaction.distance"),
        ("speed", "safety.reaction.speed"),
        ("weights", "safety.reaction"),
    ];
    let sup = Supervisor::new(limits, reaction, exp.controller.force_axis.index())
        .and_then(|s| s.with_reaction_weights(robot.reaction_weights))
        .map_err(|e| cx.param(e, &fields, "safety"))?;
    // the reaction holds its torque over a control period: its joint
    // damping must not overshoot the lightest joint
    let d = sup.reaction_damping(model, &robot.q0);
    let m = model.mass_matrix(&robot.q0);
    for i in 0..N {
        let ratio = dt * d[i] / m[(i, i)];
        if ratio > 1.0 {
            let given = s.reaction.damping();
            return Err(cx.err(
                "safety.reaction.damping",
                format!(
                    "{given} makes the reaction unstable at this control period: joint `{}` gets {:.3} N·m·s/rad on {:.4} kg·m² (dt·d/M = {:.2} > 1); use at most {:.3}",
                    robot.joint_names[i],
                    d[i],
                    m[(i, i)],
                    ratio,
                    given / ratio
                ),
            ));
        }
    }
    Ok(Some(sup))
}

/// The wrench a fault's `value` adds: `[f_x, f_y]`, `[f_x, f_y, f_z]`, the
/// six components, or one number for every force component.
fn fault_wrench(cx: &Ctx, path: &str, a: &Axes) -> Result<Wrench<f64>, ConfigError> {
    let v = &a.0;
    cx.each(path, v, Ctx::finite)?;
    Ok(match v.len() {
        1 => Wrench::from_force(Vector3::repeat(v[0])),
        2 => Wrench::from_force(Vector3::new(v[0], v[1], 0.0)),
        3 => Wrench::from_force(Vector3::new(v[0], v[1], v[2])),
        6 => Wrench::from_array([v[0], v[1], v[2], v[3], v[4], v[5]]),
        n => {
            return Err(cx.err(
                path,
                format!(
                    "needs [f_x, f_y], [f_x, f_y, f_z] or [f_x, f_y, f_z, m_x, m_y, m_z] (N, N·m), got {n} values"
                ),
            ))
        }
    })
}

/// The injector of `[[faults]]`, and whether any acts on the environment.
pub fn faults<const N: usize>(
    cx: &Ctx,
    faults: &[FaultSpec],
    duration: f64,
) -> Result<(FaultInjector<N>, bool), ConfigError> {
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
        let kind = match &f.fault {
            FaultKindSpec::SensorDropout => FaultKind::SensorDropout,
            FaultKindSpec::Spike { value } => FaultKind::Spike {
                magnitude: fault_wrench(cx, &format!("{at}.value"), value)?,
            },
            FaultKindSpec::Nan => FaultKind::NanSamples,
            FaultKindSpec::BiasJump { value } => FaultKind::BiasJump {
                bias: fault_wrench(cx, &format!("{at}.value"), value)?,
            },
            FaultKindSpec::StiffnessJump { factor } => FaultKind::StiffnessJump {
                factor: cx.non_negative(&format!("{at}.factor"), *factor)?,
            },
            FaultKindSpec::WallDisappears => FaultKind::WallDisappears,
            FaultKindSpec::DelaySpike { delay } => FaultKind::DelaySpike {
                delay: cx.positive(&format!("{at}.delay"), *delay)?,
            },
        };
        out.push(ScheduledFault {
            kind,
            start,
            duration: length,
        });
    }
    let environmental = faults.iter().any(|f| f.fault.is_environmental());
    Ok((FaultInjector::new(out), environmental))
}
