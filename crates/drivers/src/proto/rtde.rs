//! Universal Robots RTDE (Real-Time Data Exchange), TCP port 30004,
//! big-endian, protocol version 2.
//!
//! A packet is `u16 size` (header included), `u8 type`, payload. A client
//! asks for protocol version 2 (`V`), reads the controller's version
//! (`v`), sets up an output recipe (`O`: frequency and variable names; the
//! controller answers with a recipe id and the types, `NOT_FOUND` for a
//! name it does not know) and input recipes (`I`: names; `IN_USE` for a
//! register another client holds), starts (`S`), and then exchanges data
//! packages (`U`: recipe id and the fields in recipe order). `P` pauses;
//! `M` carries a text message.
//!
//! The same type letter goes both ways with different payloads, so a
//! [`Decoder`] is built for one [`Side`]. TCP does not corrupt bytes, but a
//! peer can: a header whose size is under 3 or whose type is unknown is
//! skipped a byte at a time until a plausible header (resynchronisation),
//! and a packet larger than the buffer is skipped whole.
//!
//! Sources: UniversalRobots/RTDE_Python_Client_Library rtde/rtde.py and
//! rtde/serialize.py (packet layouts, version 2 setup payloads); UR's
//! "Real-Time Data Exchange (RTDE) Guide" (variable names and types).

use super::buffer::RxBuffer;
use super::wire::{array, range, Writer};
use crate::error::{Error, ErrorKind, Result};

/// The controller's RTDE port.
pub const PORT: u16 = 30004;
/// The protocol version this codec speaks.
pub const PROTOCOL_VERSION: u16 = 2;
/// Most fields in one recipe (a controller takes more than ur_rtde's
/// default receive recipe of 58 outputs).
pub const MAX_FIELDS: usize = 128;
/// Bytes of a packet header.
pub const HEADER_LEN: usize = 3;

/// `V`: request protocol version.
pub const REQUEST_PROTOCOL_VERSION: u8 = b'V';
/// `v`: get controller version.
pub const GET_CONTROLLER_VERSION: u8 = b'v';
/// `M`: text message.
pub const TEXT_MESSAGE: u8 = b'M';
/// `U`: data package.
pub const DATA_PACKAGE: u8 = b'U';
/// `O`: set up outputs.
pub const SETUP_OUTPUTS: u8 = b'O';
/// `I`: set up inputs.
pub const SETUP_INPUTS: u8 = b'I';
/// `S`: start.
pub const START: u8 = b'S';
/// `P`: pause.
pub const PAUSE: u8 = b'P';

fn known_type(t: u8) -> bool {
    matches!(
        t,
        REQUEST_PROTOCOL_VERSION
            | GET_CONTROLLER_VERSION
            | TEXT_MESSAGE
            | DATA_PACKAGE
            | SETUP_OUTPUTS
            | SETUP_INPUTS
            | START
            | PAUSE
    )
}

/// The type of a recipe field.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FieldType {
    /// `BOOL`, one byte.
    Bool,
    /// `UINT8`.
    U8,
    /// `UINT32`.
    U32,
    /// `UINT64`.
    U64,
    /// `INT32`.
    I32,
    /// `DOUBLE`.
    F64,
    /// `VECTOR3D`.
    Vector3,
    /// `VECTOR6D`.
    Vector6,
    /// `VECTOR6INT32`.
    Vector6I32,
    /// `VECTOR6UINT32`.
    Vector6U32,
}

impl FieldType {
    /// The type's name on the wire.
    pub fn name(self) -> &'static str {
        match self {
            FieldType::Bool => "BOOL",
            FieldType::U8 => "UINT8",
            FieldType::U32 => "UINT32",
            FieldType::U64 => "UINT64",
            FieldType::I32 => "INT32",
            FieldType::F64 => "DOUBLE",
            FieldType::Vector3 => "VECTOR3D",
            FieldType::Vector6 => "VECTOR6D",
            FieldType::Vector6I32 => "VECTOR6INT32",
            FieldType::Vector6U32 => "VECTOR6UINT32",
        }
    }

    /// From its name.
    pub fn from_name(name: &str) -> Option<Self> {
        Some(match name {
            "BOOL" => FieldType::Bool,
            "UINT8" => FieldType::U8,
            "UINT32" => FieldType::U32,
            "UINT64" => FieldType::U64,
            "INT32" => FieldType::I32,
            "DOUBLE" => FieldType::F64,
            "VECTOR3D" => FieldType::Vector3,
            "VECTOR6D" => FieldType::Vector6,
            "VECTOR6INT32" => FieldType::Vector6I32,
            "VECTOR6UINT32" => FieldType::Vector6U32,
            _ => return None,
        })
    }

    /// Bytes on the wire.
    pub fn size(self) -> usize {
        match self {
            FieldType::Bool | FieldType::U8 => 1,
            FieldType::U32 | FieldType::I32 => 4,
            FieldType::U64 | FieldType::F64 => 8,
            FieldType::Vector3 => 24,
            FieldType::Vector6 => 48,
            FieldType::Vector6I32 | FieldType::Vector6U32 => 24,
        }
    }
}

