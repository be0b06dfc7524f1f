//! The error of writing or reading a log.

use std::io;
use std::path::PathBuf;

use mcap::McapError;

/// Errors of writing or reading a log. Each names the file concerned.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    /// Opening, reading, writing or flushing the file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The log file.
        path: PathBuf,
        /// The cause.
        source: io::Error,
    },
    /// The MCAP library refused a write, or the file is not valid MCAP.
    #[error("{}: MCAP error: {source}", path.display())]
    Mcap {
        /// The log file.
        path: PathBuf,
        /// The cause.
        source: McapError,
    },
    /// A message could not be serialized to JSON.
    #[error("{}: cannot encode a message on topic {topic:?} as JSON: {source}", path.display())]
    Encode {
        /// The log file.
        path: PathBuf,
        /// Its topic.
        topic: String,
        /// The cause.
        source: serde_json::Error,
    },
    /// A message in the file is not valid JSON.
    #[error(
        "{}: the message on topic {topic:?} at log time {log_time} ns is not valid JSON: {source}",
        path.display()
    )]
    Decode {
        /// The log file.
        path: PathBuf,
        /// Its topic.
        topic: String,
        /// Its log time, in nanoseconds.
        log_time: u64,
        /// The cause.
        source: serde_json::Error,
    },
    /// `add_topic` was called again for a topic with another schema.
    #[error("{}: topic {topic:?} was already added with another schema", path.display())]
    TopicConflict {
        /// The log file.
        path: PathBuf,
        /// The topic.
        topic: String,
    },
    /// A [`TopicId`] that this writer did not hand out.
    #[error("{}: topic id {id} was not returned by add_topic of this writer", path.display())]
    UnknownTopic {
        /// The log file.
        path: PathBuf,
        /// The id.
        id: u16,
    },
    /// The file is valid MCAP but not a log this module can read (another encoding, a
    /// compressed chunk, a message on an undeclared channel).
    #[error("{}: {what}", path.display())]
    Unsupported {
        /// The log file.
        path: PathBuf,
        /// What is wrong.
        what: String,
    },
    /// A [`BackgroundSink`](crate::BackgroundSink) whose thread has stopped (after the
    /// error an earlier call returned) or that was finished.
    #[error("{}: the log is closed (its writer stopped after an earlier error)", path.display())]
    Closed {
        /// The log file.
        path: PathBuf,
    },
}
