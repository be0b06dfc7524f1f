//! A virtual ATI Net F/T: RDT over UDP, and its `netftapi2.xml` over HTTP.

#[allow(unused_imports)]
use std::prelude::rust_2021::*;

use std::io::{self, Read, Write};
use std::net::{SocketAddr, TcpListener, UdpSocket};
use std::sync::Arc;
use std::time::Duration;

use super::{Fault, Handle, Mount, Shared, Ticker, WrenchCell};
use crate::proto::netft::{self, Command, Record, Request, Scale};

/// How the virtual sensor is set up.
#[derive(Debug, Clone)]
pub struct Config {
    /// UDP address to listen on (`127.0.0.1:49152`; port 0: any free one).
    pub bind: SocketAddr,
    /// Records per second.
    pub rate: f64,
    /// Counts per N and per N·m (a Nano/Mini sensor: 1e6 both).
    pub scale: Scale,
    /// Serve `netftapi2.xml` over HTTP on this address too.
    pub http: Option<SocketAddr>,
    /// Lock step (a rehearsal): a record each time the wrench is set, its
    /// `ft_sequence` the wrench's version, instead of records at `rate`.
    pub lockstep: bool,
    /// The sensor's mount: its frame and the tool hanging on it.
    pub mount: Mount,
}

impl Default for Config {
    fn default() -> Self {
        Self {
            bind: SocketAddr::from(([127, 0, 0, 1], 0)),
            rate: 1000.0,
            scale: Scale {
                counts_per_force: 1.0e6,
                counts_per_torque: 1.0e6,
                force_unit: netft::ForceUnit::N,
                torque_unit: netft::TorqueUnit::Nm,
            },
            http: None,
            lockstep: false,
            mount: Mount::default(),
        }
    }
}

/// The XML a sensor with `scale` serves.
pub fn xml(scale: &Scale) -> String {
    let fu = match scale.force_unit {
        netft::ForceUnit::Lbf => "lbf",
        netft::ForceUnit::N => "N",
        netft::ForceUnit::Klbf => "klbf",
        netft::ForceUnit::KN => "kN",
        netft::ForceUnit::Kgf => "kgf",
        netft::ForceUnit::Gf => "gf",
    };
    let tu = match scale.torque_unit {
        netft::TorqueUnit::LbfIn => "lbf-in",
        netft::TorqueUnit::LbfFt => "lbf-ft",
        netft::TorqueUnit::Nm => "N-m",
        netft::TorqueUnit::Nmm => "N-mm",
        netft::TorqueUnit::KgfCm => "kgf-cm",
        netft::TorqueUnit::KNm => "kN-m",
    };
    format!(
        "<?xml version=\"1.0\" encoding=\"ISO-8859-1\"?>\n<netft>\n<setserial>FT-SIM</setserial>\n<cfgcpf>{}</cfgcpf>\n<cfgcpt>{}</cfgcpt>\n<scfgfu>{fu}</scfgfu>\n<scfgtu>{tu}</scfgtu>\n</netft>\n",
        scale.counts_per_force, scale.counts_per_torque
    )
}

/// Start the sensor; `wrench` is what it measures.
pub fn spawn(config: Config, wrench: WrenchCell) -> io::Result<(Handle, Option<SocketAddr>)> {
    if !(config.rate.is_finite() && config.rate > 0.0) {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            "rate must be positive",
        ));
    }
    let socket = UdpSocket::bind(config.bind)?;
    let addr = socket.local_addr()?;
    let http = match config.http {
        Some(a) => Some(TcpListener::bind(a)?),
        None => None,
    };
    let http_addr = http.as_ref().map(|l| l.local_addr()).transpose()?;
    let shared = Arc::new(Shared::default());
    let s = shared.clone();
    let thread = std::thread::Builder::new()
        .name("sim-netft".into())
        .spawn(move || run(socket, http, config, wrench, &s))?;
    Ok((Handle::new(shared, thread, addr.to_string()), http_addr))
}