/// The type of a variable the controller offers, for the names forcectl
/// uses and the common ones of UR's guide; `None` for any other name (a
/// controller answers `NOT_FOUND`).
pub fn variable_type(name: &str) -> Option<FieldType> {
    use FieldType::*;
    let register = |prefix: &str, t: FieldType| -> Option<FieldType> {
        let n: u32 = name.strip_prefix(prefix)?.parse().ok()?;
        (n < 48).then_some(t)
    };
    Some(match name {
        "timestamp"
        | "speed_scaling"
        | "target_speed_fraction"
        | "actual_momentum"
        | "actual_main_voltage"
        | "actual_robot_voltage"
        | "actual_robot_current"
        | "actual_execution_time"
        | "standard_analog_input0"
        | "standard_analog_input1"
        | "standard_analog_output0"
        | "standard_analog_output1"
        | "payload" => F64,
        "target_q"
        | "target_qd"
        | "target_qdd"
        | "target_current"
        | "target_moment"
        | "actual_q"
        | "actual_qd"
        | "actual_current"
        | "joint_control_output"
        | "actual_TCP_pose"
        | "actual_TCP_speed"
        | "actual_TCP_force"
        | "target_TCP_pose"
        | "target_TCP_speed"
        | "joint_temperatures"
        | "ft_raw_wrench"
        | "actual_joint_voltage"
        | "actual_current_as_torque"
        | "payload_inertia" => Vector6,
        "actual_tool_accelerometer" | "payload_cog" => Vector3,
        "robot_mode" | "safety_mode" | "safety_status" => I32,
        "joint_mode" => Vector6I32,
        "runtime_state"
        | "robot_status_bits"
        | "safety_status_bits"
        | "output_bit_registers0_to_31"
        | "output_bit_registers32_to_63" => U32,
        "actual_digital_input_bits" | "actual_digital_output_bits" => U64,
        _ => {
            if let Some(t) = input_only_type(name) {
                return Some(t);
            }
            return register("input_double_register_", F64)
                .or_else(|| register("output_double_register_", F64))
                .or_else(|| register("input_int_register_", I32))
                .or_else(|| register("output_int_register_", I32))
                .or_else(|| register("input_bit_register_", Bool))
                .or_else(|| register("output_bit_register_", Bool));
        }
    })
}

/// The type of a variable a client can write that is not an input
/// register (what ur_rtde's `RTDEIOInterface` sets up: masks and values of
/// the digital and analog outputs, the speed slider); `None` otherwise.
pub fn input_only_type(name: &str) -> Option<FieldType> {
    use FieldType::*;
    Some(match name {
        "speed_slider_mask" => U32,
        "speed_slider_fraction" | "standard_analog_output_0" | "standard_analog_output_1" => F64,
        "standard_digital_output_mask"
        | "standard_digital_output"
        | "configurable_digital_output_mask"
        | "configurable_digital_output"
        | "tool_digital_output_mask"
        | "tool_digital_output"
        | "standard_analog_output_mask"
        | "standard_analog_output_type" => U8,
        _ => return None,
    })
}

/// A field's value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value {
    /// `BOOL`.
    Bool(bool),
    /// `UINT8`.
    U8(u8),
    /// `UINT32`.
    U32(u32),
    /// `UINT64`.
    U64(u64),
    /// `INT32`.
    I32(i32),
    /// `DOUBLE`.
    F64(f64),
    /// `VECTOR3D`.
    Vector3([f64; 3]),
    /// `VECTOR6D`.
    Vector6([f64; 6]),
    /// `VECTOR6INT32`.
    Vector6I32([i32; 6]),
    /// `VECTOR6UINT32`.
    Vector6U32([u32; 6]),
}

impl Value {
    /// Its type.
    pub fn field_type(&self) -> FieldType {
        match self {
            Value::Bool(_) => FieldType::Bool,
            Value::U8(_) => FieldType::U8,
            Value::U32(_) => FieldType::U32,
            Value::U64(_) => FieldType::U64,
            Value::I32(_) => FieldType::I32,
            Value::F64(_) => FieldType::F64,
            Value::Vector3(_) => FieldType::Vector3,
            Value::Vector6(_) => FieldType::Vector6,
            Value::Vector6I32(_) => FieldType::Vector6I32,
            Value::Vector6U32(_) => FieldType::Vector6U32,
        }
    }

