//! # forcectl-log
//!
//! MCAP logs: JSON messages described by JSON Schemas, in zstd-compressed chunks (or lz4, or
//! none: [`LogOptions`]).
//!
//! - [`LogWriter`] writes one channel per topic (`"json"` message encoding, `"jsonschema"`
//!   schema encoding). Messages go into chunks of about `chunk_size` (uncompressed) bytes; each chunk is built
//!   and compressed in memory and handed to the OS in one write as soon as it is full, so a writer killed with
//!   SIGKILL leaves a file whose complete chunks are all readable. [`LogWriter::finish`] writes
//!   the summary section (statistics, chunk, message and metadata indexes), so indexed readers
//!   (`mcap info`, Foxglove, the Python `make_reader`) take their fast path.
//! - [`read_log`] reads a log back from start to end. On a file that ends early (a killed
//!   writer, or a copy cut short) it returns the messages and metadata of every record that is
//!   complete and sets [`ReadLog::truncated`].
//! - [`json`]: a message is any [`Record`](forcectl_core::record::Record); it is written as
//!   JSON, and its channel's JSON schema is derived from the same record, so the two cannot
//!   drift.
//! - [`topics`]: the messages of forcectl's topics (`/robot/joint_state`, `/sensor/wrench`, ...).
//! - [`Sink`]: where a run's messages go: an MCAP file, or nowhere (benchmarks, tests).
//! - [`BackgroundSink`]: an MCAP file written on a thread of its own (JSON, compression and the
//!   file's I/O off the run's thread).

mod background;
mod error;
pub mod foxglove;
pub mod json;
mod reader;
mod sink;
mod tape;
pub mod topics;
pub mod view;
mod writer;

pub use background::{BackgroundSink, DEFAULT_QUEUE, MAX_BATCH};
pub use error::LogError;
pub use reader::{read_from, read_log, ReadLog};
pub use sink::{NullSink, Sink};
pub use writer::{
    Compression, LogOptions, LogWriter, TopicId, DEFAULT_CHUNK_SIZE, MESSAGE_ENCODING,
    SCHEMA_ENCODING, ZSTD_LEVEL,
};

#[cfg(test)]
mod tests;
