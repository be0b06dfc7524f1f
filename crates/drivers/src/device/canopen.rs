//! A CANopen master on a CAN bus (slcan, or SocketCAN with the `socketcan`
//! feature: [`crate::io::CanBus`]), driving one CiA 402 drive in cyclic
//! synchronous position mode.
//!
//! Set-up (in pre-operational, by expedited SDO): modes of operation 8
//! (CSP), the interpolation period, RPDO1 = controlword + target position,
//! TPDO1 = statusword + position actual value and TPDO2 = velocity actual
//! value (0x606C) on every SYNC (a drive that refuses TPDO2 reports
//! positions only), the drive's heartbeat period; then NMT start. Each
//! cycle: RPDO1 with the controlword the CiA 402 state machine asks for
//! and the target, SYNC, and the TPDOs back within the timeout. A heartbeat that stops, an
//! emergency message, a fault state or an SDO abort is an error.

#[allow(unused_imports)]
use std::prelude::rust_2021::*;
#[allow(unused_imports)]
use std::{format, vec};

use std::time::{Duration, Instant};

use super::left;
use crate::error::{Error, ErrorKind, Result};
use crate::io::{kind_of, CanBus, Transport};
use crate::proto::canopen::{
    self, addr, HeartbeatMonitor, Liveness, Mapped, NmtCommand, NmtState, PdoMap, SdoClient,
    SdoRequest,
};
use crate::proto::cia402::{self, Master, State};
use crate::proto::slcan::{self, Bitrate, Command, Frame, Line};

/// A CAN bus through an slcan adapter.
#[derive(Debug)]
pub struct Slcan<T: Transport> {
    transport: T,
    decoder: slcan::Decoder,
    pending: Vec<u8>,
    epoch: Instant,
}

impl<T: Transport> Slcan<T> {
    /// Open the channel at `bitrate`: `C`, `Sn`, `O` (answers are not
    /// required: some adapters and peers give none).
    pub fn open(mut transport: T, bitrate: Bitrate) -> Result<Self> {
        let mut b = [0u8; 8];
        for c in [Command::Close, Command::Bitrate(bitrate), Command::Open] {
            let n = c.encode(&mut b)?;
            transport
                .send(&b[..n])
                .map_err(|e| Error::new(kind_of(&e), "slcan: open"))?;
        }
        Ok(Self {
            transport,
            decoder: slcan::Decoder::new(),
            pending: Vec::new(),
            epoch: Instant::now(),
        })
    }

    /// Seconds since the bus was opened (the heartbeat monitor's clock).
    pub fn now(&self) -> f64 {
        self.epoch.elapsed().as_secs_f64()
    }

    /// Send a frame.
    pub fn send(&mut self, f: &Frame) -> Result<()> {
        let mut b = [0u8; slcan::MAX_LINE + 1];
        let n = f.encode(&mut b)?;
        self.transport
            .send(&b[..n])
            .map_err(|e| Error::new(kind_of(&e), "slcan: send"))
    }

    /// The next frame, waiting at most `timeout`; other lines (acks,
    /// answers) and unreadable lines are skipped.
    pub fn recv(&mut self, timeout: Duration) -> Result<Frame> {
        let deadline = Instant::now() + timeout;
        loop {
            while let Some(l) = self.decoder.next_line() {
                if let Ok(Line::Frame(f)) = l {
                    return Ok(f);
                }
            }
            if self.pending.is_empty() {
                let mut b = [0u8; 256];
                let n = self
                    .transport
                    .recv(&mut b, left(deadline))
                    .map_err(|e| Error::new(kind_of(&e), "slcan: no frame"))?;
                self.pending.extend_from_slice(&b[..n]);
            }
            let k = self.decoder.feed(&self.pending);
            self.pending.drain(..k);
        }
    }

    /// Close the channel (`C`).
    pub fn close(&mut self) -> Result<()> {
        let mut b = [0u8; 4];
        let n = Command::Close.encode(&mut b)?;
        self.transport
            .send(&b[..n])
            .map_err(|e| Error::new(kind_of(&e), "slcan: close"))
    }
}

/// Velocity actual value (0x6064's companion, 0x606C), increments per
/// second, i32.
pub const VELOCITY_ACTUAL: canopen::Address = addr(0x606C, 0);

