//! Every decoder fed seeded random bytes, and valid frames spliced into
//! them: no panic, and every valid frame is still found. (A stand-in for
//! coverage-guided fuzzing, which needs a nightly toolchain.)

use forcectl_drivers::proto::{ft300, modbus, netft, rtde, slcan};

/// xorshift64*: deterministic bytes.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    fn bytes(&mut self, out: &mut [u8]) {
        for b in out {
            *b = self.next() as u8;
        }
    }
}

const ROUNDS: usize = 2000;

#[test]
fn ft300_stream_finds_every_frame_in_noise() {
    let mut rng = Rng(0x5EED_0001);
    let mut d = ft300::StreamDecoder::<64>::new();
    let mut found = 0;
    let mut noise = [0u8; 40];
    for k in 0..ROUNDS {
        let n = (rng.next() % 40) as usize;
        rng.bytes(&mut noise[..n]);
        let s = ft300::Sample {
            raw: [k as i16, 1, 2, 3, 4, 5],
        };
        let mut f = [0u8; 16];
        s.encode_stream_frame(&mut f).unwrap();
        for chunk in [&noise[..n], &f[..]] {
            let mut at = 0;
            while at < chunk.len() {
                at += d.feed(&chunk[at..]);
                while let Some(r) = d.next_sample() {
                    if let Ok(x) = r {
                        if x.raw[1..] == [1, 2, 3, 4, 5] {
                            found += 1;
                        }
                    }
                }
            }
        }
    }
    // a frame can only be lost to noise that forms a valid frame around it
    assert!(found >= ROUNDS - 2, "{found} of {ROUNDS}");
}

#[test]
fn modbus_decoders_survive_noise() {
    let mut rng = Rng(0x5EED_0002);
    let mut req = modbus::RequestDecoder::<256>::new(9);
    let mut rep = modbus::ReplyDecoder::<256>::new();
    let read = modbus::Request::read_holding(9, 180, 6);
    let mut good = [0u8; 8];
    read.encode(&mut good).unwrap();
    let mut found = 0;
    let mut noise = [0u8; 64];
    for _ in 0..ROUNDS {
        let n = (rng.next() % 64) as usize;
        rng.bytes(&mut noise[..n]);
        rep.expect(&read);
        rep.feed(&noise[..n]);
        while let Some(_r) = rep.next_reply() {}
        for chunk in [&noise[..n], &good[..]] {
            let mut at = 0;
            while at < chunk.len() {
                at += req.feed(&chunk[at..]);
                while let Some(r) = req.next_request() {
                    if r == Ok(read) {
                        found += 1;
                    }
                }
            }
        }
    }
    // a 0x09 in the noise just before the frame can swallow it (a request
    // of function 16 announcing more bytes): rare, not never
    assert!(found >= ROUNDS * 95 / 100, "{found} of {ROUNDS}");
}

#[test]
fn slcan_and_rtde_and_netft_survive_noise() {
    let mut rng = Rng(0x5EED_0003);
    let mut s = slcan::Decoder::new();
    let mut r = rtde::Decoder::<512>::new(rtde::Side::Client);
    let mut c = rtde::Decoder::<512>::new(rtde::Side::Controller);
    let mut noise = [0u8; 200];
    let mut frames = 0;
    for _ in 0..ROUNDS {
        let n = (rng.next() % 200) as usize;
        rng.bytes(&mut noise[..n]);
        // slcan: noise, a CR, then a good line
        let line = b"\rt1232AB55\r";
        for chunk in [&noise[..n], &line[..]] {
            let mut at = 0;
            while at < chunk.len() {
                at += s.feed(&chunk[at..]);
                while let Some(l) = s.next_line() {
                    if let Ok(slcan::Line::Frame(f)) = l {
                        if f.data() == [0xAB, 0x55] && f.standard_id() == Some(0x123) {
                            frames += 1;
                        }
                    }
                }
            }
        }
        for d in [&mut r, &mut c] {
            let mut at = 0;
            while at < n {
                at += d.feed(&noise[at..n]);
                while let Some(_p) = d.next_packet() {}
            }
        }
        let _ = netft::records(&noise[..n]).map(|it| it.count());
        let _ = netft::Request::decode(&noise[..n.min(8)]);
    }
    assert!(frames >= ROUNDS * 99 / 100, "{frames} of {ROUNDS}");
}
