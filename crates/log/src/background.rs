//! A [`Sink`] whose file work runs on a thread of its own.
//!
//! [`BackgroundSink`] takes a [`LogWriter`] to a thread (`forcectl-log`)
//! and hands it the run's messages through a bounded queue. The run's
//! thread only copies each message's fields into a buffer (a *tape*: the
//! fields as the record visits them, names and values, no formatting); the
//! log's thread turns the tape back into the record's visits, writes the
//! JSON, fills, compresses and writes the chunks. The JSON is the one
//! [`LogWriter`] would write for the record itself, byte for byte: the
//! same serializer visits the same fields. Foxglove's messages (`/tf`,
//! `/scene`, tens of hertz) are encoded as JSON on the run's thread and
//! sent as they are.
//!
//! - Messages cross in batches (up to [`MAX_BATCH`]; an eighth of the
//!   queue when that is less): one hand-over, and at most one wake-up of
//!   the log's thread, per batch instead of per message. A batch leaves
//!   when it is full, and before the caller waits for an answer (a new
//!   topic), at [`Sink::finish`] and on drop.
//! - Nothing is dropped: when the queue is full (the disk or the
//!   compression falls behind), the run's thread waits for room.
//! - A batch's messages are written one after the other into one buffer
//!   of the batch's own; emptied batches come back from the log's thread
//!   and are reused: no allocation, and no exchange between the threads,
//!   per message once the queue has turned over.
//! - Errors: a topic id this sink did not hand out, or a message that
//!   cannot be encoded, is an error of that call, as with [`LogWriter`]. An
//!   error of the file (I/O, MCAP) stops the log's thread; the next call
//!   that hands a batch over (or [`Sink::finish`]) returns it, and every call after that
//!   [`LogError::Closed`]. The log then ends with the last chunk handed to
//!   the OS before the error (the MCAP library completes the file as it
//!   drops). A panic of the log's thread is resumed on the caller's.
//! - A SIGKILL loses, beyond the open chunk, the messages still queued (at
//!   most the queue's length) and the batch being filled.
//! - Dropping the sink without [`Sink::finish`] finishes the log on its
//!   thread and waits for it (errors are then lost).

use std::collections::BTreeMap;
use std::io::{Seek, Write};
use std::path::PathBuf;
use std::sync::mpsc::{self, Receiver, SyncSender, TrySendError};
use std::thread::JoinHandle;

use forcectl_core::record::{Record, Visitor};

use crate::foxglove;
use crate::json::{schema, Json};
use crate::tape::{self, Reader};
use crate::topics::Topic;
use crate::view;
use crate::{LogError, LogWriter, Sink, TopicId};

/// Messages a [`BackgroundSink`] queues by default before the caller waits:
/// at the 8 to 10 messages per period of a run, about half a second of a
/// 1 kHz loop.
pub const DEFAULT_QUEUE: usize = 4096;

/// The most messages a [`BackgroundSink`] hands to the log's thread at once: with the 6 to
/// 10 messages of a period, a hand-over every 6 to 10 periods of a 1 kHz loop. Handing over
/// each message woke the log's thread as often (a system call on the loop's thread each time:
/// about a tenth of the seed 000 ICFT run's loop thread).
pub const MAX_BATCH: usize = 64;

/// What the log's thread is asked to do.
enum Job {
    /// Add a topic (the caller waits for the id).
    Topic {
        name: String,
        schema_name: String,
        schema: TopicSchema,
        reply: SyncSender<Result<TopicId, LogError>>,
    },
    /// A record's fields, as a [`Tape`]: the batch's next `len` bytes.
    Record { id: TopicId, t: u64, len: usize },
    /// A message already encoded as JSON: the batch's next `len` bytes.
    Json { id: TopicId, t: u64, len: usize },
    /// The 3D view's numbers (`view::encode`), the batch's next `len`
    /// bytes: its messages are built and encoded on the log's thread.
    View {
        tf: TopicId,
        scene: TopicId,
        len: usize,
    },
    /// A metadata record.
    Metadata {
        name: String,
        entries: BTreeMap<String, String>,
    },
}

