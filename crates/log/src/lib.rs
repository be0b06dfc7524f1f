//! MCAP logging: JSON messages described by JSON Schemas, in uncompressed chunks.
//!
//! [`LogWriter`] writes one channel per topic (`"json"` message encoding, `"jsonschema"`
//! schema encoding). Messages go into chunks of about `chunk_size` bytes; each chunk is built
//! in memory and handed to the OS in one write as soon as it is full, so a writer killed with
//! SIGKILL leaves a file whose complete chunks are all readable. [`LogWriter::finish`] writes the
//! summary section (statistics, chunk, message and metadata indexes), so indexed readers
//! (`mcap info`, Foxglove, the Python `make_reader`) take their fast path.
//!
//! [`read_log`] reads a log back from start to end. On a file that ends early (a killed writer,
//! or a copy cut short) it returns the messages and metadata of every record that is complete
//! and sets [`ReadLog::truncated`].

use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::{self, BufWriter, Read, Seek, Write};
use std::path::{Path, PathBuf};

use mcap::records::{MessageHeader, Metadata, Record};
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader, LinearReaderOptions};
use mcap::McapError;

/// Chunk size used by [`LogWriter::create`]: the most message data a SIGKILL can lose.
pub const DEFAULT_CHUNK_SIZE: u64 = 256 * 1024;

/// Message encoding of every channel.
pub const MESSAGE_ENCODING: &str = "json";
/// Schema encoding of every schema.
pub const SCHEMA_ENCODING: &str = "jsonschema";

/// Bytes a message record takes in a chunk besides its payload: opcode (1), record length (8),
/// channel id (2), sequence (4), log time (8), publish time (8).
const MESSAGE_RECORD_OVERHEAD: u64 = 31;
/// Rough size of a schema or channel record besides its strings and data.
const RECORD_OVERHEAD: u64 = 32;
/// Most bytes handed to the sans-io reader at once.
const READ_BLOCK: usize = 1 << 20;
/// Stands for the file name in errors of a writer made by [`LogWriter::new`].
const STREAM_NAME: &str = "<mcap stream>";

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
}

/// A topic of a [`LogWriter`], returned by [`LogWriter::add_topic`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct TopicId(u16);

struct Topic {
    name: String,
    schema_name: String,
    schema: Vec<u8>,
    channel_id: u16,
    next_sequence: u32,
}

/// Writes a chunked, uncompressed MCAP log.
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
    /// Creates (or truncates) the log file at `path`, with [`DEFAULT_CHUNK_SIZE`].
    pub fn create(path: &Path) -> Result<Self, LogError> {
        let file = File::create(path).map_err(|source| LogError::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::with_name(BufWriter::new(file), DEFAULT_CHUNK_SIZE, path.to_owned())
    }
}

impl<W: Write + Seek> LogWriter<W> {
    /// Starts a log on `w`. A chunk is closed, and handed to `w` and flushed, once it holds
    /// about `chunk_size` bytes (at least one message each).
    pub fn new(w: W, chunk_size: u64) -> Result<Self, LogError> {
        Self::with_name(w, chunk_size, PathBuf::from(STREAM_NAME))
    }

