//! A virtual CiA 402 drive on an slcan pty: a CANopen node with an object
//! dictionary, SDO server, NMT, heartbeat producer, PDOs mapped through
//! 0x1600/0x1A00/0x1A01 (position and velocity actual values, 0x6064 and
//! 0x606C), and the CiA 402 state machine; in CSP mode its joint
//! follows the target through forcectl-sim's position servo.

#[allow(unused_imports)]
use std::prelude::rust_2021::*;

use std::collections::BTreeMap;
use std::io::{self, Read, Write};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use forcectl_sim::servo::PositionServo;
use nalgebra::SVector;
use serialport::SerialPort;

use super::{lock, Coupling, Fault, Handle, Shared};
use crate::device::canopen::VELOCITY_ACTUAL;
use crate::io::serial::{self, TTYPort};
use crate::proto::canopen::{
    self, addr, Address, Emergency, Mapped, NmtCommand, NmtState, SdoRequest, SdoResponse,
};
use crate::proto::cia402::{self, Drive};
use crate::proto::slcan::{self, Frame, Line};

/// How the virtual drive is set up.
#[derive(Debug, Clone, Copy)]
pub struct Config {
    /// Node id.
    pub node: u8,
    /// Increments per rad.
    pub increments_per_unit: f64,
    /// Joint inertia the servo sees, kg·m².
    pub inertia: f64,
    /// Servo bandwidth, Hz.
    pub bandwidth: f64,
    /// Fastest set-point speed, rad/s.
    pub max_velocity: f64,
    /// A second TPDO (0x1801/0x1A01) to map the velocity actual value to;
    /// without it the drive has one TPDO, as some small drives do, and a
    /// master configuring TPDO2 gets an SDO abort.
    pub velocity_pdo: bool,
}

impl Default for Config {
    fn default() -> Self {
        Self {
            node: 5,
            increments_per_unit: 10_000.0,
            inertia: 0.01,
            bandwidth: 30.0,
            max_velocity: 10.0,
            velocity_pdo: true,
        }
    }
}

/// The joint's true position, rad, for whoever couples the drive to a
/// simulation.
#[derive(Debug, Clone, Default)]
pub struct JointCell(Arc<Mutex<f64>>);

impl JointCell {
    /// The position, rad.
    pub fn get(&self) -> f64 {
        *lock(&self.0)
    }
}

#[derive(Debug, Clone, Copy)]
struct Entry {
    value: u32,
    len: u8,
    writable: bool,
}

struct Node {
    config: Config,
    od: BTreeMap<Address, Entry>,
    nmt: NmtState,
    drive: Drive,
    servo: PositionServo<1>,
    q: f64,
    qd: f64,
    setpoint: SVector<f64, 1>,
    last_heartbeat: Instant,
    coupling: Option<(Coupling, usize)>,
}

const DEVICE_TYPE: u32 = 0x0002_0192; // CiA 402, servo drive

impl Node {
    fn new(config: Config) -> io::Result<Self> {
        let servo = PositionServo::<1>::with_bandwidth(
            &SVector::from([config.inertia]),
            config.bandwidth,
            1.0,
            SVector::from([config.max_velocity]),
        )
        .map_err(|e| io::Error::new(io::ErrorKind::InvalidInput, e.to_string()))?;
        let node = config.node as u32;
        let mut od = BTreeMap::new();
        let mut put = |a: Address, value: u32, len: u8, writable: bool| {
            od.insert(
                a,
                Entry {
                    value,
                    len,
                    writable,
                },
            );
        };
        put(addr(0x1000, 0), DEVICE_TYPE, 4, false);
        put(addr(0x1001, 0), 0, 1, false);
        put(addr(0x1017, 0), 0, 2, true);
        put(addr(0x1018, 0), 1, 1, false);
        put(addr(0x1018, 1), 0x0000_F0C7, 4, false);
        for (comm, mapping, cob) in [
            (0x1400, 0x1600, 0x200 + node),
            (0x1800, 0x1A00, 0x180 + node),
            (0x1801, 0x1A01, 0x280 + node),
        ]
        .into_iter()
        .take(if config.velocity_pdo { 3 } else { 2 })
        {
            put(addr(comm, 0), 2, 1, false);
            put(addr(comm, 1), cob | 0x8000_0000, 4, true);
            put(addr(comm, 2), 0xFF, 1, true);
            put(addr(mapping, 0), 0, 1, true);
            for s in 1..=8 {
                put(addr(mapping, s), 0, 4, true);
            }
        }
        put(cia402::CONTROLWORD, 0, 2, true);
        put(cia402::STATUSWORD, 0, 2, false);
        put(cia402::MODES_OF_OPERATION, 0, 1, true);
        put(cia402::MODES_DISPLAY, 0, 1, false);
        put(cia402::POSITION_ACTUAL, 0, 4, false);
        put(VELOCITY_ACTUAL, 0, 4, false);
        put(cia402::TARGET_POSITION, 0, 4, true);
        put(addr(0x60C2, 0), 2, 1, false);
        put(cia402::INTERPOLATION_PERIOD, 1, 1, true);
        put(cia402::INTERPOLATION_INDEX, (-3i8) as u8 as u32, 1, true);
        let mut n = Self {
            config,
            od,
            nmt: NmtState::PreOperational,
            drive: Drive::new(),
            servo,
            q: 0.0,
            qd: 0.0,
            setpoint: SVector::zeros(),
            last_heartbeat: Instant::now(),
            coupling: None,
        };
        n.refresh();
        Ok(n)
    }

