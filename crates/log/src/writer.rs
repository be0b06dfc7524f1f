//! The MCAP writer.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};

use mcap::records::{MessageHeader, Metadata};
use mcap::McapError;

use crate::LogError;

/// Chunk size used by [`LogWriter::create`]: the most message data a SIGKILL can lose.
pub const DEFAULT_CHUNK_SIZE: u64 = 256 * 1024;

/// The zstd level of [`Compression::Zstd`]: on forcectl's JSON chunks both faster and smaller
/// than zstd's default (3).
pub const ZSTD_LEVEL: u32 = 1;

/// Message encoding of every channel.
pub const MESSAGE_ENCODING: &str = "json";
/// Schema encoding of every schema.
pub const SCHEMA_ENCODING: &str = "jsonschema";

/// Bytes a message record takes in a chunk besides its payload: opcode (1), record length (8),
/// channel id (2), sequence (4), log time (8), publish time (8).
const MESSAGE_RECORD_OVERHEAD: u64 = 31;
/// Rough size of a schema or channel record besides its strings and data.
const RECORD_OVERHEAD: u64 = 32;
/// Stands for the file name in errors of a writer made by [`LogWriter::new`].
const STREAM_NAME: &str = "<mcap stream>";

/// How a [`LogWriter`] compresses each chunk.
///
/// Measured on the seed 000 ICFT run (3 s, 1 kHz, JSON messages, with the 3D topics): 3.99 MB
/// uncompressed, 1.21 MB with zstd and 1.83 MB with lz4 (the message indexes, 16 bytes a
/// message, stay uncompressed); see the README's "Looking at a log".
/// Every reader forcectl is checked with reads all three: this crate's reader, Python's
/// `mcap` package, the Go mcap library and Foxglove.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Compression {
    /// Chunks stored as they are.
    None,
    /// Zstandard at level 1 ([`ZSTD_LEVEL`]), one thread: the smallest logs.
    #[default]
    Zstd,
    /// LZ4 (frame format): about 3x larger than zstd and several times faster to compress,
    /// for paced hardware runs where a chunk's compression must not take a period.
    Lz4,
}

impl Compression {
    /// Every choice, by its name.
    pub const NAMES: [&'static str; 3] = ["zstd", "lz4", "none"];

    /// The name MCAP and the CLI use (`none` for no compression).
    pub fn name(self) -> &'static str {
        match self {
            Compression::None => "none",
            Compression::Zstd => "zstd",
            Compression::Lz4 => "lz4",
        }
    }

    fn mcap(self) -> Option<mcap::Compression> {
        match self {
            Compression::None => None,
            Compression::Zstd => Some(mcap::Compression::Zstd),
            Compression::Lz4 => Some(mcap::Compression::Lz4),
        }
    }
}

impl core::fmt::Display for Compression {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}

impl core::str::FromStr for Compression {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "zstd" => Ok(Compression::Zstd),
            "lz4" => Ok(Compression::Lz4),
            "none" => Ok(Compression::None),
            other => Err(format!(
                "unknown log compression {other:?}: expected one of {}",
                Compression::NAMES.join(", ")
            )),
        }
    }
}

/// How a [`LogWriter`] writes: chunk size and compression.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LogOptions {
    /// A chunk is closed, compressed, written and flushed once it holds about this many
    /// (uncompressed) bytes: the most message data a SIGKILL can lose.
    pub chunk_size: u64,
    /// Chunk compression.
    pub compression: Compression,
}

impl Default for LogOptions {
    fn default() -> Self {
        Self {
            chunk_size: DEFAULT_CHUNK_SIZE,
            compression: Compression::default(),
        }
    }
}

/// A topic of a [`LogWriter`], returned by [`LogWriter::add_topic`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct TopicId(pub(crate) u16);

struct Topic {
    name: String,
    schema_name: String,
    schema: Vec<u8>,
    channel_id: u16,
    next_sequence: u32,
}

/// Writes a chunked MCAP log, each chunk compressed as [`LogOptions`] say (zstd by default).
///
/// Dropping a writer without [`finish`](Self::finish) still completes the file (the MCAP
/// library finishes it on drop), but errors are then lost.
pub struct LogWriter<W: Write + Seek> {
    mcap: mcap::Writer<W>,
    path: PathBuf,
    topics: Vec<Topic>,
    /// Reused serialization buffer.
    buf: Vec<u8>,
    chunk_size: u64,
    /// Approximate bytes in the open chunk.
    open_chunk_bytes: u64,
    /// Messages in the open chunk.
    open_chunk_messages: u64,
    /// Messages in chunks that were handed to the OS.
    flushed_messages: u64,
}