/// Jobs handed over together, and the bytes of their messages one after
/// the other (tapes and JSON, in the jobs' order): one buffer per batch, so
/// a message costs the run's thread no buffer of its own and no exchange
/// with the log's thread; the batch comes back emptied, its room kept.
#[derive(Default)]
struct Batch {
    jobs: Vec<Job>,
    bytes: Vec<u8>,
}

impl Batch {
    fn with_capacity(jobs: usize) -> Self {
        Self {
            jobs: Vec::with_capacity(jobs),
            bytes: Vec::with_capacity(256 * jobs),
        }
    }
}

/// A topic's JSON schema, to be encoded on the log's thread or already encoded.
enum TopicSchema {
    Value(serde_json::Value),
    Encoded(&'static str),
}

/// A [`Sink`] that writes a [`LogWriter`]'s file on a thread of its own
/// (see the [module](self)).
pub struct BackgroundSink {
    jobs: Option<SyncSender<Batch>>,
    /// The batch being filled.
    batch: Batch,
    /// Messages in a full batch.
    batch_len: usize,
    /// Batches the log's thread has emptied.
    spare_batches: Receiver<Batch>,
    thread: Option<JoinHandle<Result<(), LogError>>>,
    path: PathBuf,
    /// The topics handed out, by id.
    topics: Vec<String>,
}

impl BackgroundSink {
    /// Moves `writer` to a new thread, with room for about `queue` messages (at
    /// least one) between the caller and it, handed over in batches of
    /// `queue / 8` messages (at least 1, at most [`MAX_BATCH`]).
    pub fn spawn<W: Write + Seek + Send + 'static>(
        writer: LogWriter<W>,
        queue: usize,
    ) -> Result<Self, LogError> {
        let path = writer.path().to_owned();
        let queue = queue.max(1);
        let batch_len = (queue / 8).clamp(1, MAX_BATCH);
        let batches = queue.div_ceil(batch_len);
        let (jobs, inbox) = mpsc::sync_channel(batches);
        // more room than batches can be out at once: returning one never waits
        let (give_back_batches, spare_batches) = mpsc::sync_channel(batches + 4);
        let thread = std::thread::Builder::new()
            .name("forcectl-log".into())
            .spawn(move || serve(writer, inbox, give_back_batches))
            .map_err(|source| LogError::Io {
                path: path.clone(),
                source,
            })?;
        Ok(Self {
            jobs: Some(jobs),
            batch: Batch::with_capacity(batch_len),
            batch_len,
            spare_batches,
            thread: Some(thread),
            path,
            topics: Vec::new(),
        })
    }

    fn check(&self, id: TopicId) -> Result<(), LogError> {
        if (id.0 as usize) < self.topics.len() {
            Ok(())
        } else {
            Err(LogError::UnknownTopic {
                path: self.path.clone(),
                id: id.0,
            })
        }
    }

    /// [`LogError::Closed`] once the log's thread is gone (checked before a
    /// message's bytes go into the batch, so that they never lack their job).
    fn open(&self) -> Result<(), LogError> {
        if self.jobs.is_none() {
            return Err(self.closed());
        }
        Ok(())
    }

    /// Adds `job` to the batch, and hands the batch over once it is full.
    fn send(&mut self, job: Job) -> Result<(), LogError> {
        self.open()?;
        self.batch.jobs.push(job);
        if self.batch.jobs.len() >= self.batch_len {
            self.hand_over()?;
        }
        Ok(())
    }

    /// Hands the batch (if any) to the log's thread, waiting for room in the queue.
    fn hand_over(&mut self) -> Result<(), LogError> {
        if self.batch.jobs.is_empty() {
            return Ok(());
        }
        let Some(jobs) = &self.jobs else {
            return Err(self.closed());
        };
        let next = match self.spare_batches.try_recv() {
            Ok(b) => b,
            Err(_) => Batch::with_capacity(self.batch_len),
        };
        let full = std::mem::replace(&mut self.batch, next);
        if jobs.send(full).is_err() {
            return Err(self.stopped());
        }
        Ok(())
    }