    fn get(&self, a: Address) -> u32 {
        self.od.get(&a).map(|e| e.value).unwrap_or(0)
    }

    fn set(&mut self, a: Address, v: u32) {
        if let Some(e) = self.od.get_mut(&a) {
            e.value = v;
        }
    }

    /// Copy the drive's state into the dictionary.
    fn refresh(&mut self) {
        self.set(cia402::STATUSWORD, self.drive.statusword() as u32);
        let inc = (self.q * self.config.increments_per_unit).round() as i32;
        self.set(cia402::POSITION_ACTUAL, inc as u32);
        let vel = (self.qd * self.config.increments_per_unit).round() as i32;
        self.set(VELOCITY_ACTUAL, vel as u32);
        let mode = self.get(cia402::MODES_OF_OPERATION);
        self.set(cia402::MODES_DISPLAY, mode);
    }

    fn sdo(&mut self, r: SdoRequest) -> Option<SdoResponse> {
        Some(match r {
            SdoRequest::Upload(at) => match self.od.get(&at) {
                Some(e) => SdoResponse::Uploaded {
                    at,
                    len: e.len,
                    data: e.value.to_le_bytes(),
                },
                None => SdoResponse::Abort {
                    at,
                    code: self.missing(at),
                },
            },
            SdoRequest::Download { at, len, data } => match self.od.get(&at).copied() {
                None => SdoResponse::Abort {
                    at,
                    code: self.missing(at),
                },
                Some(e) if !e.writable => SdoResponse::Abort {
                    at,
                    code: canopen::ABORT_READ_ONLY,
                },
                Some(e) if e.len != len => SdoResponse::Abort {
                    at,
                    code: canopen::ABORT_LENGTH,
                },
                Some(_) => {
                    let v = u32::from_le_bytes(data);
                    if matches!(at.index, 0x1600 | 0x1A00 | 0x1A01)
                        && at.sub > 0
                        && Mapped::decode(v).is_err()
                    {
                        return Some(SdoResponse::Abort {
                            at,
                            code: canopen::ABORT_VALUE_RANGE,
                        });
                    }
                    self.set(at, v);
                    if at == cia402::CONTROLWORD {
                        self.drive.apply(v as u16);
                    }
                    self.refresh();
                    SdoResponse::Downloaded(at)
                }
            },
            SdoRequest::Abort { .. } => return None,
        })
    }

    fn missing(&self, at: Address) -> u32 {
        if self.od.keys().any(|k| k.index == at.index) {
            canopen::ABORT_NO_SUBINDEX
        } else {
            canopen::ABORT_NO_OBJECT
        }
    }

    fn mapping(&self, index: u16) -> Vec<Mapped> {
        let n = self.get(addr(index, 0)).min(8) as u8;
        (1..=n)
            .filter_map(|s| Mapped::decode(self.get(addr(index, s))).ok())
            .collect()
    }