/// How the drive is set up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriveConfig {
    /// Node id, 1..127.
    pub node: u8,
    /// Cycle (SYNC) period; also the drive's interpolation period.
    pub period: Duration,
    /// Heartbeat period asked of the drive (0x1017).
    pub heartbeat: Duration,
    /// Silence after which the drive counts as lost: a few heartbeats.
    pub heartbeat_timeout: Duration,
    /// How long to wait for an SDO answer or a TPDO.
    pub timeout: Duration,
    /// Position increments per unit (rad or m) of the joint.
    pub increments_per_unit: f64,
}

/// One cycle's feedback.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriveFeedback {
    /// The statusword.
    pub statusword: u16,
    /// Its state.
    pub state: Option<State>,
    /// Position actual value, in units (rad or m).
    pub position: f64,
    /// Velocity actual value, units per second (`None`: the drive has no
    /// TPDO2 for it).
    pub velocity: Option<f64>,
}

impl<T: Transport> CanBus for Slcan<T> {
    fn send(&mut self, f: &Frame) -> Result<()> {
        Slcan::send(self, f)
    }
    fn recv(&mut self, timeout: Duration) -> Result<Frame> {
        Slcan::recv(self, timeout)
    }
    fn now(&self) -> f64 {
        Slcan::now(self)
    }
}

/// A CiA 402 drive in CSP mode behind a CANopen master, on a CAN bus `B`
/// ([`Slcan`] or SocketCAN).
#[derive(Debug)]
pub struct Cia402<B: CanBus> {
    bus: B,
    config: DriveConfig,
    sdo: SdoClient,
    heartbeat: HeartbeatMonitor,
    master: Master,
    rpdo: PdoMap,
    tpdo: PdoMap,
    /// TPDO2, the velocity, when the drive took its set-up.
    tpdo2: Option<PdoMap>,
    last: Option<DriveFeedback>,
    enable: bool,
    started: bool,
}

fn rpdo_map() -> Result<PdoMap> {
    PdoMap::new(&[
        Mapped {
            at: cia402::CONTROLWORD,
            bits: 16,
        },
        Mapped {
            at: cia402::TARGET_POSITION,
            bits: 32,
        },
    ])
}

fn velocity_map() -> Result<PdoMap> {
    PdoMap::new(&[Mapped {
        at: VELOCITY_ACTUAL,
        bits: 32,
    }])
}

fn tpdo_map() -> Result<PdoMap> {
    PdoMap::new(&[
        Mapped {
            at: cia402::STATUSWORD,
            bits: 16,
        },
        Mapped {
            at: cia402::POSITION_ACTUAL,
            bits: 32,
        },
    ])
}

