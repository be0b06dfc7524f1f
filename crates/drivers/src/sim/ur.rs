//! A virtual Universal Robots controller: RTDE on TCP, six joints that
//! follow the set-point in input double registers 0..5 (what the URScript
//! `servoj` loop of [`crate::device::rtde::SERVOJ_SCRIPT`] does on a real
//! controller) through forcectl-sim's position servo.

#[allow(unused_imports)]
use std::prelude::rust_2021::*;

use std::io::{self, Read, Write};
use std::net::{Shutdown, SocketAddr, TcpListener, TcpStream};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use forcectl_sim::servo::PositionServo;
use nalgebra::SVector;

use super::{lock, Coupling, Fault, Handle, Shared, Ticker, WrenchCell};
use crate::proto::rtde::{
    self, Decoder, FieldType, Packet, Recipe, Reply, Request, Side, Text, Value,
};

/// How the virtual controller is set up.
#[derive(Debug, Clone, Copy)]
pub struct Config {
    /// TCP address (`127.0.0.1:30004`; port 0: any free one).
    pub bind: SocketAddr,
    /// Joint positions at start, rad.
    pub q0: [f64; 6],
    /// Joint inertias the servo sees, kg·m².
    pub inertia: [f64; 6],
    /// Servo bandwidth, Hz.
    pub bandwidth: f64,
    /// Fastest set-point speed, rad/s.
    pub max_velocity: f64,
    /// Controller version reported.
    pub version: [u32; 4],
}

impl Default for Config {
    fn default() -> Self {
        Self {
            bind: SocketAddr::from(([127, 0, 0, 1], 0)),
            q0: [0.0, -1.57, 1.57, -1.57, -1.57, 0.0],
            inertia: [2.0, 2.0, 1.0, 0.2, 0.2, 0.1],
            bandwidth: 20.0,
            max_velocity: 3.0,
            version: [5, 11, 0, 0],
        }
    }
}

/// The simulated arm's joints, shared with whoever couples the controller
/// to a simulation.
#[derive(Debug, Clone, Default)]
pub struct JointsCell(Arc<Mutex<[f64; 6]>>);

impl JointsCell {
    /// Joint positions, rad.
    pub fn get(&self) -> [f64; 6] {
        *lock(&self.0)
    }
}

struct Arm {
    servo: PositionServo<6>,
    inertia: [f64; 6],
    q: SVector<f64, 6>,
    qd: SVector<f64, 6>,
    setpoint: SVector<f64, 6>,
    target: SVector<f64, 6>,
    time: f64,
}

impl Arm {
    fn step(&mut self, dt: f64) {
        let h = 1.0e-4;
        let steps = ((dt / h).round() as usize).max(1);
        for _ in 0..steps {
            self.servo.track(&mut self.setpoint, &self.target, h);
            let tau = self
                .servo
                .torque(&self.setpoint, &self.q, &self.qd, &SVector::zeros());
            for j in 0..6 {
                self.qd[j] += tau[j] / self.inertia[j] * h;
            }
            self.q += self.qd * h;
        }
        self.time += dt;
    }
}

/// Start the controller; `wrench` is what `actual_TCP_force` reports.
pub fn spawn(config: Config, wrench: WrenchCell) -> io::Result<(Handle, JointsCell)> {
    start(config, wrench, None)
}

/// Start a controller coupled to a simulation someone else steps
/// ([`Coupling`], its first joints; the others stay at `config.q0`): each
/// state published is sent once, as a data package stamped with the
/// simulation's time, and each input package's registers are handed over
/// as the set-point.
pub fn spawn_coupled(
    config: Config,
    wrench: WrenchCell,
    coupling: Coupling,
) -> io::Result<(Handle, JointsCell)> {
    if coupling.get().q.len() > 6 {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            "a UR controller has six joints",
        ));
    }
    start(config, wrench, Some(coupling))
}

fn start(
    config: Config,
    wrench: WrenchCell,
    coupling: Option<Coupling>,
) -> io::Result<(Handle, JointsCell)> {
    let servo = PositionServo::<6>::with_bandwidth(
        &SVector::from(config.inertia),
        config.bandwidth,
        1.0,
        SVector::repeat(config.max_velocity),
    )
    .map_err(|e| io::Error::new(io::ErrorKind::InvalidInput, e.to_string()))?;
    let listener = TcpListener::bind(config.bind)?;
    let addr = listener.local_addr()?;
    listener.set_nonblocking(true)?;
    let shared = Arc::new(Shared::default());
    let s = shared.clone();
    let joints = JointsCell::default();
    *lock(&joints.0) = config.q0;
    let j = joints.clone();
    let q0 = SVector::from(config.q0);
    let mut arm = Arm {
        servo,
        inertia: config.inertia,
        q: q0,
        qd: SVector::zeros(),
        setpoint: q0,
        target: q0,
        time: 0.0,
    };
    let thread = std::thread::Builder::new()
        .name("sim-ur".into())
        .spawn(move || {
            while !s.stopped() {
                match listener.accept() {
                    Ok((stream, _)) => {
                        let _ = session(
                            stream,
                            &mut arm,
                            &config,
                            &wrench,
                            &s,
                            &j,
                            coupling.as_ref(),
                        );
                    }
                    Err(_) => std::thread::sleep(Duration::from_millis(2)),
                }
            }
        })?;
    Ok((Handle::new(shared, thread, addr.to_string()), joints))
}

