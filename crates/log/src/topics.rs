//! The topics of a forcectl log and the messages on them (see
//! `INTERFACE.md`, "MCAP log"). Each message is a [`Record`]: the writer
//! serialises it and derives its channel's schema from it. Messages borrow
//! what they show, so building one each period allocates nothing.

use forcectl_core::record::{Record, Visitor};

/// A topic: its name, the schema's name, and what its messages are.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Topic {
    /// The topic (`/robot/joint_state`).
    pub name: &'static str,
    /// The schema's name (`forcectl.JointState`).
    pub schema: &'static str,
    /// What a message says, with units: the schema's title.
    pub title: &'static str,
}

/// `/robot/joint_state`: [`JointState`].
pub const JOINT_STATE: Topic = Topic {
    name: "/robot/joint_state",
    schema: "forcectl.JointState",
    title: "Joint positions (rad, or m), velocities (rad/s, or m/s) and commanded torques (N·m, or N; 0 under a position command), as measured",
};
/// `/robot/ee_pose`: [`EePose`].
pub const EE_POSE: Topic = Topic {
    name: "/robot/ee_pose",
    schema: "forcectl.EePose",
    title: "The tool point in the base frame (m, m/s) and, for chains, its orientation as a quaternion [x, y, z, w]",
};
/// `/sensor/wrench`: [`SensorWrench`].
pub const WRENCH: Topic = Topic {
    name: "/sensor/wrench",
    schema: "forcectl.Wrench",
    title: "The force/torque sensor's reading as the controller sees it (N, N·m, sensor frame), and its normal and tangential task components (N)",
};
/// `/reference`: [`ReferenceSample`].
pub const REFERENCE: Topic = Topic {
    name: "/reference",
    schema: "forcectl.Reference",
    title: "Desired normal force (N) and tool position (m) and velocity (m/s), base frame",
};
/// `/controller/state`: [`ControllerState`].
pub const CONTROLLER: Topic = Topic {
    name: "/controller/state",
    schema: "forcectl.ControllerState",
    title: "The control law's internals (each field says what it is and its unit)",
};
/// `/sim/contact`: [`Contact`].
pub const CONTACT: Topic = Topic {
    name: "/sim/contact",
    schema: "forcectl.Contact",
    title: "Simulated ground truth of the contact: forces (N), penetration (m), stiffness (N/m)",
};
/// `/safety`: [`SafetyEvent`].
pub const SAFETY: Topic = Topic {
    name: "/safety",
    schema: "forcectl.SafetyEvent",
    title: "A fault latched by the safety supervisor, and the reaction that took over",
};
/// `/task`: [`TaskPhase`].
pub const TASK: Topic = Topic {
    name: "/task",
    schema: "forcectl.TaskPhase",
    title: "A switch between task phases",
};
/// `/metrics`: one message at the end of a run (the experiment's metrics record).
pub const METRICS: Topic = Topic {
    name: "/metrics",
    schema: "forcectl.Metrics",
    title: "The run's metrics (INTERFACE.md, Metrics)",
};

/// `/tf`: `foxglove.FrameTransforms` (see [`crate::foxglove`]), the
/// robot's link frames and the tool's, for Foxglove's 3D panel.
pub const TF: &str = "/tf";
/// `/scene`: `foxglove.SceneUpdate`, the arm, the surface and the contact
/// force, for Foxglove's 3D panel.
pub const SCENE: &str = "/scene";

/// `/robot/joint_state`.
#[derive(Debug, Clone, Copy)]
pub struct JointState<'a> {
    /// Time, s.
    pub t: f64,
    /// The measurement's own time stamp, s (older than `t` when it is late).
    pub stamp: f64,
    /// The joints' names, base to tip.
    pub names: &'a [&'a str],
    /// `q`, rad (m).
    pub position: &'a [f64],
    /// `q̇`, rad/s (m/s).
    pub velocity: &'a [f64],
    /// Commanded torque, N·m (N); 0 under a position command.
    pub effort: &'a [f64],
}

impl Record<f64> for JointState<'_> {
    fn visit(&self, v: &mut dyn Visitor<f64>) {
        v.real("t", "time, s", self.t);
        v.real(
            "stamp",
            "the measurement's time stamp, s (older than t when the sample is late)",
            self.stamp,
        );
        v.labels("name", "joint names, base to tip", self.names);
        v.reals("position", "joint positions q, rad (m)", self.position);
        v.reals("velocity", "joint velocities q̇, rad/s (m/s)", self.velocity);
        v.reals(
            "effort",
            "commanded joint torques τ, N·m (N); 0 under a position command",
            self.effort,
        );
    }
}

/// `/robot/ee_pose`.
#[derive(Debug, Clone, Copy)]
pub struct EePose<'a> {
    /// Time, s.
    pub t: f64,
    /// Tool point, base frame, m (2 coordinates for planar arms).
    pub position: &'a [f64],
    /// Its velocity, m/s.
    pub velocity: &'a [f64],
    /// Orientation `[x, y, z, w]` (chains), base frame.
    pub orientation: Option<[f64; 4]>,
}

impl Record<f64> for EePose<'_> {
    fn visit(&self, v: &mut dyn Visitor<f64>) {
        v.real("t", "time, s", self.t);
        v.reals("position", "tool point, base frame, m", self.position);
        v.reals("velocity", "tool velocity, base frame, m/s", self.velocity);
        if let Some(q) = &self.orientation {
            v.reals(
                "orientation",
                "tool orientation, base frame, unit quaternion [x, y, z, w]",
                q,
            );
        }
    }
}

