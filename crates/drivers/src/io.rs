//! Thin std transports: a connected UDP socket, a TCP stream, a serial port
//! or pty, a SocketCAN interface (`socketcan`, feature `socketcan`, Linux).
//! Each moves bytes (or CAN frames) and nothing else; the protocols are in
//! [`crate::proto`]. Reads wait at most a timeout, so a silent device is
//! noticed.

#[allow(unused_imports)]
use std::prelude::rust_2021::*;
#[allow(unused_imports)]
use std::{format, vec};

use std::io;
use std::time::Duration;

use crate::error::{Error, ErrorKind};

/// A byte transport with timed reads.
pub trait Transport {
    /// Send all of `bytes`.
    fn send(&mut self, bytes: &[u8]) -> io::Result<()>;
    /// Receive what is there, waiting at most `timeout`: `Ok(n)` with
    /// `n > 0` bytes, or an error of kind `TimedOut` (nothing came),
    /// `UnexpectedEof` (the peer closed) or another.
    fn recv(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<usize>;
}

/// A CAN bus: frames out and in, and a clock for heartbeat monitoring.
/// Behind it an slcan adapter ([`crate::device::canopen::Slcan`]) or the
/// kernel's SocketCAN ([`socketcan::SocketCan`], feature `socketcan`).
pub trait CanBus {
    /// Send a frame.
    fn send(&mut self, f: &crate::proto::slcan::Frame) -> crate::error::Result<()>;
    /// The next frame, waiting at most `timeout` (an error of kind
    /// `Timeout` if none came).
    fn recv(&mut self, timeout: Duration) -> crate::error::Result<crate::proto::slcan::Frame>;
    /// Seconds since the bus was opened.
    fn now(&self) -> f64;
}

impl<B: CanBus + ?Sized> CanBus for Box<B> {
    fn send(&mut self, f: &crate::proto::slcan::Frame) -> crate::error::Result<()> {
        (**self).send(f)
    }
    fn recv(&mut self, timeout: Duration) -> crate::error::Result<crate::proto::slcan::Frame> {
        (**self).recv(timeout)
    }
    fn now(&self) -> f64 {
        (**self).now()
    }
}

#[cfg(all(feature = "socketcan", target_os = "linux"))]
pub mod socketcan;

/// The [`ErrorKind`] of an I/O error.
pub fn kind_of(e: &io::Error) -> ErrorKind {
    match e.kind() {
        io::ErrorKind::TimedOut | io::ErrorKind::WouldBlock => ErrorKind::Timeout,
        io::ErrorKind::UnexpectedEof
        | io::ErrorKind::ConnectionReset
        | io::ErrorKind::ConnectionAborted
        | io::ErrorKind::BrokenPipe
        | io::ErrorKind::NotConnected => ErrorKind::Closed,
        io::ErrorKind::ConnectionRefused => ErrorKind::Closed,
        _ => ErrorKind::Io,
    }
}

/// An [`Error`] from an I/O error in `context`.
pub fn error(e: &io::Error, context: &'static str) -> Error {
    Error::new(kind_of(e), context)
}

fn timed_out() -> io::Error {
    io::Error::new(io::ErrorKind::TimedOut, "no data within the timeout")
}

/// Zero is "wait for ever" for the std sockets: use a microsecond instead.
fn at_least(timeout: Duration) -> Duration {
    timeout.max(Duration::from_micros(1))
}

#[cfg(feature = "net")]
mod net {
    use super::*;
    use std::io::{Read, Write};
    use std::net::{TcpStream, UdpSocket};

    impl Transport for UdpSocket {
        fn send(&mut self, bytes: &[u8]) -> io::Result<()> {
            let n = UdpSocket::send(self, bytes)?;
            if n != bytes.len() {
                return Err(io::Error::new(
                    io::ErrorKind::WriteZero,
                    "datagram truncated",
                ));
            }
            Ok(())
        }

        fn recv(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<usize> {
            // a socket timeout is rounded up to the kernel's tick (ms):
            // no wait at all is a non-blocking read
            self.set_nonblocking(timeout.is_zero())?;
            if !timeout.is_zero() {
                self.set_read_timeout(Some(at_least(timeout)))?;
            }
            match UdpSocket::recv(self, buf) {
                Err(e)
                    if matches!(
                        e.kind(),
                        io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                    ) =>
                {
                    Err(timed_out())
                }
                r => r,
            }
        }
    }