    fn closed(&self) -> LogError {
        LogError::Closed {
            path: self.path.clone(),
        }
    }

    /// The log's thread has ended before its time: its error (a panic is
    /// resumed here).
    fn stopped(&mut self) -> LogError {
        self.jobs = None;
        match self.thread.take().map(JoinHandle::join) {
            Some(Ok(Err(e))) => e,
            Some(Err(panic)) => std::panic::resume_unwind(panic),
            Some(Ok(Ok(()))) | None => self.closed(),
        }
    }

    fn topic(
        &mut self,
        name: &str,
        schema_name: &str,
        schema: TopicSchema,
    ) -> Result<TopicId, LogError> {
        let (reply, answer) = mpsc::sync_channel(1);
        self.send(Job::Topic {
            name: name.to_owned(),
            schema_name: schema_name.to_owned(),
            schema,
            reply,
        })?;
        // the answer comes once the log's thread has the job
        self.hand_over()?;
        let id = match answer.recv() {
            Ok(r) => r?,
            Err(_) => return Err(self.stopped()),
        };
        let i = id.0 as usize;
        if i == self.topics.len() {
            self.topics.push(name.to_owned());
        }
        Ok(id)
    }
}

impl Sink for BackgroundSink {
    fn add_topic(&mut self, topic: &Topic, sample: &dyn Record<f64>) -> Result<TopicId, LogError> {
        self.topic(
            topic.name,
            topic.schema,
            TopicSchema::Value(schema(topic.schema, topic.title, sample)),
        )
    }

    fn write(
        &mut self,
        id: TopicId,
        log_time_ns: u64,
        msg: &dyn Record<f64>,
    ) -> Result<(), LogError> {
        self.check(id)?;
        self.open()?;
        let start = self.batch.bytes.len();
        msg.visit(&mut Tape(&mut self.batch.bytes));
        let len = self.batch.bytes.len() - start;
        self.send(Job::Record {
            id,
            t: log_time_ns,
            len,
        })
    }

    fn add_foxglove(
        &mut self,
        topic: &'static str,
        kind: foxglove::Kind,
    ) -> Result<TopicId, LogError> {
        self.topic(
            topic,
            kind.schema_name(),
            TopicSchema::Encoded(kind.schema_json()),
        )
    }

    fn write_foxglove(
        &mut self,
        id: TopicId,
        log_time_ns: u64,
        msg: &foxglove::Message<'_>,
    ) -> Result<(), LogError> {
        self.check(id)?;
        self.open()?;
        let start = self.batch.bytes.len();
        if let Err(source) = serde_json::to_writer(&mut self.batch.bytes, msg) {
            self.batch.bytes.truncate(start);
            return Err(LogError::Encode {
                path: self.path.clone(),
                topic: self.topics.get(id.0 as usize).cloned().unwrap_or_default(),
                source,
            });
        }
        let len = self.batch.bytes.len() - start;
        self.send(Job::Json {
            id,
            t: log_time_ns,
            len,
        })
    }

    fn write_view(
        &mut self,
        tf: TopicId,
        scene: TopicId,
        v: &view::View<'_>,
    ) -> Result<(), LogError> {
        self.check(tf)?;
        self.check(scene)?;
        self.open()?;
        let start = self.batch.bytes.len();
        view::encode(v, &mut self.batch.bytes);
        let len = self.batch.bytes.len() - start;
        self.send(Job::View { tf, scene, len })
    }

    fn metadata(&mut self, name: &str, entries: &BTreeMap<String, String>) -> Result<(), LogError> {
        self.send(Job::Metadata {
            name: name.to_owned(),
            entries: entries.clone(),
        })
    }

    fn finish(mut self: Box<Self>) -> Result<(), LogError> {
        self.open()?;
        self.hand_over()?;
        self.jobs = None;
        match self.thread.take().map(JoinHandle::join) {
            Some(Ok(r)) => r,
            Some(Err(panic)) => std::panic::resume_unwind(panic),
            None => Err(self.closed()),
        }
    }
}

