//! ATI Net F/T over UDP.

#[allow(unused_imports)]
use std::prelude::rust_2021::*;
#[allow(unused_imports)]
use std::{format, vec};

use std::io::{self, Read, Write};
use std::net::{SocketAddr, TcpStream, ToSocketAddrs, UdpSocket};
use std::time::{Duration, Instant};

use super::{left, FtReading};
use crate::error::{Error, ErrorKind, Result};
use crate::io::{kind_of, Transport};
use crate::proto::netft::{self, Request, Scale, SequenceTracker};

/// A Net F/T sensor streaming RDT records.
#[derive(Debug)]
pub struct NetFt<T: Transport = UdpSocket> {
    transport: T,
    scale: Scale,
    tracker: SequenceTracker,
    streaming: bool,
}

impl NetFt<UdpSocket> {
    /// Connect to the sensor at `addr` (port 49152 on a real one) and start
    /// streaming.
    pub fn connect(addr: SocketAddr, scale: Scale) -> io::Result<Self> {
        let local: SocketAddr = if addr.is_ipv4() {
            "0.0.0.0:0".parse().map_err(io::Error::other)?
        } else {
            "[::]:0".parse().map_err(io::Error::other)?
        };
        let socket = UdpSocket::bind(local)?;
        socket.connect(addr)?;
        Self::new(socket, scale).map_err(|e| io::Error::other(e.to_string()))
    }
}

impl<T: Transport> NetFt<T> {
    /// Over `transport`, which reaches the sensor; starts streaming.
    pub fn new(transport: T, scale: Scale) -> Result<Self> {
        let mut s = Self {
            transport,
            scale,
            tracker: SequenceTracker::new(),
            streaming: false,
        };
        s.request(Request::start_streaming())?;
        s.streaming = true;
        Ok(s)
    }

    fn request(&mut self, r: Request) -> Result<()> {
        let mut b = [0u8; netft::REQUEST_LEN];
        let n = r.encode(&mut b)?;
        self.transport
            .send(&b[..n])
            .map_err(|e| Error::new(kind_of(&e), "netft: send request"))
    }

    /// The newest fresh record: waits at most `timeout` for one, then takes
    /// whatever else is already queued (so a reader slower than the sensor
    /// does not fall behind). Late and repeated records are dropped (and
    /// counted in [`NetFt::sequence`]); a datagram of the wrong length and a
    /// record with a non-zero status are errors.
    pub fn read(&mut self, timeout: Duration) -> Result<FtReading> {
        let deadline = Instant::now() + timeout;
        let mut buf = [0u8; 1500];
        let mut newest = None;
        loop {
            let wait = if newest.is_some() {
                Duration::ZERO
            } else {
                left(deadline)
            };
            let n = match self.transport.recv(&mut buf, wait) {
                Ok(n) => n,
                Err(e) if newest.is_some() && kind_of(&e) == ErrorKind::Timeout => break,
                Err(e) => return Err(Error::new(kind_of(&e), "netft: no record")),
            };
            for r in netft::records(&buf[..n])? {
                if self.tracker.observe(r.rdt_sequence).is_fresh() {
                    newest = Some(r.healthy()?);
                }
            }
            if newest.is_none() && Instant::now() >= deadline {
                return Err(Error::new(ErrorKind::Timeout, "netft: no fresh record"));
            }
        }
        let r = newest.unwrap_or_default();
        Ok(FtReading {
            wrench: self.scale.to_si(&r.counts),
            sample: Some(r.ft_sequence),
        })
    }

    /// Loss and reordering so far.
    pub fn sequence(&self) -> &SequenceTracker {
        &self.tracker
    }

    /// Tare in the sensor (command 0x0042).
    pub fn bias(&mut self) -> Result<()> {
        self.request(Request::bias())
    }

    /// Stop the stream (also done on drop).
    pub fn stop(&mut self) -> Result<()> {
        self.streaming = false;
        self.request(Request::stop())
    }
}

impl<T: Transport> Drop for NetFt<T> {
    fn drop(&mut self) {
        if self.streaming {
            let _ = self.stop();
        }
    }
}

/// Read the sensor's counts per unit from `http://HOST:PORT/netftapi2.xml`.
pub fn fetch_scale(host: &str, port: u16, timeout: Duration) -> std::result::Result<Scale, String> {
    let addr = (host, port)
        .to_socket_addrs()
        .map_err(|e| format!("{host}:{port}: {e}"))?
        .next()
        .ok_or_else(|| format!("{host}:{port}: no address"))?;
    let mut s = TcpStream::connect_timeout(&addr, timeout).map_err(|e| format!("{addr}: {e}"))?;
    s.set_read_timeout(Some(timeout))
        .map_err(|e| e.to_string())?;
    write!(s, "GET /netftapi2.xml HTTP/1.0\r\nHost: {host}\r\n\r\n")
        .map_err(|e| format!("{addr}: {e}"))?;
    let mut body = Vec::new();
    s.read_to_end(&mut body)
        .map_err(|e| format!("{addr}: reading netftapi2.xml: {e}"))?;
    let text = String::from_utf8_lossy(&body);
    let (head, xml) = text
        .split_once("\r\n\r\n")
        .ok_or_else(|| format!("{addr}: not an HTTP reply"))?;
    if !head.starts_with("HTTP/1.") || head.split_whitespace().nth(1) != Some("200") {
        return Err(format!(
            "{addr}: netftapi2.xml: {}",
            head.lines().next().unwrap_or("")
        ));
    }
    Scale::from_xml(xml).map_err(|e| format!("{addr}: netftapi2.xml: {e}"))
}