    fn with_name(w: W, chunk_size: u64, path: PathBuf) -> Result<Self, LogError> {
        let options = mcap::WriteOptions::new()
            .compression(None)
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

    fn mcap_err(&self, source: McapError) -> LogError {
        LogError::Mcap {
            path: self.path.clone(),
            source,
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
            .add_schema(schema_name, SCHEMA_ENCODING, &schema)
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
            schema,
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
        let Some(t) = self.topics.get_mut(topic.0 as usize) else {
            return Err(LogError::UnknownTopic {
                path: self.path.clone(),
                id: topic.0,
            });
        };
        self.buf.clear();
        if let Err(source) = serde_json::to_writer(&mut self.buf, msg) {
            return Err(LogError::Encode {
                path: self.path.clone(),
                topic: t.name.clone(),
                source,
            });
        }
        let header = MessageHeader {
            channel_id: t.channel_id,
            sequence: t.next_sequence,
            log_time: log_time_ns,
            publish_time: log_time_ns,
        };
        if let Err(e) = self.mcap.write_to_known_channel(&header, &self.buf) {
            return Err(self.mcap_err(e));
        }
        t.next_sequence = t.next_sequence.wrapping_add(1);
        self.open_chunk_messages += 1;
        self.open_chunk_bytes += MESSAGE_RECORD_OVERHEAD + self.buf.len() as u64;
        if self.open_chunk_bytes >= self.chunk_size {
            self.flush()?;
        }
        Ok(())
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

/// A log read back by [`read_log`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ReadLog {
    /// Messages by topic, each as (log time in ns, message), in file order. Every topic whose
    /// channel was read has an entry, even with no message.
    pub messages: BTreeMap<String, Vec<(u64, serde_json::Value)>>,
    /// Metadata records by name (records of the same name are merged, later entries win).
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// The file ends before its end magic: the writer was killed, or the copy was cut. Then
    /// `messages` holds those of the complete chunks.
    pub truncated: bool,
}

/// Reads the log at `path` from start to end, checking chunk and section CRCs.
///
/// A file that ends early is not an error: every complete chunk and metadata record before the
/// cut is returned, with `truncated` set. A file that is damaged otherwise is an error.
pub fn read_log(path: &Path) -> Result<ReadLog, LogError> {
    let io_err = |source| LogError::Io {
        path: path.to_owned(),
        source,
    };
    let file = File::open(path).map_err(io_err)?;
    let size = file.metadata().map_err(io_err)?.len();
    read_from(file, size, path)
}

/// Reads a log of `size` bytes from `r`; `path` names it in errors.
fn read_from(mut r: impl Read, size: u64, path: &Path) -> Result<ReadLog, LogError> {
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            // Whole chunk records: a chunk cut by the end of the file yields nothing.
            .with_emit_chunks(true)
            .with_validate_data_section_crc(true)
            .with_validate_summary_section_crc(true)
            // No record is longer than the file. This also stops a length field that was never
            // filled in (a chunk placeholder of a writer that seeks back) from being trusted.
            .with_record_length_limit(usize::try_from(size).unwrap_or(usize::MAX)),
    );
    let mut acc = Accumulator {
        path,
        log: ReadLog::default(),
        channels: HashMap::new(),
    };
    while let Some(event) = reader.next_event() {
        match event {
            Ok(LinearReadEvent::ReadRequest(n)) => {
                let buf = reader.insert(n.min(READ_BLOCK));
                let read = loop {
                    match r.read(buf) {
                        Ok(read) => break read,
                        Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                        Err(source) => {
                            return Err(LogError::Io {
                                path: path.to_owned(),
                                source,
                            })
                        }
                    }
                };
                reader.notify_read(read);
            }
            Ok(LinearReadEvent::Record { opcode, data }) => {
                let record = mcap::parse_record(opcode, data).map_err(|e| acc.mcap_err(e))?;
                acc.record(record)?;
            }
            Err(McapError::UnexpectedEof) => {
                acc.log.truncated = true;
                break;
            }
            Err(McapError::RecordTooLarge { len, .. }) if len > size => {
                acc.log.truncated = true;
                break;
            }
            Err(e) => return Err(acc.mcap_err(e)),
        }
    }
    Ok(acc.log)
}

struct Accumulator<'p> {
    path: &'p Path,
    log: ReadLog,
    /// Channel id to (topic, message encoding).
    channels: HashMap<u16, (String, String)>,
}

impl Accumulator<'_> {
    fn mcap_err(&self, source: McapError) -> LogError {
        LogError::Mcap {
            path: self.path.to_owned(),
            source,
        }
    }

    fn unsupported(&self, what: String) -> LogError {
        LogError::Unsupported {
            path: self.path.to_owned(),
            what,
        }
    }

