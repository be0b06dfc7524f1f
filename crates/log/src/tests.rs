//! Writer and reader tests: round trips through forcectl's and the mcap crate's readers,
//! truncation at every chunk boundary, damage, SIGKILL.

use crate::reader::read_from;
use crate::*;
use mcap::records::Metadata;
use mcap::McapError;
use serde::Serialize;
use serde_json::json;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::io::{BufRead, BufReader, Cursor};
use std::path::{Path, PathBuf};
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
    for compression in [Compression::Zstd, Compression::Lz4, Compression::None] {
        round_trip_with_mcap_readers_in(compression);
    }
}

fn round_trip_with_mcap_readers_in(compression: Compression) {
    let options = LogOptions {
        chunk_size: 4096,
        compression,
    };
    let w = LogWriter::with_options(Cursor::new(Vec::new()), options).unwrap();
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

    // The summary section: statistics and indexes, chunks compressed as asked.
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
        match compression {
            Compression::None => {
                assert_eq!(ci.compression, "");
                assert_eq!(ci.compressed_size, ci.uncompressed_size);
            }
            c => {
                assert_eq!(ci.compression, c.name());
                // (the first chunk, schemas and channels only, is too small to shrink much)
                if i > 0 {
                    assert!(
                        ci.compressed_size * 2 < ci.uncompressed_size,
                        "{c}: {} of {} bytes",
                        ci.compressed_size,
                        ci.uncompressed_size
                    );
                }
            }
        }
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
fn a_damaged_chunk_is_left_out_and_named_the_rest_recovered() {
    for compression in [Compression::Zstd, Compression::Lz4, Compression::None] {
        a_damaged_chunk_is_left_out_in(compression);
    }
}

fn a_damaged_chunk_is_left_out_in(compression: Compression) {
    let options = LogOptions {
        chunk_size: 1024,
        compression,
    };
    let w = LogWriter::with_options(Cursor::new(Vec::new()), options).unwrap();
    let (mut bytes, full) = write_sample(w, 100);
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    assert!(summary.chunk_indexes.len() > 3);
    let ci = &summary.chunk_indexes[1];
    // the messages of the chunk about to be damaged
    let lost: Vec<u64> = mcap::read::ChunkReader::new(
        match mcap::parse_record(
            mcap::records::op::CHUNK,
            &bytes[ci.chunk_start_offset as usize + 9
                ..(ci.chunk_start_offset + ci.chunk_length) as usize],
        )
        .unwrap()
        {
            mcap::records::Record::Chunk { header, .. } => header,
            _ => unreachable!(),
        },
        &bytes[(ci.chunk_start_offset + ci.chunk_length) as usize - ci.compressed_size as usize
            ..(ci.chunk_start_offset + ci.chunk_length) as usize],
    )
    .unwrap()
    .filter_map(|r| match r.unwrap() {
        mcap::records::Record::Message { header, .. } => Some(header.log_time),
        _ => None,
    })
    .collect();
    assert!(!lost.is_empty());
    let inside = (ci.chunk_start_offset + ci.chunk_length - 5) as usize;
    bytes[inside] ^= 0x55;
    let got = read_from(&bytes[..], bytes.len() as u64, Path::new("damaged.mcap")).unwrap();
    assert!(!got.truncated);
    assert_eq!(got.damaged.len(), 1, "{:?}", got.damaged);
    // uncompressed, the chunk's CRC finds the flipped bit; compressed, the decompressor
    // may find it first
    assert!(
        got.damaged[0].contains("Chunk CRC failed")
            || (compression != Compression::None && got.damaged[0].contains("do not decompress")),
        "{compression}: {:?}",
        got.damaged
    );
    assert_eq!(got.metadata, full.metadata);
    // every message but those of the damaged chunk, in order
    for (topic, msgs) in &full.messages {
        let kept: Vec<_> = msgs
            .iter()
            .filter(|(t, _)| !lost.contains(t))
            .cloned()
            .collect();
        assert_eq!(&got.messages[topic], &kept, "{topic}");
    }
    let total: usize = full.messages.values().map(Vec::len).sum();
    let read: usize = got.messages.values().map(Vec::len).sum();
    assert_eq!(read + lost.len(), total);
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

// ---- BackgroundSink ----

/// A record with a field of every kind, odd numbers included.
struct Every {
    i: u64,
    names: Vec<&'static str>,
}

impl forcectl_core::record::Record<f64> for Every {
    fn visit(&self, v: &mut dyn forcectl_core::record::Visitor<f64>) {
        let x = self.i as f64;
        v.real("t", "time, s", x * 1e-3);
        v.real(
            "odd",
            "not finite",
            if self.i % 3 == 0 {
                f64::NAN
            } else {
                f64::INFINITY
            },
        );
        v.reals("q", "joints, rad", &[x.sin(), -x / 7.0, 1e-300, f64::NAN]);
        v.reals("none", "no values", &[]);
        v.flag("contact", "in contact", self.i % 2 == 0);
        v.count("k", "period", self.i);
        v.label(
            "mode",
            "mode",
            if self.i % 2 == 0 {
                "free"
            } else {
                "\"qu\u{f6}te\"\n"
            },
            &[],
        );
        v.labels("joints", "names", &self.names);
        v.text("note", "text", (self.i % 4 == 1).then_some("a note"));
    }
}

fn every(i: u64, joints: usize) -> Every {
    const NAMES: [&str; 4] = ["shoulder", "elbow", "wrist", "tool"];
    Every {
        i,
        names: (0..joints).map(|j| NAMES[j % 4]).collect(),
    }
}

const EVERY: topics::Topic = topics::Topic {
    name: "/every",
    schema: "forcectl.Every",
    title: "Every kind of field",
};

/// Writes the same messages through `sink`: records (one with more joint
/// names than the replay keeps on its stack), a Foxglove message and
/// metadata.
fn write_every(mut sink: Box<dyn Sink>) {
    sink.metadata("run", &entries(&[("seed", "000")])).unwrap();
    let id = sink.add_topic(&EVERY, &every(0, 2)).unwrap();
    let tf = sink
        .add_foxglove("/tf", foxglove::Kind::FrameTransforms)
        .unwrap();
    for i in 0..2000 {
        sink.write(id, i * 1_000_000, &every(i, if i == 7 { 40 } else { 2 }))
            .unwrap();
        if i % 20 == 0 {
            let frame = foxglove::FrameTransform {
                timestamp: foxglove::Time::from_secs(i as f64 * 1e-3),
                parent_frame_id: "base",
                child_frame_id: "tool",
                translation: [i as f64, 0.5, -1.0].into(),
                rotation: [0.0, 0.0, 0.0, 1.0].into(),
            };
            let msg = foxglove::Message::FrameTransforms(foxglove::FrameTransforms {
                transforms: &[frame],
            });
            sink.write_foxglove(tf, i * 1_000_000, &msg).unwrap();
        }
    }
    sink.metadata("metrics", &entries(&[("iae", "0.5")]))
        .unwrap();
    sink.finish().unwrap();
}

#[test]
fn background_sink_writes_the_writers_file_byte_for_byte() {
    for compression in [Compression::Zstd, Compression::Lz4, Compression::None] {
        let options = LogOptions {
            chunk_size: 8192,
            compression,
        };
        let direct = TempPath::new("direct");
        let background = TempPath::new("background");
        write_every(Box::new(
            LogWriter::create_with(&direct.0, options).unwrap(),
        ));
        let w = LogWriter::create_with(&background.0, options).unwrap();
        // a short queue: the caller waits for room many times (batches of one message)
        write_every(Box::new(BackgroundSink::spawn(w, 3).unwrap()));
        let batched = TempPath::new("batched");
        // the default queue: batches of MAX_BATCH, the last one partial at `finish`
        let w = LogWriter::create_with(&batched.0, options).unwrap();
        write_every(Box::new(BackgroundSink::spawn(w, DEFAULT_QUEUE).unwrap()));
        let (a, b) = (
            std::fs::read(&direct.0).unwrap(),
            std::fs::read(&background.0).unwrap(),
        );
        assert!(a.len() > 20_000, "{compression}: {} bytes", a.len());
        assert!(a == b, "{compression}: the files differ");
        assert!(
            a == std::fs::read(&batched.0).unwrap(),
            "{compression}: the batched file differs"
        );
        let log = read_log(&background.0).unwrap();
        assert!(!log.truncated);
        assert_eq!(log.messages["/every"].len(), 2000);
        assert_eq!(log.messages["/tf"].len(), 100);
        let m = &log.messages["/every"][7].1;
        assert_eq!(m["joints"].as_array().unwrap().len(), 40);
        assert_eq!(m["odd"], serde_json::Value::Null);
        assert_eq!(log.messages["/every"][2].1["mode"], "free");
        assert_eq!(log.messages["/every"][1].1["mode"], "\"qu\u{f6}te\"\n");
        assert_eq!(log.messages["/every"][1].1["note"], "a note");
        assert_eq!(log.messages["/every"][2].1["note"], serde_json::Value::Null);
    }
}

#[test]
fn background_sink_errors_of_a_call_leave_the_log_going() {
    let path = TempPath::new("bg-calls");
    let mut sink = BackgroundSink::spawn(LogWriter::create(&path.0).unwrap(), 16).unwrap();
    let id = sink.add_topic(&EVERY, &every(0, 2)).unwrap();
    assert_eq!(sink.add_topic(&EVERY, &every(0, 2)).unwrap(), id);
    // another schema for the same topic
    let other = topics::Topic {
        schema: "forcectl.Other",
        ..EVERY
    };
    assert!(matches!(
        sink.add_topic(&other, &every(0, 2)),
        Err(LogError::TopicConflict { .. })
    ));
    assert!(matches!(
        sink.write(TopicId(9), 0, &every(0, 2)),
        Err(LogError::UnknownTopic { id: 9, .. })
    ));
    sink.write(id, 5, &every(5, 2)).unwrap();
    Box::new(sink).finish().unwrap();
    let log = read_log(&path.0).unwrap();
    assert_eq!(log.messages["/every"].len(), 1);
    assert_eq!(log.messages["/every"][0].0, 5);
}

/// A file that takes `room` bytes, then fails every write.
struct Full {
    inner: Cursor<Vec<u8>>,
    room: usize,
}

impl Write for Full {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        if self.inner.get_ref().len() + buf.len() > self.room {
            return Err(io::Error::new(io::ErrorKind::StorageFull, "disk full"));
        }
        self.inner.write(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

impl io::Seek for Full {
    fn seek(&mut self, pos: io::SeekFrom) -> io::Result<u64> {
        self.inner.seek(pos)
    }
}

#[test]
fn background_sink_reports_a_file_error_then_closed() {
    let full = Full {
        inner: Cursor::new(Vec::new()),
        room: 50_000,
    };
    let w = LogWriter::with_options(
        full,
        LogOptions {
            chunk_size: 4096,
            compression: Compression::None,
        },
    )
    .unwrap();
    let mut sink = BackgroundSink::spawn(w, 8).unwrap();
    let id = sink.add_topic(&EVERY, &every(0, 2)).unwrap();
    let mut first = None;
    for i in 0..100_000 {
        if let Err(e) = sink.write(id, i, &every(i, 2)) {
            first = Some((i, e));
            break;
        }
    }
    let (i, e) = first.expect("the full disk was never reported");
    // 50 kB hold a few hundred messages: the error comes within the queue's length after
    assert!((100..2000).contains(&i), "reported at message {i}");
    assert!(
        e.to_string().contains("disk full") && e.to_string().contains("<mcap stream>"),
        "{e}"
    );
    assert!(matches!(
        sink.write(id, i + 1, &every(i + 1, 2)),
        Err(LogError::Closed { .. })
    ));
    assert!(matches!(
        Box::new(sink).finish(),
        Err(LogError::Closed { .. })
    ));
}

#[test]
fn dropped_background_sink_still_finishes_the_file() {
    let path = TempPath::new("bg-dropped");
    let mut sink = BackgroundSink::spawn(LogWriter::create(&path.0).unwrap(), 4).unwrap();
    let id = sink.add_topic(&EVERY, &every(0, 2)).unwrap();
    for i in 0..100 {
        sink.write(id, i, &every(i, 2)).unwrap();
    }
    drop(sink);
    let log = read_log(&path.0).unwrap();
    assert!(!log.truncated);
    assert_eq!(log.messages["/every"].len(), 100);
}

/// The minified Foxglove schemas a log stores are serde_json's encoding of
/// the published ones, byte for byte (so a log's schema records are what
/// `add_topic` would write from the published schema). After updating a
/// published schema, regenerate its `.min.json` with
/// `python3 -c 'import json,sys; v=json.load(open(sys.argv[1])); print(json.dumps(v, separators=(",", ":"), sort_keys=True, ensure_ascii=False), end="")' X.json > X.min.json`.
#[test]
fn the_minified_foxglove_schemas_are_the_published_ones() {
    for (kind, published) in [
        (
            foxglove::Kind::FrameTransforms,
            foxglove::FRAME_TRANSFORMS_SCHEMA,
        ),
        (foxglove::Kind::SceneUpdate, foxglove::SCENE_UPDATE_SCHEMA),
    ] {
        let v: serde_json::Value = serde_json::from_str(published).expect("published JSON");
        let encoded = serde_json::to_string(&v).expect("encodes");
        assert!(
            encoded == kind.schema_json(),
            "{}: the .min.json differs from the published schema",
            kind.schema_name()
        );
        assert_eq!(kind.schema(), v);
    }
    // and a writer stores them as add_topic would
    let mut a = LogWriter::new(Cursor::new(Vec::new()), 4096).expect("writer");
    let mut b = LogWriter::new(Cursor::new(Vec::new()), 4096).expect("writer");
    let kind = foxglove::Kind::SceneUpdate;
    a.add_topic("/scene", kind.schema_name(), &kind.schema())
        .expect("topic");
    Sink::add_foxglove(&mut b, "/scene", kind).expect("topic");
    assert_eq!(
        a.finish().expect("finish").into_inner(),
        b.finish().expect("finish").into_inner()
    );
}
