//! `model = "planar_2link"`: two revolute joints in a vertical plane
//! (`forcectl_core::model::Planar2Link`), a 2-D task `[x, y]`, a surface
//! line in the arm's plane: the simulation of [BaptistaPredictive] and
//! [MarquesFuzzyAdaptive].

use forcectl_config::ConfigError;
use forcectl_core::model::{Manipulator, Planar2Link};
use forcectl_sim::planar::{JointFriction, PlanarArmWorld};
use forcectl_sim::surface::{ContactSpec, Environment, Line};
use nalgebra::{Matrix3, SVector, UnitQuaternion, Vector2, Vector3};
use serde::Deserialize;

use super::{JointFrictionSpec, PositionInterfaceSpec};
use crate::context::Ctx;
use crate::model::Model;
use crate::parts;
use crate::plant::{Kinematics, Simulated, SurfaceBox};
use crate::robot::{Assembler, Inputs, Robot};
use crate::schema::{Axes, SurfaceSpec};

/// Named parameter sets of the planar arm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
pub enum Preset {
    /// PUMA 560 links 2 and 3 ([BaptistaPredictive], [MarquesFuzzyAdaptive]):
    /// 15.91 kg, 11.86 kg, 0.432 m, 0.432 m; uniform rods assumed.
    #[serde(rename = "puma560_links_2_3")]
    Puma560Links23,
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

/// The `[robot]` keys of the planar arm.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    /// A named parameter set; the keys below override it.
    #[serde(default)]
    pub preset: Option<Preset>,
    /// Link lengths, m.
    #[serde(default)]
    pub length: Option<[f64; 2]>,
    /// Link masses, kg.
    #[serde(default)]
    pub mass: Option<[f64; 2]>,
    /// Centre-of-mass distance from each proximal joint, m (default: mid-link).
    #[serde(default)]
    pub com: Option<[f64; 2]>,
    /// Link inertia about the centre of mass, kg·m² (default: uniform rod).
    #[serde(default)]
    pub inertia: Option<[f64; 2]>,
    /// Gravitational acceleration along −y, m/s² (default 9.81).
    #[serde(default)]
    pub gravity: Option<f64>,
    /// Elbow configuration at the start.
    #[serde(default)]
    pub elbow: Elbow,
    /// Start position of the tool, m (default: the position reference at t = 0).
    #[serde(default)]
    pub start: Option<[f64; 2]>,
    /// Joint friction.
    #[serde(default)]
    pub joint_friction: JointFrictionSpec,
    /// The joint position loop for position commands.
    #[serde(default)]
    pub position_interface: PositionInterfaceSpec,
}

struct PlanarKinematics(Planar2Link<f64>, Option<SurfaceBox>);

impl Kinematics<2> for PlanarKinematics {
    fn tool(
        &self,
        q: &SVector<f64, 2>,
        qd: &SVector<f64, 2>,
    ) -> (Vector3<f64>, Vector3<f64>, Option<UnitQuaternion<f64>>) {
        let p = self.0.position(q);
        let v = self.0.jacobian(q) * qd;
        (
            Vector3::new(p.x, p.y, 0.0),
            Vector3::new(v.x, v.y, 0.0),
            None,
        )
    }

    fn links(&self, q: &SVector<f64, 2>) -> Option<[([f64; 3], [f64; 4]); 2]> {
        // joint 1 at the base, joint 2 at the end of link 1, both about z
        let about_z = |a: f64| {
            let q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), a);
            [q.i, q.j, q.k, q.w]
        };
        let l1 = self.0.length[0];
        Some([
            ([0.0; 3], about_z(q[0])),
            (
                [l1 * q[0].cos(), l1 * q[0].sin(), 0.0],
                about_z(q[0] + q[1]),
            ),
        ])
    }

    fn surface(&self) -> Option<SurfaceBox> {
        self.1
    }
}

fn arm(cx: &Ctx, r: &Spec) -> Result<Planar2Link<f64>, ConfigError> {
    let base = r.preset.map(|p| match p {
        Preset::Puma560Links23 => Planar2Link::<f64>::puma_560_links_2_3(),
    });
    let (length, mass) = match (r.length, r.mass, base) {
        (Some(l), Some(m), _) => (l, m),
        (l, m, Some(b)) => (l.unwrap_or(b.length), m.unwrap_or(b.mass)),
        _ => return Err(cx.err("robot", "needs `preset`, or `length` and `mass`")),
    };
    let gravity = r.gravity.unwrap_or(9.81);
    let rods = Planar2Link::uniform_rods(length, mass, gravity);
    let com = r.com.unwrap_or(rods.com);
    let inertia = r.inertia.unwrap_or(rods.inertia);
    Planar2Link::new(length, mass, com, inertia, gravity).map_err(|e| {
        cx.param(
            e,
            &[
                ("length", "robot.length"),
                ("mass", "robot.mass"),
                ("com", "robot.com"),
                ("inertia", "robot.inertia"),
                ("gravity", "robot.gravity"),
            ],
            "robot",
        )
    })
}

