//! Robotiq FT 300 over a serial line (or a pty).

#[allow(unused_imports)]
use std::prelude::rust_2021::*;
#[allow(unused_imports)]
use std::{format, vec};

use std::time::{Duration, Instant};

use super::{left, FtReading};
use crate::error::{Error, ErrorKind, Result};
use crate::io::{kind_of, Transport};
use crate::proto::ft300::{self, Sample, StreamDecoder};
use crate::proto::modbus::{ReplyDecoder, Request};

/// How long the line must stay quiet after the jam signal for the stream
/// to count as stopped.
const QUIET: Duration = Duration::from_millis(60);

/// An FT 300 in stream mode.
#[derive(Debug)]
pub struct Ft300<T: Transport> {
    transport: T,
    stream: StreamDecoder<256>,
    streaming: bool,
    firmware: [u8; 6],
}

impl<T: Transport> Ft300<T> {
    /// Take the sensor over ([`Ft300::connect`]) and start the stream.
    /// `timeout` bounds each step.
    pub fn open(transport: T, timeout: Duration) -> Result<Self> {
        let mut s = Self::connect(transport, timeout)?;
        s.start_stream(timeout)?;
        Ok(s)
    }

    /// Take the sensor over on Modbus: stop a stream left running, check
    /// that it answers (firmware registers, which start with `F`).
    pub fn connect(transport: T, timeout: Duration) -> Result<Self> {
        let mut s = Self {
            transport,
            stream: StreamDecoder::new(),
            streaming: false,
            firmware: [0; 6],
        };
        s.stop_stream(timeout)?;
        let fw = s.read_registers(ft300::REG_FIRMWARE, 3, timeout)?;
        for (i, w) in fw.iter().enumerate() {
            s.firmware[2 * i..2 * i + 2].copy_from_slice(&w.to_be_bytes());
        }
        if s.firmware[0] != b'F' {
            return Err(Error::new(
                ErrorKind::UnexpectedReply,
                "ft300: firmware register does not start with F",
            ));
        }
        Ok(s)
    }

    /// The firmware version's characters (registers 500..502).
    pub fn firmware(&self) -> &[u8] {
        let end = self.firmware.iter().position(|&b| b == 0).unwrap_or(6);
        &self.firmware[..end]
    }

    fn send(&mut self, bytes: &[u8], context: &'static str) -> Result<()> {
        self.transport
            .send(bytes)
            .map_err(|e| Error::new(kind_of(&e), context))
    }

    /// Send the jam signal until the line stays quiet (a sensor that was
    /// not streaming is quiet at once).
    pub fn stop_stream(&mut self, timeout: Duration) -> Result<()> {
        let deadline = Instant::now() + timeout;
        let mut jam = [0u8; ft300::JAM_LEN];
        ft300::encode_stop_stream(&mut jam)?;
        let mut buf = [0u8; 256];
        loop {
            self.send(&jam, "ft300: send stop")?;
            let quiet_from = Instant::now();
            let mut quiet = true;
            while quiet_from.elapsed() < QUIET {
                match self
                    .transport
                    .recv(&mut buf, QUIET.saturating_sub(quiet_from.elapsed()))
                {
                    Ok(_) => {
                        quiet = false;
                    }
                    Err(e) if kind_of(&e) == ErrorKind::Timeout => break,
                    Err(e) => return Err(Error::new(kind_of(&e), "ft300: stop stream")),
                }
            }
            if quiet {
                self.streaming = false;
                self.stream = StreamDecoder::new();
                return Ok(());
            }
            if Instant::now() >= deadline {
                return Err(Error::new(
                    ErrorKind::Timeout,
                    "ft300: the stream does not stop",
                ));
            }
        }
    }

    /// Read `count` registers from `start` (Modbus function 3; the stream
    /// must be stopped).
    pub fn read_registers(
        &mut self,
        start: u16,
        count: u16,
        timeout: Duration,
    ) -> Result<Vec<u16>> {
        let req = Request::read_holding(ft300::SLAVE, start, count);
        let r = self.transact(&req, timeout)?;
        Ok(r.registers().unwrap_or(&[]).to_vec())
    }

