//! `[hardware]`: devices that take the place of simulated parts. Any part
//! not named stays simulated.
//!
//! ```toml
//! [hardware.sensor]
//! device = "netft"              # or "ft300"
//! address = "192.168.1.1"       # netft: HOST[:PORT] (49152); ft300: a serial port
//! timeout = 0.05                # s without a new sample before the run stops
//! tare = true                   # zero the sensor on its first sample (core's Tare)
//! # netft: counts per N and per N·m; without them, read from the sensor's
//! # http://HOST/netftapi2.xml
//! counts_per_force = 1000000
//! counts_per_torque = 1000000
//! # the wrench from the device's six values, f = M·v + c ([LlamaPA10]
//! # eq. (7.11)); default the identity (Net F/T and FT 300 report N, N·m)
//! calibration = { matrix = [[...6 values...], ...6 rows...], offset = [0, 0, 0, 0, 0, 0] }
//! tool = { mass = 0.5, com = [0.0, 0.0, 0.05] }  # kg; m, sensor frame
//! mount = [0.0, 0.0, 0.0]       # rad: the sensor in the robot's last frame (roll, pitch, yaw)
//! gravity = [0.0, 0.0, -9.81]   # m/s², base frame (default −y for planar arms, −z otherwise)
//! frame = "sensor"              # the device reports in its own frame ("base": in the robot's)
//! ```
//!
//! Each sample goes through core's [`forcectl_core::ft`]: the calibration,
//! then (on the first sample, with `tare`) the tare, captured with the
//! tool's weight at that moment left out (`Tare::capture(reading,
//! tool_load)`), then the tool's weight removed (`ToolGravity::compensate`)
//! at the sensor's orientation: the robot's forward kinematics (the
//! tool's orientation, or a planar arm's last link) at the measured joint
//! positions, times `mount`. The result is turned into the base frame,
//! where the robot models take the wrench (torques about the sensor's
//! origin). So a tool turned after the tare shows no phantom force.
//!
//! `address = "rehearse"` runs the device's simulator in-process and feeds
//! it the simulated sensor's reading each period: the whole device path
//! (socket or pty, protocol, driver, timeouts) with the simulator's
//! physics, to rehearse a run before the hardware is there.
//! `rehearse_fault = { kind = "silent", at = 0.5 }` (kinds: silent,
//! corrupt, device_fault) makes the rehearsed device fail at that time.
//! A rehearsed sensor is mounted as described: it reports the simulated
//! wrench in its own frame (at the orientation of the simulated robot),
//! with the weight of `tool` (or of `rehearse_tool`, a tool the plant is
//! not told of) and, with a `calibration`, as the values it came from.
//!
//! With hardware the loop is paced to the wall clock (as `run.realtime`).
//! The sensor is sampled and held: each period takes the newest sample
//! without waiting; a sensor silent (or only corrupt) for longer than
//! `timeout`, a fault status, or a closed connection stops the run (exit
//! code 3) with the reason, the log kept up to that period.

use std::net::{SocketAddr, ToSocketAddrs, UdpSocket};
use std::time::{Duration, Instant};

use forcectl_config::ConfigError;
use forcectl_core::plant::{Command, Measurement, Truth};
use forcectl_drivers::device::ft300::Ft300;
use forcectl_drivers::device::netft::{fetch_scale, NetFt};
use forcectl_drivers::device::FtReading;
use forcectl_drivers::io::serial::{self, TTYPort};
use forcectl_drivers::proto::netft::Scale;
use forcectl_drivers::sim::{self, Fault, WrenchCell};
use forcectl_drivers::ErrorKind;
use nalgebra::SVector;
use serde::Deserialize;

use crate::context::Ctx;
use crate::controllers::Interface;
use crate::plant::{Kinematics, LoopPlant, PlantError};

mod robot;
mod wrench;

/// The least wall-clock time a rehearsal's answers are awaited: its
/// silences count in simulated time, and a loaded machine may leave a
/// simulator thread unscheduled for longer than a device timeout.
pub(crate) const REHEARSAL_WAIT: Duration = Duration::from_secs(2);
pub use robot::{Addresses, HardwareRobotPlant, RobotDeviceSpec};
pub use wrench::{CalibrationSpec, ToolSpec};
use wrench::{PathSpec, SharedKinematics, WrenchPath};

/// The `[hardware]` table.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HardwareSpec {
    /// A force/torque sensor in place of the simulated one.
    #[serde(default)]
    pub sensor: Option<SensorDeviceSpec>,
    /// A robot in place of the simulated one.
    #[serde(default)]
    pub robot: Option<RobotDeviceSpec>,
}

