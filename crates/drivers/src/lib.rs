//! Device protocols for force/torque sensors and robots.
//!
//! [`proto`] holds one sans-io codec per protocol: `no_std`, no allocation,
//! every checksum, length and sequence field checked. A codec encodes into a
//! caller's buffer and decodes from bytes the caller feeds it; it never does
//! I/O. The transports behind the `net` and `serial` features move those
//! bytes over std sockets and serial ports.
//!
//! | protocol | module |
//! | --- | --- |
//! | ATI Net F/T, RDT over UDP | [`proto::netft`] |
//! | Robotiq FT 300, Modbus RTU and stream mode | [`proto::modbus`], [`proto::ft300`] |
//! | slcan (Lawicel ASCII CAN) | [`proto::slcan`] |
//! | CANopen (CiA 301) | [`proto::canopen`] |
//! | CiA 402 drive state machine | [`proto::cia402`] |
//! | Universal Robots RTDE | [`proto::rtde`] |
#![no_std]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

#[cfg(any(feature = "std", test))]
extern crate std;

#[cfg(feature = "std")]
pub mod device;
pub mod error;
#[cfg(feature = "std")]
pub mod io;
pub mod proto;
#[cfg(feature = "sim")]
pub mod sim;

pub use error::{Error, ErrorKind};
