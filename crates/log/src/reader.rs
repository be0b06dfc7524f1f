//! Reading a log back, complete or cut short.

use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::{self, Read};
use std::path::Path;

use mcap::records::Record;
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader, LinearReaderOptions};
use mcap::McapError;

use crate::{LogError, MESSAGE_ENCODING};

/// Most bytes handed to the sans-io reader at once.
const READ_BLOCK: usize = 1 << 20;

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
    /// Chunks left out because they are damaged (a CRC that does not match,
    /// records that do not parse), each as what is wrong and the time span
    /// of its messages; the messages of the other chunks are all returned.
    pub damaged: Vec<String>,
}

/// Reads the log at `path` from start to end, checking chunk and section CRCs.
///
/// A file that ends early is not an error: every complete chunk and metadata record before the
/// cut is returned, with `truncated` set. A chunk whose CRC or records are damaged is left out
/// and named in `damaged` (the data section's CRC then cannot match either, and is not
/// checked); a file damaged otherwise (a record's length or opcode) is an error.
pub fn read_log(path: &Path) -> Result<ReadLog, LogError> {
    let io_err = |source| LogError::Io {
        path: path.to_owned(),
        source,
    };
    let file = File::open(path).map_err(io_err)?;
    let size = file.metadata().map_err(io_err)?.len();
    read_from(file, size, path)
}

/// Reads a log of `size` bytes from `r` (a file, or bytes in memory); `path` names it in errors.
pub fn read_from(mut r: impl Read, size: u64, path: &Path) -> Result<ReadLog, LogError> {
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
            // Attachments are not read (forcectl writes none). mcap 0.26's parse_record slices
            // an attachment's body before checking its length: a damaged one panics
            // (found by the `mcap` fuzz target, tests/fuzz_regressions/mcap/).
            Ok(LinearReadEvent::Record { opcode, .. })
                if opcode == mcap::records::op::ATTACHMENT => {}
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
            // the section CRCs cover the damaged chunks too: what is left is read
            Err(McapError::BadDataCrc { .. } | McapError::BadSummaryCrc { .. })
                if !acc.log.damaged.is_empty() =>
            {
                break
            }
            Err(e) => return Err(acc.mcap_err(e)),
        }
    }
    Ok(acc.log)
}

/// Whether every record in the data of an uncompressed chunk (opcode, u64
/// length, body) fits in it. mcap 0.26's `ChunkReader` does not bound a
/// record's length before adding the 9 bytes of its opcode and length: a
/// damaged length near `u64::MAX` overflows (a panic with overflow checks,
/// a bad slice without), found by the `mcap` fuzz target
/// (tests/fuzz_regressions/mcap/).
fn records_fit(data: &[u8]) -> bool {
    let mut rest = data;
    while !rest.is_empty() {
        let Some((head, tail)) = rest.split_at_checked(9) else {
            return false;
        };
        let len = head
            .get(1..)
            .and_then(|b| <[u8; 8]>::try_from(b).ok())
            .and_then(|b| usize::try_from(u64::from_le_bytes(b)).ok());
        match len.and_then(|n| tail.get(n..)) {
            Some(after) => rest = after,
            None => return false,
        }
    }
    true
}

/// The largest chunk [`decompress`] unpacks: forcectl writes 256 KiB chunks, other writers
/// a few MiB; a damaged size field must not make the reader allocate gigabytes.
const MAX_CHUNK: u64 = 1 << 30;

/// A chunk's records, unpacked from `compression` ("zstd" or "lz4"): exactly `size` bytes,
/// else what is wrong.
fn decompress(compression: &str, data: &[u8], size: u64) -> Result<Vec<u8>, String> {
    if size > MAX_CHUNK {
        return Err(format!("it claims {size} bytes uncompressed"));
    }
    let decoder: Box<dyn Read + '_> = match compression {
        "zstd" => {
            Box::new(zstd::stream::read::Decoder::with_buffer(data).map_err(|e| e.to_string())?)
        }
        "lz4" => Box::new(lz4::Decoder::new(data).map_err(|e| e.to_string())?),
        other => return Err(format!("unknown compression {other:?}")),
    };
    // grows as the data unpack, never past the size the chunk states (plus one byte, to see
    // a chunk that unpacks to more)
    let mut plain = Vec::new();
    decoder
        .take(size + 1)
        .read_to_end(&mut plain)
        .map_err(|e| e.to_string())?;
    if plain.len() as u64 != size {
        return Err(format!(
            "{} bytes where the chunk states {size}",
            if plain.len() as u64 > size {
                format!("more than {size}")
            } else {
                plain.len().to_string()
            }
        ));
    }
    Ok(plain)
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
                if !matches!(header.compression.as_str(), "" | "zstd" | "lz4") {
                    return Err(self.unsupported(format!(
                        "chunk compressed with {:?}: this reader decompresses zstd and lz4",
                        header.compression
                    )));
                }
                // Decompressed here (zstd, lz4). The chunk CRC is checked after its last record: read them all first, so that
                // a damaged chunk is reported as such rather than as a bad message.
                let span = (header.message_start_time, header.message_end_time);
                let compression = header.compression.clone();
                let span_text = format!(
                    "a chunk with the messages from log time {:.3} s to {:.3} s",
                    span.0 as f64 * 1e-9,
                    span.1 as f64 * 1e-9
                );
                // Decompressed here, so that the records' lengths can be checked before
                // mcap's ChunkReader trusts them; it then reads an uncompressed chunk and
                // checks its CRC.
                let (header, data) = if compression.is_empty() {
                    (header, data)
                } else {
                    match decompress(&compression, &data, header.uncompressed_size) {
                        Ok(plain) => (
                            mcap::records::ChunkHeader {
                                compression: String::new(),
                                compressed_size: plain.len() as u64,
                                ..header
                            },
                            std::borrow::Cow::Owned(plain),
                        ),
                        Err(what) => {
                            self.log.damaged.push(format!(
                                "{span_text}: its {compression} data do not decompress ({what})"
                            ));
                            return Ok(());
                        }
                    }
                };
                if !records_fit(&data) {
                    self.log.damaged.push(format!(
                        "{span_text}: a record's length runs past the chunk's end"
                    ));
                    return Ok(());
                }
                let records = match mcap::read::ChunkReader::new(header, &data)
                    .and_then(|chunk| chunk.collect::<Result<Vec<_>, _>>())
                {
                    Ok(r) => r,
                    Err(e) => {
                        self.log.damaged.push(format!("{span_text}: {e}"));
                        return Ok(());
                    }
                };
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
                    if !self.log.damaged.is_empty() {
                        // its channel was announced in a damaged chunk
                        return Ok(());
                    }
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