    fn record(&mut self, record: Record<'_>) -> Result<(), LogError> {
        match record {
            Record::Chunk { header, data } => {
                if !header.compression.is_empty() {
                    return Err(self.unsupported(format!(
                        "chunk compressed with {:?}: this reader has no decompressor",
                        header.compression
                    )));
                }
                // The chunk CRC is checked after its last record: read them all first, so that
                // a damaged chunk is reported as such rather than as a bad message.
                let records = mcap::read::ChunkReader::new(header, &data)
                    .and_then(|chunk| chunk.collect::<Result<Vec<_>, _>>())
                    .map_err(|e| self.mcap_err(e))?;
                for inner in records {
                    self.record(inner)?;
                }
            }
            Record::Channel(channel) => {
                let value = (channel.topic, channel.message_encoding);
                match self.channels.get(&channel.id) {
                    Some(known) if *known != value => {
                        return Err(self.mcap_err(McapError::ConflictingChannels(value.0)))
                    }
                    Some(_) => {}
                    None => {
                        self.log.messages.entry(value.0.clone()).or_default();
                        self.channels.insert(channel.id, value);
                    }
                }
            }
            Record::Message { header, data } => {
                let Some((topic, encoding)) = self.channels.get(&header.channel_id) else {
                    return Err(self.mcap_err(McapError::UnknownChannel(
                        header.sequence,
                        header.channel_id,
                    )));
                };
                if encoding != MESSAGE_ENCODING {
                    return Err(self.unsupported(format!(
                        "topic {topic:?} has message encoding {encoding:?}, not {MESSAGE_ENCODING:?}"
                    )));
                }
                let value: serde_json::Value =
                    serde_json::from_slice(&data).map_err(|source| LogError::Decode {
                        path: self.path.to_owned(),
                        topic: topic.clone(),
                        log_time: header.log_time,
                        source,
                    })?;
                let topic = topic.clone();
                self.log
                    .messages
                    .entry(topic)
                    .or_default()
                    .push((header.log_time, value));
            }
            Record::Metadata(m) => {
                self.log
                    .metadata
                    .entry(m.name)
                    .or_default()
                    .extend(m.metadata);
            }
            // Schemas (the reader needs none), indexes, statistics, attachments, header,
            // footer and unknown records.
            _ => {}
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Serialize;
    use serde_json::json;
    use std::io::{BufRead, BufReader, Cursor};
    use std::sync::atomic::{AtomicU32, Ordering};

    #[derive(Serialize)]
    struct Wrench {
        force: [f64; 3],
        torque: [f64; 3],
    }

    #[derive(Serialize)]
    struct State {
        q: Vec<f64>,
        mode: &'static str,
    }

    fn wrench_schema() -> serde_json::Value {
        json!({
            "type": "object",
            "properties": {
                "force": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3},
                "torque": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3}
            },
            "required": ["force", "torque"]
        })
    }

    fn state_schema() -> serde_json::Value {
        json!({
            "type": "object",
            "properties": {"q": {"type": "array", "items": {"type": "number"}}, "mode": {"type": "string"}},
            "required": ["q", "mode"]
        })
    }

    /// A fresh path in the temp dir, removed on drop.
    struct TempPath(PathBuf);

    impl TempPath {
        fn new(tag: &str) -> Self {
            static N: AtomicU32 = AtomicU32::new(0);
            let n = N.fetch_add(1, Ordering::Relaxed);
            TempPath(std::env::temp_dir().join(format!(
                "forcectl-log-test-{}-{tag}-{n}.mcap",
                std::process::id()
            )))
        }
    }

    impl Drop for TempPath {
        fn drop(&mut self) {
            let _ = std::fs::remove_file(&self.0);
        }
    }

    fn wrench(i: u64) -> Wrench {
        let x = i as f64;
        Wrench {
            force: [x, -x, 0.5 * x],
            torque: [0.0, x / 8.0, 1.0],
        }
    }

    fn entries(pairs: &[(&str, &str)]) -> BTreeMap<String, String> {
        pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect()
    }

