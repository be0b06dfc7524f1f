//! `[hardware.robot]`: a position-interface robot behind a real protocol.
//!
//! ```toml
//! [hardware.robot]
//! device = "ur"                 # UR RTDE: a controller at HOST[:PORT] (30004)
//! address = "192.168.1.10"
//! timeout = 0.05                # s without a state before the run stops
//! frequency = 500.0             # RTDE output rate asked for, Hz (default: the control rate, at most 500)
//! script = true                 # send the servoj URScript to HOST:30002 first
//!
//! [hardware.robot]
//! device = "cia402"             # CANopen CiA 402 drives in CSP mode over slcan
//! address = ["/dev/ttyACM0", "/dev/ttyACM1"]  # one slcan adapter per joint
//! # or SocketCAN interfaces (Linux; bit rate set with `ip link`):
//! # address = ["socketcan:can0", "socketcan:can1"]
//! nodes = [1, 2]                # node ids, one per joint (default: all 1)
//! increments_per_unit = 10000   # position increments per rad (or m)
//! bitrate = 1000000             # bit/s (slcan only)
//! heartbeat = 0.1               # s, asked of each drive (lost after 3 of them)
//! ```
//!
//! `address = "rehearse"` runs the device's simulator in-process behind a
//! real socket (UR) or one pty per drive (CiA 402), coupled in lock step to
//! the experiment's simulated robot: each period the simulator reports the
//! simulated joint state through the protocol and hands over the set-point
//! it decoded, and the simulation steps with that set-point. The protocol
//! carries the whole loop; the physics is forcectl-sim's, so a rehearsal
//! gets the pure simulation's result up to the protocol's resolution.

use std::net::{SocketAddr, TcpStream};
use std::time::{Duration, Instant};

use forcectl_config::ConfigError;
use forcectl_core::plant::{Command, Measurement, Truth};
use forcectl_drivers::device::canopen::{Cia402, DriveConfig, Slcan};
use forcectl_drivers::device::rtde::{self, RobotState, Rtde};
use forcectl_drivers::io::serial;
use forcectl_drivers::io::CanBus;
use forcectl_drivers::proto::slcan::Bitrate;
use forcectl_drivers::sim::{self, Coupling, Fault, WrenchCell};
use nalgebra::SVector;
use serde::Deserialize;

use super::{fault_kind, socket_addr, RehearseFault};
use crate::context::Ctx;
use crate::plant::{LoopPlant, PlantError};

/// `[hardware.robot]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotDeviceSpec {
    /// `ur` or `cia402`.
    pub device: String,
    /// ur: `HOST[:PORT]`; cia402: the serial port of each joint's slcan
    /// adapter; `rehearse`: in-process simulators.
    pub address: Addresses,
    /// Longest wait for a state (ur) or a drive's answer (cia402), s
    /// (default: 20 control periods, at least 50 ms).
    #[serde(default)]
    pub timeout: Option<f64>,
    /// ur: the output rate asked of the controller, Hz.
    #[serde(default)]
    pub frequency: Option<f64>,
    /// ur: send [`rtde::SERVOJ_SCRIPT`] to port 30002 before starting.
    #[serde(default = "yes")]
    pub script: bool,
    /// cia402: node ids, one per joint.
    #[serde(default)]
    pub nodes: Option<Vec<u8>>,
    /// cia402: position increments per rad (or m).
    #[serde(default)]
    pub increments_per_unit: Option<f64>,
    /// cia402: the CAN bit rate, bit/s.
    #[serde(default)]
    pub bitrate: Option<u32>,
    /// cia402: the heartbeat period asked of each drive, s.
    #[serde(default)]
    pub heartbeat: Option<f64>,
    /// A rehearsed device fails at this time (every drive of the robot).
    #[serde(default)]
    pub rehearse_fault: Option<RehearseFault>,
}

fn yes() -> bool {
    true
}

/// One address or one per joint.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub enum Addresses {
    /// One.
    One(String),
    /// One per joint.
    Many(Vec<String>),
}