impl<B: CanBus> Cia402<B> {
    /// Set the drive up and start it (NMT operational); the power stage is
    /// still off: [`Cia402::enable`] switches it on.
    pub fn connect(mut bus: B, config: DriveConfig) -> Result<Self> {
        let node = canopen::node_id(config.node)?;
        if !(config.increments_per_unit.is_finite() && config.increments_per_unit > 0.0) {
            return Err(Error::new(
                ErrorKind::Config,
                "cia402: increments_per_unit must be positive",
            ));
        }
        let period_ms = config.period.as_millis();
        if config.period.is_zero() || period_ms > 255 || config.period.as_micros() % 1000 != 0 {
            return Err(Error::new(
                ErrorKind::Config,
                "cia402: period must be 1..255 ms in whole ms",
            ));
        }
        let hb_ms = u16::try_from(config.heartbeat.as_millis())
            .map_err(|_| Error::new(ErrorKind::Config, "cia402: heartbeat over 65535 ms"))?;
        let rpdo = rpdo_map()?;
        let tpdo = tpdo_map()?;
        bus.send(&canopen::nmt(NmtCommand::PreOperational, node))?;
        let mut d = Self {
            heartbeat: HeartbeatMonitor::new(node, config.heartbeat_timeout.as_secs_f64())?,
            sdo: SdoClient::new(node)?,
            bus,
            config,
            master: Master::new(),
            rpdo,
            tpdo,
            tpdo2: None,
            last: None,
            enable: false,
            started: false,
        };
        let mut writes: Vec<SdoRequest> = vec![
            SdoRequest::download(cia402::MODES_OF_OPERATION, cia402::MODE_CSP as u8 as u32, 1)?,
            SdoRequest::download(cia402::INTERPOLATION_PERIOD, period_ms as u32, 1)?,
            SdoRequest::download(cia402::INTERPOLATION_INDEX, (-3i8) as u8 as u32, 1)?,
        ];
        let (r, n) = canopen::pdo_config(node, 1, true, &rpdo, 1)?;
        writes.extend_from_slice(&r[..n]);
        let (t, n) = canopen::pdo_config(node, 1, false, &tpdo, 1)?;
        writes.extend_from_slice(&t[..n]);
        writes.push(SdoRequest::download(addr(0x1017, 0), hb_ms as u32, 2)?);
        for w in writes {
            d.sdo_transfer(w)?;
        }
        // the velocity, if the drive maps it (an SDO abort: it does not)
        let velocity = velocity_map()?;
        let (v, n) = canopen::pdo_config(node, 2, false, &velocity, 1)?;
        let mut mapped = true;
        for w in &v[..n] {
            match d.sdo_transfer(*w) {
                Ok(_) => {}
                Err(e) if e.kind() == ErrorKind::Device => {
                    mapped = false;
                    break;
                }
                Err(e) => return Err(e),
            }
        }
        d.tpdo2 = mapped.then_some(velocity);
        let mode = d.sdo_transfer(SdoRequest::Upload(cia402::MODES_DISPLAY))? as u8 as i8;
        if mode != cia402::MODE_CSP {
            return Err(
                Error::new(ErrorKind::Device, "cia402: drive does not report CSP mode")
                    .with_code(mode as u8 as u32),
            );
        }
        d.bus.send(&canopen::nmt(NmtCommand::Start, node))?;
        d.started = true;
        Ok(d)
    }

    /// A master for the node at `config.node` that sets nothing up: for
    /// SDO access alone (a drive configured by other means, a node that is
    /// not a drive).
    pub fn connect_without_setup(bus: B, config: DriveConfig) -> Result<Self> {
        let node = canopen::node_id(config.node)?;
        Ok(Self {
            heartbeat: HeartbeatMonitor::new(node, config.heartbeat_timeout.as_secs_f64())?,
            sdo: SdoClient::new(node)?,
            bus,
            config,
            master: Master::new(),
            rpdo: rpdo_map()?,
            tpdo: tpdo_map()?,
            tpdo2: None,
            last: None,
            enable: false,
            started: false,
        })
    }

    /// One expedited SDO transfer; the value read (0 for a write).
    pub fn sdo_transfer(&mut self, r: SdoRequest) -> Result<u32> {
        let f = self.sdo.request(r);
        self.bus.send(&f)?;
        let deadline = Instant::now() + self.config.timeout;
        loop {
            let f = self.bus.recv(left(deadline)).map_err(|e| {
                if e.kind() == ErrorKind::Timeout {
                    Error::new(ErrorKind::Timeout, "cia402: no SDO answer")
                } else {
                    e
                }
            })?;
            self.watch(&f)?;
            if let Some(r) = self.sdo.on_frame(&f) {
                return r;
            }
        }
    }

    fn watch(&mut self, f: &Frame) -> Result<()> {
        let now = self.bus.now();
        if let Some(state) = self.heartbeat.on_frame(f, now) {
            if self.started && (state == NmtState::BootUp || state == NmtState::Stopped) {
                return Err(Error::new(
                    ErrorKind::Device,
                    "cia402: drive left operational (heartbeat)",
                )
                .with_code(state.code() as u32));
            }
        }
        if let Ok(e) = canopen::Emergency::decode(f) {
            if e.node == self.config.node && e.code != 0 {
                return Err(Error::new(ErrorKind::Device, "cia402: emergency message")
                    .with_code(e.code as u32));
            }
        }
        Ok(())
    }

    /// One cycle: RPDO (controlword, target in units), SYNC, wait for TPDO.
    pub fn cycle(&mut self, target: f64) -> Result<DriveFeedback> {
        self.start_cycle(target)?;
        self.finish_cycle()
    }

