//! Fuzzy inference benchmarks: one evaluation of [PositionInterface]'s 2-input, 49-rule
//! Mamdani fuzzy PI at resolution 101, and of [MarquesFuzzyAdaptive]'s 2-input, 25-rule
//! Sugeno fuzzy inverse model (the 1 kHz-loop case), and of a 2-input, 25-rule
//! first-order Sugeno system (Linear consequents) on the fuzzylite engine, on
//! self-generated inputs.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::path::Path;

use forcectl::core::fuzzy::fl::LiteState;
use forcectl::core::fuzzy::FisFiring;
use forcectl::fuzzy::{Lite, System};

fn load(name: &str) -> System {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fuzzy")
        .join(name);
    System::from_file(&path).expect("fuzzy fixture")
}

/// 64 input pairs spread over the ranges (before the input gains `ge`, `gde`).
fn inputs(ge: f64, gde: f64) -> Vec<[f64; 2]> {
    (0..64)
        .map(|k| {
            let a = ((k * 37) % 64) as f64 / 63.0 * 2.0 - 1.0;
            let b = ((k * 11) % 64) as f64 / 63.0 * 2.0 - 1.0;
            [0.9 * a / ge, 0.9 * b / gde]
        })
        .collect()
}

fn bench_eval(c: &mut Criterion, id: &str, sys: &System, xs: &[[f64; 2]]) {
    let fis = sys.core();
    let mut firing = FisFiring::new();
    let mut k = 0usize;
    c.bench_function(id, |b| {
        b.iter(|| {
            k = (k + 1) % xs.len();
            let x = xs.get(k).copied().unwrap_or([0.0, 0.0]);
            black_box(fis.evaluate(black_box(&x), &mut firing).first())
        })
    });
}

fn fuzzy(c: &mut Criterion) {
    let pi = load("position_interface_fuzzy_pi.toml");
    assert_eq!(pi.core().n_rules(), 49);
    assert_eq!(pi.core().operators().resolution, 101);
    bench_eval(c, "fuzzy/mamdani_7x7_r101", &pi, &inputs(0.0167, 0.3333));
    let inv = load("marques_inverse.toml");
    assert_eq!(inv.core().n_rules(), 25);
    bench_eval(c, "fuzzy/sugeno_5x5", &inv, &inputs(4.0, 1.0));

    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzzy/sugeno_linear_5x5.fll");
    let lin = Lite::from_file(&path).expect("fuzzy fixture");
    assert_eq!(lin.core().n_rules(), 25);
    let engine = lin.core();
    let mut state = Box::new(LiteState::new());
    let xs = inputs(1.0, 1.0);
    let mut k = 0usize;
    c.bench_function("fuzzy/sugeno_linear_5x5", |b| {
        b.iter(|| {
            k = (k + 1) % xs.len();
            let x = xs.get(k).copied().unwrap_or([0.0, 0.0]);
            black_box(engine.evaluate(black_box(&x), &mut state).first().copied())
        })
    });
}

criterion_group!(benches, fuzzy);
criterion_main!(benches);