/// Builds the planar arm and its world, and hands them to `a`.
pub fn build<A: Assembler>(
    r: &Spec,
    cx: &Ctx,
    inputs: &Inputs,
    a: A,
) -> Result<A::Output, ConfigError> {
    if inputs.task_frame.is_some() {
        return Err(cx.err(
            "controller.task_frame",
            "is for chains (URDF, D-H), not the planar arm: its task frame is the base frame",
        ));
    }
    let trajectory = parts::trajectory(cx, inputs.reference, 2, None, Matrix3::identity())?;
    let arm = arm(cx, r)?;
    let elbow_up = r.elbow == Elbow::Up;
    for (i, p) in trajectory.position.path_points(50).iter().enumerate() {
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
        None => trajectory.sample(0.0).x_d.xy(),
    };
    let q0 = arm.inverse_kinematics(&start, elbow_up).ok_or_else(|| {
        cx.err(
            "robot.start",
            format!("({}, {}) m is out of the arm's reach", start.x, start.y),
        )
    })?;

    let jf = &r.joint_friction;
    let zero = Axes::splat(0.0);
    let per_joint = |path: &str, a: Option<&Axes>| -> Result<[f64; 2], ConfigError> {
        let v = cx.axes_checked(path, a.unwrap_or(&zero), 2, "one per joint", |p, x| {
            cx.non_negative(p, x)
        })?;
        Ok([v[0], v[1]])
    };
    let joint_friction = JointFriction {
        viscous: per_joint("robot.joint_friction.viscous", jf.viscous.as_ref())?,
        coulomb: per_joint("robot.joint_friction.coulomb", jf.coulomb.as_ref())?,
        smoothing: match jf.smoothing {
            Some(s) => cx.positive("robot.joint_friction.smoothing", s)?,
            None => JointFriction::default_smoothing(),
        },
    };

    let axis = inputs.force_axis.index();
    let mut retract = SVector::<f64, 2>::zeros();
    if axis < 2 {
        retract[axis] = -1.0;
    }
    let mut normal = None;
    let mut surface = None;
    let env = match inputs.environment {
        Some(e) => {
            let SurfaceSpec::Line { from, to, inward } = e.surface else {
                return Err(cx.err(
                    "environment.surface.kind",
                    format!(
                        "`{}` is for chains; the planar arm's surface is a line `{{ from, to, inward }}`",
                        e.surface.kind()
                    ),
                ));
            };
            for (key, v) in [("from", from), ("to", to), ("inward", inward)] {
                cx.each(&format!("environment.surface.{key}"), &v, Ctx::finite)?;
            }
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
            let c = parts::contact_parts(cx, e, inputs.duration)?;
            retract = -line.normal;
            normal = Some(Vector3::new(line.normal.x, line.normal.y, 0.0));
            // the 3D view: the segment from..to, 1 cm thick, 20 cm deep in z
            let (a, b) = (Vector2::from(from), Vector2::from(to));
            let mid = (a + b) / 2.0;
            surface = SurfaceBox::behind(
                Vector3::new(mid.x, mid.y, 0.0),
                Vector3::new(line.normal.x, line.normal.y, 0.0),
                Vector3::new(line.tangent.x, line.tangent.y, 0.0),
                (b - a).norm() * 1.2,
                0.2,
                0.01,
            );
            Some(Environment {
                line,
                offset: c.offset,
                contact: ContactSpec {
                    law: c.law,
                    stiffness: c.stiffness,
                    friction: c.friction,
                },
            })
        }
        None => None,
    };
    let sensor = parts::force_sensor::<2>(cx, inputs.sensor, inputs.dt, "f_x, f_y")?;
    let servo = super::servo(
        cx,
        &r.position_interface,
        &parts::joint_inertia(&arm, &q0),
        inputs.dt,
    )?;
    let world = PlanarArmWorld::new(arm, joint_friction, env, sensor, inputs.substeps, q0)
        .with_servo(servo);
    let inf = SVector::repeat(f64::INFINITY);
    let robot = Robot {
        plant: Box::new(Simulated(world)),
        model: Model::new(arm),
        kinematics: Box::new(PlanarKinematics(arm, surface)),
        joint_names: vec!["joint1".into(), "joint2".into()],
        axis_names: "x, y",
        position_dims: 2,
        frame: Matrix3::identity(),
        trajectory,
        q0,
        joint_box: (-inf, inf),
        retract,
        normal,
        reaction_weights: SVector::repeat(1.0),
    };
    a.assemble(robot)
}
