//! `forcectl sim-device KIND`: one device simulator, speaking the real
//! protocol, until Ctrl-C (or `--duration`).

use std::io::Write;
use std::net::{IpAddr, SocketAddr};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use clap::ValueEnum;
use forcectl_drivers::proto::netft::Scale;
use forcectl_drivers::sim::{self, WrenchCell};

/// The devices `sim-device` can be.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Kind {
    /// ATI Net F/T: RDT over UDP (default port 49152), netftapi2.xml over HTTP.
    Netft,
    /// Robotiq FT 300: Modbus RTU and stream mode on a pty.
    Ft300,
    /// A CiA 402 drive (CANopen over slcan) on a pty.
    Cia402,
    /// A Universal Robots controller: RTDE over TCP (default port 30004).
    Ur,
}

/// Options of `sim-device`.
#[derive(Debug, Clone, clap::Args)]
pub struct Options {
    /// Which device.
    #[arg(value_enum)]
    pub kind: Kind,
    /// netft, ur: the UDP/TCP port (0: any free one; default the device's
    /// own, 49152 or 30004). ft300, cia402: a path to link to the pty.
    #[arg(long)]
    pub port: Option<String>,
    /// The address to listen on (netft, ur).
    #[arg(long, default_value = "127.0.0.1")]
    pub bind: IpAddr,
    /// netft: the TCP port of the HTTP server for netftapi2.xml (0: any free one).
    #[arg(long)]
    pub http_port: Option<u16>,
    /// The wrench the sensor reports (netft, ft300) or the robot's TCP force (ur):
    /// Fx,Fy,Fz,Tx,Ty,Tz in N and N·m.
    #[arg(long, value_parser = parse_wrench, default_value = "0,0,0,0,0,0", allow_hyphen_values = true)]
    pub wrench: [f64; 6],
    /// Samples per second (netft: 1000, ft300: 100).
    #[arg(long, value_parser = parse_positive)]
    pub rate: Option<f64>,
    /// ft300: stream from the start, as a sensor a previous session left streaming.
    #[arg(long)]
    pub streaming: bool,
    /// cia402: the CANopen node id.
    #[arg(long, default_value_t = 5)]
    pub node: u8,
    /// Stop after this many seconds (default: run until Ctrl-C).
    #[arg(long, value_parser = parse_positive)]
    pub duration: Option<f64>,
}

fn parse_positive(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("`{s}` is not a positive number")),
    }
}

fn parse_wrench(s: &str) -> Result<[f64; 6], String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| {
            x.trim()
                .parse::<f64>()
                .map_err(|_| format!("`{x}` is not a number"))
        })
        .collect::<Result<_, _>>()?;
    let w: [f64; 6] = v
        .try_into()
        .map_err(|v: Vec<f64>| format!("six values Fx,Fy,Fz,Tx,Ty,Tz, got {}", v.len()))?;
    if w.iter().any(|x| !x.is_finite()) {
        return Err("values must be finite".into());
    }
    Ok(w)
}

fn io_err(context: String) -> impl FnOnce(std::io::Error) -> forcectl::Error {
    move |source| forcectl::Error::Io { context, source }
}

fn net_port(o: &Options, default: u16) -> Result<u16, forcectl::Error> {
    match &o.port {
        None => Ok(default),
        Some(p) => p.parse::<u16>().map_err(|_| forcectl::Error::Io {
            context: format!("--port {p}"),
            source: std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                "not a port number (0..65535)",
            ),
        }),
    }
}

/// Link `--port PATH` to the pty, replacing an old link.
fn link(o: &Options, pty: &str) -> Result<Option<PathBuf>, forcectl::Error> {
    let Some(p) = &o.port else { return Ok(None) };
    let path = PathBuf::from(p);
    if std::fs::symlink_metadata(&path).is_ok_and(|m| m.file_type().is_symlink()) {
        let _ = std::fs::remove_file(&path);
    }
    std::os::unix::fs::symlink(pty, &path).map_err(io_err(format!(
        "--port {}: linking to {pty}",
        path.display()
    )))?;
    Ok(Some(path))
}

/// Run the simulator.
pub fn run(o: &Options) -> Result<(), forcectl::Error> {
    let cell = WrenchCell::new(o.wrench);
    let mut linked = None;
    let (_handle, line) = match o.kind {
        Kind::Netft => {
            let port = net_port(o, forcectl_drivers::proto::netft::PORT)?;
            let cfg = sim::netft::Config {
                bind: SocketAddr::new(o.bind, port),
                rate: o.rate.unwrap_or(1000.0),
                scale: Scale::si(1.0e6, 1.0e6).map_err(|e| forcectl::Error::Io {
                    context: "netft scale".into(),
                    source: std::io::Error::other(e.to_string()),
                })?,
                http: o.http_port.map(|p| SocketAddr::new(o.bind, p)),
                lockstep: false,
                mount: Default::default(),
            };
            let (h, http) = sim::netft::spawn(cfg, cell)
                .map_err(io_err(format!("netft: udp {}:{port}", o.bind)))?;
            let mut line = format!("netft listening on udp {}", h.address);
            if let Some(a) = http {
                line += &format!(", http://{a}/netftapi2.xml");
            }
            (h, line)
        }
        Kind::Ft300 => {
            let cfg = sim::ft300::Config {
                rate: o.rate.unwrap_or(100.0),
                streaming: o.streaming,
                lockstep_every: None,
                mount: Default::default(),
            };
            let h = sim::ft300::spawn(cfg, cell).map_err(io_err("ft300: pty".into()))?;
            linked = link(o, &h.address)?;
            let line = format!(
                "ft300 listening on {} (Modbus RTU, slave 9, 19200 8N1)",
                h.address
            );
            (h, line)
        }
        Kind::Cia402 => {
            let cfg = sim::cia402::Config {
                node: o.node,
                ..Default::default()
            };
            let (h, _) = sim::cia402::spawn(cfg).map_err(io_err("cia402: pty".into()))?;
            linked = link(o, &h.address)?;
            let line = format!(
                "cia402 listening on {} (slcan, CANopen node {})",
                h.address, o.node
            );
            (h, line)
        }
        Kind::Ur => {
            let port = net_port(o, forcectl_drivers::proto::rtde::PORT)?;
            let cfg = sim::ur::Config {
                bind: SocketAddr::new(o.bind, port),
                ..Default::default()
            };
            let (h, _) =
                sim::ur::spawn(cfg, cell).map_err(io_err(format!("ur: tcp {}:{port}", o.bind)))?;
            let line = format!("ur listening on tcp {} (RTDE)", h.address);
            (h, line)
        }
    };
    match &linked {
        Some(p) => println!("{line}, linked at {}", p.display()),
        None => println!("{line}"),
    }
    let _ = std::io::stdout().flush();
    let stop: &'static AtomicBool = Box::leak(Box::new(AtomicBool::new(false)));
    if let Err(e) = ctrlc::set_handler(move || stop.store(true, Ordering::SeqCst)) {
        eprintln!("warning: cannot install the Ctrl-C handler: {e}");
    }
    let t0 = Instant::now();
    let until = o.duration.map(Duration::from_secs_f64);
    while !stop.load(Ordering::SeqCst) && until.is_none_or(|d| t0.elapsed() < d) {
        std::thread::sleep(Duration::from_millis(20));
    }
    if let Some(p) = linked {
        let _ = std::fs::remove_file(p);
    }
    Ok(())
}
