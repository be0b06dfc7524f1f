//! A Universal Robots controller through RTDE: state feedback (output
//! recipe) and joint set-points (input recipe, six double registers that a
//! URScript `servoj` loop on the controller reads: [`SERVOJ_SCRIPT`]).

#[allow(unused_imports)]
use std::prelude::rust_2021::*;
#[allow(unused_imports)]
use std::{format, vec};

use std::io::{self, Write};
use std::net::{SocketAddr, TcpStream};
use std::time::{Duration, Instant};

use super::left;
use crate::error::{Error, ErrorKind, Result};
use crate::io::{kind_of, Transport};
use crate::proto::rtde::{self, Decoder, Packet, Recipe, Reply, Request, Side, Value};

/// The outputs read each cycle, in this order.
pub const OUTPUTS: &str = "timestamp,actual_q,actual_qd,actual_TCP_force,robot_mode";
/// The inputs written each cycle: the joint set-point, rad.
pub const INPUTS: &str = "input_double_register_0,input_double_register_1,input_double_register_2,input_double_register_3,input_double_register_4,input_double_register_5";

/// The URScript program that makes a controller follow the set-point in
/// the input registers (send it to port 30002 with [`send_script`]).
pub const SERVOJ_SCRIPT: &str = "def forcectl_servo():\n  while True:\n    q = [read_input_float_register(0), read_input_float_register(1), read_input_float_register(2), read_input_float_register(3), read_input_float_register(4), read_input_float_register(5)]\n    servoj(q, t=0.008, lookahead_time=0.1, gain=300)\n  end\nend\n";

/// The robot's state from one data package.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotState {
    /// Controller time, s.
    pub timestamp: f64,
    /// Joint positions, rad.
    pub q: [f64; 6],
    /// Joint velocities, rad/s.
    pub qd: [f64; 6],
    /// TCP wrench in the base frame, N and N·m.
    pub tcp_force: [f64; 6],
    /// Robot mode (7: running).
    pub robot_mode: i32,
}

/// An RTDE session, started.
#[derive(Debug)]
pub struct Rtde<T: Transport = TcpStream> {
    transport: T,
    decoder: Decoder<4096>,
    outputs: Recipe,
    inputs: Recipe,
    version: [u32; 4],
    timeout: Duration,
}

impl Rtde<TcpStream> {
    /// Connect to the controller at `addr` (port 30004) and start a session
    /// at `frequency` Hz.
    pub fn connect(addr: SocketAddr, frequency: f64, timeout: Duration) -> io::Result<Self> {
        let s = TcpStream::connect_timeout(&addr, timeout)?;
        s.set_nodelay(true)?;
        Self::start(s, frequency, timeout).map_err(|e| io::Error::other(e.to_string()))
    }
}

impl<T: Transport> Rtde<T> {
    /// Negotiate protocol version 2, read the controller version, set up
    /// [`OUTPUTS`] at `frequency` Hz and [`INPUTS`], and start.
    pub fn start(transport: T, frequency: f64, timeout: Duration) -> Result<Self> {
        if !(frequency.is_finite() && frequency > 0.0) {
            return Err(Error::new(
                ErrorKind::Config,
                "rtde: frequency must be positive",
            ));
        }
        let placeholder = Recipe::new(0, &[rtde::FieldType::U8])?;
        let mut s = Self {
            transport,
            decoder: Decoder::new(Side::Client),
            outputs: placeholder,
            inputs: placeholder,
            version: [0; 4],
            timeout,
        };
        match s.ask(&Request::ProtocolVersion(rtde::PROTOCOL_VERSION))? {
            Answer::Flag(true) => {}
            _ => {
                return Err(Error::new(
                    ErrorKind::Device,
                    "rtde: protocol version 2 refused",
                ))
            }
        }
        match s.ask(&Request::ControllerVersion)? {
            Answer::Version(v) => s.version = v,
            _ => {
                return Err(Error::new(
                    ErrorKind::UnexpectedReply,
                    "rtde: controller version",
                ))
            }
        }
        s.outputs = match s.ask(&Request::SetupOutputs {
            frequency,
            names: OUTPUTS,
        })? {
            Answer::Recipe(r) => r,
            _ => {
                return Err(Error::new(
                    ErrorKind::UnexpectedReply,
                    "rtde: setup outputs",
                ))
            }
        };
        s.inputs = match s.ask(&Request::SetupInputs(INPUTS))? {
            Answer::Recipe(r) => r,
            _ => return Err(Error::new(ErrorKind::UnexpectedReply, "rtde: setup inputs")),
        };
        match s.ask(&Request::Start)? {
            Answer::Flag(true) => {}
            _ => return Err(Error::new(ErrorKind::Device, "rtde: start refused")),
        }
        Ok(s)
    }

    /// The controller's version: major, minor, bugfix, build.
    pub fn controller_version(&self) -> [u32; 4] {
        self.version
    }

    fn send(&mut self, r: &Request) -> Result<()> {
        let mut b = [0u8; 1024];
        let n = r.encode(&mut b)?;
        self.transport
            .send(&b[..n])
            .map_err(|e| Error::new(kind_of(&e), "rtde: send"))
    }