impl Addresses {
    fn is_rehearse(&self) -> bool {
        matches!(self, Addresses::One(a) if a == "rehearse")
    }
}

enum Device {
    Ur {
        rtde: Box<Rtde<TcpStream>>,
        /// Set-points of the joints beyond the experiment's.
        hold: [f64; 6],
    },
    Cia402 {
        drives: Vec<Cia402<Box<dyn CanBus + Send>>>,
        nodes: Vec<u8>,
    },
}

struct Rehearsal {
    handles: Vec<sim::Handle>,
    coupling: Coupling,
    fault: Option<(Fault, f64)>,
}

/// A plant whose robot is a device; the rest (the force sensor, unless a
/// [`super::HardwareSensorPlant`] wraps this one) is `inner`.
pub struct HardwareRobotPlant<const N: usize> {
    inner: Box<dyn LoopPlant<N>>,
    device: Device,
    name: String,
    timeout: Duration,
    /// How long a device's answer is awaited in wall-clock time: the
    /// timeout, or for a rehearsal (whose silences count in simulated
    /// time) at least [`super::REHEARSAL_WAIT`], so that a loaded machine
    /// does not fail it.
    wait: Duration,
    dt: f64,
    /// Periods advanced.
    k: u64,
    /// The feedback of period `fresh`.
    q: SVector<f64, N>,
    qd: SVector<f64, N>,
    fresh: Option<u64>,
    last_state: Option<Instant>,
    rehearsal: Option<Rehearsal>,
    /// Set-points sent per joint (rehearsal: awaited before each step).
    sent: u64,
    health: String,
}

impl<const N: usize> HardwareRobotPlant<N> {
    /// What the device last said: `ok`, or the reason it stopped.
    pub fn health(&self) -> &str {
        &self.health
    }

    fn fault(&mut self, what: impl std::fmt::Display) -> PlantError {
        self.health = what.to_string();
        PlantError(format!("hardware.robot ({}): {what}", self.name))
    }

    fn time(&self) -> f64 {
        self.k as f64 * self.dt
    }
}

