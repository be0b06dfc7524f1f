//! CANopen and CiA 402: any frame (id from the first two bytes, up to 8
//! data bytes) through every decoder of a frame, PDO unpacking with a
//! mapping from the next bytes, and the statusword's state.
#![no_main]
use forcectl_drivers::proto::canopen::{
    parse_heartbeat, parse_nmt, Emergency, HeartbeatMonitor, Mapped, PdoMap, SdoClient,
    SdoRequest, SdoResponse,
};
use forcectl_drivers::proto::cia402::{Master, State};
use forcectl_drivers::proto::slcan::Frame;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if data.len() < 3 {
        return;
    }
    let id = u16::from_le_bytes([data[0], data[1]]) & 0x7FF;
    let node = (data[2] % 127) + 1;
    let rest = &data[3..];
    let (payload, mapping) = rest.split_at(rest.len().min(8));
    let Some(f) = Frame::new(id, payload) else {
        return;
    };
    let _ = parse_nmt(&f);
    let _ = parse_heartbeat(&f);
    let _ = Emergency::decode(&f);
    let _ = SdoRequest::decode(&f, node);
    let _ = SdoResponse::decode(&f, node);
    if let Ok(mut c) = SdoClient::new(node) {
        let _ = c.request(SdoRequest::Upload(forcectl_drivers::proto::canopen::addr(0x6041, 0)));
        let _ = c.on_frame(&f);
    }
    if let Ok(mut h) = HeartbeatMonitor::new(node, 0.1) {
        let _ = h.on_frame(&f, 0.0);
        let _ = h.check(0.05);
    }
    let mut entries = [Mapped {
        at: forcectl_drivers::proto::canopen::addr(0, 0),
        bits: 8,
    }; 8];
    let mut n = 0;
    for w in mapping.chunks_exact(4).take(8) {
        if let Ok(m) = Mapped::decode(u32::from_le_bytes([w[0], w[1], w[2], w[3]])) {
            entries[n] = m;
            n += 1;
        }
    }
    if let Ok(map) = PdoMap::new(&entries[..n]) {
        let mut out = [0u32; 8];
        if map.unpack(&f, &mut out).is_ok() {
            let g = map.pack(id, &out[..n]).expect("unpacked values pack");
            assert_eq!(&g.data()[..map.bytes()], &f.data()[..map.bytes()]);
        }
    }
    if payload.len() >= 2 {
        let sw = u16::from_le_bytes([payload[0], payload[1]]);
        let _ = State::from_statusword(sw);
        let mut m = Master::new();
        let _ = m.controlword(sw, payload.len() % 2 == 0);
    }
});
