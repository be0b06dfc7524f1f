//! Net F/T: an RDT record (the sensor's datagram) and an RDT request (the
//! client's), from any bytes; decoded records feed the sequence tracker.
#![no_main]
use forcectl_drivers::proto::netft::{Record, Request, SequenceTracker};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = Request::decode(data);
    let mut t = SequenceTracker::default();
    for chunk in data.chunks(36) {
        if let Ok(r) = Record::decode(chunk) {
            let mut out = [0u8; 36];
            r.encode(&mut out).expect("a decoded record encodes");
            assert_eq!(Record::decode(&out), Ok(r));
            let _ = t.observe(r.rdt_sequence);
        }
    }
});
