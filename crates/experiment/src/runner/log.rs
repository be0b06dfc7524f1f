//! A run's log: its topics over a [`Sink`], channels added at the first
//! message of each (the message is the sample the schema is derived from).

use std::collections::BTreeMap;

use forcectl_core::record::Record;
use forcectl_log::foxglove as fg;
use forcectl_log::topics::{self, Topic};
use forcectl_log::{LogError, Sink, TopicId};

use crate::plant::SurfaceBox;

/// The topics of a run, in the order of [`Slot`].
const TOPICS: [Topic; 9] = [
    topics::JOINT_STATE,
    topics::EE_POSE,
    topics::WRENCH,
    topics::REFERENCE,
    topics::CONTROLLER,
    topics::CONTACT,
    topics::SAFETY,
    topics::TASK,
    topics::METRICS,
];

/// A topic of the run's log.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Slot {
    /// `/robot/joint_state`.
    JointState,
    /// `/robot/ee_pose`.
    EePose,
    /// `/sensor/wrench`.
    Wrench,
    /// `/reference`.
    Reference,
    /// `/controller/state`.
    Controller,
    /// `/sim/contact`.
    Contact,
    /// `/safety`.
    Safety,
    /// `/task`.
    Task,
    /// `/metrics`.
    Metrics,
}

/// The run's log.
pub struct RunLog {
    sink: Box<dyn Sink>,
    ids: [Option<TopicId>; 9],
    /// `/tf` and `/scene`, once added.
    view: Option<(TopicId, TopicId)>,
}

/// The most links the 3D view draws.
const MAX_LINKS: usize = 8;
/// The contact force arrow's length per newton, m/N.
const ARROW_M_PER_N: f64 = 0.01;

/// What the 3D view shows at one time (base frame, m).
pub struct View<'a> {
    /// Time, s.
    pub t: f64,
    /// The joints' names: each link's frame is named after its joint.
    pub joints: &'a [&'a str],
    /// Each joint's frame: origin and orientation `[x, y, z, w]`.
    pub links: &'a [([f64; 3], [f64; 4])],
    /// The tool point.
    pub tool: [f64; 3],
    /// The tool's orientation, for chains.
    pub tool_orientation: Option<[f64; 4]>,
    /// The surface.
    pub surface: Option<SurfaceBox>,
    /// The normal force the tool applies, N (drawn along the surface's
    /// normal from the tool point).
    pub normal_force: f64,
}

impl RunLog {
    /// A log over `sink`, with the metadata records of the run.
    pub fn new(
        mut sink: Box<dyn Sink>,
        metadata: &[(&str, BTreeMap<String, String>)],
    ) -> Result<Self, LogError> {
        for (name, entries) in metadata {
            sink.metadata(name, entries)?;
        }
        Ok(Self {
            sink,
            ids: [None; 9],
            view: None,
        })
    }

    /// Adds a topic now, with `sample` for its schema (a topic that may
    /// carry no message in a run, like `/safety`, is still announced).
    pub fn announce(&mut self, slot: Slot, sample: &dyn Record<f64>) -> Result<(), LogError> {
        let i = slot as usize;
        if self.ids[i].is_none() {
            self.ids[i] = Some(self.sink.add_topic(&TOPICS[i], sample)?);
        }
        Ok(())
    }

    /// Writes `msg` on `slot` at time `t` (s).
    pub fn write(&mut self, slot: Slot, t: f64, msg: &dyn Record<f64>) -> Result<(), LogError> {
        let i = slot as usize;
        let id = match self.ids[i] {
            Some(id) => id,
            None => {
                let id = self.sink.add_topic(&TOPICS[i], msg)?;
                self.ids[i] = Some(id);
                id
            }
        };
        self.sink.write(id, (t * 1e9).round() as u64, msg)
    }

