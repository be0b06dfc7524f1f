//! Writes seed corpora for the cargo-fuzz targets in `fuzz/`: the frames
//! the codecs' byte-vector tests check (encoded by the codecs themselves,
//! whose tests compare them with the sources' documented bytes), alone,
//! back to back, truncated and with garbage between them.
//!
//! cargo run -p forcectl-drivers --example fuzz_seeds -- crates/drivers/fuzz/corpus

use std::path::Path;

use forcectl_drivers::proto::canopen::{
    self, addr, Emergency, NmtCommand, NmtState, SdoRequest, SdoResponse,
};
use forcectl_drivers::proto::ft300::{self, Sample};
use forcectl_drivers::proto::modbus::{
    encode_exception, encode_read_reply, encode_write_reply, Request,
};
use forcectl_drivers::proto::netft::{Record, Request as RdtRequest};
use forcectl_drivers::proto::rtde::{self, FieldType, Recipe, Reply, Value};
use forcectl_drivers::proto::slcan::Frame;

fn write(dir: &Path, target: &str, name: &str, bytes: &[u8]) {
    let d = dir.join(target);
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join(name), bytes).unwrap();
}

/// `bytes` as is, twice, cut short, and with garbage before and between.
fn variants(dir: &Path, target: &str, name: &str, prefix: &[u8], bytes: &[u8]) {
    let mut v = prefix.to_vec();
    v.extend_from_slice(bytes);
    write(dir, target, name, &v);
    let mut twice = v.clone();
    twice.extend_from_slice(bytes);
    write(dir, target, &format!("{name}_twice"), &twice);
    write(dir, target, &format!("{name}_short"), &v[..v.len() - 1]);
    let mut noisy = prefix.to_vec();
    noisy.extend_from_slice(&[0x00, 0xFF, 0x13, 0x37]);
    noisy.extend_from_slice(bytes);
    noisy.extend_from_slice(&[0xAA]);
    noisy.extend_from_slice(bytes);
    write(dir, target, &format!("{name}_noisy"), &noisy);
}