    /// Writes two topics and two metadata records; returns the file bytes and what read_log
    /// must return for them.
    fn write_sample(w: LogWriter<Cursor<Vec<u8>>>, n: u64) -> (Vec<u8>, ReadLog) {
        let mut w = w;
        let mut expected = ReadLog::default();
        let wt = w
            .add_topic("/wrench", "forcectl.Wrench", &wrench_schema())
            .unwrap();
        let st = w
            .add_topic("/state", "forcectl.State", &state_schema())
            .unwrap();
        let run = entries(&[("experiment", "peg_in_hole"), ("seed", "7")]);
        w.write_metadata("run", &run).unwrap();
        expected.metadata.insert("run".into(), run);
        let ws = expected.messages.entry("/wrench".into()).or_default();
        for i in 0..n {
            let t = 1_000_000 * i;
            w.write(wt, t, &wrench(i)).unwrap();
            ws.push((t, serde_json::to_value(wrench(i)).unwrap()));
        }
        let ss = expected.messages.entry("/state".into()).or_default();
        for i in 0..n / 10 {
            let t = 10_000_000 * i + 1;
            let s = State {
                q: vec![i as f64, 0.25],
                mode: "admittance",
            };
            w.write(st, t, &s).unwrap();
            ss.push((t, serde_json::to_value(&s).unwrap()));
        }
        let end = entries(&[("status", "ok")]);
        w.write_metadata("end", &end).unwrap();
        expected.metadata.insert("end".into(), end);
        let bytes = w.finish().unwrap().into_inner();
        (bytes, expected)
    }

    #[test]
    fn round_trip_file() {
        let path = TempPath::new("roundtrip");
        let mut w = LogWriter::create(&path.0).unwrap();
        let wt = w
            .add_topic("/wrench", "forcectl.Wrench", &wrench_schema())
            .unwrap();
        let st = w
            .add_topic("/state", "forcectl.State", &state_schema())
            .unwrap();
        // Adding a topic again with the same schema is idempotent; another schema conflicts.
        assert_eq!(
            w.add_topic("/wrench", "forcectl.Wrench", &wrench_schema())
                .unwrap(),
            wt
        );
        assert!(matches!(
            w.add_topic("/wrench", "forcectl.Other", &wrench_schema()),
            Err(LogError::TopicConflict { .. })
        ));
        for i in 0..1000 {
            w.write(wt, i * 1000, &wrench(i)).unwrap();
        }
        w.write(st, 5, &json!({"q": [1.0], "mode": "stop"}))
            .unwrap();
        w.write_metadata("run", &entries(&[("k", "v")])).unwrap();
        assert_eq!(w.messages_written(), 1001);
        assert_eq!(w.messages_flushed(), 1001);
        let file = w.finish().unwrap();
        drop(file);

        let log = read_log(&path.0).unwrap();
        assert!(!log.truncated);
        assert_eq!(log.messages["/wrench"].len(), 1000);
        assert_eq!(
            log.messages["/wrench"][3],
            (3000, serde_json::to_value(wrench(3)).unwrap())
        );
        assert_eq!(
            log.messages["/state"],
            vec![(5, json!({"q": [1.0], "mode": "stop"}))]
        );
        assert_eq!(log.metadata["run"], entries(&[("k", "v")]));
    }

