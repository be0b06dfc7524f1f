//! `model = "urdf"` and `model = "dh"`: serial chains of 6 joints (a 6-D
//! task: position and small-angle orientation in the task frame,
//! [`TaskChain`]) or 7 (one joint held as a seventh task coordinate), from
//! a URDF file or Denavit-Hartenberg rows; workpieces through parry.

use forcectl_config::ConfigError;
use forcectl_core::chain::{Chain, Pose, TaskChain};
use forcectl_sim::chain_world::{ChainWorld, Workpiece};
use forcectl_sim::geometry::{Contour2, Shape};
use forcectl_sim::profile::Profile;
use nalgebra::{Matrix3, Rotation3, SVector, UnitQuaternion, Vector3};
use serde::Deserialize;

use super::{JointFrictionSpec, PositionInterfaceSpec};
use crate::context::Ctx;
use crate::model::Model;
use crate::parts;
use crate::plant::{Kinematics, Simulated, SurfaceBox};
use crate::robot::{Assembler, Inputs, Robot};
use crate::schema::{Axes, EnvironmentSpec, SurfaceSpec};

/// The `[robot]` keys of a URDF robot.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UrdfSpec {
    /// The URDF file, relative to the experiment file.
    pub urdf: String,
    /// The base link.
    pub base: String,
    /// The tip link.
    pub tip: String,
    /// The tool point in the tip frame, m (default: its origin).
    #[serde(default)]
    pub tool: Option<[f64; 3]>,
    /// Joint positions at the start, rad or m (one per joint).
    pub q0: Vec<f64>,
    /// 7-joint chains: the joint (by name) held at its start value as a
    /// seventh task coordinate.
    #[serde(default)]
    pub hold_joint: Option<String>,
    /// Gravitational acceleration along the base's −z, m/s² (default 9.81).
    #[serde(default)]
    pub gravity: Option<f64>,
    /// Joint friction (default: the URDF's `damping` and `friction`).
    #[serde(default)]
    pub joint_friction: JointFrictionSpec,
    /// The joint position loop for position commands.
    #[serde(default)]
    pub position_interface: PositionInterfaceSpec,
}

/// Named D-H robots.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DhPreset {
    /// The 6-DOF Mitsubishi PA10 of [LlamaPA10], Table 7.2 (Craig D-H;
    /// inertial parameters assumed, see `forcectl_sim::dh::pa10_rows`).
    Pa10,
}

/// The `[robot]` keys of a D-H robot.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DhSpec {
    /// D-H rows of 4, 5, 14 or 15 values: `a, α, d, θ`, optionally `σ`
    /// (0 revolute, 1 prismatic), optionally `m, cx, cy, cz, Ixx, Iyy, Izz,
    /// Ixy, Iyz, Ixz` (see `forcectl_sim::dh`); or a `preset`.
    #[serde(default)]
    pub dh: Option<Vec<Vec<f64>>>,
    /// A named robot instead of `dh` rows.
    #[serde(default)]
    pub preset: Option<DhPreset>,
    /// `"standard"` or `"modified"` (Craig; default).
    #[serde(default)]
    pub convention: Option<String>,
    /// The tool point in the tip frame, m (default: its origin).
    #[serde(default)]
    pub tool: Option<[f64; 3]>,
    /// Joint positions at the start, rad or m (one per joint).
    pub q0: Vec<f64>,
    /// 7-joint chains: the joint (`joint1` … `joint7`) held at its start
    /// value as a seventh task coordinate.
    #[serde(default)]
    pub hold_joint: Option<String>,
    /// Gravitational acceleration along the base's −z, m/s² (default 9.81).
    #[serde(default)]
    pub gravity: Option<f64>,
    /// Joint friction (default none).
    #[serde(default)]
    pub joint_friction: JointFrictionSpec,
    /// The joint position loop for position commands.
    #[serde(default)]
    pub position_interface: PositionInterfaceSpec,
}

/// What the two sources share once the chain is loaded.
struct LoadedChain<'a> {
    chain: Chain<f64, 8>,
    names: Vec<String>,
    q0: &'a [f64],
    hold_joint: &'a Option<String>,
    position_interface: &'a PositionInterfaceSpec,
}

fn size_message(n: usize) -> String {
    format!(
        "has {n} joints; experiments run chains of 6 joints (a 6-D task: position and orientation) or 7 (plus a held joint, `robot.hold_joint`)"
    )
}