    /// The zero of type `t`.
    pub fn zero(t: FieldType) -> Self {
        match t {
            FieldType::Bool => Value::Bool(false),
            FieldType::U8 => Value::U8(0),
            FieldType::U32 => Value::U32(0),
            FieldType::U64 => Value::U64(0),
            FieldType::I32 => Value::I32(0),
            FieldType::F64 => Value::F64(0.0),
            FieldType::Vector3 => Value::Vector3([0.0; 3]),
            FieldType::Vector6 => Value::Vector6([0.0; 6]),
            FieldType::Vector6I32 => Value::Vector6I32([0; 6]),
            FieldType::Vector6U32 => Value::Vector6U32([0; 6]),
        }
    }

    fn write(&self, w: &mut Writer<'_>) -> Result<()> {
        fn each<const K: usize, const M: usize>(w: &mut Writer<'_>, v: [[u8; M]; K]) -> Result<()> {
            v.iter().try_for_each(|b| w.put(b))
        }
        match self {
            Value::Bool(b) => w.byte(*b as u8),
            Value::U8(v) => w.byte(*v),
            Value::U32(v) => w.put(&v.to_be_bytes()),
            Value::U64(v) => w.put(&v.to_be_bytes()),
            Value::I32(v) => w.put(&v.to_be_bytes()),
            Value::F64(v) => w.put(&v.to_be_bytes()),
            Value::Vector3(v) => each(w, v.map(f64::to_be_bytes)),
            Value::Vector6(v) => each(w, v.map(f64::to_be_bytes)),
            Value::Vector6I32(v) => each(w, v.map(i32::to_be_bytes)),
            Value::Vector6U32(v) => each(w, v.map(u32::to_be_bytes)),
        }
    }

    fn read(t: FieldType, b: &[u8]) -> Result<Self> {
        if b.len() < t.size() {
            return Err(Error::new(ErrorKind::Length, "rtde: data package field"));
        }
        // `b` holds the whole field: the zero fallbacks are never taken
        let w4 = |i: usize| array::<4>(b, 4 * i).unwrap_or([0; 4]);
        let w8 = |i: usize| array::<8>(b, 8 * i).unwrap_or([0; 8]);
        let first = b.first().copied().unwrap_or(0);
        Ok(match t {
            FieldType::Bool => match first {
                0 => Value::Bool(false),
                1 => Value::Bool(true),
                _ => return Err(Error::new(ErrorKind::Malformed, "rtde: BOOL not 0 or 1")),
            },
            FieldType::U8 => Value::U8(first),
            FieldType::U32 => Value::U32(u32::from_be_bytes(w4(0))),
            FieldType::U64 => Value::U64(u64::from_be_bytes(w8(0))),
            FieldType::I32 => Value::I32(i32::from_be_bytes(w4(0))),
            FieldType::F64 => Value::F64(f64::from_be_bytes(w8(0))),
            FieldType::Vector3 => {
                Value::Vector3(core::array::from_fn(|i| f64::from_be_bytes(w8(i))))
            }
            FieldType::Vector6 => {
                Value::Vector6(core::array::from_fn(|i| f64::from_be_bytes(w8(i))))
            }
            FieldType::Vector6I32 => {
                Value::Vector6I32(core::array::from_fn(|i| i32::from_be_bytes(w4(i))))
            }
            FieldType::Vector6U32 => {
                Value::Vector6U32(core::array::from_fn(|i| u32::from_be_bytes(w4(i))))
            }
        })
    }
}

/// A recipe: its id and its fields' types, in order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Recipe {
    /// The id the controller gave.
    pub id: u8,
    types: [FieldType; MAX_FIELDS],
    len: usize,
}

impl Recipe {
    /// From `types` (at most [`MAX_FIELDS`]).
    pub fn new(id: u8, types: &[FieldType]) -> Result<Self> {
        if types.is_empty() || types.len() > MAX_FIELDS {
            return Err(Error::new(
                ErrorKind::Config,
                "rtde: recipe must have 1 to 128 fields",
            ));
        }
        let mut t = [FieldType::U8; MAX_FIELDS];
        for (d, s) in t.iter_mut().zip(types) {
            *d = *s;
        }
        Ok(Self {
            id,
            types: t,
            len: types.len(),
        })
    }