impl LogWriter<BufWriter<File>> {
    /// Creates (or truncates) the log file at `path`, with the default [`LogOptions`]
    /// ([`DEFAULT_CHUNK_SIZE`], zstd).
    pub fn create(path: &Path) -> Result<Self, LogError> {
        Self::create_with(path, LogOptions::default())
    }

    /// Creates (or truncates) the log file at `path`, written as `options` say.
    pub fn create_with(path: &Path, options: LogOptions) -> Result<Self, LogError> {
        let file = File::create(path).map_err(|source| LogError::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::with_name(BufWriter::new(file), options, path.to_owned())
    }
}

impl<W: Write + Seek> LogWriter<W> {
    /// Starts a log on `w`, compressed with zstd. A chunk is closed, and handed to `w` and
    /// flushed, once it holds about `chunk_size` bytes (at least one message each).
    pub fn new(w: W, chunk_size: u64) -> Result<Self, LogError> {
        Self::with_options(
            w,
            LogOptions {
                chunk_size,
                ..LogOptions::default()
            },
        )
    }

    /// Starts a log on `w`, written as `options` say.
    pub fn with_options(w: W, options: LogOptions) -> Result<Self, LogError> {
        Self::with_name(w, options, PathBuf::from(STREAM_NAME))
    }

    fn with_name(w: W, log_options: LogOptions, path: PathBuf) -> Result<Self, LogError> {
        let chunk_size = log_options.chunk_size;
        let options = mcap::WriteOptions::new()
            .compression(log_options.compression.mcap())
            // zstd at level 1: on forcectl's JSON chunks of 256 KiB both faster and smaller
            // than its default 3 (the seed 000 ICFT log: 4.6x against 4.1x); lz4 at its default.
            // No compression threads: the writer's thread compresses its own chunks, and a
            // sweep's runs do not spawn threads of their own
            .compression_level(match log_options.compression {
                Compression::Zstd => ZSTD_LEVEL,
                Compression::Lz4 | Compression::None => 0,
            })
            .compression_threads(0)
            .library(format!(
                "{}/{} ({})",
                env!("CARGO_PKG_NAME"),
                env!("CARGO_PKG_VERSION"),
                mcap::LIBRARY_IDENTIFIER
            ))
            // This module closes chunks itself, right after the message that fills one, so that
            // it can flush each chunk as it is done.
            .chunk_size(None)
            // Build each chunk in memory and write it whole: the file then never holds a chunk
            // whose header is still a placeholder, and a kill mid-chunk leaves only complete
            // chunks (plus, at worst, a prefix of the one being written at that instant).
            // `w` may still seek: the summary and chunk offsets use `stream_position`.
            .disable_seeking(true);
        let mcap = mcap::Writer::with_options(w, options).map_err(|source| LogError::Mcap {
            path: path.clone(),
            source,
        })?;
        Ok(Self {
            mcap,
            path,
            topics: Vec::new(),
            buf: Vec::with_capacity(1024),
            chunk_size,
            open_chunk_bytes: 0,
            open_chunk_messages: 0,
            flushed_messages: 0,
        })
    }

    /// An error of the MCAP library; one of the file's I/O as such (the
    /// library's message would hide its cause: "disk full", "permission denied").
    fn mcap_err(&self, source: McapError) -> LogError {
        match source {
            McapError::Io(source) => LogError::Io {
                path: self.path.clone(),
                source,
            },
            source => LogError::Mcap {
                path: self.path.clone(),
                source,
            },
        }
    }

    /// Adds a topic whose messages match `json_schema`. Adding the same topic again with the
    /// same schema returns the same id; with another schema, it is an error.
    pub fn add_topic(
        &mut self,
        topic: &str,
        schema_name: &str,
        json_schema: &serde_json::Value,
    ) -> Result<TopicId, LogError> {
        let schema = serde_json::to_vec(json_schema).map_err(|source| LogError::Encode {
            path: self.path.clone(),
            topic: topic.to_owned(),
            source,
        })?;
        self.add_topic_encoded(topic, schema_name, &schema)
    }

    /// [`add_topic`](Self::add_topic) with the JSON schema already encoded: `schema` is
    /// written as given (the caller's promise that it is a JSON schema), and two schemas are
    /// the same when their bytes are.
    pub fn add_topic_encoded(
        &mut self,
        topic: &str,
        schema_name: &str,
        schema: &[u8],
    ) -> Result<TopicId, LogError> {
        if let Some(i) = self.topics.iter().position(|t| t.name == topic) {
            let t = &self.topics[i];
            if t.schema_name == schema_name && t.schema == schema {
                return Ok(TopicId(i as u16));
            }
            return Err(LogError::TopicConflict {
                path: self.path.clone(),
                topic: topic.to_owned(),
            });
        }
        let index = u16::try_from(self.topics.len())
            .map_err(|_| self.mcap_err(McapError::TooManyChannels))?;
        let schema_id = self
            .mcap
            .add_schema(schema_name, SCHEMA_ENCODING, schema)
            .map_err(|e| self.mcap_err(e))?;
        let channel_id = self
            .mcap
            .add_channel(schema_id, topic, MESSAGE_ENCODING, &BTreeMap::new())
            .map_err(|e| self.mcap_err(e))?;
        self.open_chunk_bytes +=
            2 * RECORD_OVERHEAD + (schema.len() + schema_name.len() + topic.len()) as u64;
        self.topics.push(Topic {
            name: topic.to_owned(),
            schema_name: schema_name.to_owned(),
            schema: schema.to_vec(),
            channel_id,
            next_sequence: 0,
        });
        Ok(TopicId(index))
    }