/// The robot of `spec` in place of `inner`'s; opened (and answering) here.
pub fn plant<const N: usize>(
    cx: &Ctx,
    s: &RobotDeviceSpec,
    mut inner: Box<dyn LoopPlant<N>>,
    dt: f64,
    real_sensor: bool,
) -> Result<Box<dyn LoopPlant<N>>, ConfigError> {
    let timeout = match s.timeout {
        Some(t) => cx.positive("hardware.robot.timeout", t)?,
        None => (20.0 * dt).max(0.05),
    };
    let timeout = Duration::from_secs_f64(timeout);
    let rehearse = s.address.is_rehearse();
    let wait = if rehearse {
        timeout.max(super::REHEARSAL_WAIT)
    } else {
        timeout
    };
    let open_timeout = wait.max(Duration::from_millis(500));
    if !rehearse && !real_sensor {
        return Err(cx.err(
            "hardware.robot.address",
            "a real robot needs a real force sensor ([hardware.sensor] with an address): a simulated or rehearsed sensor measures the simulated world, which a real robot does not move",
        ));
    }
    let fault = match &s.rehearse_fault {
        None => None,
        Some(f) => {
            if !rehearse {
                return Err(cx.err(
                    "hardware.robot.rehearse_fault",
                    "only for address = \"rehearse\" (a real device fails by itself)",
                ));
            }
            Some((
                fault_kind(cx, "hardware.robot.rehearse_fault.kind", &f.kind, true)?,
                cx.non_negative("hardware.robot.rehearse_fault.at", f.at)?,
            ))
        }
    };
    let m0 = inner.measure().map_err(|e| cx.err("hardware", e))?;
    let coupling = rehearse.then(|| {
        let c = Coupling::new(m0.q.as_slice());
        c.publish(0.0, m0.q.as_slice(), m0.qd.as_slice());
        c
    });
    let only_for = |key: &str, device: &str| {
        cx.err(&format!("hardware.robot.{key}"), format!("{device} only"))
    };
    let mut handles = Vec::new();
    let (device, name) = match s.device.as_str() {
        "ur" => {
            for (set, key) in [
                (s.nodes.is_some(), "nodes"),
                (s.increments_per_unit.is_some(), "increments_per_unit"),
                (s.bitrate.is_some(), "bitrate"),
                (s.heartbeat.is_some(), "heartbeat"),
            ] {
                if set {
                    return Err(only_for(key, "cia402"));
                }
            }
            if N > 6 {
                return Err(cx.err(
                    "hardware.robot.device",
                    format!("a UR arm has 6 joints, the experiment's robot {N}"),
                ));
            }
            let frequency = match s.frequency {
                Some(f) => cx.positive("hardware.robot.frequency", f)?,
                None => (1.0 / dt).min(500.0),
            };
            let addr: SocketAddr = match (&s.address, &coupling) {
                (Addresses::One(_), Some(c)) => {
                    let (h, _) = sim::ur::spawn_coupled(
                        sim::ur::Config::default(),
                        WrenchCell::default(),
                        c.clone(),
                    )
                    .map_err(|e| cx.err("hardware.robot.address", format!("ur rehearsal: {e}")))?;
                    let a = h.address.parse().map_err(|e| {
                        cx.err("hardware.robot.address", format!("ur rehearsal: {e}"))
                    })?;
                    handles.push(h);
                    a
                }
                (Addresses::One(a), None) => socket_addr(cx, "hardware.robot.address", a, 30004)?,
                (Addresses::Many(_), _) => {
                    return Err(cx.err("hardware.robot.address", "ur: one address, HOST[:PORT]"))
                }
            };
            let name = format!("ur {addr}");
            if !rehearse && s.script {
                rtde::send_script(
                    SocketAddr::new(addr.ip(), 30002),
                    rtde::SERVOJ_SCRIPT,
                    open_timeout,
                )
                .map_err(|e| {
                    cx.err(
                        "hardware.robot.address",
                        format!("{name}: the servoj script to port 30002: {e} (or script = false, with the script already running)"),
                    )
                })?;
            }
            let r = Rtde::connect(addr, frequency, open_timeout).map_err(|e| {
                cx.err(
                    "hardware.robot.address",
                    format!("{name}: does not answer ({e})"),
                )
            })?;
            let mut hold = [0.0; 6];
            hold[..N].copy_from_slice(m0.q.as_slice());
            (
                Device::Ur {
                    rtde: Box::new(r),
                    hold,
                },
                name,
            )
        }
        "cia402" => {
            for (set, key) in [(s.frequency.is_some(), "frequency")] {
                if set {
                    return Err(only_for(key, "ur"));
                }
            }
            let nodes = s.nodes.clone().unwrap_or_else(|| vec![1; N]);
            if nodes.len() != N {
                return Err(cx.err(
                    "hardware.robot.nodes",
                    format!(
                        "{} node ids for a robot of {N} joints (one drive per joint)",
                        nodes.len()
                    ),
                ));
            }
            let inc = cx.positive(
                "hardware.robot.increments_per_unit",
                s.increments_per_unit.unwrap_or(10_000.0),
            )?;
            let bitrate = s.bitrate.unwrap_or(1_000_000);
            let bitrate = Bitrate::from_bits_per_second(bitrate).ok_or_else(|| {
                cx.err(
                    "hardware.robot.bitrate",
                    format!("{bitrate} bit/s: slcan has 10k, 20k, 50k, 100k, 125k, 250k, 500k, 800k, 1M"),
                )
            })?;
            let heartbeat = cx.positive("hardware.robot.heartbeat", s.heartbeat.unwrap_or(0.1))?;
            let ms = dt * 1000.0;
            if (ms - ms.round()).abs() > 1e-6 || !(1.0..=255.0).contains(&ms.round()) {
                return Err(cx.err(
                    "run.control_period",
                    format!(
                        "{dt} s: a CiA 402 drive's interpolation period is 1..255 ms in whole ms"
                    ),
                ));
            }
            let ports: Vec<String> = match (&s.address, &coupling) {
                (_, Some(c)) => {
                    let mut ports = Vec::new();
                    for (j, &node) in nodes.iter().enumerate() {
                        let cfg = sim::cia402::Config {
                            node,
                            increments_per_unit: inc,
                            ..Default::default()
                        };
                        let (h, _) =
                            sim::cia402::spawn_coupled(cfg, c.clone(), j).map_err(|e| {
                                cx.err(
                                    "hardware.robot.address",
                                    format!("cia402 rehearsal of joint {j}: {e}"),
                                )
                            })?;
                        ports.push(h.address.clone());
                        handles.push(h);
                    }
                    ports
                }
                (Addresses::One(a), None) if N == 1 => vec![a.clone()],
                (Addresses::Many(a), None) if a.len() == N => a.clone(),
                _ => {
                    return Err(cx.err(
                        "hardware.robot.address",
                        format!("cia402: one bus per joint, a serial port (slcan adapter) or `socketcan:IFACE`: a list of {N}"),
                    ))
                }
            };
            for (j, p) in ports.iter().enumerate() {
                if ports[..j].contains(p) {
                    return Err(cx.err(
                        "hardware.robot.address",
                        format!("cia402: `{p}` named for joints {} and {j}: one bus per drive (a shared bus is not done yet)", ports.iter().position(|q| q == p).unwrap_or(0)),
                    ));
                }
            }
            if s.bitrate.is_some() && ports.iter().any(|p| can_interface(p).is_some()) {
                return Err(cx.err(
                    "hardware.robot.bitrate",
                    "slcan only: a SocketCAN interface's bit rate is the kernel's (ip link set IFACE type can bitrate N)",
                ));
            }
            let mut drives = Vec::new();
            for (j, (port, &node)) in ports.iter().zip(&nodes).enumerate() {
                let what = format!("cia402 node {node} on {port}");
                let err = |e: &dyn std::fmt::Display| {
                    cx.err("hardware.robot.address", format!("{what}: {e}"))
                };
                let bus: Box<dyn CanBus + Send> = match can_interface(port) {
                    Some(iface) => open_socketcan(iface).map_err(|e| err(&e))?,
                    None => {
                        let t = serial::open(port, 115_200).map_err(|e| err(&e))?;
                        Box::new(Slcan::open(t, bitrate).map_err(|e| err(&e))?)
                    }
                };
                let cfg = DriveConfig {
                    node,
                    period: Duration::from_millis(ms.round() as u64),
                    heartbeat: Duration::from_secs_f64(heartbeat),
                    heartbeat_timeout: Duration::from_secs_f64(3.0 * heartbeat).max(wait),
                    timeout: open_timeout,
                    increments_per_unit: inc,
                };
                let mut d = Cia402::connect(bus, cfg)
                    .map_err(|e| err(&format!("does not answer ({e})")))?;
                let fb = d
                    .enable(50)
                    .map_err(|e| err(&format!("not enabled ({e})")))?;
                let _ = (j, fb);
                // from now on a cycle's answer is awaited for `timeout`
                d.set_timeout(wait);
                drives.push(d);
            }
            let name = format!("cia402 nodes {nodes:?}");
            (Device::Cia402 { drives, nodes }, name)
        }
        other => {
            return Err(cx.err(
                "hardware.robot.device",
                format!("unknown device `{other}`: one of ur, cia402"),
            ))
        }
    };
    let mut p = HardwareRobotPlant {
        inner,
        device,
        name,
        timeout,
        wait,
        dt,
        k: 0,
        q: m0.q,
        qd: SVector::zeros(),
        fresh: None,
        last_state: None,
        rehearsal: coupling.map(|coupling| Rehearsal {
            handles,
            coupling,
            fault,
        }),
        sent: 0,
        health: "ok".into(),
    };
    if let Device::Cia402 { drives, .. } = &mut p.device {
        for (j, d) in drives.iter().enumerate() {
            if let Some(fb) = d.last() {
                p.q[j] = fb.position;
            }
        }
        // the drives hold their position now: their answers are what the
        // loop starts from
        p.fresh = Some(0);
        p.last_state = Some(Instant::now());
    }
    if let Some(r) = &p.rehearsal {
        r.coupling.set_stepping(true);
    }
    // the first state must come now: a wrong address is a configuration error
    p.feedback(open_timeout).map_err(|e| {
        cx.err(
            "hardware.robot.address",
            format!("{}: does not answer ({})", p.name, e.0),
        )
    })?;
    Ok(Box::new(p))
}