    impl Transport for TcpStream {
        fn send(&mut self, bytes: &[u8]) -> io::Result<()> {
            self.write_all(bytes)
        }

        fn recv(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<usize> {
            // as for UDP: no wait at all is a non-blocking read
            self.set_nonblocking(timeout.is_zero())?;
            if !timeout.is_zero() {
                self.set_read_timeout(Some(at_least(timeout)))?;
            }
            match self.read(buf) {
                Ok(0) => Err(io::Error::new(
                    io::ErrorKind::UnexpectedEof,
                    "peer closed the connection",
                )),
                Err(e)
                    if matches!(
                        e.kind(),
                        io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                    ) =>
                {
                    Err(timed_out())
                }
                r => r,
            }
        }
    }
}

#[cfg(feature = "serial")]
pub mod serial {
    //! Serial ports and ptys through the serialport crate.
    use super::*;
    use std::io::{Read, Write};

    pub use serialport::{SerialPort, TTYPort};

    /// Open `path` at `baud`, 8N1, no flow control.
    pub fn open(path: &str, baud: u32) -> io::Result<TTYPort> {
        serialport::new(path, baud)
            .data_bits(serialport::DataBits::Eight)
            .parity(serialport::Parity::None)
            .stop_bits(serialport::StopBits::One)
            .flow_control(serialport::FlowControl::None)
            .timeout(Duration::from_millis(10))
            .open_native()
            .map_err(into_io)
    }

    /// A pty pair: the first end for the device simulator, the second, whose
    /// path is `name()`, for the client.
    pub fn pty_pair() -> io::Result<(TTYPort, TTYPort)> {
        let (master, slave) = TTYPort::pair().map_err(into_io)?;
        Ok((master, slave))
    }

    fn into_io(e: serialport::Error) -> io::Error {
        let kind = match e.kind() {
            serialport::ErrorKind::NoDevice => io::ErrorKind::NotFound,
            serialport::ErrorKind::Io(k) => k,
            _ => io::ErrorKind::Other,
        };
        io::Error::new(kind, e.description)
    }

    impl Transport for TTYPort {
        fn send(&mut self, bytes: &[u8]) -> io::Result<()> {
            self.write_all(bytes)?;
            self.flush()
        }

        fn recv(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<usize> {
            use serialport::SerialPort;
            self.set_timeout(at_least(timeout)).map_err(into_io)?;
            match self.read(buf) {
                Ok(0) => Err(timed_out()),
                Err(e)
                    if matches!(
                        e.kind(),
                        io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                    ) =>
                {
                    Err(timed_out())
                }
                r => r,
            }
        }
    }
}

#[cfg(all(test, feature = "net"))]
mod tests {
    use super::*;
    use std::net::{TcpListener, TcpStream, UdpSocket};

    #[test]
    fn udp_and_tcp_time_out_and_report_a_closed_peer() {
        let a = UdpSocket::bind("127.0.0.1:0").unwrap();
        let mut b = UdpSocket::bind("127.0.0.1:0").unwrap();
        b.connect(a.local_addr().unwrap()).unwrap();
        let mut buf = [0u8; 8];
        let e = Transport::recv(&mut b, &mut buf, Duration::from_millis(5)).unwrap_err();
        assert_eq!(kind_of(&e), ErrorKind::Timeout);
        Transport::send(&mut b, &[1, 2, 3]).unwrap();
        let (n, from) = a.recv_from(&mut buf).unwrap();
        assert_eq!((n, from), (3, b.local_addr().unwrap()));

        let l = TcpListener::bind("127.0.0.1:0").unwrap();
        let mut c = TcpStream::connect(l.local_addr().unwrap()).unwrap();
        let (s, _) = l.accept().unwrap();
        let e = Transport::recv(&mut c, &mut buf, Duration::from_millis(5)).unwrap_err();
        assert_eq!(kind_of(&e), ErrorKind::Timeout);
        drop(s);
        let e = Transport::recv(&mut c, &mut buf, Duration::from_millis(500)).unwrap_err();
        assert_eq!(kind_of(&e), ErrorKind::Closed);
    }
}
