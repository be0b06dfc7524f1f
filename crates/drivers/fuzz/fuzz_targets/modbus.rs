//! Modbus RTU: the reply decoder awaiting a request chosen by the first
//! bytes, and the request decoder (the device side), fed in pieces.
#![no_main]
use forcectl_drivers::proto::modbus::{ReplyDecoder, Request, RequestDecoder};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if data.len() < 6 {
        return;
    }
    let (head, body) = data.split_at(6);
    let a = u16::from_be_bytes([head[2], head[3]]);
    let b = u16::from_be_bytes([head[4], head[5]]);
    let request = match head[1] % 3 {
        0 => Request::Read {
            slave: head[0],
            input: head[1] & 0x80 != 0,
            start: a,
            count: b % 126,
        },
        1 => Request::WriteSingle {
            slave: head[0],
            register: a,
            value: b,
        },
        _ => Request::WriteMultiple {
            slave: head[0],
            start: a,
            count: b % 124,
            values: [b; forcectl_drivers::proto::modbus::MAX_WRITE],
        },
    };
    let mut replies = ReplyDecoder::<256>::new();
    let mut requests = RequestDecoder::<256>::new(head[0]);
    let step = (head[1] as usize % 7) + 1;
    for chunk in body.chunks(step) {
        replies.expect(&request);
        let mut at = 0;
        while at < chunk.len() {
            let k = replies.feed(&chunk[at..]);
            while replies.next_reply().is_some() {}
            if k == 0 {
                break;
            }
            at += k;
        }
        let mut at = 0;
        while at < chunk.len() {
            let k = requests.feed(&chunk[at..]);
            while let Some(r) = requests.next_request() {
                if let Ok(r) = r {
                    let mut out = [0u8; 256];
                    let _ = r.encode(&mut out);
                }
            }
            if k == 0 {
                break;
            }
            at += k;
        }
    }
    let _ = Request::decode(body);
});