    /// From the controller's setup reply (comma-separated type names).
    /// `NOT_FOUND` and `IN_USE` are [`ErrorKind::Config`] errors whose code
    /// is the field's position.
    pub fn from_setup_reply(id: u8, types: &str) -> Result<Self> {
        let mut t = [FieldType::U8; MAX_FIELDS];
        let mut n = 0;
        for (i, name) in types.split(',').enumerate() {
            let name = name.trim();
            let ft = match name {
                "NOT_FOUND" => {
                    return Err(Error::new(ErrorKind::Config, "rtde: variable not found")
                        .with_code(i as u32))
                }
                "IN_USE" => {
                    return Err(Error::new(
                        ErrorKind::Config,
                        "rtde: input in use by another client",
                    )
                    .with_code(i as u32))
                }
                _ => FieldType::from_name(name).ok_or(
                    Error::new(ErrorKind::Malformed, "rtde: unknown field type")
                        .with_code(i as u32),
                )?,
            };
            *t.get_mut(n).ok_or(Error::new(
                ErrorKind::Config,
                "rtde: recipe over 128 fields",
            ))? = ft;
            n += 1;
        }
        if id == 0 {
            // the controller gives id 0 with a failed setup
            return Err(Error::new(
                ErrorKind::Device,
                "rtde: setup refused (recipe id 0)",
            ));
        }
        // `n` <= MAX_FIELDS (checked above): the fallback is never taken
        Self::new(id, t.get(..n).unwrap_or(&[]))
    }

    /// The fields' types.
    pub fn types(&self) -> &[FieldType] {
        // `len` <= MAX_FIELDS (`new`): the fallback is never taken
        self.types.get(..self.len).unwrap_or(&[])
    }

    /// Bytes of a data package's fields.
    pub fn payload_len(&self) -> usize {
        self.types().iter().map(|t| t.size()).sum()
    }

    /// The fields of a data package's payload (after the recipe id), into
    /// `out`; the number of fields.
    pub fn decode(&self, fields: &[u8], out: &mut [Value]) -> Result<usize> {
        if fields.len() != self.payload_len() {
            return Err(Error::new(ErrorKind::Length, "rtde: data package length"));
        }
        if out.len() < self.len {
            return Err(Error::new(
                ErrorKind::BufferTooSmall,
                "rtde: data package fields",
            ));
        }
        let mut rest = fields;
        for (t, o) in self.types().iter().zip(out.iter_mut()) {
            let (field, tail) = rest
                .split_at_checked(t.size())
                .ok_or(Error::new(ErrorKind::Length, "rtde: data package length"))?;
            *o = Value::read(*t, field)?;
            rest = tail;
        }
        Ok(self.len)
    }

    /// The data package carrying `values` (in recipe order and types).
    pub fn encode(&self, values: &[Value], out: &mut [u8]) -> Result<usize> {
        if values.len() != self.len
            || values
                .iter()
                .zip(self.types())
                .any(|(v, t)| v.field_type() != *t)
        {
            return Err(Error::new(
                ErrorKind::Malformed,
                "rtde: values do not match the recipe",
            ));
        }
        let size = HEADER_LEN + 1 + self.payload_len();
        let dst = out
            .get_mut(..size)
            .ok_or(Error::new(ErrorKind::BufferTooSmall, "rtde: data package"))?;
        // the values match the recipe, so they fill `dst` exactly
        let mut w = Writer::new(dst, "rtde: data package");
        w.put(&(size as u16).to_be_bytes())?;
        w.put(&[DATA_PACKAGE, self.id])?;
        for v in values {
            v.write(&mut w)?;
        }
        Ok(size)
    }
}

fn packet(kind: u8, parts: &[&[u8]], out: &mut [u8]) -> Result<usize> {
    let size = HEADER_LEN + parts.iter().map(|p| p.len()).sum::<usize>();
    if size > u16::MAX as usize {
        return Err(Error::new(
            ErrorKind::Length,
            "rtde: packet over 65535 bytes",
        ));
    }
    let dst = out
        .get_mut(..size)
        .ok_or(Error::new(ErrorKind::BufferTooSmall, "rtde: packet"))?;
    // `size` is the header and the parts: they fill `dst` exactly
    let mut w = Writer::new(dst, "rtde: packet");
    w.put(&(size as u16).to_be_bytes())?;
    w.byte(kind)?;
    for p in parts {
        w.put(p)?;
    }
    Ok(size)
}

/// What a client sends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Request<'a> {
    /// `V`: use this protocol version.
    ProtocolVersion(u16),
    /// `v`.
    ControllerVersion,
    /// `O`: output recipe at `frequency` Hz of comma-separated `names`.
    SetupOutputs {
        /// Hz.
        frequency: f64,
        /// `"timestamp,actual_q"`.
        names: &'a str,
    },
    /// `I`: input recipe of comma-separated `names`.
    SetupInputs(&'a str),
    /// `S`.
    Start,
    /// `P`.
    Pause,
    /// `U`: an input recipe's data (recipe id, then the fields).
    Data {
        /// The input recipe.
        recipe: u8,
        /// The fields, to decode with the recipe.
        fields: &'a [u8],
    },
    /// `M`.
    Text(Text<'a>),
}

/// A text message (`M`, protocol version 2).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Text<'a> {
    /// The message.
    pub message: &'a str,
    /// Who sent it.
    pub source: &'a str,
    /// 0 exception, 1 error, 2 warning, 3 info.
    pub level: u8,
}