    fn ask(&mut self, r: &Request) -> Result<Answer> {
        self.send(r)?;
        let want = match r {
            Request::ProtocolVersion(_) => rtde::REQUEST_PROTOCOL_VERSION,
            Request::ControllerVersion => rtde::GET_CONTROLLER_VERSION,
            Request::SetupOutputs { .. } => rtde::SETUP_OUTPUTS,
            Request::SetupInputs(_) => rtde::SETUP_INPUTS,
            Request::Start => rtde::START,
            _ => rtde::PAUSE,
        };
        let deadline = Instant::now() + self.timeout;
        loop {
            if let Some(a) = self.poll(want)? {
                return Ok(a);
            }
            self.fill(deadline)?;
        }
    }

    fn fill(&mut self, deadline: Instant) -> Result<()> {
        let mut b = [0u8; 2048];
        let n = self
            .transport
            .recv(&mut b, left(deadline))
            .map_err(|e| Error::new(kind_of(&e), "rtde: receive"))?;
        let mut at = 0;
        while at < n {
            let k = self.decoder.feed(&b[at..n]);
            at += k;
            if k == 0 {
                return Err(Error::new(
                    ErrorKind::BufferTooSmall,
                    "rtde: receive buffer",
                ));
            }
        }
        Ok(())
    }

    /// The answer of type `want` if a whole packet is buffered; text
    /// messages are skipped, errors returned.
    fn poll(&mut self, want: u8) -> Result<Option<Answer>> {
        let (outputs, inputs) = (self.outputs, self.inputs);
        while let Some(p) = self.decoder.next_packet() {
            let Packet::Reply(r) = p? else { continue };
            let a = match r {
                Reply::ProtocolVersion(ok) if want == rtde::REQUEST_PROTOCOL_VERSION => {
                    Answer::Flag(ok)
                }
                Reply::Started(ok) if want == rtde::START => Answer::Flag(ok),
                Reply::Paused(ok) if want == rtde::PAUSE => Answer::Flag(ok),
                Reply::ControllerVersion(v) if want == rtde::GET_CONTROLLER_VERSION => {
                    Answer::Version(v)
                }
                Reply::Setup {
                    kind,
                    recipe,
                    types,
                } if kind == want => Answer::Recipe(Recipe::from_setup_reply(recipe, types)?),
                Reply::Data { recipe, fields } if want == rtde::DATA_PACKAGE => {
                    if recipe != outputs.id {
                        return Err(Error::new(
                            ErrorKind::UnexpectedReply,
                            "rtde: data package of another recipe",
                        ));
                    }
                    let mut v = [Value::U8(0); 5];
                    outputs.decode(fields, &mut v)?;
                    Answer::State(state(&v)?)
                }
                Reply::Text(t) if t.level <= 1 => {
                    return Err(
                        Error::new(ErrorKind::Device, "rtde: controller error message")
                            .with_code(t.level as u32),
                    );
                }
                _ => continue,
            };
            let _ = inputs;
            return Ok(Some(a));
        }
        Ok(None)
    }

    /// The next state the controller sends, waiting at most `timeout`.
    pub fn state(&mut self, timeout: Duration) -> Result<RobotState> {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(Answer::State(s)) = self.poll(rtde::DATA_PACKAGE)? {
                return Ok(s);
            }
            self.fill(deadline).map_err(|e| {
                if e.kind() == ErrorKind::Timeout {
                    Error::new(ErrorKind::Timeout, "rtde: no data package")
                } else {
                    e
                }
            })?;
        }
    }

    /// Send the joint set-point `q`, rad.
    pub fn command(&mut self, q: &[f64; 6]) -> Result<()> {
        let v = q.map(Value::F64);
        let mut b = [0u8; 128];
        let n = self.inputs.encode(&v, &mut b)?;
        self.transport
            .send(&b[..n])
            .map_err(|e| Error::new(kind_of(&e), "rtde: send set-point"))
    }

    /// Pause the session.
    pub fn pause(&mut self) -> Result<()> {
        self.send(&Request::Pause)
    }
}

enum Answer {
    Flag(bool),
    Version([u32; 4]),
    Recipe(Recipe),
    State(RobotState),
}

fn state(v: &[Value; 5]) -> Result<RobotState> {
    match v {
        [Value::F64(t), Value::Vector6(q), Value::Vector6(qd), Value::Vector6(f), Value::I32(m)] => {
            Ok(RobotState {
                timestamp: *t,
                q: *q,
                qd: *qd,
                tcp_force: *f,
                robot_mode: *m,
            })
        }
        _ => Err(Error::new(
            ErrorKind::UnexpectedReply,
            "rtde: output recipe types",
        )),
    }
}

/// Send a URScript program to the controller's primary interface (port
/// 30002).
pub fn send_script(addr: SocketAddr, script: &str, timeout: Duration) -> io::Result<()> {
    let mut s = TcpStream::connect_timeout(&addr, timeout)?;
    s.write_all(script.as_bytes())?;
    s.flush()
}