    fn rpdo(&mut self, f: &Frame) {
        let map = self.mapping(0x1600);
        let Ok(pdo) = canopen::PdoMap::new(&map) else {
            return;
        };
        let mut v = [0u32; 8];
        if pdo.unpack(f, &mut v).is_err() {
            return;
        }
        for (m, val) in map.iter().zip(v) {
            if let Some(e) = self.od.get_mut(&m.at) {
                e.value = val;
            }
            if m.at == cia402::CONTROLWORD {
                self.drive.apply(val as u16);
            }
        }
        self.refresh();
    }

    /// SYNC: take the target, move for one interpolation period, answer
    /// with TPDO1 and TPDO2 (those configured).
    fn sync(&mut self, shared: &Shared) -> Vec<Frame> {
        let period = self.get(cia402::INTERPOLATION_PERIOD) as f64
            * 10f64.powi(self.get(cia402::INTERPOLATION_INDEX) as u8 as i8 as i32);
        let target =
            self.get(cia402::TARGET_POSITION) as i32 as f64 / self.config.increments_per_unit;
        let csp = self.get(cia402::MODES_OF_OPERATION) as u8 as i8 == cia402::MODE_CSP;
        let enabled = self.drive.is_enabled() && csp;
        if let Some((c, j)) = &self.coupling {
            // lock step: hand the target over, report the state the
            // simulation reaches with it
            let state = match enabled.then(|| c.receive(*j, &[target])).flatten() {
                // the owner steps the simulation: long on a loaded machine
                Some(published) => c.wait_published(published, Duration::from_secs(10), shared),
                None => Some(c.get()),
            };
            if let Some(s) = state {
                self.q = s.q[*j];
                self.qd = s.qd[*j];
            }
            return self.tpdos();
        }
        let h = 1.0e-4;
        let steps = ((period / h).round() as usize).clamp(1, 1000);
        for _ in 0..steps {
            let q = SVector::from([self.q]);
            let qd = SVector::from([self.qd]);
            let tau = if enabled {
                self.servo
                    .track(&mut self.setpoint, &SVector::from([target]), h);
                self.servo
                    .torque(&self.setpoint, &q, &qd, &SVector::zeros())[0]
            } else {
                self.setpoint = q;
                // brake: damping only
                -self.servo.kd[0] * self.qd
            };
            self.qd += tau / self.config.inertia * h;
            self.q += self.qd * h;
        }
        self.tpdos()
    }

    /// TPDO1 and TPDO2 of the present state, those configured.
    fn tpdos(&mut self) -> Vec<Frame> {
        self.refresh();
        (0..2).filter_map(|n| self.tpdo(n)).collect()
    }

    /// TPDO `n + 1` of the present state, if it is configured and the
    /// node runs.
    fn tpdo(&self, n: u16) -> Option<Frame> {
        let comm = self.get(addr(0x1800 + n, 1));
        if comm & 0x8000_0000 != 0 || self.nmt != NmtState::Operational {
            return None;
        }
        let map = self.mapping(0x1A00 + n);
        let pdo = canopen::PdoMap::new(&map).ok()?;
        let values: Vec<u32> = map.iter().map(|m| self.get(m.at)).collect();
        pdo.pack((comm & 0x7FF) as u16, &values).ok()
    }
}

/// Start the drive on a new pty; the handle's address is the pty's path.
pub fn spawn(config: Config) -> io::Result<(Handle, JointCell)> {
    start(config, None)
}

/// Start a drive for joint `joint` of a simulation someone else steps
/// ([`Coupling`]): on SYNC, enabled in CSP mode, it hands its target over
/// and answers with the position the simulation reaches; otherwise it
/// reports the published position.
pub fn spawn_coupled(
    config: Config,
    coupling: Coupling,
    joint: usize,
) -> io::Result<(Handle, JointCell)> {
    if joint >= coupling.get().q.len() {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            "no such joint in the coupling",
        ));
    }
    start(config, Some((coupling, joint)))
}