/// Builds a URDF robot and its world, and hands them to `a`.
pub fn build_urdf<A: Assembler>(
    r: &UrdfSpec,
    cx: &Ctx,
    inputs: &Inputs,
    a: A,
) -> Result<A::Output, ConfigError> {
    let path = cx.base_dir().join(&r.urdf);
    // load with room to spare, so a chain of the wrong size gets a clear message
    let u = forcectl_sim::urdf::load_file::<8>(&path, &r.base, &r.tip).map_err(|e| {
        // a read error or a place in the file names the file already
        let msg = if e.names_file() {
            e.to_string()
        } else {
            format!("{}: {e}", path.display())
        };
        cx.err("robot.urdf", msg)
    })?;
    let chain = finish(cx, u.chain, &r.joint_friction, r.tool, r.gravity)?;
    build_chain(
        cx,
        inputs,
        a,
        LoadedChain {
            chain,
            names: u.joints,
            q0: &r.q0,
            hold_joint: &r.hold_joint,
            position_interface: &r.position_interface,
        },
    )
}

/// Builds a D-H robot and its world, and hands them to `a`.
pub fn build_dh<A: Assembler>(
    r: &DhSpec,
    cx: &Ctx,
    inputs: &Inputs,
    a: A,
) -> Result<A::Output, ConfigError> {
    let convention = match &r.convention {
        Some(c) => c
            .parse::<forcectl_sim::dh::DhConvention>()
            .map_err(|e| cx.err("robot.convention", e))?,
        None => forcectl_sim::dh::DhConvention::Modified,
    };
    let chain = match (&r.dh, r.preset) {
        (Some(rows), None) => {
            // the loader's room (8) is not what runs: say what does
            if rows.len() > 7 {
                return Err(cx.err("robot.dh", size_message(rows.len())));
            }
            forcectl_sim::dh::chain_from_rows::<8, _>(rows, convention)
                .map_err(|e| cx.err("robot.dh", e))?
        }
        (None, Some(DhPreset::Pa10)) => {
            if r.convention.is_some() {
                return Err(cx.err(
                    "robot.convention",
                    "the PA10 preset is Craig's table; give `dh` rows to change it",
                ));
            }
            forcectl_sim::dh::chain_from_rows::<8, _>(&forcectl_sim::dh::pa10_rows(), convention)
                .map_err(|e| cx.err("robot.preset", e))?
        }
        (Some(_), Some(_)) => {
            return Err(cx.err(
                "robot.preset",
                "give either `dh` rows or a `preset`, not both",
            ))
        }
        (None, None) => return Err(cx.err("robot", "needs `dh` rows or `preset = \"pa10\"`")),
    };
    let names = (1..=chain.dof()).map(|i| format!("joint{i}")).collect();
    let chain = finish(cx, chain, &r.joint_friction, r.tool, r.gravity)?;
    build_chain(
        cx,
        inputs,
        a,
        LoadedChain {
            chain,
            names,
            q0: &r.q0,
            hold_joint: &r.hold_joint,
            position_interface: &r.position_interface,
        },
    )
}

/// The chain with the tool, joint losses and gravity of the experiment.
fn finish(
    cx: &Ctx,
    chain: Chain<f64, 8>,
    jf: &JointFrictionSpec,
    tool: Option<[f64; 3]>,
    gravity: Option<f64>,
) -> Result<Chain<f64, 8>, ConfigError> {
    if !(6..=7).contains(&chain.dof()) {
        return Err(cx.err("robot", size_message(chain.dof())));
    }
    let mut joints: Vec<_> = chain.joints().to_vec();
    let n = joints.len();
    let per_joint = |path: &str, a: &Axes| {
        cx.axes_checked(path, a, n, "one per joint", |p, x| cx.non_negative(p, x))
    };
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
    if let Some(t) = tool {
        cx.each("robot.tool", &t, Ctx::finite)?;
        tip = tip.compose(&Pose::translation(t[0], t[1], t[2]));
    }
    let fields = [("gravity", "robot.gravity")];
    let mut out = Chain::<f64, 8>::new(&joints, tip).map_err(|e| cx.param(e, &fields, "robot"))?;
    let g = cx.non_negative("robot.gravity", gravity.unwrap_or(9.81))?;
    out.set_gravity(Vector3::new(0.0, 0.0, -g));
    Ok(out)
}