fn run(
    socket: UdpSocket,
    http: Option<TcpListener>,
    config: Config,
    wrench: WrenchCell,
    shared: &Shared,
) {
    if let Some(l) = &http {
        let _ = l.set_nonblocking(true);
    }
    let page = xml(&config.scale);
    let mut ticker = Ticker::new(Duration::from_secs_f64(1.0 / config.rate));
    let mut client: Option<SocketAddr> = None;
    let mut remaining: Option<u32> = None;
    let (mut rdt, mut ft) = (0u32, 0u32);
    let mut bias = [0i32; 6];
    let mut buf = [0u8; 64];
    // lock step: the version last sent (none yet: the present one is sent)
    let mut version = None;
    // socket timeouts are rounded to the kernel's tick: poll without
    // blocking, and sleep (a high-resolution timer) until the next sample
    let _ = socket.set_nonblocking(true);
    while !shared.stopped() {
        if config.lockstep {
            std::thread::sleep(Duration::from_micros(50));
        } else if !ticker.due_soon() {
            std::thread::sleep(ticker.until().min(Duration::from_millis(1)));
        }
        while let Ok((n, from)) = socket.recv_from(&mut buf) {
            if let Ok(r) = Request::decode(&buf[..n]) {
                match r.command {
                    Command::Stop => client = None,
                    Command::StartRealtime | Command::StartBuffered | Command::StartMultiUnit => {
                        client = Some(from);
                        remaining = (r.sample_count > 0).then_some(r.sample_count);
                    }
                    Command::SetSoftwareBias => {
                        bias = config.scale.to_counts(&wrench.reading(&config.mount).0)
                    }
                    Command::ResetThresholdLatch => {}
                }
            }
        }
        if let Some(l) = &http {
            if let Ok((mut c, _)) = l.accept() {
                let _ = c.set_nonblocking(false);
                let _ = c.set_read_timeout(Some(Duration::from_millis(200)));
                let mut req = [0u8; 512];
                let _ = c.read(&mut req);
                let ok = req.starts_with(b"GET /netftapi2.xml");
                let reply = if ok {
                    format!("HTTP/1.0 200 OK\r\nContent-Type: text/xml\r\nContent-Length: {}\r\n\r\n{page}", page.len())
                } else {
                    "HTTP/1.0 404 Not Found\r\nContent-Length: 0\r\n\r\n".to_string()
                };
                let _ = c.write_all(reply.as_bytes());
            }
        }
        if config.lockstep {
            let v = wrench.versioned().1;
            // a version set before anyone listens is sent once someone does
            if version == Some(v) || client.is_none() {
                continue;
            }
            version = Some(v);
            ft = v;
        } else {
            if !ticker.due() {
                continue;
            }
            ft = ft.wrapping_add(1);
        }
        let Some(to) = client else { continue };
        let fault = shared.fault();
        if fault == Some(Fault::Silent) {
            continue;
        }
        rdt = rdt.wrapping_add(1);
        let mut counts = config.scale.to_counts(&wrench.reading(&config.mount).0);
        for (c, b) in counts.iter_mut().zip(bias) {
            *c = c.saturating_sub(b);
        }
        let record = Record {
            rdt_sequence: rdt,
            ft_sequence: ft,
            status: if fault == Some(Fault::DeviceFault) {
                0x8000_1000
            } else {
                0
            },
            counts,
        };
        let mut out = [0u8; netft::RECORD_LEN];
        if record.encode(&mut out).is_err() {
            continue;
        }
        let len = if fault == Some(Fault::Corrupt) {
            out.len() - 1
        } else {
            out.len()
        };
        let _ = socket.send_to(&out[..len], to);
        if let Some(r) = remaining.as_mut() {
            *r -= 1;
            if *r == 0 {
                client = None;
            }
        }
    }
}
