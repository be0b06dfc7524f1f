//! CAN through the kernel's SocketCAN (`can0`, `vcan0`, a USB adapter the
//! kernel drives: gs_usb, peak_usb, ...), a raw `CAN_RAW` socket from the
//! `socketcan` crate. The interface is set up outside forcectl, its bit
//! rate included (`ip link set can0 up type can bitrate 1000000`).

#[allow(unused_imports)]
use std::prelude::rust_2021::*;
#[allow(unused_imports)]
use std::{format, vec};

use std::io;
use std::time::{Duration, Instant};

use socketcan::{
    CanFrame, CanSocket, EmbeddedFrame, ExtendedId, Id as KernelId, Socket, StandardId,
};

use super::{kind_of, CanBus};
use crate::error::{Error, Result};
use crate::proto::slcan::{Frame, Id};

/// The prefix of an address that names a SocketCAN interface:
/// `socketcan:can0`.
pub const PREFIX: &str = "socketcan:";

/// The interface an address names (`socketcan:IFACE`), if it names one.
pub fn interface(address: &str) -> Option<&str> {
    address.strip_prefix(PREFIX)
}

/// The kernel's frame (a `struct can_frame` inside) of `f`; `None` for an
/// identifier or length out of range.
pub fn to_kernel(f: &Frame) -> Option<CanFrame> {
    let id: KernelId = match f.id {
        Id::Standard(id) => StandardId::new(id)?.into(),
        Id::Extended(id) => ExtendedId::new(id)?.into(),
    };
    if f.remote {
        CanFrame::new_remote(id, f.dlc as usize)
    } else {
        CanFrame::new(id, f.data())
    }
}

/// The frame of the kernel's `f`; `None` for an error frame (the kernel's
/// bus-error report, not a frame on the bus).
pub fn from_kernel(f: &CanFrame) -> Option<Frame> {
    if matches!(f, CanFrame::Error(_)) {
        return None;
    }
    let id = match f.id() {
        KernelId::Standard(id) => Id::Standard(id.as_raw()),
        KernelId::Extended(id) => Id::Extended(id.as_raw()),
    };
    let mut data = [0u8; 8];
    let d = f.data();
    data[..d.len()].copy_from_slice(d);
    Some(Frame {
        id,
        remote: f.is_remote_frame(),
        dlc: f.dlc().min(8) as u8,
        data,
        timestamp_ms: None,
    })
}

/// A CAN bus through a SocketCAN interface.
#[derive(Debug)]
pub struct SocketCan {
    socket: CanSocket,
    interface: String,
    epoch: Instant,
}

impl SocketCan {
    /// Open a raw socket on `interface` (`can0`). The error says which
    /// interface and why: none of that name, or a kernel without CAN
    /// sockets (no `can`/`can-raw` modules, a container without them).
    pub fn open(interface: &str) -> io::Result<Self> {
        let socket = CanSocket::open(interface).map_err(|e| {
            let why = match e.raw_os_error() {
                Some(libc::ENODEV) => "no such interface (ip link add / ip link set up)".to_string(),
                Some(libc::EAFNOSUPPORT) => {
                    "the kernel offers no CAN sockets (modprobe can-raw; a container may not have them)"
                        .to_string()
                }
                _ => e.to_string(),
            };
            io::Error::new(e.kind(), format!("socketcan `{interface}`: {why}"))
        })?;
        Ok(Self {
            socket,
            interface: interface.to_string(),
            epoch: Instant::now(),
        })
    }

    /// A bus on a socket opened elsewhere (a `CAN_RAW` socket with its own
    /// filters, one handed over by a supervisor; or, in tests, one end of a
    /// datagram socket pair whose peer speaks the kernel's 16-byte
    /// `struct can_frame`), named `interface` in errors.
    pub fn from_fd(fd: std::os::fd::OwnedFd, interface: &str) -> Self {
        Self {
            socket: CanSocket::from(fd),
            interface: interface.to_string(),
            epoch: Instant::now(),
        }
    }