impl<const N: usize> HardwareRobotPlant<N> {
    /// This period's joint state from the device (once per period).
    fn feedback(&mut self, first: Duration) -> Result<(), PlantError> {
        if self.fresh == Some(self.k) {
            return Ok(());
        }
        let timeout = if self.last_state.is_none() {
            first
        } else {
            self.wait
        };
        let lockstep = self.rehearsal.is_some();
        let now = self.time();
        let Device::Ur { rtde, .. } = &mut self.device else {
            // a drive's answer comes with its cycle (`advance`)
            return Err(self.fault("no answer from the drives this period"));
        };
        let mut newest: Option<RobotState> = None;
        let deadline = Instant::now() + timeout;
        let r = loop {
            // lock step: the package stamped with this period's time;
            // otherwise the newest one, waiting only if none came yet
            let wait = if lockstep || newest.is_none() && self.fresh.is_none() {
                deadline.saturating_duration_since(Instant::now())
            } else {
                Duration::ZERO
            };
            match rtde.state(wait) {
                Ok(s) => {
                    if lockstep && (s.timestamp - now).abs() > 1e-9 {
                        continue;
                    }
                    newest = Some(s);
                    if lockstep {
                        break Ok(());
                    }
                }
                Err(e) if e.kind() == forcectl_drivers::ErrorKind::Timeout => break Ok(()),
                Err(e) => break Err(e),
            }
        };
        if let Err(e) = r {
            return Err(self.fault(e));
        }
        match newest {
            Some(s) => {
                if s.robot_mode != 7 {
                    return Err(self.fault(format!("robot mode {} (not running: 7)", s.robot_mode)));
                }
                for j in 0..N {
                    self.q[j] = s.q[j];
                    self.qd[j] = s.qd[j];
                }
                self.fresh = Some(self.k);
                self.last_state = Some(Instant::now());
                Ok(())
            }
            None => {
                let age = self
                    .last_state
                    .map_or(timeout, |t| t.elapsed())
                    .as_secs_f64();
                if lockstep || age > self.timeout.as_secs_f64() {
                    let why = format!(
                        "no state for {age:.3} s (timeout {} s)",
                        self.timeout.as_secs_f64()
                    );
                    return Err(self.fault(why));
                }
                // held: the controller streams slower than the loop
                Ok(())
            }
        }
    }

