//! slcan (LAWICEL ASCII): lines out of any byte stream; each frame decoded
//! is encoded again and must decode to itself.
#![no_main]
use forcectl_drivers::proto::slcan::{Decoder, Line, MAX_LINE};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&k, body)) = data.split_first() else {
        return;
    };
    let mut d = Decoder::new();
    for chunk in body.chunks(k as usize % 16 + 1) {
        let mut at = 0;
        while at < chunk.len() {
            let n = d.feed(&chunk[at..]);
            while let Some(l) = d.next_line() {
                if let Ok(Line::Frame(f)) = l {
                    let mut out = [0u8; MAX_LINE + 1];
                    let n = f.encode(&mut out).expect("a decoded frame encodes");
                    let mut again = Decoder::new();
                    assert_eq!(again.feed(&out[..n]), n);
                    match again.next_line() {
                        Some(Ok(Line::Frame(g))) => assert_eq!(f, g),
                        other => panic!("{f:?} encoded as {:?} decodes as {other:?}", &out[..n]),
                    }
                }
            }
            if n == 0 {
                break;
            }
            at += n;
        }
    }
});