fn build_chain<A: Assembler>(
    cx: &Ctx,
    inputs: &Inputs,
    a: A,
    c: LoadedChain,
) -> Result<A::Output, ConfigError> {
    match c.chain.dof() {
        6 => build_n::<6, A>(cx, inputs, a, c),
        7 => build_n::<7, A>(cx, inputs, a, c),
        n => Err(cx.err("robot", size_message(n))),
    }
}

/// The task frame of an experiment (identity unless `controller.task_frame`).
fn task_frame(cx: &Ctx, inputs: &Inputs) -> Result<Matrix3<f64>, ConfigError> {
    Ok(match inputs.task_frame {
        Some(f) => {
            cx.each("controller.task_frame", &f, Ctx::finite)?;
            Pose::from_xyz_rpy([0.0; 3], f).rot
        }
        None => Matrix3::identity(),
    })
}

struct ChainKinematics<const N: usize>(Chain<f64, N>, Option<SurfaceBox>);

impl<const N: usize> Kinematics<N> for ChainKinematics<N> {
    fn tool(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
    ) -> (Vector3<f64>, Vector3<f64>, Option<UnitQuaternion<f64>>) {
        let (tool, j) = self.0.tip_jacobian(q);
        let v = j * qd;
        let rot = Rotation3::from_matrix_unchecked(tool.rot);
        (
            tool.pos,
            Vector3::new(v[0], v[1], v[2]),
            Some(UnitQuaternion::from_rotation_matrix(&rot)),
        )
    }

    fn links(&self, q: &SVector<f64, N>) -> Option<[([f64; 3], [f64; 4]); N]> {
        let poses = self.0.body_poses(q);
        Some(core::array::from_fn(|i| {
            let p = &poses[i];
            let r = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(p.rot));
            ([p.pos.x, p.pos.y, p.pos.z], [r.i, r.j, r.k, r.w])
        }))
    }

    fn surface(&self) -> Option<SurfaceBox> {
        self.1
    }
}

/// The workpiece as a box for the 3D view: a plane as a 60 cm square, 1 cm
/// thick, around the point nearest the tool; a box as itself; a contour
/// prism is not drawn.
fn surface_box(shape: &Shape, tool: &Vector3<f64>) -> Option<SurfaceBox> {
    match shape {
        Shape::Plane { point, normal } => {
            let foot = tool - normal * (tool - point).dot(normal);
            let along = if normal.x.abs() < 0.9 {
                Vector3::x()
            } else {
                Vector3::y()
            };
            SurfaceBox::behind(foot, *normal, along, 0.6, 0.6, 0.01)
        }
        Shape::Box { pose, half_extents } => {
            let r =
                UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(pose.rot));
            let n = shape.query(tool).normal;
            Some(SurfaceBox {
                centre: [pose.pos.x, pose.pos.y, pose.pos.z],
                orientation: [r.i, r.j, r.k, r.w],
                size: [
                    2.0 * half_extents.x,
                    2.0 * half_extents.y,
                    2.0 * half_extents.z,
                ],
                normal: [n.x, n.y, n.z],
            })
        }
        Shape::Contour { .. } => None,
    }
}