fn start(config: Config, coupling: Option<(Coupling, usize)>) -> io::Result<(Handle, JointCell)> {
    canopen::node_id(config.node)
        .map_err(|e| io::Error::new(io::ErrorKind::InvalidInput, e.to_string()))?;
    let mut node = Node::new(config)?;
    if let Some((c, j)) = &coupling {
        node.q = c.get().q[*j];
        node.refresh();
    }
    node.coupling = coupling;
    let (device, client) = serial::pty_pair()?;
    let path = client
        .name()
        .ok_or_else(|| io::Error::other("the pty has no name"))?;
    let shared = Arc::new(Shared::default());
    let s = shared.clone();
    let joint = JointCell::default();
    let j = joint.clone();
    let thread = std::thread::Builder::new()
        .name("sim-cia402".into())
        .spawn(move || run(device, client, node, &s, &j))?;
    Ok((Handle::new(shared, thread, path), joint))
}

fn send(port: &mut TTYPort, f: &Frame) {
    let mut b = [0u8; slcan::MAX_LINE + 1];
    if let Ok(n) = f.encode(&mut b) {
        let _ = port.write_all(&b[..n]);
    }
}

fn run(mut port: TTYPort, _client: TTYPort, mut node: Node, shared: &Shared, joint: &JointCell) {
    let id = node.config.node;
    let mut decoder = slcan::Decoder::new();
    let mut buf = [0u8; 256];
    let mut faulted = false;
    send(&mut port, &canopen::heartbeat(id, NmtState::BootUp));
    while !shared.stopped() {
        let fault = shared.fault();
        if fault == Some(Fault::DeviceFault) && !faulted {
            faulted = true;
            node.drive.fault();
            node.set(addr(0x1001, 0), 0x01);
            node.refresh();
            send(
                &mut port,
                &Emergency {
                    node: id,
                    code: 0x8611,
                    register: 0x01,
                }
                .encode(),
            );
        }
        if fault.is_none() {
            faulted = false;
        }
        let silent = fault == Some(Fault::Silent);
        let hb = node.get(addr(0x1017, 0));
        if hb > 0 && !silent && node.last_heartbeat.elapsed() >= Duration::from_millis(hb as u64) {
            node.last_heartbeat = Instant::now();
            send(&mut port, &canopen::heartbeat(id, node.nmt));
        }
        let _ = port.set_timeout(Duration::from_millis(2));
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
        let mut at = 0;
        while at < n {
            at += decoder.feed(&buf[at..n]);
            while let Some(line) = decoder.next_line() {
                let Ok(line) = line else { continue };
                match line {
                    // the adapter's side of slcan: commands are acknowledged
                    Line::Command(_) => {
                        let _ = port.write_all(b"\r");
                    }
                    Line::Frame(f) if !silent => {
                        for reply in handle(&mut node, &f, shared) {
                            send(&mut port, &reply);
                        }
                    }
                    _ => {}
                }
            }
        }
        *lock(&joint.0) = node.q;
    }
}

fn handle(node: &mut Node, f: &Frame, shared: &Shared) -> Vec<Frame> {
    let id = node.config.node;
    let Some(cob) = f.standard_id() else {
        return vec![];
    };
    if cob == 0 {
        if let Ok((cmd, target)) = canopen::parse_nmt(f) {
            if target == 0 || target == id {
                node.nmt = match cmd {
                    NmtCommand::Start => NmtState::Operational,
                    NmtCommand::Stop => NmtState::Stopped,
                    NmtCommand::PreOperational => NmtState::PreOperational,
                    NmtCommand::ResetNode | NmtCommand::ResetCommunication => {
                        return vec![canopen::heartbeat(id, NmtState::BootUp)];
                    }
                };
            }
        }
        return vec![];
    }
    if cob == canopen::SYNC_ID {
        return node.sync(shared);
    }
    if cob == 0x600 + id as u16 {
        return match SdoRequest::decode(f, id) {
            Ok(r) => node.sdo(r).map(|r| r.encode(id)).into_iter().collect(),
            Err(e) => {
                let c = e.code().unwrap_or(0);
                let at = addr((c >> 8) as u16, c as u8);
                vec![SdoResponse::Abort {
                    at,
                    code: canopen::ABORT_COMMAND,
                }
                .encode(id)]
            }
        };
    }
    let rpdo_cob = node.get(addr(0x1400, 1));
    if rpdo_cob & 0x8000_0000 == 0
        && cob as u32 == rpdo_cob & 0x7FF
        && node.nmt == NmtState::Operational
    {
        node.rpdo(f);
    }
    vec![]
}