impl Drop for BackgroundSink {
    fn drop(&mut self) {
        // what is left of the batch still goes in; an error has no one to go to, and a
        // panic of the log's thread is not resumed here (drop may run during unwinding)
        if let Some(jobs) = &self.jobs {
            if !self.batch.jobs.is_empty() {
                let _ = jobs.send(std::mem::take(&mut self.batch));
            }
        }
        self.jobs = None;
        if let Some(t) = self.thread.take() {
            // the log is finished on its thread; errors and panics have no one to go to
            let _ = t.join();
        }
    }
}

/// The log's thread: every job in order, then the summary and footer.
fn serve<W: Write + Seek>(
    mut w: LogWriter<W>,
    inbox: Receiver<Batch>,
    give_back_batches: SyncSender<Batch>,
) -> Result<(), LogError> {
    let mut scratch = Scratch::default();
    for mut batch in inbox {
        serve_batch(&mut w, &mut batch, &mut scratch)?;
        give_back_spare(&give_back_batches, batch);
    }
    w.finish().map(|_| ())
}

/// Returns an emptied batch to the run's thread for reuse, never waiting: when its channel
/// is full (or the sink is gone) the batch is simply dropped.
fn give_back_spare<T>(to: &SyncSender<T>, spare: T) {
    match to.try_send(spare) {
        Ok(()) | Err(TrySendError::Full(_) | TrySendError::Disconnected(_)) => {}
    }
}

/// The jobs of one batch, in order (the batch is left empty, its room kept).
fn serve_batch<W: Write + Seek>(
    w: &mut LogWriter<W>,
    batch: &mut Batch,
    scratch: &mut Scratch,
) -> Result<(), LogError> {
    let mut bytes = &batch.bytes[..];
    // the next `len` bytes of the batch (the sink wrote them in the jobs' order)
    let mut next = |len: usize| {
        let (this, rest) = bytes.split_at(len.min(bytes.len()));
        bytes = rest;
        this
    };
    for job in batch.jobs.drain(..) {
        match job {
            Job::Topic {
                name,
                schema_name,
                schema,
                reply,
            } => {
                // a conflicting topic is the caller's error; the log goes on
                let added = match schema {
                    TopicSchema::Value(v) => w.add_topic(&name, &schema_name, &v),
                    TopicSchema::Encoded(json) => {
                        w.add_topic_encoded(&name, &schema_name, json.as_bytes())
                    }
                };
                let _ = reply.send(added);
            }
            Job::Record { id, t, len } => {
                w.write(id, t, &Json(&Replay::new(next(len), scratch)))?;
            }
            Job::Json { id, t, len } => {
                w.write_encoded(id, t, next(len))?;
            }
            Job::View { tf, scene, len } => {
                // the tape is this module's own: it always reads back
                view::decode(next(len), |v| {
                    view::messages(v, tf, scene, |id, ns, msg| w.write(id, ns, msg))
                })
                .unwrap_or(Ok(()))?;
            }
            Job::Metadata { name, entries } => w.write_metadata(&name, &entries)?,
        }
    }
    batch.bytes.clear();
    Ok(())
}

// A tape: per field, its kind (one byte), its name (a u16 length and the
// bytes), then its value: f64 (8 bytes, little-endian), a list of f64 (a
// u32 count, then each), a flag (one byte), a count (u64), a word (a u32
// length and the bytes), a list of words (a u32 count, then each word),
// free text (a byte 0 for none, 1 and the word). Descriptions and a
// label's choices are left out: the JSON does not carry them.
const REAL: u8 = 0;
const REALS: u8 = 1;
const FLAG: u8 = 2;
const COUNT: u8 = 3;
const LABEL: u8 = 4;
const LABELS: u8 = 5;
const TEXT: u8 = 6;

/// Records a record's visit on a tape.
struct Tape<'a>(&'a mut Vec<u8>);

impl Tape<'_> {
    fn field(&mut self, kind: u8, name: &str) {
        // names are short identifiers; one longer than 65535 bytes is cut there
        let name = &name.as_bytes()[..name.len().min(u16::MAX as usize)];
        let [l0, l1] = (name.len() as u16).to_le_bytes();
        self.0.extend_from_slice(&[kind, l0, l1]);
        self.0.extend_from_slice(name);
    }
}

