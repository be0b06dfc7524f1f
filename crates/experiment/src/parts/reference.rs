//! `[reference]`: the desired force and motion.

use forcectl_config::ConfigError;
use nalgebra::{Matrix3, Vector3};

use crate::context::Ctx;
use crate::schema::{ForceRefSpec, PositionRefSpec, ReferenceSpec};
use crate::trajectory::{ForceRef, PositionRef, Trajectory};

/// The trajectory of `r` over `dims` position coordinates (2: planar, 3:
/// chains, base frame), starting from `default_from` when `from` is not
/// given (chains: the tool at `q0`), controlled in the task `frame`.
pub fn trajectory(
    cx: &Ctx,
    r: &ReferenceSpec,
    dims: usize,
    default_from: Option<Vector3<f64>>,
    frame: Matrix3<f64>,
) -> Result<Trajectory, ConfigError> {
    let force = match r.force {
        ForceRefSpec::Constant { value } => {
            ForceRef::Constant(cx.finite("reference.force.value", value)?)
        }
        ForceRefSpec::SmoothStep {
            from,
            to,
            start,
            rise,
        } => ForceRef::SmoothStep {
            from: cx.finite("reference.force.from", from)?,
            to: cx.finite("reference.force.to", to)?,
            start: cx.non_negative("reference.force.start", start)?,
            rise: cx.positive("reference.force.rise", rise)?,
        },
    };
    let what = if dims == 2 { "x, y" } else { "x, y, z" };
    let point = |path: &str, v: &[f64]| -> Result<Vector3<f64>, ConfigError> {
        cx.exactly(path, v, dims, what)?;
        Ok(Vector3::new(v[0], v[1], if dims == 3 { v[2] } else { 0.0 }))
    };
    let from = match (r.position.from(), default_from) {
        (Some(v), _) => point("reference.position.from", v)?,
        (None, Some(d)) => d,
        (None, None) => {
            return Err(cx.err("reference.position.from", "is required for the planar arm"))
        }
    };
    let position = match &r.position {
        PositionRefSpec::Constant { .. } => PositionRef::Constant(from),
        PositionRefSpec::Quintic {
            to,
            start,
            duration,
            ..
        } => PositionRef::Quintic {
            from,
            to: point("reference.position.to", to)?,
            start: cx.non_negative("reference.position.start", *start)?,
            duration: cx.positive("reference.position.duration", *duration)?,
        },
    };
    Ok(Trajectory {
        force,
        position,
        dims,
        frame,
    })
}