/// `[hardware.sensor]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorDeviceSpec {
    /// `netft` or `ft300`.
    pub device: String,
    /// netft: `HOST[:PORT]`; ft300: a serial port; `rehearse`: an
    /// in-process simulator.
    pub address: String,
    /// Longest time without a new sample, s (default: 20 control periods,
    /// at least 50 ms: a loop without real-time scheduling stalls for
    /// milliseconds now and then).
    #[serde(default)]
    pub timeout: Option<f64>,
    /// Zero the sensor on its first sample.
    #[serde(default)]
    pub tare: bool,
    /// netft: counts per N (`cfgcpf` for a sensor set to N).
    #[serde(default)]
    pub counts_per_force: Option<f64>,
    /// netft: counts per N·m.
    #[serde(default)]
    pub counts_per_torque: Option<f64>,
    /// netft: the port of the sensor's web server, for netftapi2.xml.
    #[serde(default = "default_http_port")]
    pub http_port: u16,
    /// A rehearsed device fails at this time.
    #[serde(default)]
    pub rehearse_fault: Option<RehearseFault>,
    /// The map from the device's six values to the wrench (default: the
    /// identity: Net F/T and FT 300 report N and N·m).
    #[serde(default)]
    pub calibration: Option<CalibrationSpec>,
    /// The tool hanging on the sensor, whose weight is removed.
    #[serde(default)]
    pub tool: Option<ToolSpec>,
    /// The sensor's orientation in the robot's last frame, roll, pitch,
    /// yaw, rad (default: aligned).
    #[serde(default)]
    pub mount: Option<Vec<f64>>,
    /// Gravity in the robot's base frame, m/s² (default: −9.81 along y for
    /// a planar arm, along z for the others).
    #[serde(default)]
    pub gravity: Option<Vec<f64>>,
    /// `sensor` (default: the device reports in its own frame, turning
    /// with the tool) or `base` (in the robot's base frame).
    #[serde(default)]
    pub frame: Option<String>,
    /// The tool a rehearsed sensor carries (default: `tool`).
    #[serde(default)]
    pub rehearse_tool: Option<ToolSpec>,
}

fn default_http_port() -> u16 {
    80
}

/// A fault of a rehearsed device.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RehearseFault {
    /// `silent`, `corrupt` or `device_fault`.
    pub kind: String,
    /// When, s.
    pub at: f64,
}

enum Sensor {
    NetFt(NetFt<UdpSocket>),
    Ft300(Box<Ft300<TTYPort>>),
}

impl Sensor {
    fn read(&mut self, timeout: Duration) -> Result<FtReading, forcectl_drivers::Error> {
        match self {
            Sensor::NetFt(s) => s.read(timeout),
            Sensor::Ft300(s) => s.read(timeout),
        }
    }
}

/// A rehearsal: the simulator and what it is fed.
struct Rehearsal {
    handle: sim::Handle,
    cell: WrenchCell,
    fault: Option<(Fault, f64)>,
    /// The simulator sends one sample per wrench set, numbered with its
    /// version (netft): each period reads the sample of its own wrench.
    lockstep: bool,
    /// The simulator sends a sample every `n` wrenches set, at its own
    /// rate in simulated time (ft300): those periods read it, the others
    /// hold the last.
    every: Option<u32>,
}

/// A plant whose force sensor is a device: the rest is `inner`.
pub struct HardwareSensorPlant<const N: usize> {
    inner: Box<dyn LoopPlant<N>>,
    sensor: Sensor,
    name: String,
    timeout: Duration,
    /// Wall-clock wait for a sample: the timeout, or for a rehearsal at
    /// least [`REHEARSAL_WAIT`].
    wait: Duration,
    /// Calibration, tare, tool gravity, frame.
    path: WrenchPath<N>,
    last: Option<(FtReading, Instant)>,
    /// The simulated time of the last sample.
    last_time: f64,
    last_error: Option<forcectl_drivers::Error>,
    rehearsal: Option<Rehearsal>,
    time: f64,
    started: bool,
}

/// A plant with devices in it, and the robot's kinematics shared with it.
pub type WithDevices<const N: usize> = (Box<dyn LoopPlant<N>>, Box<dyn Kinematics<N>>);

