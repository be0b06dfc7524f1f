//! A run's log: its topics over a [`Sink`], channels added at the first
//! message of each (the message is the sample the schema is derived from).

use std::collections::BTreeMap;

use forcectl_core::record::Record;
use forcectl_log::foxglove as fg;
use forcectl_log::topics::{self, Topic};
use forcectl_log::{LogError, Sink, TopicId};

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

/// What the 3D view shows at one time (base frame, m): built into `/tf` and
/// `/scene` by [`forcectl_log::view::messages`].
pub use forcectl_log::view::View;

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
        self.sink.write_view(tf, scene, v)
    }

    /// Finishes the log.
    pub fn finish(self) -> Result<(), LogError> {
        self.sink.finish()
    }
}
