//! Device drivers: a codec from [`crate::proto`] over a
//! [`Transport`](crate::io::Transport), with timeouts. Each read waits at
//! most its timeout and returns an [`Error`](crate::Error) of kind
//! `Timeout`, `Closed`, `Checksum`, `Device`, ... so the caller can tell a
//! silent device from a broken one.

#[allow(unused_imports)]
use std::prelude::rust_2021::*;
#[allow(unused_imports)]
use std::{format, vec};

pub mod canopen;
pub mod ft300;
#[cfg(feature = "net")]
pub mod netft;
#[cfg(feature = "net")]
pub mod rtde;

use std::time::{Duration, Instant};

/// One force/torque sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FtReading {
    /// `[Fx, Fy, Fz, Tx, Ty, Tz]`, N and N·m, in the sensor's frame.
    pub wrench: [f64; 6],
    /// The sensor's sample counter, where it has one.
    pub sample: Option<u32>,
}

/// The time left until `deadline` (zero once past).
pub(crate) fn left(deadline: Instant) -> Duration {
    deadline.saturating_duration_since(Instant::now())
}