    /// The interface's name.
    pub fn interface(&self) -> &str {
        &self.interface
    }
}

impl CanBus for SocketCan {
    fn send(&mut self, f: &Frame) -> Result<()> {
        let k = to_kernel(f).ok_or(Error::new(
            crate::error::ErrorKind::Malformed,
            "socketcan: frame out of range",
        ))?;
        self.socket
            .write_frame(&k)
            .map_err(|e| Error::new(kind_of(&e), "socketcan: send"))
    }

    fn recv(&mut self, timeout: Duration) -> Result<Frame> {
        let deadline = Instant::now() + timeout;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            let k = self
                .socket
                .read_frame_timeout(left)
                .map_err(|e| Error::new(kind_of(&e), "socketcan: no frame"))?;
            if let Some(f) = from_kernel(&k) {
                return Ok(f);
            }
        }
    }

    fn now(&self) -> f64 {
        self.epoch.elapsed().as_secs_f64()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_convert_to_and_from_the_kernels_can_frame() {
        // standard data frame: can_id is the 11-bit id, no flags
        let f = Frame::new(0x181, &[0x37, 0x02, 0x10, 0x27, 0x00, 0x00]).unwrap();
        let k = to_kernel(&f).unwrap();
        let raw: &libc::can_frame = k.as_ref();
        assert_eq!(raw.can_id, 0x181);
        assert_eq!(raw.can_dlc, 6);
        assert_eq!(&raw.data[..6], &[0x37, 0x02, 0x10, 0x27, 0x00, 0x00]);
        assert_eq!(from_kernel(&k), Some(f));
        // extended id: CAN_EFF_FLAG set
        let mut e = f;
        e.id = Id::Extended(0x1234_5678);
        let k = to_kernel(&e).unwrap();
        let raw: &libc::can_frame = k.as_ref();
        assert_eq!(raw.can_id, 0x1234_5678 | libc::CAN_EFF_FLAG);
        assert_eq!(from_kernel(&k), Some(e));
        // remote frame: CAN_RTR_FLAG, the dlc asked for, no data
        let r = Frame {
            id: Id::Standard(0x701),
            remote: true,
            dlc: 1,
            data: [0; 8],
            timestamp_ms: None,
        };
        let k = to_kernel(&r).unwrap();
        let raw: &libc::can_frame = k.as_ref();
        assert_eq!(raw.can_id, 0x701 | libc::CAN_RTR_FLAG);
        assert_eq!(raw.can_dlc, 1);
        assert_eq!(from_kernel(&k), Some(r));
        // from a kernel frame as read(2) fills it: SYNC (0x80, no data)
        let mut raw: libc::can_frame = unsafe_free_zeroed();
        raw.can_id = 0x80;
        let k = CanFrame::from(raw);
        assert_eq!(from_kernel(&k), Frame::new(0x80, &[]));
        // an error frame is the kernel's report, not a frame on the bus
        raw.can_id = libc::CAN_ERR_FLAG | 0x004;
        raw.can_dlc = 8;
        assert_eq!(from_kernel(&CanFrame::from(raw)), None);
        // out of range: an 11-bit id over 0x7FF
        let mut bad = f;
        bad.id = Id::Standard(0x800);
        assert!(to_kernel(&bad).is_none());
    }

    /// A zeroed `can_frame` without `unsafe`: from the crate's own frame.
    fn unsafe_free_zeroed() -> libc::can_frame {
        let k = CanFrame::new(StandardId::ZERO, &[]).unwrap();
        *k.as_ref()
    }

    #[test]
    fn an_interface_that_does_not_exist_is_named_in_the_error() {
        let e = SocketCan::open("forcectl-none").unwrap_err();
        let s = e.to_string();
        assert!(s.contains("socketcan `forcectl-none`:"), "{s}");
        assert_eq!(interface("socketcan:can0"), Some("can0"));
        assert_eq!(interface("/dev/ttyACM0"), None);
    }
}
