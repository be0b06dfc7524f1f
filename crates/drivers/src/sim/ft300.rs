//! A virtual Robotiq FT 300 on a pty: Modbus RTU registers, stream mode,
//! and the jam signal that stops the stream.

#[allow(unused_imports)]
use std::prelude::rust_2021::*;

use std::io::{self, Read, Write};
use std::sync::Arc;
use std::time::Duration;

use serialport::SerialPort;

use super::{Fault, Handle, Mount, Shared, Ticker, WrenchCell};
use crate::io::serial::{self, TTYPort};
use crate::proto::ft300::{self, Sample};
use crate::proto::modbus::{self, Request, RequestDecoder};

/// 0xFF bytes in a row that stop the stream (the driver sends 50).
pub const JAM_STOPS_AFTER: usize = 8;

/// How the virtual sensor is set up.
#[derive(Debug, Clone, Copy)]
pub struct Config {
    /// Stream frames per second (the real sensor: about 100).
    pub rate: f64,
    /// Start streaming at once, as a sensor left streaming does.
    pub streaming: bool,
    /// Lock step (a rehearsal): a stream frame each time the wrench is set
    /// with a version `v` where `(v - 1) % n == 0` (versions 1, 1 + n, ...),
    /// carrying that wrench, instead of frames at `rate`.
    pub lockstep_every: Option<u32>,
    /// The sensor's mount: its frame and the tool hanging on it.
    pub mount: Mount,
}

impl Default for Config {
    fn default() -> Self {
        Self {
            rate: 100.0,
            streaming: false,
            lockstep_every: None,
            mount: Mount::default(),
        }
    }
}

/// The register the virtual sensor holds at `addr`, if it has one.
fn register(addr: u16, sample: &Sample) -> Option<u16> {
    const FIRMWARE: &[u8; 6] = b"FTS300";
    const SERIAL: &[u8; 8] = b"SIM00001";
    Some(match addr {
        180..=185 => sample.to_registers()[(addr - 180) as usize],
        190..=192 => 0,
        410 => 0,
        500..=502 => {
            let i = 2 * (addr - 500) as usize;
            u16::from_be_bytes([FIRMWARE[i], FIRMWARE[i + 1]])
        }
        510..=513 => {
            let i = 2 * (addr - 510) as usize;
            u16::from_be_bytes([SERIAL[i], SERIAL[i + 1]])
        }
        514 => 2026,
        _ => return None,
    })
}

/// Start the sensor on a new pty; the handle's address is the pty's path.
pub fn spawn(config: Config, wrench: WrenchCell) -> io::Result<Handle> {
    if !(config.rate.is_finite() && config.rate > 0.0) {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            "rate must be positive",
        ));
    }
    let (device, client) = serial::pty_pair()?;
    let path = client
        .name()
        .ok_or_else(|| io::Error::other("the pty has no name"))?;
    let shared = Arc::new(Shared::default());
    let s = shared.clone();
    let thread = std::thread::Builder::new()
        .name("sim-ft300".into())
        .spawn(move || run(device, client, config, wrench, &s))?;
    Ok(Handle::new(shared, thread, path))
}