/// The plant `inner` with the devices of `spec` in place of its parts;
/// devices are opened (and must answer) here, so a wrong address is a
/// configuration error naming its key. The robot's `kinematics` give the
/// sensor's orientation; they come back shared with the plant.
pub fn plant<const N: usize>(
    cx: &Ctx,
    spec: &HardwareSpec,
    inner: Box<dyn LoopPlant<N>>,
    kinematics: Box<dyn Kinematics<N>>,
    dt: f64,
    interface: Interface,
) -> Result<WithDevices<N>, ConfigError> {
    let inner = match &spec.robot {
        Some(r) => {
            if interface != Interface::Position {
                return Err(cx.err(
                    "hardware.robot",
                    format!("{} takes joint position set-points; the controller commands torques (use a position-interface kind: admittance, fuzzy_pi, force_p, contour_force)", r.device),
                ));
            }
            let real_sensor = spec
                .sensor
                .as_ref()
                .is_some_and(|s| s.address != "rehearse");
            robot::plant(cx, r, inner, dt, real_sensor)?
        }
        None => inner,
    };
    let Some(s) = &spec.sensor else {
        return Ok((inner, kinematics));
    };
    let kinematics = SharedKinematics::new(kinematics);
    let shared = kinematics.clone_box();
    let path = WrenchPath::new(
        cx,
        &PathSpec {
            calibration: s.calibration.as_ref(),
            tool: s.tool.as_ref(),
            rehearse_tool: s.rehearse_tool.as_ref(),
            mount: s.mount.as_deref(),
            gravity: s.gravity.as_deref(),
            frame: s.frame.as_deref(),
            tare: s.tare,
        },
        kinematics,
        &SVector::zeros(),
    )?;
    let rehearse = s.address == "rehearse";
    if !rehearse && s.rehearse_tool.is_some() {
        return Err(cx.err(
            "hardware.sensor.rehearse_tool",
            "only for address = \"rehearse\" (a real sensor carries the real tool)",
        ));
    }
    let mount = path.rehearsal_mount();
    let timeout = match s.timeout {
        Some(t) => cx.positive("hardware.sensor.timeout", t)?,
        None => (20.0 * dt).max(0.05),
    };
    let timeout = Duration::from_secs_f64(timeout);
    let wait = if s.address == "rehearse" {
        timeout.max(REHEARSAL_WAIT)
    } else {
        timeout
    };
    // the first sample may take longer (a stream being stopped and started)
    let open_timeout = wait.max(Duration::from_millis(500));
    let fault = match &s.rehearse_fault {
        None => None,
        Some(f) => {
            let kind = fault_kind(cx, "hardware.sensor.rehearse_fault.kind", &f.kind, false)?;
            if s.address != "rehearse" {
                return Err(cx.err(
                    "hardware.sensor.rehearse_fault",
                    "only for address = \"rehearse\" (a real device fails by itself)",
                ));
            }
            Some((
                kind,
                cx.non_negative("hardware.sensor.rehearse_fault.at", f.at)?,
            ))
        }
    };
    let cell = WrenchCell::default();
    // a rehearsed FT 300 streams at its ~100 Hz in simulated time
    let every = (rehearse && s.device == "ft300").then(|| {
        let rate = sim::ft300::Config::default().rate;
        ((1.0 / (rate * dt)).round() as u32).max(1)
    });
    let (sensor, rehearsal, name) = match s.device.as_str() {
        "netft" => {
            let scale = netft_scale(cx, s, rehearse, open_timeout)?;
            let (addr, handle) = if rehearse {
                let cfg = sim::netft::Config {
                    rate: 1.0 / dt,
                    scale,
                    lockstep: true,
                    mount,
                    ..Default::default()
                };
                let (h, _) = sim::netft::spawn(cfg, cell.clone()).map_err(|e| {
                    cx.err("hardware.sensor.address", format!("netft rehearsal: {e}"))
                })?;
                let a: SocketAddr = h.address.parse().map_err(|e| {
                    cx.err("hardware.sensor.address", format!("netft rehearsal: {e}"))
                })?;
                (a, Some(h))
            } else {
                (
                    socket_addr(
                        cx,
                        "hardware.sensor.address",
                        &s.address,
                        forcectl_drivers::proto::netft::PORT,
                    )?,
                    None,
                )
            };
            let name = format!("netft {addr}");
            let d = NetFt::connect(addr, scale)
                .map_err(|e| cx.err("hardware.sensor.address", format!("{name}: {e}")))?;
            (Sensor::NetFt(d), handle, name)
        }
        "ft300" => {
            if s.counts_per_force.is_some() || s.counts_per_torque.is_some() {
                return Err(cx.err(
                    "hardware.sensor.counts_per_force",
                    "netft only: the FT 300 reports N and N·m",
                ));
            }
            let (path, handle) = if rehearse {
                let cfg = sim::ft300::Config {
                    lockstep_every: every,
                    mount,
                    ..Default::default()
                };
                let h = sim::ft300::spawn(cfg, cell.clone()).map_err(|e| {
                    cx.err("hardware.sensor.address", format!("ft300 rehearsal: {e}"))
                })?;
                (h.address.clone(), Some(h))
            } else {
                (s.address.clone(), None)
            };
            let name = format!("ft300 {path}");
            let port = serial::open(&path, forcectl_drivers::proto::ft300::BAUD)
                .map_err(|e| cx.err("hardware.sensor.address", format!("{name}: {e}")))?;
            let d = Ft300::open(port, open_timeout)
                .map_err(|e| cx.err("hardware.sensor.address", format!("{name}: {e}")))?;
            (Sensor::Ft300(Box::new(d)), handle, name)
        }
        other => {
            return Err(cx.err(
                "hardware.sensor.device",
                format!("unknown device `{other}`: one of netft, ft300"),
            ))
        }
    };
    let mut p = HardwareSensorPlant {
        inner,
        sensor,
        name,
        timeout,
        wait,
        path,
        last: None,
        last_time: 0.0,
        last_error: None,
        rehearsal: rehearsal.map(|handle| Rehearsal {
            handle,
            cell,
            fault,
            lockstep: s.device == "netft",
            every,
        }),
        time: 0.0,
        started: false,
    };
    // the device must answer now: a wrong address is a configuration error
    let mut want = None;
    if let Some(r) = &p.rehearsal {
        let m = p.inner.measure().map_err(|e| cx.err("hardware", e))?;
        let v = r
            .cell
            .set_oriented(m.wrench.to_array(), p.path.rotation(&m.q));
        want = r.lockstep.then_some(v);
    }
    let first = p.read_sample(open_timeout, want).map_err(|e| {
        cx.err(
            "hardware.sensor.address",
            format!("{}: does not answer ({e})", p.name),
        )
    })?;
    p.last = Some((first, Instant::now()));
    Ok((Box::new(p), shared))
}