impl Text<'_> {
    fn encode(&self, out: &mut [u8]) -> Result<usize> {
        let (m, s) = (self.message.as_bytes(), self.source.as_bytes());
        if m.len() > 255 || s.len() > 255 {
            return Err(Error::new(
                ErrorKind::Length,
                "rtde: text message over 255 bytes",
            ));
        }
        packet(
            TEXT_MESSAGE,
            &[&[m.len() as u8], m, &[s.len() as u8], s, &[self.level]],
            out,
        )
    }

    fn decode(p: &[u8]) -> Result<Text<'_>> {
        const C: &str = "rtde: text message";
        let len = |e| Error::new(ErrorKind::Length, e);
        let ml = *p.first().ok_or(len(C))? as usize;
        let m = p.get(1..1 + ml).ok_or(len(C))?;
        let sl = *p.get(1 + ml).ok_or(len(C))? as usize;
        let s = p.get(2 + ml..2 + ml + sl).ok_or(len(C))?;
        let level = *p.get(2 + ml + sl).ok_or(len(C))?;
        if p.len() != 3 + ml + sl {
            return Err(len(C));
        }
        Ok(Text {
            message: text(m)?,
            source: text(s)?,
            level,
        })
    }
}

fn text(b: &[u8]) -> Result<&str> {
    core::str::from_utf8(b).map_err(|_| Error::new(ErrorKind::Malformed, "rtde: text not UTF-8"))
}

impl Request<'_> {
    /// The packet, into `out`.
    pub fn encode(&self, out: &mut [u8]) -> Result<usize> {
        match self {
            Request::ProtocolVersion(v) => {
                packet(REQUEST_PROTOCOL_VERSION, &[&v.to_be_bytes()], out)
            }
            Request::ControllerVersion => packet(GET_CONTROLLER_VERSION, &[], out),
            Request::SetupOutputs { frequency, names } => packet(
                SETUP_OUTPUTS,
                &[&frequency.to_be_bytes(), names.as_bytes()],
                out,
            ),
            Request::SetupInputs(names) => packet(SETUP_INPUTS, &[names.as_bytes()], out),
            Request::Start => packet(START, &[], out),
            Request::Pause => packet(PAUSE, &[], out),
            Request::Data { recipe, fields } => packet(DATA_PACKAGE, &[&[*recipe], fields], out),
            Request::Text(t) => t.encode(out),
        }
    }

    fn decode(kind: u8, p: &[u8]) -> Result<Request<'_>> {
        let len = |c| Err(Error::new(ErrorKind::Length, c));
        Ok(match kind {
            REQUEST_PROTOCOL_VERSION => match p {
                [a, b] => Request::ProtocolVersion(u16::from_be_bytes([*a, *b])),
                _ => return len("rtde: protocol version request"),
            },
            GET_CONTROLLER_VERSION if p.is_empty() => Request::ControllerVersion,
            START if p.is_empty() => Request::Start,
            PAUSE if p.is_empty() => Request::Pause,
            GET_CONTROLLER_VERSION | START | PAUSE => return len("rtde: request with a payload"),
            SETUP_OUTPUTS => {
                let Some((f, names)) = p.split_first_chunk::<8>() else {
                    return len("rtde: setup outputs");
                };
                Request::SetupOutputs {
                    frequency: f64::from_be_bytes(*f),
                    names: text(names)?,
                }
            }
            SETUP_INPUTS => Request::SetupInputs(text(p)?),
            DATA_PACKAGE => match p.split_first() {
                Some((r, fields)) => Request::Data { recipe: *r, fields },
                None => return len("rtde: data package"),
            },
            _ => Request::Text(Text::decode(p)?),
        })
    }
}

/// What a controller sends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reply<'a> {
    /// `V`: the version was accepted.
    ProtocolVersion(bool),
    /// `v`: major, minor, bugfix, build.
    ControllerVersion([u32; 4]),
    /// `O` or `I`: the recipe id (0: refused) and the types, comma-separated.
    Setup {
        /// `b'O'` or `b'I'`.
        kind: u8,
        /// The id.
        recipe: u8,
        /// `"DOUBLE,VECTOR6D"`, with `NOT_FOUND` / `IN_USE` for refused names.
        types: &'a str,
    },
    /// `S`: started.
    Started(bool),
    /// `P`: paused.
    Paused(bool),
    /// `U`: an output recipe's data.
    Data {
        /// The output recipe.
        recipe: u8,
        /// The fields, to decode with the recipe.
        fields: &'a [u8],
    },
    /// `M`.
    Text(Text<'a>),
}

