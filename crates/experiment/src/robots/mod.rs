//! Robot kinds: one module each (the chains from URDF and from D-H rows
//! share one), holding the kind's `[robot]` keys and the function that
//! builds its simulated plant and model. The kinds are listed once, in
//! [`crate::registry`].

pub mod chain;
pub mod planar;

use serde::Deserialize;

use crate::schema::Axes;

/// `[robot.joint_friction]` (simulated, never modelled by the controller).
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
    /// Joint speed below which the Coulomb sign is smoothed, rad/s (planar arm).
    #[serde(default)]
    pub smoothing: Option<f64>,
}

/// `[robot.position_interface]`: the robot's own joint position loop, which
/// tracks [`Command::Position`](forcectl_core::plant::Command::Position)
/// set-points (controllers for position-interface robots).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PositionInterfaceSpec {
    /// Closed-loop bandwidth, Hz: gains `K_p = M_ii·ω²`, `K_d = 2ζ·M_ii·ω`
    /// from the joint inertia at the start (default 20).
    #[serde(default = "default_bandwidth")]
    pub bandwidth: f64,
    /// Damping ratio ζ (default 1).
    #[serde(default = "default_zeta")]
    pub damping_ratio: f64,
    /// Explicit `K_p` per joint, N·m/rad (overrides the bandwidth).
    #[serde(default)]
    pub kp: Option<Axes>,
    /// Explicit `K_d` per joint, N·m·s/rad (overrides the bandwidth).
    #[serde(default)]
    pub kd: Option<Axes>,
    /// Largest speed of the internal set-point per joint, rad/s (default 2;
    /// `inf`: none): the interpolation of an industrial position interface.
    #[serde(default = "default_max_velocity")]
    pub max_velocity: Axes,
    /// Largest acceleration of the internal set-point per joint, rad/s²
    /// (default `inf`: none).
    #[serde(default)]
    pub max_acceleration: Option<Axes>,
    /// The loop's rate, Hz (default: continuous, every integration step):
    /// set-point and torque updated at this rate and held between. The
    /// force loop (`run.control_period`) may not run faster.
    #[serde(default)]
    pub rate: Option<f64>,
    /// Velocity feed-forward in the loop: `K_d·(q̇_s − q̇)` with the
    /// set-point's speed, so that a ramp is tracked without lag (default false).
    #[serde(default)]
    pub velocity_feedforward: bool,
    /// Velocity mode ([RobustAdaptiveImpedance]'s KUKA: a PI loop on the
    /// joint velocity, fed desired velocities): each set-point is taken as
    /// the joint velocity that reaches it over the control period, with
    /// velocity feed-forward (default false; not with `rate`).
    #[serde(default)]
    pub velocity_mode: bool,
}

fn default_bandwidth() -> f64 {
    20.0
}
fn default_zeta() -> f64 {
    1.0
}
fn default_max_velocity() -> Axes {
    Axes::splat(2.0)
}

impl Default for PositionInterfaceSpec {
    fn default() -> Self {
        Self {
            bandwidth: default_bandwidth(),
            damping_ratio: default_zeta(),
            kp: None,
            kd: None,
            max_velocity: default_max_velocity(),
            max_acceleration: None,
            rate: None,
            velocity_feedforward: false,
            velocity_mode: false,
        }
    }
}

mod servo {
    use forcectl_config::ConfigError;
    use forcectl_sim::servo::PositionServo;
    use nalgebra::SVector;

    use super::PositionInterfaceSpec;
    use crate::context::Ctx;

    const JOINTS: &str = "one per joint";

    /// The position loop of `s` for joints of inertia `inertia` (kg·m²),
    /// under a controller of period `dt` (s).
    pub fn build<const N: usize>(
        cx: &Ctx,
        s: &PositionInterfaceSpec,
        inertia: &SVector<f64, N>,
        dt: f64,
    ) -> Result<PositionServo<N>, ConfigError> {
        let p = "robot.position_interface";
        let bandwidth = cx.positive(&format!("{p}.bandwidth"), s.bandwidth)?;
        let zeta = cx.non_negative(&format!("{p}.damping_ratio"), s.damping_ratio)?;
        let vmax = cx.axes::<N>(&format!("{p}.max_velocity"), &s.max_velocity, JOINTS)?;
        let sized = PositionServo::with_bandwidth(inertia, bandwidth, zeta, vmax);
        let mut servo = sized.map_err(|e| cx.err(&format!("{p}.{}", e.field), e))?;
        if let Some(kp) = &s.kp {
            servo.kp = cx.axes::<N>(&format!("{p}.kp"), kp, JOINTS)?;
        }
        if let Some(kd) = &s.kd {
            servo.kd = cx.axes::<N>(&format!("{p}.kd"), kd, JOINTS)?;
        }
        let servo = PositionServo::new(servo.kp, servo.kd, servo.max_velocity)
            .map_err(|e| cx.err(&format!("{p}.{}[{}]", e.field, e.joint), e))?;
        let amax = match &s.max_acceleration {
            Some(a) => cx.axes::<N>(&format!("{p}.max_acceleration"), a, JOINTS)?,
            None => SVector::repeat(f64::INFINITY),
        };
        let period = match s.rate {
            Some(r) => {
                let r = cx.positive(&format!("{p}.rate"), r)?;
                // the force loop runs at its own rate, at most the position loop's
                if dt < 1.0 / r * (1.0 - 1e-9) {
                    return Err(cx.err(
                        "run.control_period",
                        format!(
                            "the force loop would run at {} Hz, above the robot's position loop ({r} Hz, `{p}.rate`): a position-interface robot takes at most one set-point per period of its own loop; make the control period at least {} s",
                            1.0 / dt,
                            1.0 / r
                        ),
                    ));
                }
                1.0 / r
            }
            None => 0.0,
        };
        let servo = servo.with_velocity_feedforward(s.velocity_feedforward);
        let servo = servo.with_limits(amax, period).map_err(|e| {
            let at = if e.field == "period" {
                format!("{p}.rate")
            } else {
                cx.element(&format!("{p}.{}", e.field), e.joint)
            };
            cx.err(&at, e)
        })?;
        if !s.velocity_mode {
            return Ok(servo);
        }
        if s.rate.is_some() {
            return Err(cx.err(
                &format!("{p}.velocity_mode"),
                "a velocity-mode loop takes each command over the control period: leave out `rate`",
            ));
        }
        servo
            .with_velocity_mode(dt)
            .map_err(|e| cx.err(&format!("{p}.velocity_mode"), e))
    }
}

pub(crate) use servo::build as servo;