/// The fault of a rehearsal named `kind` (at `key`); `close` for TCP devices.
fn fault_kind(cx: &Ctx, key: &str, kind: &str, tcp: bool) -> Result<Fault, ConfigError> {
    Ok(match kind {
        "silent" => Fault::Silent,
        "corrupt" => Fault::Corrupt,
        "device_fault" => Fault::DeviceFault,
        "close" if tcp => Fault::Close,
        k => {
            let kinds = if tcp {
                "silent, corrupt, device_fault, close"
            } else {
                "silent, corrupt, device_fault"
            };
            return Err(cx.err(key, format!("unknown fault `{k}`: one of {kinds}")));
        }
    })
}

fn socket_addr(
    cx: &Ctx,
    key: &str,
    address: &str,
    default_port: u16,
) -> Result<SocketAddr, ConfigError> {
    let with_port = if address.parse::<SocketAddr>().is_ok()
        || address
            .rsplit_once(':')
            .is_some_and(|(h, p)| !h.contains(':') && p.parse::<u16>().is_ok())
    {
        address.to_string()
    } else {
        format!("{address}:{default_port}")
    };
    with_port
        .to_socket_addrs()
        .map_err(|e| cx.err(key, format!("`{address}`: {e}")))?
        .next()
        .ok_or_else(|| cx.err(key, format!("`{address}`: no address")))
}

fn netft_scale(
    cx: &Ctx,
    s: &SensorDeviceSpec,
    rehearse: bool,
    timeout: Duration,
) -> Result<Scale, ConfigError> {
    match (s.counts_per_force, s.counts_per_torque) {
        (Some(f), Some(t)) => {
            cx.positive("hardware.sensor.counts_per_force", f)?;
            cx.positive("hardware.sensor.counts_per_torque", t)?;
            Scale::si(f, t).map_err(|e| cx.err("hardware.sensor.counts_per_force", e))
        }
        (None, None) if rehearse => {
            Scale::si(1.0e6, 1.0e6).map_err(|e| cx.err("hardware.sensor", e))
        }
        (None, None) => {
            let host = s
                .address
                .rsplit_once(':')
                .map_or(s.address.as_str(), |(h, _)| h);
            fetch_scale(host, s.http_port, timeout).map_err(|e| {
                cx.err(
                    "hardware.sensor.address",
                    format!("netft: counts per unit from netftapi2.xml: {e} (or give counts_per_force and counts_per_torque)"),
                )
            })
        }
        (Some(_), None) => Err(cx.err(
            "hardware.sensor.counts_per_torque",
            "needed with counts_per_force",
        )),
        (None, Some(_)) => Err(cx.err(
            "hardware.sensor.counts_per_force",
            "needed with counts_per_torque",
        )),
    }
}