struct Session {
    outputs: Option<(Recipe, Vec<String>)>,
    inputs: Option<(Recipe, Vec<String>)>,
    frequency: f64,
    running: bool,
    registers: [f64; 48],
}

/// The types of a setup request's `names`, `NOT_FOUND` for one the
/// controller does not have (for inputs: one a client cannot write), and
/// the recipe if all were found. A trailing comma ends the list: ur_rtde
/// sends `"timestamp,actual_q,"`, which a controller takes as two names
/// (an extra `NOT_FOUND` there makes ur_rtde read past its list of names).
fn setup(names: &str, id: u8, inputs: bool) -> (String, Option<(Recipe, Vec<String>)>) {
    let names = names.strip_suffix(',').unwrap_or(names);
    let names: Vec<String> = names.split(',').map(|n| n.trim().to_string()).collect();
    let mut types = Vec::new();
    let mut ok = Vec::new();
    for n in &names {
        let found = if inputs {
            rtde::input_only_type(n)
                .or_else(|| rtde::variable_type(n).filter(|_| n.starts_with("input_")))
        } else {
            rtde::variable_type(n)
        };
        match found {
            Some(t) => {
                types.push(t.name());
                ok.push(t);
            }
            None => types.push("NOT_FOUND"),
        }
    }
    let recipe = (ok.len() == names.len())
        .then(|| Recipe::new(id, &ok).ok())
        .flatten();
    (types.join(","), recipe.map(|r| (r, names)))
}

fn output(name: &str, arm: &Arm, wrench: &[f64; 6], regs: &[f64; 48]) -> Value {
    let v6 = |v: &SVector<f64, 6>| Value::Vector6([v[0], v[1], v[2], v[3], v[4], v[5]]);
    match name {
        "timestamp" => Value::F64(arm.time),
        "actual_q" => v6(&arm.q),
        "actual_qd" => v6(&arm.qd),
        "target_q" => v6(&arm.setpoint),
        "actual_TCP_force" | "ft_raw_wrench" => Value::Vector6(*wrench),
        "robot_mode" => Value::I32(7),
        "safety_mode" | "safety_status" => Value::I32(1),
        "runtime_state" => Value::U32(2),
        "speed_scaling" | "target_speed_fraction" | "speed_slider_fraction" => Value::F64(1.0),
        _ => {
            if let Some(i) = name
                .strip_prefix("input_double_register_")
                .and_then(|n| n.parse::<usize>().ok())
            {
                return Value::F64(regs.get(i).copied().unwrap_or(0.0));
            }
            Value::zero(rtde::variable_type(name).unwrap_or(FieldType::F64))
        }
    }
}