    #[test]
    fn round_trip_with_mcap_readers() {
        let w = LogWriter::new(Cursor::new(Vec::new()), 4096).unwrap();
        let (bytes, expected) = write_sample(w, 500);
        assert_eq!(
            read_from(&bytes[..], bytes.len() as u64, Path::new("mem")).unwrap(),
            expected
        );

        // mcap's own linear message reader.
        let mut sequences: BTreeMap<String, Vec<u32>> = BTreeMap::new();
        let mut count = 0;
        for m in mcap::MessageStream::new(&bytes).unwrap() {
            let m = m.unwrap();
            count += 1;
            assert_eq!(m.channel.message_encoding, "json");
            let schema = m.channel.schema.as_ref().unwrap();
            assert_eq!(schema.encoding, "jsonschema");
            let schema_json: serde_json::Value = serde_json::from_slice(&schema.data).unwrap();
            match m.channel.topic.as_str() {
                "/wrench" => {
                    assert_eq!(schema.name, "forcectl.Wrench");
                    assert_eq!(schema_json, wrench_schema());
                }
                "/state" => assert_eq!(schema_json, state_schema()),
                t => panic!("unexpected topic {t}"),
            }
            assert_eq!(m.log_time, m.publish_time);
            let value: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
            let seq = sequences.entry(m.channel.topic.clone()).or_default();
            assert_eq!(
                expected.messages[&m.channel.topic][seq.len()],
                (m.log_time, value)
            );
            seq.push(m.sequence);
        }
        assert_eq!(count, 550);
        for seqs in sequences.values() {
            assert!(seqs.iter().enumerate().all(|(i, &s)| s as usize == i));
        }

        // The summary section: statistics and indexes, uncompressed chunks.
        let summary = mcap::Summary::read(&bytes).unwrap().expect("summary");
        let stats = summary.stats.as_ref().unwrap();
        assert_eq!(stats.message_count, 550);
        assert_eq!(stats.channel_count, 2);
        assert_eq!(stats.schema_count, 2);
        assert_eq!(stats.metadata_count, 2);
        assert!(stats.chunk_count > 10, "{} chunks", stats.chunk_count);
        assert_eq!(summary.chunk_indexes.len(), stats.chunk_count as usize);
        let mut from_chunks = 0;
        for (i, ci) in summary.chunk_indexes.iter().enumerate() {
            assert_eq!(ci.compression, "");
            assert_eq!(ci.compressed_size, ci.uncompressed_size);
            // (The first chunk holds only the schema and channel records.)
            assert_eq!(ci.message_index_offsets.is_empty(), i == 0);
            for m in summary.stream_chunk(&bytes, ci).unwrap() {
                m.unwrap();
                from_chunks += 1;
            }
        }
        assert_eq!(from_chunks, 550);
        assert_eq!(summary.metadata_indexes.len(), 2);
        let run = mcap::read::metadata(&bytes, &summary.metadata_indexes[0]).unwrap();
        assert_eq!(run.name, "run");
        assert_eq!(run.metadata, expected.metadata["run"]);
    }

    #[test]
    fn truncated_file_keeps_complete_chunks() {
        let w = LogWriter::new(Cursor::new(Vec::new()), 1024).unwrap();
        let (bytes, full) = write_sample(w, 400);
        let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
        assert!(summary.chunk_indexes.len() > 20);

        // Cut at every chunk boundary and one byte either side of it, inside the summary,
        // at each end of the file, and every 211 bytes.
        let mut cuts: Vec<usize> = (0..bytes.len()).step_by(211).collect();
        for ci in &summary.chunk_indexes {
            let end = (ci.chunk_start_offset + ci.chunk_length) as usize;
            cuts.extend([ci.chunk_start_offset as usize, end - 1, end, end + 1]);
        }
        for mi in &summary.metadata_indexes {
            let end = (mi.offset + mi.length) as usize;
            cuts.extend([end - 1, end]);
        }
        cuts.extend([0, 1, 8, bytes.len() - 1, bytes.len()]);
        cuts.sort_unstable();
        cuts.dedup();

        // Each chunk's end offset and messages, and each metadata record's end and content.
        type Messages = Vec<(String, u64, serde_json::Value)>;
        let chunks: Vec<(u64, Messages)> = summary
            .chunk_indexes
            .iter()
            .map(|ci| {
                let messages = summary
                    .stream_chunk(&bytes, ci)
                    .unwrap()
                    .map(|m| {
                        let m = m.unwrap();
                        let value = serde_json::from_slice(&m.data).unwrap();
                        (m.channel.topic.clone(), m.log_time, value)
                    })
                    .collect();
                (ci.chunk_start_offset + ci.chunk_length, messages)
            })
            .collect();
        let metadata: Vec<(u64, Metadata)> = summary
            .metadata_indexes
            .iter()
            .map(|mi| {
                (
                    mi.offset + mi.length,
                    mcap::read::metadata(&bytes, mi).unwrap(),
                )
            })
            .collect();

        for &cut in &cuts {
            let got = read_from(&bytes[..cut], cut as u64, Path::new("cut"))
                .unwrap_or_else(|e| panic!("cut at {cut}: {e}"));
            let mut expected = ReadLog {
                truncated: cut < bytes.len(),
                ..ReadLog::default()
            };
            for (_, messages) in chunks.iter().filter(|c| c.0 <= cut as u64) {
                // Both channels are in the first chunk.
                for topic in full.messages.keys() {
                    expected.messages.entry(topic.clone()).or_default();
                }
                for (topic, t, v) in messages {
                    expected
                        .messages
                        .get_mut(topic)
                        .unwrap()
                        .push((*t, v.clone()));
                }
            }
            for (_, m) in metadata.iter().filter(|m| m.0 <= cut as u64) {
                expected.metadata.insert(m.name.clone(), m.metadata.clone());
            }
            assert_eq!(got, expected, "cut at {cut} of {}", bytes.len());
        }
        assert_eq!(
            read_from(&bytes[..], bytes.len() as u64, Path::new("whole")).unwrap(),
            full
        );
    }