    /// The first half of a cycle: RPDO (controlword, target in units) and
    /// SYNC; [`Cia402::finish_cycle`] waits for the answer (so that several
    /// drives can be synchronised before any answer is awaited).
    pub fn start_cycle(&mut self, target: f64) -> Result<()> {
        let sw = self.last.map(|l| l.statusword).unwrap_or(0);
        let cw = self.master.controlword(sw, self.enable);
        let inc = (target * self.config.increments_per_unit).round();
        if !(inc.is_finite() && inc.abs() <= i32::MAX as f64) {
            return Err(Error::new(
                ErrorKind::Config,
                "cia402: target position out of the i32 range",
            ));
        }
        let node = self.config.node as u16;
        let rpdo = self
            .rpdo
            .pack(0x200 + node, &[cw as u32, inc as i32 as u32])?;
        self.bus.send(&rpdo)?;
        self.bus.send(&canopen::sync())
    }

    /// The second half of a cycle: wait for TPDO1 (and TPDO2, the
    /// velocity, when configured) within the timeout, watching heartbeat
    /// and emergencies; a drive in fault while enabled is an error.
    pub fn finish_cycle(&mut self) -> Result<DriveFeedback> {
        let node = self.config.node as u16;
        let deadline = Instant::now() + self.config.timeout;
        let mut fb: Option<DriveFeedback> = None;
        let mut velocity: Option<f64> = None;
        loop {
            if let Some(mut f) = fb {
                if self.tpdo2.is_none() || velocity.is_some() {
                    f.velocity = velocity;
                    self.last = Some(f);
                    return Ok(f);
                }
            }
            if self.heartbeat.check(self.bus.now()) == Liveness::Lost {
                return Err(Error::new(ErrorKind::Timeout, "cia402: heartbeat lost"));
            }
            let f = self.bus.recv(left(deadline)).map_err(|e| {
                if e.kind() == ErrorKind::Timeout {
                    Error::new(ErrorKind::Timeout, "cia402: no TPDO after SYNC")
                } else {
                    e
                }
            })?;
            self.watch(&f)?;
            if f.standard_id() == Some(0x180 + node) {
                let mut v = [0u32; 2];
                self.tpdo.unpack(&f, &mut v)?;
                let statusword = v[0] as u16;
                let state = State::from_statusword(statusword);
                let got = DriveFeedback {
                    statusword,
                    state,
                    position: v[1] as i32 as f64 / self.config.increments_per_unit,
                    velocity: None,
                };
                if matches!(state, Some(State::Fault | State::FaultReactionActive)) && self.enable {
                    self.last = Some(got);
                    return Err(Error::new(ErrorKind::Device, "cia402: drive fault")
                        .with_code(statusword as u32));
                }
                fb = Some(got);
            } else if let (Some(map), Some(0x280)) =
                (&self.tpdo2, f.standard_id().map(|id| id.wrapping_sub(node)))
            {
                let mut v = [0u32; 1];
                map.unpack(&f, &mut v)?;
                velocity = Some(v[0] as i32 as f64 / self.config.increments_per_unit);
            }
        }
    }

    /// Bring the drive to operation enabled, holding its present position;
    /// at most `cycles` cycles.
    pub fn enable(&mut self, cycles: usize) -> Result<DriveFeedback> {
        let mut fb = self.cycle(self.last.map(|l| l.position).unwrap_or(0.0))?;
        self.enable = true;
        for _ in 0..cycles {
            if fb.state == Some(State::OperationEnabled) {
                return Ok(fb);
            }
            fb = self.cycle(fb.position)?;
        }
        Err(Error::new(ErrorKind::Timeout, "cia402: drive not enabled")
            .with_code(fb.statusword as u32))
    }

    /// Switch the power stage off (disable voltage) and stop the node.
    pub fn disable(&mut self) -> Result<()> {
        self.enable = false;
        let hold = self.last.map(|l| l.position).unwrap_or(0.0);
        let r = self.cycle(hold).map(|_| ());
        self.started = false;
        self.bus
            .send(&canopen::nmt(NmtCommand::Stop, self.config.node))?;
        r
    }

    /// How long an SDO answer or a TPDO is awaited from now on.
    pub fn set_timeout(&mut self, timeout: Duration) {
        self.config.timeout = timeout;
    }

    /// The last feedback.
    pub fn last(&self) -> Option<DriveFeedback> {
        self.last
    }
}