impl Reply<'_> {
    /// The packet, into `out`.
    pub fn encode(&self, out: &mut [u8]) -> Result<usize> {
        match self {
            Reply::ProtocolVersion(ok) => packet(REQUEST_PROTOCOL_VERSION, &[&[*ok as u8]], out),
            Reply::ControllerVersion(v) => {
                let mut b = [0u8; 16];
                for (d, x) in b.chunks_exact_mut(4).zip(v) {
                    d.copy_from_slice(&x.to_be_bytes());
                }
                packet(GET_CONTROLLER_VERSION, &[&b], out)
            }
            Reply::Setup {
                kind,
                recipe,
                types,
            } => packet(*kind, &[&[*recipe], types.as_bytes()], out),
            Reply::Started(ok) => packet(START, &[&[*ok as u8]], out),
            Reply::Paused(ok) => packet(PAUSE, &[&[*ok as u8]], out),
            Reply::Data { recipe, fields } => packet(DATA_PACKAGE, &[&[*recipe], fields], out),
            Reply::Text(t) => t.encode(out),
        }
    }

    fn decode(kind: u8, p: &[u8]) -> Result<Reply<'_>> {
        let flag = |c: &'static str| match p {
            [0] => Ok(false),
            [1] => Ok(true),
            [_] => Err(Error::new(ErrorKind::Malformed, c)),
            _ => Err(Error::new(ErrorKind::Length, c)),
        };
        Ok(match kind {
            REQUEST_PROTOCOL_VERSION => {
                Reply::ProtocolVersion(flag("rtde: protocol version reply")?)
            }
            START => Reply::Started(flag("rtde: start reply")?),
            PAUSE => Reply::Paused(flag("rtde: pause reply")?),
            GET_CONTROLLER_VERSION => {
                let Ok(p) = <&[u8; 16]>::try_from(p) else {
                    return Err(Error::new(ErrorKind::Length, "rtde: controller version"));
                };
                // `p` holds 16 bytes: the fallback is never taken
                Reply::ControllerVersion(core::array::from_fn(|i| {
                    u32::from_be_bytes(array(p, 4 * i).unwrap_or([0; 4]))
                }))
            }
            SETUP_OUTPUTS | SETUP_INPUTS => match p.split_first() {
                Some((r, t)) => Reply::Setup {
                    kind,
                    recipe: *r,
                    types: text(t)?,
                },
                None => return Err(Error::new(ErrorKind::Length, "rtde: setup reply")),
            },
            DATA_PACKAGE => match p.split_first() {
                Some((r, fields)) => Reply::Data { recipe: *r, fields },
                None => return Err(Error::new(ErrorKind::Length, "rtde: data package")),
            },
            _ => Reply::Text(Text::decode(p)?),
        })
    }
}

/// A decoded packet: a client's request or a controller's reply.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Packet<'a> {
    /// From a client (a [`Side::Controller`] decoder).
    Request(Request<'a>),
    /// From a controller (a [`Side::Client`] decoder).
    Reply(Reply<'a>),
}

/// Which end decodes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// Decodes what a controller sends.
    Client,
    /// Decodes what a client sends.
    Controller,
}

/// Finds packets in a TCP byte stream, with an `N`-byte buffer.
#[derive(Debug, Clone)]
pub struct Decoder<const N: usize = 2048> {
    side: Side,
    rx: RxBuffer<N>,
    done: usize,
    skip: usize,
    discarded: u64,
}

impl<const N: usize> Decoder<N> {
    /// For `side`.
    pub const fn new(side: Side) -> Self {
        Self {
            side,
            rx: RxBuffer::new(),
            done: 0,
            skip: 0,
            discarded: 0,
        }
    }

    /// Bytes skipped (unreadable headers, packets larger than the buffer).
    pub fn discarded(&self) -> u64 {
        self.discarded
    }

    /// Take as much of `bytes` as the buffer holds; the number taken.
    pub fn feed(&mut self, bytes: &[u8]) -> usize {
        self.release();
        let s = self.skip.min(bytes.len());
        self.skip -= s;
        self.discarded += s as u64;
        s + self.rx.extend(bytes.get(s..).unwrap_or(&[]))
    }

    fn release(&mut self) {
        self.rx.consume(self.done);
        self.done = 0;
    }