    #[test]
    fn placeholder_chunk_length_counts_as_truncation() {
        // What a killed writer that seeks back to patch chunk headers leaves: a chunk record
        // whose length is still !0.
        let w = LogWriter::new(Cursor::new(Vec::new()), 1024).unwrap();
        let (bytes, _) = write_sample(w, 100);
        let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
        let ci = &summary.chunk_indexes[2];
        let start = ci.chunk_start_offset as usize;
        let mut cut = bytes[..start + 200].to_vec();
        cut[start + 1..start + 9].copy_from_slice(&u64::MAX.to_le_bytes());
        let got = read_from(&cut[..], cut.len() as u64, Path::new("placeholder")).unwrap();
        assert!(got.truncated);
        let n: usize = got.messages.values().map(Vec::len).sum();
        let expected: usize = summary.chunk_indexes[..2]
            .iter()
            .map(|ci| summary.stream_chunk(&bytes, ci).unwrap().count())
            .sum();
        assert_eq!(n, expected);
    }

    #[test]
    fn damaged_chunk_is_an_error_not_truncation() {
        let w = LogWriter::new(Cursor::new(Vec::new()), 1024).unwrap();
        let (mut bytes, _) = write_sample(w, 100);
        let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
        let ci = &summary.chunk_indexes[1];
        let inside = (ci.chunk_start_offset + ci.chunk_length - 5) as usize;
        bytes[inside] ^= 0x55;
        let err = read_from(&bytes[..], bytes.len() as u64, Path::new("damaged.mcap")).unwrap_err();
        assert!(
            matches!(
                err,
                LogError::Mcap {
                    source: McapError::BadChunkCrc { .. },
                    ..
                }
            ),
            "{err}"
        );
        assert!(err.to_string().starts_with("damaged.mcap: "), "{err}");
    }