    fn inject(&mut self) {
        let t = self.time();
        if let Some(r) = &self.rehearsal {
            if let Some((f, at)) = r.fault {
                if t >= at - 1e-12 {
                    for h in &r.handles {
                        h.inject(Some(f));
                    }
                }
            }
        }
    }
}

impl<const N: usize> LoopPlant<N> for HardwareRobotPlant<N> {
    fn measure(&mut self) -> Result<Measurement<f64, N>, PlantError> {
        self.inject();
        self.feedback(self.wait)?;
        let mut m = if self.rehearsal.is_some() {
            self.inner.measure()?
        } else {
            // a real robot: the wrench comes from the real sensor around
            // this plant; the inner simulation is not stepped
            let mut m = self.inner.measure()?;
            m.time = self.time();
            m
        };
        m.q = self.q;
        m.qd = self.qd;
        Ok(m)
    }

    fn apply(&mut self, command: &Command<f64, N>) -> Result<(), PlantError> {
        let Some(q) = command.position() else {
            return Err(self
                .fault("takes joint position set-points only (a position-interface controller)"));
        };
        let r = match &mut self.device {
            Device::Ur { rtde, hold } => {
                let mut q6 = *hold;
                q6[..N].copy_from_slice(q.as_slice());
                rtde.command(&q6)
            }
            Device::Cia402 { drives, .. } => drives
                .iter_mut()
                .zip(q.iter())
                .try_for_each(|(d, &x)| d.start_cycle(x)),
        };
        if let Err(e) = r {
            return Err(self.fault(e));
        }
        self.sent += 1;
        Ok(())
    }