    /// Logs `msg` as JSON on `topic`, with log time = publish time = `log_time_ns`. Sequence
    /// numbers count 0, 1, 2, ... per topic.
    pub fn write<M: serde::Serialize>(
        &mut self,
        topic: TopicId,
        log_time_ns: u64,
        msg: &M,
    ) -> Result<(), LogError> {
        let mut buf = std::mem::take(&mut self.buf);
        buf.clear();
        let result = match serde_json::to_writer(&mut buf, msg) {
            Ok(()) => self.write_encoded(topic, log_time_ns, &buf),
            Err(source) => Err(LogError::Encode {
                path: self.path.clone(),
                topic: self.topic_name(topic),
                source,
            }),
        };
        self.buf = buf;
        result
    }

    /// Logs `json`, a message already encoded as JSON (by [`write`](Self::write)'s rules), on
    /// `topic`, with log time = publish time = `log_time_ns`.
    pub fn write_encoded(
        &mut self,
        topic: TopicId,
        log_time_ns: u64,
        json: &[u8],
    ) -> Result<(), LogError> {
        let Some(t) = self.topics.get_mut(topic.0 as usize) else {
            return Err(LogError::UnknownTopic {
                path: self.path.clone(),
                id: topic.0,
            });
        };
        let header = MessageHeader {
            channel_id: t.channel_id,
            sequence: t.next_sequence,
            log_time: log_time_ns,
            publish_time: log_time_ns,
        };
        if let Err(e) = self.mcap.write_to_known_channel(&header, json) {
            return Err(self.mcap_err(e));
        }
        t.next_sequence = t.next_sequence.wrapping_add(1);
        self.open_chunk_messages += 1;
        self.open_chunk_bytes += MESSAGE_RECORD_OVERHEAD + json.len() as u64;
        if self.open_chunk_bytes >= self.chunk_size {
            self.flush()?;
        }
        Ok(())
    }

    /// The name of `topic`, for errors (`?` for an id this writer did not hand out).
    pub(crate) fn topic_name(&self, topic: TopicId) -> String {
        self.topics
            .get(topic.0 as usize)
            .map_or_else(|| "?".to_owned(), |t| t.name.clone())
    }

    /// The file (or stream name) this writer writes, for errors.
    pub(crate) fn path(&self) -> &Path {
        &self.path
    }

    /// Writes a metadata record `name` with `entries`. This closes the open chunk, and the
    /// record is flushed to the OS at once.
    pub fn write_metadata(
        &mut self,
        name: &str,
        entries: &BTreeMap<String, String>,
    ) -> Result<(), LogError> {
        let metadata = Metadata {
            name: name.to_owned(),
            metadata: entries.clone(),
        };
        self.mcap
            .write_metadata(&metadata)
            .map_err(|e| self.mcap_err(e))?;
        self.flush()
    }

    /// Closes the open chunk, if any, and flushes everything written so far to the OS (not to
    /// the disk: call `sync_data` on the file for that).
    pub fn flush(&mut self) -> Result<(), LogError> {
        self.mcap.flush().map_err(|e| self.mcap_err(e))?;
        self.flushed_messages += self.open_chunk_messages;
        self.open_chunk_messages = 0;
        self.open_chunk_bytes = 0;
        Ok(())
    }

    /// Messages written so far.
    pub fn messages_written(&self) -> u64 {
        self.flushed_messages + self.open_chunk_messages
    }

    /// Messages in closed chunks, already handed to the OS: those a reader of the file would
    /// find if this process were killed now.
    pub fn messages_flushed(&self) -> u64 {
        self.flushed_messages
    }

    /// Closes the last chunk, writes the summary section and footer, flushes, and returns
    /// the stream.
    pub fn finish(self) -> Result<W, LogError> {
        let LogWriter { mut mcap, path, .. } = self;
        if let Err(source) = mcap.finish() {
            return Err(LogError::Mcap { path, source });
        }
        let mut w = mcap.into_inner();
        w.flush().map_err(|source| LogError::Io { path, source })?;
        Ok(w)
    }
}
