//! forcectl's drivers against independent device-side peers from PyPI:
//! pymodbus's serial server (the FT 300 driver's Modbus side) and canopen's
//! LocalNode over python-can's slcan (the SDO client), each on a pty.
//! The Python is FORCECTL_PYTHON (scripts/test.sh: the project's venv);
//! without the packages the tests say so and pass, except under CI, where
//! scripts/requirements-test.txt installs them and their absence fails.

use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use forcectl_drivers::device::canopen::{Cia402, DriveConfig, Slcan};
use forcectl_drivers::device::ft300::Ft300;
use forcectl_drivers::io::serial::{self, SerialPort};
use forcectl_drivers::proto::canopen::{addr, SdoRequest, ABORT_NO_OBJECT};
use forcectl_drivers::proto::slcan::Bitrate;
use forcectl_drivers::ErrorKind;

struct Peer(Child);

impl Drop for Peer {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn script(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/python/peers")
        .join(name)
}

/// Start the peer; `None` (with a note) when its Python packages are absent
/// outside CI.
fn peer(args: &[&str], modules: &str) -> Option<Peer> {
    let python = std::env::var("FORCECTL_PYTHON").unwrap_or_else(|_| "python3".into());
    let probe = Command::new(&python)
        .args(["-c", &format!("import {modules}")])
        .output();
    if !probe.as_ref().is_ok_and(|o| o.status.success()) {
        assert!(
            std::env::var_os("CI").is_none(),
            "{python} lacks {modules} (scripts/requirements-test.txt installs them)"
        );
        eprintln!("note: {python} lacks {modules}: peer test not run");
        return None;
    }
    let mut child = Command::new(&python)
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    assert_eq!(line.trim(), "ready", "the peer did not start");
    Some(Peer(child))
}

#[test]
fn ft300_driver_reads_registers_from_pymodbus() {
    let (master, slave) = serial::pty_pair().unwrap();
    let path = slave.name().unwrap();
    let server = script("modbus_server.py");
    let Some(_peer) = peer(&[server.to_str().unwrap(), &path], "pymodbus, serial") else {
        return;
    };
    let t = Duration::from_millis(1000);
    let mut s = Ft300::connect(master, t).unwrap();
    assert_eq!(s.firmware(), b"FTS300");
    let regs = s.read_registers(180, 6, t).unwrap();
    assert_eq!(
        regs,
        vec![150, (-200i16) as u16, 1025, 100, (-200i16) as u16, 30]
    );
    assert_eq!(s.read_registers(514, 1, t).unwrap(), vec![2026]);
    // pymodbus answers an address outside its block with exception 2
    let e = s.read_registers(590, 20, t).unwrap_err();
    assert_eq!((e.kind(), e.code()), (ErrorKind::Device, Some(2)), "{e}");
    drop(slave);
}

#[test]
fn sdo_client_against_canopen_local_node() {
    let (master, slave) = serial::pty_pair().unwrap();
    let path = slave.name().unwrap();
    let node = script("canopen_node.py");
    let Some(_peer) = peer(
        &[node.to_str().unwrap(), &path, "5"],
        "canopen, can, serial",
    ) else {
        return;
    };
    let bus = Slcan::open(master, Bitrate::K500).unwrap();
    let cfg = DriveConfig {
        node: 5,
        period: Duration::from_millis(2),
        heartbeat: Duration::from_millis(20),
        heartbeat_timeout: Duration::from_millis(100),
        timeout: Duration::from_millis(1000),
        increments_per_unit: 10_000.0,
    };
    // SDO access alone: this node has no PDO objects to set up
    let mut d = Cia402::connect_without_setup(bus, cfg).unwrap();
    assert_eq!(
        d.sdo_transfer(SdoRequest::Upload(addr(0x1000, 0))).unwrap(),
        0x0002_0192
    );
    assert_eq!(
        d.sdo_transfer(SdoRequest::Upload(addr(0x6041, 0))).unwrap(),
        0x0250
    );
    d.sdo_transfer(SdoRequest::download(addr(0x607A, 0), (-1234i32) as u32, 4).unwrap())
        .unwrap();
    assert_eq!(
        d.sdo_transfer(SdoRequest::Upload(addr(0x607A, 0))).unwrap() as i32,
        -1234
    );
    d.sdo_transfer(SdoRequest::download(addr(0x6060, 0), 8, 1).unwrap())
        .unwrap();
    assert_eq!(
        d.sdo_transfer(SdoRequest::Upload(addr(0x6060, 0))).unwrap(),
        8
    );
    let e = d
        .sdo_transfer(SdoRequest::Upload(addr(0x2345, 0)))
        .unwrap_err();
    assert_eq!(
        (e.kind(), e.code()),
        (ErrorKind::Device, Some(ABORT_NO_OBJECT)),
        "{e}"
    );
    // the CSP set-up's first PDO write, refused as a node without it would
    let e = d
        .sdo_transfer(SdoRequest::download(addr(0x1400, 1), 0x205, 4).unwrap())
        .unwrap_err();
    assert_eq!(
        (e.kind(), e.code()),
        (ErrorKind::Device, Some(ABORT_NO_OBJECT)),
        "{e}"
    );
    drop(slave);
}