    /// Writes the 3D view: `/tf` (`foxglove.FrameTransforms`: a frame per
    /// link named after its joint, and `tool`, all children of `base`) and
    /// `/scene` (`foxglove.SceneUpdate`: the arm as a line through the
    /// joints to the tool, the surface as a box, the contact force as an
    /// arrow of 1 cm per newton).
    pub fn write_view(&mut self, v: &View) -> Result<(), LogError> {
        let (tf, scene) = match self.view {
            Some(ids) => ids,
            None => {
                let ids = (
                    self.sink
                        .add_foxglove(topics::TF, fg::Kind::FrameTransforms)?,
                    self.sink
                        .add_foxglove(topics::SCENE, fg::Kind::SceneUpdate)?,
                );
                self.view = Some(ids);
                ids
            }
        };
        let ns = (v.t * 1e9).round() as u64;
        let stamp = fg::Time::from_secs(v.t);
        let n = v.links.len().min(v.joints.len()).min(MAX_LINKS);
        let frame = |child: &'static str, p: [f64; 3], q: [f64; 4]| fg::FrameTransform {
            timestamp: stamp,
            parent_frame_id: "base",
            child_frame_id: child,
            translation: p.into(),
            rotation: q.into(),
        };
        let tool_q = v.tool_orientation.unwrap_or([0.0, 0.0, 0.0, 1.0]);
        let mut transforms = [frame("tool", v.tool, tool_q); MAX_LINKS + 1];
        for (i, t) in transforms.iter_mut().take(n).enumerate() {
            *t = fg::FrameTransform {
                child_frame_id: v.joints[i],
                ..frame("tool", v.links[i].0, v.links[i].1)
            };
        }
        let msg = fg::Message::FrameTransforms(fg::FrameTransforms {
            transforms: &transforms[..=n],
        });
        self.sink.write_foxglove(tf, ns, &msg)?;
        // the arm: base, every joint, the tool
        let mut points = [fg::Vector3::default(); MAX_LINKS + 2];
        for (p, l) in points[1..].iter_mut().zip(&v.links[..n]) {
            *p = l.0.into();
        }
        points[n + 1] = v.tool.into();
        let grey = fg::Color {
            r: 0.55,
            g: 0.57,
            b: 0.6,
            a: 1.0,
        };
        let arm = [fg::LineStrip {
            kind: 0,
            pose: fg::Pose::default(),
            thickness: 0.02,
            scale_invariant: false,
            points: &points[..n + 2],
            color: grey,
            colors: &[],
            indices: &[],
        }];
        let mut entities = [fg::SceneEntity::new(v.t, "base", "arm"); 3];
        entities[0].lines = &arm;
        let mut count = 1;
        let cube;
        let arrow;
        if let Some(s) = &v.surface {
            cube = [fg::Cube {
                pose: fg::Pose {
                    position: s.centre.into(),
                    orientation: s.orientation.into(),
                },
                size: s.size.into(),
                color: fg::Color {
                    r: 0.8,
                    g: 0.6,
                    b: 0.4,
                    a: 0.6,
                },
            }];
            entities[count] = fg::SceneEntity {
                cubes: &cube,
                ..fg::SceneEntity::new(v.t, "base", "surface")
            };
            count += 1;
            // the force on the surface: along its normal, from the tool point
            let f = if v.normal_force.is_finite() {
                v.normal_force.max(0.0)
            } else {
                0.0
            };
            let nrm = nalgebra::Vector3::from(s.normal);
            let q = nalgebra::UnitQuaternion::rotation_between(&nalgebra::Vector3::x(), &nrm)
                .unwrap_or_else(|| {
                    nalgebra::UnitQuaternion::from_axis_angle(
                        &nalgebra::Vector3::z_axis(),
                        std::f64::consts::PI,
                    )
                });
            let length = f * ARROW_M_PER_N;
            arrow = [fg::Arrow {
                pose: fg::Pose {
                    position: v.tool.into(),
                    orientation: [q.i, q.j, q.k, q.w].into(),
                },
                shaft_length: 0.8 * length,
                shaft_diameter: 0.006,
                head_length: 0.2 * length,
                head_diameter: 0.015,
                color: fg::Color {
                    r: 0.85,
                    g: 0.15,
                    b: 0.1,
                    a: 1.0,
                },
            }];
            // no force: an entity without the arrow replaces the last one
            entities[count] = fg::SceneEntity {
                arrows: if f > 0.0 { &arrow } else { &[] },
                ..fg::SceneEntity::new(v.t, "base", "contact_force")
            };
            count += 1;
        }
        let msg = fg::Message::SceneUpdate(fg::SceneUpdate {
            deletions: &[],
            entities: &entities[..count],
        });
        self.sink.write_foxglove(scene, ns, &msg)
    }

    /// Finishes the log.
    pub fn finish(self) -> Result<(), LogError> {
        self.sink.finish()
    }
}