    fn advance(&mut self, dt: f64) -> Result<(), PlantError> {
        if let Some(r) = &self.rehearsal {
            // lock step: the set-points the device decoded drive the simulation
            let Some(targets) = r.coupling.wait_targets(self.sent, self.wait) else {
                return Err(self.fault(format!(
                    "the rehearsed device passed no set-point on within {} s",
                    self.wait.as_secs_f64()
                )));
            };
            let q = SVector::<f64, N>::from_column_slice(&targets[..N]);
            self.inner.apply(&Command::Position(q))?;
            self.inner.advance(dt)?;
            let m = self.inner.measure()?;
            r.coupling.publish(
                (self.k + 1) as f64 * self.dt,
                m.q.as_slice(),
                m.qd.as_slice(),
            );
        }
        self.k += 1;
        if let Device::Cia402 { drives, nodes } = &mut self.device {
            let before = self.q;
            let mut err = None;
            for (j, d) in drives.iter_mut().enumerate() {
                match d.finish_cycle() {
                    Ok(fb) => {
                        self.q[j] = fb.position;
                        // the drive's velocity actual value (0x606C), or
                        // for a drive without it the difference of positions
                        self.qd[j] = fb.velocity.unwrap_or((fb.position - before[j]) / dt);
                    }
                    Err(e) => {
                        err = Some(format!("node {}: {e}", nodes[j]));
                        break;
                    }
                }
            }
            if let Some(e) = err {
                return Err(self.fault(e));
            }
            self.fresh = Some(self.k);
            self.last_state = Some(Instant::now());
        }
        Ok(())
    }

    fn truth(&self) -> Option<Truth<f64>> {
        self.rehearsal.as_ref().and_then(|_| self.inner.truth())
    }

    fn set_environment_faults(&mut self, stiffness_factor: f64, surface_present: bool) -> bool {
        self.rehearsal.is_some()
            && self
                .inner
                .set_environment_faults(stiffness_factor, surface_present)
    }
}

impl<const N: usize> Drop for HardwareRobotPlant<N> {
    fn drop(&mut self) {
        if let Some(r) = &self.rehearsal {
            // the simulation steps no more: the drives answer at once
            r.coupling.set_stepping(false);
        }
        match &mut self.device {
            Device::Ur { rtde, .. } => {
                let _ = rtde.pause();
            }
            Device::Cia402 { drives, .. } => {
                for d in drives {
                    let _ = d.disable();
                }
            }
        }
    }
}

/// The SocketCAN interface an address names (`socketcan:can0`).
fn can_interface(address: &str) -> Option<&str> {
    address.strip_prefix("socketcan:")
}

#[cfg(target_os = "linux")]
fn open_socketcan(interface: &str) -> std::io::Result<Box<dyn CanBus + Send>> {
    let bus = forcectl_drivers::io::socketcan::SocketCan::open(interface)?;
    Ok(Box::new(bus))
}

#[cfg(not(target_os = "linux"))]
fn open_socketcan(interface: &str) -> std::io::Result<Box<dyn CanBus + Send>> {
    Err(std::io::Error::new(
        std::io::ErrorKind::Unsupported,
        format!("socketcan `{interface}`: SocketCAN is Linux's"),
    ))
}
