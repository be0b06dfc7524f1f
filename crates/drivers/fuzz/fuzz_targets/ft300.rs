//! Robotiq FT 300 stream mode: frames out of any byte stream, fed in
//! pieces of a size chosen by the first byte.
#![no_main]
use forcectl_drivers::proto::ft300::StreamDecoder;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&k, body)) = data.split_first() else {
        return;
    };
    let mut d = StreamDecoder::<64>::default();
    for chunk in body.chunks(k as usize % 32 + 1) {
        let mut at = 0;
        while at < chunk.len() {
            let n = d.feed(&chunk[at..]);
            while d.next_sample().is_some() {}
            if n == 0 {
                break;
            }
            at += n;
        }
    }
    while d.next_sample().is_some() {}
});
