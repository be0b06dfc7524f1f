//! UR RTDE: packets out of any byte stream for both sides (a client reads
//! the controller's packets, the controller a client's), fed in pieces;
//! data packages decoded against a recipe chosen by the first bytes.
#![no_main]
use forcectl_drivers::proto::rtde::{Decoder, FieldType, Packet, Recipe, Reply, Side, Value};
use libfuzzer_sys::fuzz_target;

const TYPES: [FieldType; 5] = [
    FieldType::F64,
    FieldType::Vector6,
    FieldType::I32,
    FieldType::U8,
    FieldType::Vector3,
];

fuzz_target!(|data: &[u8]| {
    let Some((&k, body)) = data.split_first() else {
        return;
    };
    let types: Vec<FieldType> = (0..(k % 4 + 1))
        .map(|i| TYPES[((k >> i) as usize + i as usize) % TYPES.len()])
        .collect();
    let recipe = Recipe::new(1, &types).expect("a recipe of known types");
    for side in [Side::Client, Side::Controller] {
        let mut d = Decoder::<512>::new(side);
        for chunk in body.chunks(k as usize % 64 + 1) {
            let mut at = 0;
            while at < chunk.len() {
                let n = d.feed(&chunk[at..]);
                while let Some(p) = d.next_packet() {
                    if let Ok(Packet::Reply(Reply::Data { fields, .. })) = p {
                        let mut v = [Value::U8(0); 4];
                        let _ = recipe.decode(fields, &mut v);
                    }
                    if let Ok(Packet::Reply(Reply::Setup { recipe: id, types, .. })) = p {
                        let _ = Recipe::from_setup_reply(id, types);
                    }
                }
                if n == 0 {
                    break;
                }
                at += n;
            }
        }
    }
});