    /// The next whole packet (borrowed until the next call); an error for a
    /// packet that does not parse (skipped whole) or a header that cannot
    /// be one (skipped a byte at a time); `None` while more bytes are
    /// needed.
    pub fn next_packet(&mut self) -> Option<Result<Packet<'_>>> {
        self.release();
        let mut resync = false;
        loop {
            let buf = self.rx.as_slice();
            let Some(&[s0, s1, kind]) = buf.first_chunk::<HEADER_LEN>() else {
                return resync
                    .then_some(Err(Error::new(ErrorKind::Malformed, "rtde: packet header")));
            };
            let size = u16::from_be_bytes([s0, s1]) as usize;
            if size < HEADER_LEN || !known_type(kind) {
                self.discarded += 1;
                self.rx.consume(1);
                resync = true;
                continue;
            }
            if resync {
                return Some(Err(Error::new(ErrorKind::Malformed, "rtde: packet header")));
            }
            if size > N {
                let have = buf.len();
                self.skip = size - have;
                self.discarded += have as u64;
                self.rx.clear();
                return Some(Err(Error::new(
                    ErrorKind::BufferTooSmall,
                    "rtde: packet larger than the decoder's buffer",
                )));
            }
            if buf.len() < size {
                return None;
            }
            // `HEADER_LEN <= size <= buf.len()`: `?` never returns here
            let p = range(self.rx.as_slice(), HEADER_LEN, size)?;
            self.done = size;
            return Some(match self.side {
                Side::Client => Reply::decode(kind, p).map(Packet::Reply),
                Side::Controller => Request::decode(kind, p).map(Packet::Request),
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn handshake_packets_as_rtde_py_sends_them() {
        let mut b = [0u8; 128];
        // rtde.py: struct.pack('>HB', size, cmd) + struct.pack('>H', 2)
        let n = Request::ProtocolVersion(2).encode(&mut b).unwrap();
        assert_eq!(&b[..n], &[0x00, 0x05, b'V', 0x00, 0x02]);
        let n = Request::ControllerVersion.encode(&mut b).unwrap();
        assert_eq!(&b[..n], &[0x00, 0x03, b'v']);
        let n = Request::SetupOutputs {
            frequency: 125.0,
            names: "timestamp,actual_q",
        }
        .encode(&mut b)
        .unwrap();
        assert_eq!(&b[..3], &[0x00, 29, b'O']);
        assert_eq!(&b[3..11], &125.0f64.to_be_bytes());
        assert_eq!(&b[11..n], b"timestamp,actual_q");
        let n = Request::Start.encode(&mut b).unwrap();
        assert_eq!(&b[..n], &[0x00, 0x03, b'S']);
        assert!(Request::Start.encode(&mut b[..2]).is_err());
    }

    #[test]
    fn a_session_through_both_decoders() {
        let mut wire = [0u8; 512];
        let mut n = 0;
        for r in [
            Request::ProtocolVersion(2),
            Request::SetupOutputs {
                frequency: 500.0,
                names: "timestamp,actual_q,robot_mode",
            },
            Request::SetupInputs("input_double_register_0,input_int_register_1"),
            Request::Start,
        ] {
            n += r.encode(&mut wire[n..]).unwrap();
        }
        let mut ctl = Decoder::<256>::new(Side::Controller);
        // byte by byte: truncated packets wait
        let mut seen = 0;
        for i in 0..n {
            ctl.feed(&wire[i..i + 1]);
            while let Some(p) = ctl.next_packet() {
                let Packet::Request(r) = p.unwrap() else {
                    panic!()
                };
                match seen {
                    0 => assert_eq!(r, Request::ProtocolVersion(2)),
                    1 => assert!(
                        matches!(r, Request::SetupOutputs { frequency, names } if frequency == 500.0 && names == "timestamp,actual_q,robot_mode")
                    ),
                    2 => assert_eq!(
                        r,
                        Request::SetupInputs("input_double_register_0,input_int_register_1")
                    ),
                    _ => assert_eq!(r, Request::Start),
                }
                seen += 1;
            }
        }
        assert_eq!(seen, 4);

        // the controller's answers
        let types = "DOUBLE,VECTOR6D,INT32";
        let out = Recipe::from_setup_reply(1, types).unwrap();
        assert_eq!(out.payload_len(), 8 + 48 + 4);
        let mut n = 0;
        n += Reply::ProtocolVersion(true).encode(&mut wire[n..]).unwrap();
        n += Reply::ControllerVersion([5, 11, 1, 108318])
            .encode(&mut wire[n..])
            .unwrap();
        n += Reply::Setup {
            kind: SETUP_OUTPUTS,
            recipe: 1,
            types,
        }
        .encode(&mut wire[n..])
        .unwrap();
        let values = [
            Value::F64(12.5),
            Value::Vector6([0.1, -0.2, 0.3, 0.0, 1.0, -1.0]),
            Value::I32(7),
        ];
        n += out.encode(&values, &mut wire[n..]).unwrap();
        n += Reply::Text(Text {
            message: "hello",
            source: "sim",
            level: 3,
        })
        .encode(&mut wire[n..])
        .unwrap();
        let mut cli = Decoder::<256>::new(Side::Client);
        cli.feed(&wire[..n]);
        assert_eq!(
            cli.next_packet().unwrap().unwrap(),
            Packet::Reply(Reply::ProtocolVersion(true))
        );
        assert_eq!(
            cli.next_packet().unwrap().unwrap(),
            Packet::Reply(Reply::ControllerVersion([5, 11, 1, 108318]))
        );
        let Packet::Reply(Reply::Setup {
            recipe, types: t, ..
        }) = cli.next_packet().unwrap().unwrap()
        else {
            panic!()
        };
        assert_eq!((recipe, t), (1, types));
        let Packet::Reply(Reply::Data { recipe, fields }) = cli.next_packet().unwrap().unwrap()
        else {
            panic!()
        };
        assert_eq!(recipe, 1);
        let mut got = [Value::U8(0); 3];
        assert_eq!(out.decode(fields, &mut got).unwrap(), 3);
        assert_eq!(got, values);
        let Packet::Reply(Reply::Text(t)) = cli.next_packet().unwrap().unwrap() else {
            panic!()
        };
        assert_eq!((t.message, t.source, t.level), ("hello", "sim", 3));
        assert!(cli.next_packet().is_none());
    }

    #[test]
    fn refused_names_wrong_lengths_and_values() {
        let e = Recipe::from_setup_reply(1, "DOUBLE,NOT_FOUND").unwrap_err();
        assert_eq!((e.kind(), e.code()), (ErrorKind::Config, Some(1)));
        let e = Recipe::from_setup_reply(2, "IN_USE").unwrap_err();
        assert_eq!(e.context(), "rtde: input in use by another client");
        assert_eq!(
            Recipe::from_setup_reply(1, "FLOAT").unwrap_err().kind(),
            ErrorKind::Malformed
        );
        let r = Recipe::new(3, &[FieldType::F64, FieldType::Bool]).unwrap();
        let mut out = [Value::U8(0); 2];
        assert_eq!(
            r.decode(&[0; 8], &mut out).unwrap_err().kind(),
            ErrorKind::Length
        );
        let mut bad = [0u8; 9];
        bad[8] = 2;
        assert_eq!(
            r.decode(&bad, &mut out).unwrap_err().kind(),
            ErrorKind::Malformed
        );
        let mut b = [0u8; 64];
        assert!(r.encode(&[Value::F64(1.0), Value::U8(1)], &mut b).is_err());
        assert!(r.encode(&[Value::F64(1.0)], &mut b).is_err());
        assert_eq!(variable_type("actual_TCP_force"), Some(FieldType::Vector6));
        assert_eq!(
            variable_type("input_double_register_23"),
            Some(FieldType::F64)
        );
        assert_eq!(variable_type("input_double_register_48"), None);
        assert_eq!(variable_type("bogus"), None);
    }

    #[test]
    fn garbage_and_bad_headers_resync() {
        let mut wire = [0u8; 64];
        let mut n = 0;
        wire[..4].copy_from_slice(&[0x00, 0x01, 0xEE, 0xEE]); // size 1, then junk
        n += 4;
        n += Reply::Started(true).encode(&mut wire[n..]).unwrap();
        // a start reply of the wrong length
        wire[n..n + 5].copy_from_slice(&[0x00, 0x05, b'S', 1, 1]);
        n += 5;
        n += Reply::Paused(false).encode(&mut wire[n..]).unwrap();
        let mut d = Decoder::<64>::new(Side::Client);
        d.feed(&wire[..n]);
        assert_eq!(
            d.next_packet().unwrap().unwrap_err().kind(),
            ErrorKind::Malformed
        );
        assert_eq!(
            d.next_packet().unwrap().unwrap(),
            Packet::Reply(Reply::Started(true))
        );
        assert_eq!(
            d.next_packet().unwrap().unwrap_err().kind(),
            ErrorKind::Length
        );
        assert_eq!(
            d.next_packet().unwrap().unwrap(),
            Packet::Reply(Reply::Paused(false))
        );
        assert!(d.next_packet().is_none());
        assert_eq!(d.discarded(), 4);
    }

    #[test]
    fn a_packet_larger_than_the_buffer_is_skipped_whole() {
        let mut d = Decoder::<16>::new(Side::Client);
        let mut big = [0u8; 40];
        let n = Reply::Text(Text {
            message: "a long message here",
            source: "x",
            level: 1,
        })
        .encode(&mut big)
        .unwrap();
        let mut k = d.feed(&big[..n]);
        assert_eq!(
            d.next_packet().unwrap().unwrap_err().kind(),
            ErrorKind::BufferTooSmall
        );
        while k < n {
            k += d.feed(&big[k..n]);
        }
        let mut tail = [0u8; 8];
        let m = Reply::Started(true).encode(&mut tail).unwrap();
        d.feed(&tail[..m]);
        assert_eq!(
            d.next_packet().unwrap().unwrap(),
            Packet::Reply(Reply::Started(true))
        );
    }
}