/// `/sensor/wrench`.
#[derive(Debug, Clone, Copy)]
pub struct SensorWrench {
    /// Time, s.
    pub t: f64,
    /// Force `[f_x, f_y, f_z]`, N, sensor frame.
    pub force: [f64; 3],
    /// Torque `[m_x, m_y, m_z]`, N·m, sensor frame.
    pub torque: [f64; 3],
    /// The task force along the force axis, N (what force control tracks).
    pub normal: f64,
    /// The task force along the first position axis, N.
    pub tangential: f64,
}

impl Record<f64> for SensorWrench {
    fn visit(&self, v: &mut dyn Visitor<f64>) {
        v.real("t", "time, s", self.t);
        v.reals(
            "force",
            "measured force [f_x, f_y, f_z], sensor frame, N",
            &self.force,
        );
        v.reals(
            "torque",
            "measured torque [m_x, m_y, m_z], sensor frame, N·m",
            &self.torque,
        );
        v.real(
            "normal",
            "measured task force along the force axis (the controller's f_n), N",
            self.normal,
        );
        v.real(
            "tangential",
            "measured task force along the first position axis, N",
            self.tangential,
        );
    }
}

/// `/reference`.
#[derive(Debug, Clone, Copy)]
pub struct ReferenceSample<'a> {
    /// Time, s.
    pub t: f64,
    /// Desired normal force `f_d`, N.
    pub force: f64,
    /// Desired tool position `x_d`, base frame, m.
    pub position: &'a [f64],
    /// Desired tool velocity `ẋ_d`, base frame, m/s.
    pub velocity: &'a [f64],
}

impl Record<f64> for ReferenceSample<'_> {
    fn visit(&self, v: &mut dyn Visitor<f64>) {
        v.real("t", "time, s", self.t);
        v.real("force", "desired normal force f_d, N", self.force);
        v.reals(
            "position",
            "desired tool position x_d, base frame, m",
            self.position,
        );
        v.reals(
            "velocity",
            "desired tool velocity ẋ_d, base frame, m/s",
            self.velocity,
        );
    }
}

/// `/controller/state`: the time and the law's internals.
#[derive(Clone, Copy)]
pub struct ControllerState<'a> {
    /// Time, s.
    pub t: f64,
    /// What the law reports.
    pub internals: &'a dyn Record<f64>,
}

impl Record<f64> for ControllerState<'_> {
    fn visit(&self, v: &mut dyn Visitor<f64>) {
        v.real("t", "time, s", self.t);
        self.internals.visit(v);
    }
}

/// `/sim/contact`.
#[derive(Debug, Clone, Copy)]
pub struct Contact {
    /// Time, s.
    pub t: f64,
    /// True normal force, N.
    pub normal_force: f64,
    /// True friction force, N.
    pub tangential_force: f64,
    /// Penetration, m (negative: distance to the surface).
    pub penetration: f64,
    /// Stiffness in effect, N/m.
    pub stiffness: f64,
}

impl Record<f64> for Contact {
    fn visit(&self, v: &mut dyn Visitor<f64>) {
        v.real("t", "time, s", self.t);
        v.real(
            "normal_force",
            "true normal contact force, N",
            self.normal_force,
        );
        v.real(
            "tangential_force",
            "true friction force, N",
            self.tangential_force,
        );
        v.real(
            "penetration",
            "penetration, m (negative: distance to the surface; null without one)",
            self.penetration,
        );
        v.real(
            "stiffness",
            "contact stiffness in effect, N/m",
            self.stiffness,
        );
    }
}

/// `/safety`.
#[derive(Debug, Clone, Copy)]
pub struct SafetyEvent<'a> {
    /// Time, s.
    pub t: f64,
    /// The limit that tripped.
    pub fault: &'a str,
    /// The fault and its time, as the metrics' `stopped` says it.
    pub reason: &'a str,
    /// The reaction that took over.
    pub reaction: &'a str,
}

impl Record<f64> for SafetyEvent<'_> {
    fn visit(&self, v: &mut dyn Visitor<f64>) {
        v.real("t", "time, s", self.t);
        v.label("fault", "the limit that tripped", self.fault, &[]);
        v.label("reason", "the fault and its time", self.reason, &[]);
        v.label(
            "reaction",
            "the reaction that took over",
            self.reaction,
            &["hold", "retract", "damped_stop", "none"],
        );
    }
}

/// `/task`.
#[derive(Debug, Clone, Copy)]
pub struct TaskPhase<'a> {
    /// Time, s.
    pub t: f64,
    /// The phase entered.
    pub phase: &'a str,
    /// Why.
    pub cause: &'a str,
}

/// The phases of [`TaskPhase`].
pub const PHASES: &[&str] = &["approach", "contact", "lift_off", "reaction"];

impl Record<f64> for TaskPhase<'_> {
    fn visit(&self, v: &mut dyn Visitor<f64>) {
        v.real("t", "time, s", self.t);
        v.label(
            "phase",
            "the phase entered: approach (no contact yet), contact, lift_off (contact lost), reaction (the supervisor drives)",
            self.phase,
            PHASES,
        );
        v.label("cause", "what switched it", self.cause, &[]);
    }
}
