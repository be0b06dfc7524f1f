//! Where a run's messages go.

use std::collections::BTreeMap;
use std::io::{Seek, Write};

use forcectl_core::record::Record;

use crate::foxglove;
use crate::json::{schema, Json};
use crate::topics::Topic;
use crate::view;
use crate::{LogError, LogWriter, TopicId};

/// A destination for typed messages: an MCAP file ([`LogWriter`]), or
/// [`NullSink`]. Object-safe: a run holds a `Box<dyn Sink>`.
pub trait Sink: Send {
    /// Adds `topic`, whose messages look like `sample` (the channel's
    /// schema is derived from it).
    fn add_topic(&mut self, topic: &Topic, sample: &dyn Record<f64>) -> Result<TopicId, LogError>;
    /// Writes one message at `log_time_ns`.
    fn write(
        &mut self,
        id: TopicId,
        log_time_ns: u64,
        msg: &dyn Record<f64>,
    ) -> Result<(), LogError>;
    /// Adds a topic of Foxglove's message type `kind`, with Foxglove's
    /// published schema under its well-known name.
    fn add_foxglove(
        &mut self,
        topic: &'static str,
        kind: foxglove::Kind,
    ) -> Result<TopicId, LogError>;
    /// Writes one Foxglove message at `log_time_ns`.
    fn write_foxglove(
        &mut self,
        id: TopicId,
        log_time_ns: u64,
        msg: &foxglove::Message<'_>,
    ) -> Result<(), LogError>;
    /// Writes the 3D view's `/tf` and `/scene` messages (topics `tf` and
    /// `scene`, added with [`add_foxglove`](Self::add_foxglove)) at the
    /// view's time: see [`view::messages`].
    fn write_view(
        &mut self,
        tf: TopicId,
        scene: TopicId,
        v: &view::View<'_>,
    ) -> Result<(), LogError> {
        view::messages(v, tf, scene, |id, ns, msg| self.write_foxglove(id, ns, msg))
    }
    /// Writes a metadata record.
    fn metadata(&mut self, name: &str, entries: &BTreeMap<String, String>) -> Result<(), LogError>;
    /// Finishes the log (summary, footer, flush).
    fn finish(self: Box<Self>) -> Result<(), LogError>;
}

impl<W: Write + Seek + Send> Sink for LogWriter<W> {
    fn add_topic(&mut self, topic: &Topic, sample: &dyn Record<f64>) -> Result<TopicId, LogError> {
        LogWriter::add_topic(
            self,
            topic.name,
            topic.schema,
            &schema(topic.schema, topic.title, sample),
        )
    }

    fn write(
        &mut self,
        id: TopicId,
        log_time_ns: u64,
        msg: &dyn Record<f64>,
    ) -> Result<(), LogError> {
        LogWriter::write(self, id, log_time_ns, &Json(msg))
    }

    fn add_foxglove(
        &mut self,
        topic: &'static str,
        kind: foxglove::Kind,
    ) -> Result<TopicId, LogError> {
        LogWriter::add_topic_encoded(
            self,
            topic,
            kind.schema_name(),
            kind.schema_json().as_bytes(),
        )
    }

    fn write_foxglove(
        &mut self,
        id: TopicId,
        log_time_ns: u64,
        msg: &foxglove::Message<'_>,
    ) -> Result<(), LogError> {
        LogWriter::write(self, id, log_time_ns, msg)
    }

    fn metadata(&mut self, name: &str, entries: &BTreeMap<String, String>) -> Result<(), LogError> {
        self.write_metadata(name, entries)
    }

    fn finish(self: Box<Self>) -> Result<(), LogError> {
        LogWriter::finish(*self).map(|_| ())
    }
}

/// Encodes every message as the log would (JSON into a reused buffer),
/// counts, and drops it: the whole cost of logging but the file. For
/// benchmarks and for tests that a run allocates nothing per period.
#[derive(Debug, Default)]
pub struct NullSink {
    buf: Vec<u8>,
    topics: Vec<&'static str>,
    /// Messages written.
    pub messages: u64,
    /// Bytes of JSON they took.
    pub bytes: u64,
}

impl NullSink {
    /// A sink whose buffer starts with `capacity` bytes.
    pub fn with_capacity(capacity: usize) -> Self {
        Self {
            buf: Vec::with_capacity(capacity),
            ..Self::default()
        }
    }
}

impl Sink for NullSink {
    fn add_topic(&mut self, topic: &Topic, _: &dyn Record<f64>) -> Result<TopicId, LogError> {
        if let Some(i) = self.topics.iter().position(|t| *t == topic.name) {
            return Ok(TopicId(i as u16));
        }
        self.topics.push(topic.name);
        Ok(TopicId((self.topics.len() - 1) as u16))
    }

    fn add_foxglove(
        &mut self,
        topic: &'static str,
        _: foxglove::Kind,
    ) -> Result<TopicId, LogError> {
        self.add_topic(
            &Topic {
                name: topic,
                schema: "",
                title: "",
            },
            &(),
        )
    }

    fn write_foxglove(
        &mut self,
        id: TopicId,
        _: u64,
        msg: &foxglove::Message<'_>,
    ) -> Result<(), LogError> {
        self.encode(id, msg)
    }

    fn write(&mut self, id: TopicId, _: u64, msg: &dyn Record<f64>) -> Result<(), LogError> {
        self.encode(id, &Json(msg))
    }

    fn metadata(&mut self, _: &str, _: &BTreeMap<String, String>) -> Result<(), LogError> {
        Ok(())
    }

    fn finish(self: Box<Self>) -> Result<(), LogError> {
        Ok(())
    }
}

impl NullSink {
    fn encode(&mut self, id: TopicId, msg: &impl serde::Serialize) -> Result<(), LogError> {
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, msg).map_err(|source| LogError::Encode {
            path: "<null sink>".into(),
            topic: self
                .topics
                .get(id.0 as usize)
                .copied()
                .unwrap_or("?")
                .to_string(),
            source,
        })?;
        self.messages += 1;
        self.bytes += self.buf.len() as u64;
        Ok(())
    }
}