impl<const N: usize> HardwareSensorPlant<N> {
    fn fault(&self, what: String) -> PlantError {
        PlantError(format!("hardware.sensor ({}): {what}", self.name))
    }

    /// A sample, waiting at most `timeout`; with `want`, the sample of that
    /// number (older ones skipped).
    fn read_sample(
        &mut self,
        timeout: Duration,
        want: Option<u32>,
    ) -> Result<FtReading, forcectl_drivers::Error> {
        let deadline = Instant::now() + timeout;
        loop {
            let s = self
                .sensor
                .read(deadline.saturating_duration_since(Instant::now()))?;
            match want {
                Some(v) if s.sample != Some(v) => continue,
                _ => return Ok(s),
            }
        }
    }
}

impl<const N: usize> LoopPlant<N> for HardwareSensorPlant<N> {
    fn measure(&mut self) -> Result<Measurement<f64, N>, PlantError> {
        let mut m = self.inner.measure()?;
        // the sensor's orientation, from the robot's joints
        let rot = self.path.rotation(&m.q);
        let mut want = None;
        // a lock-step rehearsal: this period's sample is due
        let mut due = false;
        if let Some(r) = &self.rehearsal {
            if let Some((f, at)) = r.fault {
                if self.time >= at - 1e-12 {
                    r.handle.inject(Some(f));
                }
            }
            let v = r.cell.set_oriented(m.wrench.to_array(), rot);
            want = r.lockstep.then_some(v);
            due = r.lockstep || r.every.is_some_and(|n| v.wrapping_sub(1) % n == 0);
        }
        // the first period waits for a fresh sample (opening the log may have
        // taken longer than the timeout), as does each period of a lock-step
        // rehearsal whose sample is due; otherwise samples are held, not
        // awaited
        let wait = if !self.started || due {
            self.wait
        } else {
            Duration::ZERO
        };
        self.started = true;
        match self.read_sample(wait, want) {
            Ok(s) => {
                self.last = Some((s, Instant::now()));
                self.last_time = self.time;
                self.last_error = None;
            }
            // lock step: the due sample did not come within the timeout
            Err(e) if due && e.kind() == ErrorKind::Timeout => {
                return Err(self.fault(format!(
                    "no sample for {} s (timeout {} s)",
                    wait.as_secs_f64(),
                    self.timeout.as_secs_f64()
                )));
            }
            Err(e)
                if matches!(
                    e.kind(),
                    ErrorKind::Timeout | ErrorKind::Checksum | ErrorKind::Length
                ) =>
            {
                if e.kind() != ErrorKind::Timeout {
                    self.last_error = Some(e);
                }
            }
            Err(e) => return Err(self.fault(e.to_string())),
        }
        let Some((sample, at)) = self.last else {
            return Err(self.fault("no sample".into()));
        };
        // a rehearsal runs in lock step with the simulation: its silences
        // are measured in simulated time, whatever the machine's load
        let age = match self.rehearsal {
            Some(_) => Duration::from_secs_f64((self.time - self.last_time).max(0.0)),
            None => at.elapsed(),
        };
        if age > self.timeout {
            let why = match self.last_error {
                Some(e) => format!("only corrupt data for {:.3} s ({e})", age.as_secs_f64()),
                None => format!(
                    "no sample for {:.3} s (timeout {} s)",
                    age.as_secs_f64(),
                    self.timeout.as_secs_f64()
                ),
            };
            return Err(self.fault(why));
        }
        m.wrench = self.path.wrench(sample.wrench, &rot);
        Ok(m)
    }

    fn apply(&mut self, command: &Command<f64, N>) -> Result<(), PlantError> {
        self.inner.apply(command)
    }

    fn advance(&mut self, dt: f64) -> Result<(), PlantError> {
        self.time += dt;
        self.inner.advance(dt)
    }

    fn truth(&self) -> Option<Truth<f64>> {
        // a rehearsal keeps the simulator's truth; a real sensor's world has none
        if self.rehearsal.is_some() {
            self.inner.truth()
        } else {
            None
        }
    }

    fn set_environment_faults(&mut self, stiffness_factor: f64, surface_present: bool) -> bool {
        self.inner
            .set_environment_faults(stiffness_factor, surface_present)
    }
}