fn build_n<const N: usize, A: Assembler>(
    cx: &Ctx,
    inputs: &Inputs,
    a: A,
    c: LoadedChain,
) -> Result<A::Output, ConfigError> {
    let names = c.names;
    let mut chain = Chain::<f64, N>::new(c.chain.joints(), *c.chain.tip())
        .map_err(|e| cx.param(e, &[], "robot"))?;
    chain.set_gravity(c.chain.gravity());
    cx.exactly("robot.q0", c.q0, N, "one per joint")?;
    cx.each("robot.q0", c.q0, Ctx::finite)?;
    let q0 = SVector::<f64, N>::from_column_slice(c.q0);
    // an arm without inertia cannot be simulated (nor controlled)
    let m = chain.mass_matrix(&q0);
    if m.cholesky().is_none() || m.iter().any(|x| !x.is_finite()) {
        let diag: Vec<String> = (0..N).map(|i| format!("{:.3e}", m[(i, i)])).collect();
        return Err(cx.err(
            "robot",
            format!(
                "the arm's mass matrix at q0 is not positive definite (diagonal [{}] kg·m²): \
                 links between base and tip without mass or inertia?",
                diag.join(", ")
            ),
        ));
    }
    // a redundant chain holds one joint as its seventh task coordinate
    let held = match (c.hold_joint, N) {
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
    let tool0 = chain.forward_kinematics(&q0);
    let frame = task_frame(cx, inputs)?;
    let trajectory = parts::trajectory(cx, inputs.reference, 3, Some(tool0.pos), frame)?;
    let start: Vec<f64> = held.iter().map(|&j| q0[j]).collect();
    let task = TaskChain::redundant(chain, frame, tool0.rot, &held, &start)
        .map_err(|e| cx.param(e, &[], "robot"))?;

    let axis = inputs.force_axis.index();
    let mut retract = SVector::<f64, N>::zeros();
    if axis < 3 {
        retract[axis] = -1.0;
    }
    let servo = super::servo(
        cx,
        c.position_interface,
        &parts::joint_inertia(&task, &q0),
        inputs.dt,
    )?;
    let mut world = ChainWorld::new(chain, q0)
        .with_substeps(inputs.substeps)
        .with_joint_losses(true)
        .with_sensor(parts::force_sensor::<6>(
            cx,
            inputs.sensor,
            inputs.dt,
            "f_x, f_y, f_z, m_x, m_y, m_z",
        )?)
        .with_servo(servo);
    let mut normal = None;
    let mut surface = None;
    if let Some(e) = inputs.environment {
        let w = workpiece(cx, e, inputs.duration)?;
        // away from the surface at the start: minus its normal, in task coordinates
        let n = frame.transpose() * w.shape.query(&tool0.pos).normal;
        surface = surface_box(&w.shape, &tool0.pos);
        normal = Some(n);
        retract = SVector::<f64, N>::zeros();
        for i in 0..3 {
            retract[i] = -n[i];
        }
        world = world.with_workpiece(w);
    }
    // a chain's rotational axes: the reaction's gains act at a 5 cm lever arm
    let weights = SVector::<f64, N>::from_fn(|i, _| if i < 3 { 1.0 } else { 0.0025 });
    let robot = Robot {
        plant: Box::new(Simulated(world)),
        model: Model::new(task),
        kinematics: Box::new(ChainKinematics(chain, surface)),
        joint_names: names,
        axis_names: if N == 6 {
            "x, y, z, rx, ry, rz"
        } else {
            "x, y, z, rx, ry, rz, held joint"
        },
        position_dims: 3,
        frame,
        trajectory,
        q0,
        joint_box: (lower, upper),
        retract,
        normal,
        reaction_weights: weights,
    };
    a.assemble(robot)
}

/// The workpiece of `[environment]` for a chain.
fn workpiece(cx: &Ctx, e: &EnvironmentSpec, duration: f64) -> Result<Workpiece, ConfigError> {
    let p = "environment.surface";
    let v3 = |key: &str, v: [f64; 3]| -> Result<Vector3<f64>, ConfigError> {
        cx.each(&format!("{p}.{key}"), &v, Ctx::finite)?;
        Ok(Vector3::from(v))
    };
    let shape = match &e.surface {
        SurfaceSpec::Line { .. } => {
            return Err(cx.err(
                p,
                "a line `{ from, to, inward }` is the planar arm's surface; chains take a shape (`kind` = \"plane\", \"inclined_plane\", \"box\" or \"contour\")",
            ))
        }
        SurfaceSpec::Plane { point, normal } => Shape::plane(v3("point", *point)?, v3("normal", *normal)?)
            .map_err(|e| cx.err(&format!("{p}.normal"), e))?,
        SurfaceSpec::InclinedPlane { point, angle } => Shape::inclined_plane(
            v3("point", *point)?,
            cx.finite(&format!("{p}.angle"), *angle)?,
        ),
        SurfaceSpec::Box {
            center,
            half_extents,
            rpy,
        } => {
            let c = v3("center", *center)?;
            let h = v3("half_extents", *half_extents)?;
            v3("rpy", *rpy)?;
            Shape::cuboid(Pose::from_xyz_rpy(c.into(), *rpy), h)
                .map_err(|e| cx.err(&format!("{p}.half_extents"), e))?
        }
        SurfaceSpec::Contour {
            center,
            rpy,
            start,
            path,
        } => {
            let origin = v3("center", *center)?;
            v3("rpy", *rpy)?;
            cx.each(&format!("{p}.start"), start, Ctx::finite)?;
            let mut b = Contour2::start(*start);
            for (i, st) in path.iter().enumerate() {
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
                pose: Pose::from_xyz_rpy(origin.into(), *rpy),
                contour,
            }
        }
    };
    let c = parts::contact_parts(cx, e, duration)?;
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