    #[test]
    fn errors_name_the_file() {
        let missing = Path::new("/nonexistent/dir/log.mcap");
        let err = read_log(missing).unwrap_err();
        assert!(matches!(err, LogError::Io { .. }));
        assert!(
            err.to_string().contains("/nonexistent/dir/log.mcap"),
            "{err}"
        );
        assert!(LogWriter::create(missing).is_err());

        let path = TempPath::new("garbage");
        std::fs::write(&path.0, b"not an mcap file at all").unwrap();
        let err = read_log(&path.0).unwrap_err();
        assert!(
            matches!(
                err,
                LogError::Mcap {
                    source: McapError::BadMagic,
                    ..
                }
            ),
            "{err}"
        );
        assert!(
            err.to_string().contains(&*path.0.to_string_lossy()),
            "{err}"
        );

        let mut w = LogWriter::new(Cursor::new(Vec::new()), 1024).unwrap();
        let err = w.write(TopicId(3), 0, &1).unwrap_err();
        assert!(matches!(err, LogError::UnknownTopic { id: 3, .. }), "{err}");
        let t = w.add_topic("/x", "X", &json!({})).unwrap();
        let mut bad = BTreeMap::new();
        bad.insert(vec![1u8], 2u8); // a map with non-string keys is not JSON
        assert!(matches!(w.write(t, 0, &bad), Err(LogError::Encode { .. })));
        // The failed message took no sequence number and the writer still works.
        w.write(t, 1, &json!({"ok": true})).unwrap();
        let bytes = w.finish().unwrap().into_inner();
        let m: Vec<_> = mcap::MessageStream::new(&bytes)
            .unwrap()
            .map(Result::unwrap)
            .collect();
        assert_eq!(m.len(), 1);
        assert_eq!(m[0].sequence, 0);
    }

    #[test]
    fn dropped_writer_still_finishes_the_file() {
        let path = TempPath::new("dropped");
        let mut w = LogWriter::create(&path.0).unwrap();
        let t = w.add_topic("/w", "W", &wrench_schema()).unwrap();
        for i in 0..10 {
            w.write(t, i, &wrench(i)).unwrap();
        }
        drop(w);
        let log = read_log(&path.0).unwrap();
        assert!(!log.truncated);
        assert_eq!(log.messages["/w"].len(), 10);
    }

    const CHILD_ENV: &str = "FORCECTL_LOG_SIGKILL_CHILD";

    /// The child of `sigkill_leaves_complete_chunks`; does nothing in a normal test run.
    #[test]
    fn sigkill_child() {
        let Some(path) = std::env::var_os(CHILD_ENV) else {
            return;
        };
        let mut w = LogWriter::new(
            BufWriter::new(File::create(PathBuf::from(path)).unwrap()),
            2048,
        )
        .unwrap();
        let t = w
            .add_topic("/wrench", "forcectl.Wrench", &wrench_schema())
            .unwrap();
        for i in 0..1234 {
            w.write(t, i, &wrench(i)).unwrap();
        }
        assert!(w.messages_flushed() < w.messages_written());
        println!("READY {} {}", w.messages_flushed(), w.messages_written());
        io::stdout().flush().unwrap();
        loop {
            std::thread::sleep(std::time::Duration::from_secs(1));
        }
    }

    #[test]
    fn sigkill_leaves_complete_chunks() {
        if std::env::var_os(CHILD_ENV).is_some() {
            return;
        }
        let path = TempPath::new("sigkill");
        let name = module_path!().split_once("::").map_or("", |p| p.1);
        let mut child = std::process::Command::new(std::env::current_exe().unwrap())
            .args(["--exact", &format!("{name}::sigkill_child"), "--nocapture"])
            .env(CHILD_ENV, &path.0)
            .stdout(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let mut flushed = None;
        for line in BufReader::new(child.stdout.take().unwrap()).lines() {
            let line = line.unwrap();
            if let Some(rest) = line.strip_prefix("READY ") {
                let (f, _written) = rest.split_once(' ').unwrap();
                flushed = Some(f.parse::<usize>().unwrap());
                break;
            }
        }
        child.kill().unwrap(); // SIGKILL on Unix
        child.wait().unwrap();
        let flushed = flushed.expect("the child did not get ready");
        let log = read_log(&path.0).unwrap();
        assert!(log.truncated);
        assert_eq!(log.messages["/wrench"].len(), flushed);
        for (i, (t, v)) in log.messages["/wrench"].iter().enumerate() {
            assert_eq!(*t, i as u64);
            assert_eq!(*v, serde_json::to_value(wrench(i as u64)).unwrap());
        }
    }
}