fn run(mut port: TTYPort, _client: TTYPort, config: Config, wrench: WrenchCell, shared: &Shared) {
    let mut ticker = Ticker::new(Duration::from_secs_f64(1.0 / config.rate));
    let mut streaming = config.streaming;
    let mut jam = 0usize;
    let mut requests = RequestDecoder::<512>::new(ft300::SLAVE);
    let mut buf = [0u8; 256];
    let mut out = [0u8; 300];
    let mut corrupt_flip = 0u8;
    let mut version = None;
    while !shared.stopped() {
        let wait = match config.lockstep_every {
            Some(_) => Duration::from_micros(100),
            None => ticker
                .until()
                .clamp(Duration::from_micros(100), Duration::from_millis(5)),
        };
        let _ = port.set_timeout(wait);
        let fault = shared.fault();
        let n = match port.read(&mut buf) {
            Ok(n) => n,
            Err(e)
                if e.kind() == io::ErrorKind::TimedOut || e.kind() == io::ErrorKind::WouldBlock =>
            {
                0
            }
            Err(_) => {
                std::thread::sleep(Duration::from_millis(2));
                0
            }
        };
        let (w, v) = wrench.reading(&config.mount);
        let mut sample = Sample::from_si(&w);
        if streaming {
            for &b in &buf[..n] {
                jam = if b == ft300::JAM_BYTE { jam + 1 } else { 0 };
                if jam >= JAM_STOPS_AFTER {
                    streaming = false;
                    requests = RequestDecoder::new(ft300::SLAVE);
                }
            }
        } else if fault != Some(Fault::Silent) {
            let mut at = 0;
            while at < n {
                at += requests.feed(&buf[at..n]);
                while let Some(r) = requests.next_request() {
                    let Ok(r) = r else { continue };
                    let len = answer(&r, &sample, &mut out, &mut streaming);
                    if let Some(len) = len {
                        let _ = port.write_all(&out[..len]);
                    }
                }
            }
            if streaming {
                jam = 0;
            }
        }
        let due = match config.lockstep_every {
            // the stream's start sends the present wrench (the driver waits
            // for a first frame); then only versions 1, 1 + n, ...
            Some(every) if streaming && version != Some(v) => {
                let first = version.is_none();
                version = Some(v);
                sample = Sample::from_si(&w);
                first || v.wrapping_sub(1) % every.max(1) == 0
            }
            Some(_) => false,
            None => ticker.due(),
        };
        if due && streaming && fault != Some(Fault::Silent) {
            let mut f = [0u8; ft300::STREAM_FRAME_LEN];
            if sample.encode_stream_frame(&mut f).is_ok() {
                if fault == Some(Fault::Corrupt) {
                    corrupt_flip = corrupt_flip.wrapping_add(1) | 1;
                    f[5] ^= corrupt_flip;
                }
                let _ = port.write_all(&f);
            }
        }
    }
}

/// The reply to `r`, into `out`; `None` for a request not answered.
fn answer(r: &Request, sample: &Sample, out: &mut [u8], streaming: &mut bool) -> Option<usize> {
    let slave = ft300::SLAVE;
    match *r {
        Request::Read {
            start,
            count,
            input,
            ..
        } => {
            let f = if input {
                modbus::READ_INPUT
            } else {
                modbus::READ_HOLDING
            };
            let mut v = [0u16; modbus::MAX_READ];
            for (i, x) in v[..count as usize].iter_mut().enumerate() {
                match register(start.wrapping_add(i as u16), sample) {
                    Some(val) => *x = val,
                    None => return modbus::encode_exception(slave, f, 2, out).ok(),
                }
            }
            modbus::encode_read_reply(slave, f, &v[..count as usize], out).ok()
        }
        Request::WriteMultiple {
            start,
            count,
            values,
            ..
        } => {
            if start == ft300::REG_STREAM && count == 1 && values[0] == ft300::STREAM_START {
                *streaming = true;
                modbus::encode_write_reply(slave, modbus::WRITE_MULTIPLE, start, count, out).ok()
            } else if start == ft300::REG_STREAM && count == 1 {
                modbus::encode_write_reply(slave, modbus::WRITE_MULTIPLE, start, count, out).ok()
            } else {
                modbus::encode_exception(slave, modbus::WRITE_MULTIPLE, 2, out).ok()
            }
        }
        Request::WriteSingle {
            register: reg,
            value,
            ..
        } => {
            if reg == ft300::REG_STREAM {
                *streaming = value == ft300::STREAM_START;
                modbus::encode_write_reply(slave, modbus::WRITE_SINGLE, reg, value, out).ok()
            } else {
                modbus::encode_exception(slave, modbus::WRITE_SINGLE, 2, out).ok()
            }
        }
    }
}