    fn transact(
        &mut self,
        req: &Request,
        timeout: Duration,
    ) -> Result<crate::proto::modbus::Reply> {
        let deadline = Instant::now() + timeout;
        let mut b = [0u8; 256];
        let n = req.encode(&mut b)?;
        self.send(&b[..n], "ft300: send request")?;
        let mut dec = ReplyDecoder::<512>::new();
        dec.expect(req);
        let mut last_error = None;
        loop {
            let n = match self.transport.recv(&mut b, left(deadline)) {
                Ok(n) => n,
                Err(e) if kind_of(&e) == ErrorKind::Timeout => {
                    // a frame that failed its CRC says more than "no reply"
                    return Err(last_error
                        .unwrap_or(Error::new(ErrorKind::Timeout, "ft300: no Modbus reply")));
                }
                Err(e) => return Err(Error::new(kind_of(&e), "ft300: Modbus reply")),
            };
            dec.feed(&b[..n]);
            while let Some(r) = dec.next_reply() {
                match r {
                    Ok(reply) => return Ok(reply),
                    Err(e) if e.kind() == ErrorKind::Checksum => last_error = Some(e),
                    Err(e) => return Err(e),
                }
            }
        }
    }

    /// Write 0x0200 to register 410: the sensor streams.
    pub fn start_stream(&mut self, timeout: Duration) -> Result<()> {
        let req = ft300::start_stream_request();
        let mut b = [0u8; 16];
        let n = req.encode(&mut b)?;
        self.send(&b[..n], "ft300: start stream")?;
        self.streaming = true;
        // the echo, then frames: wait for the first good frame
        self.read(timeout).map(|_| ())
    }

    /// The newest stream sample, waiting at most `timeout` for one. Frames
    /// that fail their CRC are skipped; if nothing good comes, the error
    /// says whether the line was silent (`Timeout`) or corrupt (`Checksum`).
    pub fn read(&mut self, timeout: Duration) -> Result<FtReading> {
        let deadline = Instant::now() + timeout;
        let mut bad = None;
        let mut newest = None;
        let mut b = [0u8; 256];
        self.drain(&mut newest, &mut bad);
        loop {
            if let Some(s) = newest {
                return Ok(reading(&s));
            }
            match self.transport.recv(&mut b, left(deadline)) {
                Ok(n) => {
                    let mut at = 0;
                    while at < n {
                        at += self.stream.feed(&b[at..n]);
                        self.drain(&mut newest, &mut bad);
                    }
                }
                Err(e) if kind_of(&e) == ErrorKind::Timeout => {
                    return Err(
                        bad.unwrap_or(Error::new(ErrorKind::Timeout, "ft300: no stream frame"))
                    );
                }
                Err(e) => return Err(Error::new(kind_of(&e), "ft300: stream")),
            }
        }
    }

    fn drain(&mut self, newest: &mut Option<Sample>, bad: &mut Option<Error>) {
        while let Some(r) = self.stream.next_sample() {
            match r {
                Ok(s) => *newest = Some(s),
                Err(e) => *bad = Some(e),
            }
        }
    }

    /// Frames decoded and frames that failed their CRC.
    pub fn counts(&self) -> (u64, u64) {
        (self.stream.frames(), self.stream.bad_crc())
    }
}

fn reading(s: &Sample) -> FtReading {
    FtReading {
        wrench: s.to_si(),
        sample: None,
    }
}

impl<T: Transport> Drop for Ft300<T> {
    fn drop(&mut self) {
        if self.streaming {
            let mut jam = [0u8; ft300::JAM_LEN];
            if ft300::encode_stop_stream(&mut jam).is_ok() {
                let _ = self.transport.send(&jam);
            }
        }
    }
}
