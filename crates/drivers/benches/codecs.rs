//! Decode + encode of one frame for each codec: what a control period
//! spends in protocol code, apart from the I/O.
//!
//!     cargo bench -p forcectl-drivers --bench codecs

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use forcectl_drivers::proto::{canopen, cia402, ft300, modbus, netft, rtde, slcan};

fn netft(c: &mut Criterion) {
    let scale = netft::Scale::si(1.0e6, 1.0e6).unwrap();
    let mut wire = [0u8; 36];
    c.bench_function("netft: record encode + decode + scale", |b| {
        let mut tracker = netft::SequenceTracker::new();
        let mut seq = 0u32;
        b.iter(|| {
            seq = seq.wrapping_add(1);
            let r = netft::Record {
                rdt_sequence: seq,
                ft_sequence: seq,
                status: 0,
                counts: [1, -2, 3, -4, 5, -6],
            };
            r.encode(&mut wire).unwrap();
            let d = netft::Record::decode(black_box(&wire)).unwrap();
            tracker.observe(d.rdt_sequence);
            black_box(scale.to_si(&d.counts))
        })
    });
}

fn ft300(c: &mut Criterion) {
    let mut wire = [0u8; 16];
    let mut dec = ft300::StreamDecoder::<64>::new();
    c.bench_function("ft300: stream frame encode + decode (CRC both ways)", |b| {
        b.iter(|| {
            let s = ft300::Sample {
                raw: [100, -200, 300, -400, 500, -600],
            };
            s.encode_stream_frame(&mut wire).unwrap();
            dec.feed(black_box(&wire));
            black_box(dec.next_sample().unwrap().unwrap().to_si())
        })
    });
    let mut req = [0u8; 8];
    let mut reply = [0u8; 32];
    let mut rd = modbus::ReplyDecoder::<256>::new();
    c.bench_function(
        "modbus: read request encode + 6-register reply decode",
        |b| {
            let n = modbus::encode_read_reply(9, 3, &[1, 2, 3, 4, 5, 6], &mut reply).unwrap();
            b.iter(|| {
                let r = ft300::read_force_request();
                r.encode(&mut req).unwrap();
                rd.expect(&r);
                rd.feed(black_box(&reply[..n]));
                black_box(rd.next_reply().unwrap().unwrap())
            })
        },
    );
}

fn slcan_canopen(c: &mut Criterion) {
    let map = canopen::PdoMap::new(&[
        canopen::Mapped {
            at: cia402::CONTROLWORD,
            bits: 16,
        },
        canopen::Mapped {
            at: cia402::TARGET_POSITION,
            bits: 32,
        },
    ])
    .unwrap();
    let mut line = [0u8; 32];
    let mut dec = slcan::Decoder::new();
    let mut master = cia402::Master::new();
    c.bench_function(
        "slcan + CANopen: RPDO encode, TPDO decode, CiA 402 step",
        |b| {
            b.iter(|| {
                let f = map.pack(0x205, &[0x0F, 123_456]).unwrap();
                let n = f.encode(&mut line).unwrap();
                dec.feed(black_box(&line[..n]));
                let Some(Ok(slcan::Line::Frame(g))) = dec.next_line() else {
                    unreachable!()
                };
                let mut v = [0u32; 2];
                map.unpack(&g, &mut v).unwrap();
                black_box(master.controlword(0x0237, true))
            })
        },
    );
}

fn rtde(c: &mut Criterion) {
    use rtde::{FieldType as T, Value as V};
    let recipe =
        rtde::Recipe::new(1, &[T::F64, T::Vector6, T::Vector6, T::Vector6, T::I32]).unwrap();
    let values = [
        V::F64(1.0),
        V::Vector6([0.1; 6]),
        V::Vector6([0.2; 6]),
        V::Vector6([0.3; 6]),
        V::I32(7),
    ];
    let mut wire = [0u8; 256];
    let mut dec = rtde::Decoder::<512>::new(rtde::Side::Client);
    c.bench_function("rtde: 160-byte data package encode + decode", |b| {
        b.iter(|| {
            let n = recipe.encode(&values, &mut wire).unwrap();
            dec.feed(black_box(&wire[..n]));
            let Some(Ok(rtde::Packet::Reply(rtde::Reply::Data { fields, .. }))) = dec.next_packet()
            else {
                unreachable!()
            };
            let mut out = [V::U8(0); 5];
            recipe.decode(fields, &mut out).unwrap();
            black_box(out)
        })
    });
}

criterion_group!(benches, netft, ft300, slcan_canopen, rtde);
criterion_main!(benches);