fn main() {
    let dir = std::env::args().nth(1).expect("usage: fuzz_seeds DIR");
    let dir = Path::new(&dir);
    let mut b = [0u8; 1024];

    // Net F/T: a record and the start request
    let r = Record {
        rdt_sequence: 7,
        ft_sequence: 1234,
        status: 0,
        counts: [1_000_000, -2_000_000, 3, -4, 5, 600],
    };
    let n = r.encode(&mut b).unwrap();
    variants(dir, "netft", "record", &[], &b[..n]);
    let n = RdtRequest::start_streaming().encode(&mut b).unwrap();
    write(dir, "netft", "request", &b[..n]);

    // Modbus RTU / FT 300 registers: the first 6 bytes choose the request
    // the target awaits (slave, function selector, two u16)
    let read = ft300::read_force_request();
    let n = encode_read_reply(ft300::SLAVE, 3, &[100, 200, 300, 4, 5, 6], &mut b).unwrap();
    let head = [ft300::SLAVE, 0, 0, 180, 0, 6];
    variants(dir, "modbus", "read_reply", &head, &b[..n]);
    let n = read.encode(&mut b).unwrap();
    variants(dir, "modbus", "read_request", &head, &b[..n]);
    let n = encode_write_reply(ft300::SLAVE, 16, ft300::REG_STREAM, 1, &mut b).unwrap();
    variants(
        dir,
        "modbus",
        "write_reply",
        &[ft300::SLAVE, 2, 1, 154, 0, 1],
        &b[..n],
    );
    let n = ft300::start_stream_request().encode(&mut b).unwrap();
    variants(
        dir,
        "modbus",
        "stream_start",
        &[ft300::SLAVE, 2, 1, 154, 0, 1],
        &b[..n],
    );
    let n = encode_exception(ft300::SLAVE, 3, 2, &mut b).unwrap();
    variants(dir, "modbus", "exception", &head, &b[..n]);
    let n = Request::WriteSingle {
        slave: 1,
        register: 2,
        value: 3,
    }
    .encode(&mut b)
    .unwrap();
    variants(dir, "modbus", "write_single", &[1, 1, 0, 2, 0, 3], &b[..n]);

    // FT 300 stream frames (first byte: the feeding chunk size)
    let n = Sample::from_si(&[1.0, -2.0, 3.5, 0.1, -0.2, 0.3])
        .encode_stream_frame(&mut b)
        .unwrap();
    variants(dir, "ft300", "frame", &[15], &b[..n]);
    let n = ft300::encode_stop_stream(&mut b).unwrap();
    write(
        dir,
        "ft300",
        "jam",
        &[3].iter().chain(&b[..n]).copied().collect::<Vec<_>>(),
    );

    // slcan lines of the codec's tests
    for (i, line) in [
        &b"t10021133\r"[..],
        b"T000001002AA55\r",
        b"r7FF4\r",
        b"C\rS6\r\rO\rt10021133\rt7FF81122334455667788EA5F\rr1230\rz\r\x07V1013\r",
        b"t1002113\rt10X0\rt8000\rxyz\rt1\r\nt1000\r",
        b"\rt1001FF\r",
    ]
    .iter()
    .enumerate()
    {
        variants(dir, "slcan", &format!("line{i}"), &[3], line);
    }

    // CANopen frames: id (LE, 2 bytes), node, data, then PDO mapping words
    let node = 5u8;
    let mut frames: Vec<(String, Frame)> = vec![
        ("nmt".into(), canopen::nmt(NmtCommand::Start, node)),
        (
            "heartbeat".into(),
            canopen::heartbeat(node, NmtState::Operational),
        ),
        ("sync".into(), canopen::sync()),
        (
            "emcy".into(),
            Emergency {
                node,
                code: 0x8611,
                register: 1,
            }
            .encode(),
        ),
        (
            "sdo_upload".into(),
            SdoRequest::Upload(addr(0x6041, 0)).encode(node),
        ),
        (
            "sdo_download".into(),
            SdoRequest::download(addr(0x6060, 0), 8, 1)
                .unwrap()
                .encode(node),
        ),
        (
            "sdo_uploaded".into(),
            SdoResponse::Uploaded {
                at: addr(0x6041, 0),
                len: 2,
                data: [0x37, 0x02, 0, 0],
            }
            .encode(node),
        ),
        (
            "sdo_abort".into(),
            SdoResponse::Abort {
                at: addr(0x6041, 0),
                code: canopen::ABORT_NO_OBJECT,
            }
            .encode(node),
        ),
    ];
    frames.push((
        "tpdo".into(),
        Frame::new(0x185, &[0x37, 0x02, 0x10, 0x27, 0, 0]).unwrap(),
    ));
    for (name, f) in frames {
        let id = f.standard_id().unwrap_or(0);
        let mut v = id.to_le_bytes().to_vec();
        v.push(node - 1);
        let mut data = f.data().to_vec();
        data.resize(8, 0);
        v.extend_from_slice(&data[..8]);
        // statusword (16 bit) and position actual (32 bit) mapped
        for m in [0x6041_0010u32, 0x6064_0020] {
            v.extend_from_slice(&m.to_le_bytes());
        }
        write(dir, "canopen", &name, &v);
    }

    // RTDE: the first byte chooses the recipe and the feeding chunk size
    let recipe = Recipe::new(1, &[FieldType::F64, FieldType::Vector6]).unwrap();
    let n = recipe
        .encode(
            &[
                Value::F64(1.5),
                Value::Vector6([0.1, 0.2, 0.3, 0.4, 0.5, 0.6]),
            ],
            &mut b,
        )
        .unwrap();
    let data = b[..n].to_vec();
    let mut seq = Vec::new();
    for r in [
        Reply::ProtocolVersion(true),
        Reply::ControllerVersion([5, 11, 0, 0]),
        Reply::Setup {
            kind: rtde::SETUP_OUTPUTS,
            recipe: 1,
            types: "DOUBLE,VECTOR6D",
        },
        Reply::Started(true),
    ] {
        let n = r.encode(&mut b).unwrap();
        seq.extend_from_slice(&b[..n]);
    }
    seq.extend_from_slice(&data);
    variants(dir, "rtde", "session", &[0x05], &seq);
    variants(dir, "rtde", "data", &[0x41], &data);
    let n = rtde::Request::SetupOutputs {
        frequency: 125.0,
        names: "timestamp,actual_q",
    }
    .encode(&mut b)
    .unwrap();
    variants(dir, "rtde", "setup_request", &[0x05], &b[..n]);
}