impl Visitor<f64> for Tape<'_> {
    fn real(&mut self, name: &str, _: &str, value: f64) {
        self.field(REAL, name);
        tape::put_f64(self.0, value);
    }
    fn reals(&mut self, name: &str, _: &str, values: &[f64]) {
        self.field(REALS, name);
        tape::put_len(self.0, values.len());
        tape::put_f64s(self.0, values);
    }
    fn flag(&mut self, name: &str, _: &str, value: bool) {
        self.field(FLAG, name);
        self.0.push(value as u8);
    }
    fn count(&mut self, name: &str, _: &str, value: u64) {
        self.field(COUNT, name);
        self.0.extend_from_slice(&value.to_le_bytes());
    }
    fn label(&mut self, name: &str, _: &str, value: &str, _: &'static [&'static str]) {
        self.field(LABEL, name);
        tape::put_word(self.0, value);
    }
    fn labels(&mut self, name: &str, _: &str, values: &[&str]) {
        self.field(LABELS, name);
        tape::put_len(self.0, values.len());
        for v in values {
            tape::put_word(self.0, v);
        }
    }
    fn text(&mut self, name: &str, _: &str, value: Option<&str>) {
        self.field(TEXT, name);
        match value {
            None => self.0.push(0),
            Some(w) => {
                self.0.push(1);
                tape::put_word(self.0, w);
            }
        }
    }
}

/// Reused storage for [`Replay`]'s lists.
#[derive(Default)]
struct Scratch {
    reals: Vec<f64>,
    words: Vec<(usize, usize)>,
}

/// A tape played back as the record it was taken from.
struct Replay<'a> {
    tape: &'a [u8],
    scratch: core::cell::RefCell<&'a mut Scratch>,
}

impl<'a> Replay<'a> {
    fn new(tape: &'a [u8], scratch: &'a mut Scratch) -> Self {
        Self {
            tape,
            scratch: core::cell::RefCell::new(scratch),
        }
    }
}

impl Record<f64> for Replay<'_> {
    fn visit(&self, v: &mut dyn Visitor<f64>) {
        let mut scratch = self.scratch.borrow_mut();
        let mut r = Reader::new(self.tape);
        let _ = play(&mut r, &mut scratch, v);
    }
}

fn play(r: &mut Reader<'_>, s: &mut Scratch, v: &mut dyn Visitor<f64>) -> Option<()> {
    while r.at < r.tape.len() {
        let kind = r.u8()?;
        let n = u16::from_le_bytes(r.array()?) as usize;
        let name = r.str(n)?;
        match kind {
            REAL => v.real(name, "", r.f64()?),
            REALS => {
                let n = r.len()?;
                s.reals.clear();
                for _ in 0..n {
                    s.reals.push(r.f64()?);
                }
                v.reals(name, "", &s.reals);
            }
            FLAG => v.flag(name, "", r.u8()? != 0),
            COUNT => v.count(name, "", u64::from_le_bytes(r.array()?)),
            LABEL => v.label(name, "", r.word()?, &[]),
            LABELS => {
                let n = r.len()?;
                s.words.clear();
                for _ in 0..n {
                    let len = r.len()?;
                    s.words.push((r.at, len));
                    r.bytes(len)?;
                }
                let tape = r.tape;
                let words = s.words.iter().map(|&(at, len)| {
                    tape.get(at..at + len)
                        .and_then(|b| core::str::from_utf8(b).ok())
                        .unwrap_or("")
                });
                // a short list of joint names: on the stack when it fits
                let mut small = [""; 32];
                if s.words.len() <= small.len() {
                    for (slot, w) in small.iter_mut().zip(words) {
                        *slot = w;
                    }
                    v.labels(name, "", &small[..s.words.len()]);
                } else {
                    let all: Vec<&str> = words.collect();
                    v.labels(name, "", &all);
                }
            }
            TEXT => match r.u8()? {
                0 => v.text(name, "", None),
                _ => v.text(name, "", Some(r.word()?)),
            },
            _ => return None,
        }
    }
    Some(())
}