fn session(
    mut stream: TcpStream,
    arm: &mut Arm,
    config: &Config,
    wrench: &WrenchCell,
    shared: &Shared,
    joints: &JointsCell,
    coupling: Option<&Coupling>,
) -> io::Result<()> {
    stream.set_nodelay(true)?;
    stream.set_nonblocking(false)?;
    let mut dec = Decoder::<8192>::new(Side::Controller);
    let mut s = Session {
        outputs: None,
        inputs: None,
        frequency: 125.0,
        running: false,
        registers: [0.0; 48],
    };
    let mut ticker = Ticker::new(Duration::from_secs_f64(1.0 / s.frequency));
    let mut buf = [0u8; 4096];
    let mut out = vec![0u8; 8192];
    // the state published last is sent first
    let mut sent = coupling.map_or(0, |c| c.get().published.saturating_sub(1));
    loop {
        if shared.stopped() {
            return Ok(());
        }
        match shared.fault() {
            Some(Fault::Close) => {
                let _ = stream.shutdown(Shutdown::Both);
                return Ok(());
            }
            Some(Fault::Silent) => {
                std::thread::sleep(Duration::from_millis(2));
                continue;
            }
            _ => {}
        }
        // socket timeouts are rounded to the kernel's tick: read without
        // blocking, sleep (a high-resolution timer) until the next package
        let fresh = match coupling {
            // lock step: woken by a new state, or soon to read set-points
            Some(c) => c.wait_published(sent, Duration::from_micros(100), shared),
            None => {
                if !ticker.due_soon() {
                    std::thread::sleep(ticker.until().min(Duration::from_millis(1)));
                }
                None
            }
        };
        stream.set_nonblocking(true)?;
        let r = stream.read(&mut buf);
        stream.set_nonblocking(false)?;
        match r {
            Ok(0) => return Ok(()),
            Ok(n) => {
                let mut at = 0;
                while at < n {
                    at += dec.feed(&buf[at..n]);
                    while let Some(p) = dec.next_packet() {
                        let Ok(Packet::Request(r)) = p else { continue };
                        let len = match r {
                            Request::ProtocolVersion(v) => {
                                Reply::ProtocolVersion(v == rtde::PROTOCOL_VERSION).encode(&mut out)
                            }
                            Request::ControllerVersion => {
                                Reply::ControllerVersion(config.version).encode(&mut out)
                            }
                            Request::SetupOutputs { frequency, names } => {
                                let (types, recipe) = setup(names, 1, false);
                                if frequency.is_finite() && frequency > 0.0 && frequency <= 500.0 {
                                    s.frequency = frequency;
                                }
                                s.outputs = recipe;
                                Reply::Setup {
                                    kind: rtde::SETUP_OUTPUTS,
                                    recipe: 1,
                                    types: &types,
                                }
                                .encode(&mut out)
                            }
                            Request::SetupInputs(names) => {
                                let (types, recipe) = setup(names, 2, true);
                                s.inputs = recipe;
                                Reply::Setup {
                                    kind: rtde::SETUP_INPUTS,
                                    recipe: 2,
                                    types: &types,
                                }
                                .encode(&mut out)
                            }
                            Request::Start => {
                                s.running = s.outputs.is_some();
                                ticker = Ticker::new(Duration::from_secs_f64(1.0 / s.frequency));
                                Reply::Started(s.running).encode(&mut out)
                            }
                            Request::Pause => {
                                s.running = false;
                                Reply::Paused(true).encode(&mut out)
                            }
                            Request::Data { recipe, fields } => {
                                if let Some((r, names)) = &s.inputs {
                                    let mut v = vec![Value::U8(0); names.len()];
                                    if recipe == r.id && r.decode(fields, &mut v).is_ok() {
                                        for (n, v) in names.iter().zip(&v) {
                                            if let (Some(i), Value::F64(x)) = (
                                                n.strip_prefix("input_double_register_")
                                                    .and_then(|i| i.parse::<usize>().ok()),
                                                v,
                                            ) {
                                                if let Some(slot) = s.registers.get_mut(i) {
                                                    *slot = *x;
                                                }
                                            }
                                        }
                                        for j in 0..6 {
                                            if s.registers[j].is_finite() {
                                                arm.target[j] = s.registers[j];
                                            }
                                        }
                                        if let Some(c) = coupling {
                                            let n = c.get().q.len();
                                            c.receive(0, &s.registers[..n]);
                                        }
                                    }
                                }
                                continue;
                            }
                            Request::Text(_) => continue,
                        };
                        if let Ok(n) = len {
                            stream.write_all(&out[..n])?;
                        }
                    }
                }
            }
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                ) => {}
            Err(e) => return Err(e),
        }
        match (coupling, fresh) {
            // a state is sent once the session runs
            (Some(_), None) => continue,
            (Some(_), Some(_)) if !s.running => continue,
            (Some(_), Some(state)) => {
                sent = state.published;
                for (j, (&q, &qd)) in state.q.iter().zip(&state.qd).enumerate() {
                    arm.q[j] = q;
                    arm.qd[j] = qd;
                }
                arm.time = state.time;
            }
            (None, _) => {
                if !ticker.due() {
                    continue;
                }
                arm.step(1.0 / s.frequency);
            }
        }
        *lock(&joints.0) = [arm.q[0], arm.q[1], arm.q[2], arm.q[3], arm.q[4], arm.q[5]];
        if !s.running {
            continue;
        }
        let Some((r, names)) = &s.outputs else {
            continue;
        };
        let w = wrench.get();
        let values: Vec<Value> = names
            .iter()
            .map(|n| output(n, arm, &w, &s.registers))
            .collect();
        let n = match shared.fault() {
            Some(Fault::Corrupt) => {
                // a data package one byte short of its recipe
                let n = r.encode(&values, &mut out).unwrap_or(0);
                if n > 4 {
                    let m = (n - 1) as u16;
                    out[..2].copy_from_slice(&m.to_be_bytes());
                }
                n.saturating_sub(1)
            }
            Some(Fault::DeviceFault) => Reply::Text(Text {
                message: "protective stop",
                source: "sim",
                level: 1,
            })
            .encode(&mut out)
            .unwrap_or(0),
            _ => r.encode(&values, &mut out).unwrap_or(0),
        };
        stream.write_all(&out[..n])?;
    }
}
