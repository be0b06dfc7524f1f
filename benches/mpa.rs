//! Branch-and-bound against exhaustive search on [BaptistaPredictive] problems, and one
//! whole MPA control step.
//!
//! `bnb/H{h}_M{m}` and `exhaustive/H{h}_M{m}`: one solve with horizon
//! `H_p = H_c = h` and `m` alternatives evenly spaced in [−0.05, 0.05] m, on
//! 64 [BaptistaPredictive] states (1 ms model, k_e = 1000 N/m, ρ_e = 45, references
//! within ±0.3 N of the current force), cycled. `mpa_step`: eqs (7), (14)-(20)
//! and the fuzzy scaling machine for the 2-DOF arm, H_p = H_c = 2, M = 3.
//! The fraction of nodes pruned is printed to stderr once per size.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

use forcectl::core::controller::Controller;
use forcectl::core::law::mpa::*;
use forcectl::core::plant::{Measurement, Wrench};
use forcectl::core::presets::baptista_predictive;
use nalgebra::{Vector2, Vector3};

struct Case<const H: usize> {
    x: f64,
    xdot: f64,
    xv_prev: f64,
    f_ref: [f64; H],
}

fn model() -> ForceModel<f64> {
    baptista_predictive::force_model().expect("model")
}

/// Deterministic [BaptistaPredictive] states (a small LCG, no RNG dependency).
fn cases<const H: usize>() -> Vec<Case<H>> {
    let mut s: u64 = 0x2545_F491_4F6C_DD1D;
    let mut u = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let m = model();
    (0..64)
        .map(|_| {
            let x = 0.505 + 0.01 * u();
            let xdot = -0.05 + 0.1 * u();
            let f0 = m.force(x, xdot);
            let mut f_ref = [0.0; H];
            let slope = -0.05 + 0.1 * u();
            let off = -0.3 + 0.6 * u();
            for (i, f) in f_ref.iter_mut().enumerate() {
                *f = f0 + off + slope * (i + 1) as f64;
            }
            Case {
                x,
                xdot,
                xv_prev: 0.5 + 0.1 * u(),
                f_ref,
            }
        })
        .collect()
}

fn make_input<'a, const H: usize>(
    c: &'a Case<H>,
    alts: &'a [f64],
    warm: &'a [f64],
) -> Input<'a, f64> {
    Input {
        x: c.x,
        xdot: c.xdot,
        xv_prev: c.xv_prev,
        f_ref: &c.f_ref,
        alternatives: alts,
        warm_start: Some(warm),
    }
}

fn alternatives<const M: usize>() -> [f64; M] {
    let mut a = [0.0; M];
    for (i, v) in a.iter_mut().enumerate() {
        *v = -0.05 + 0.1 * i as f64 / (M - 1) as f64;
    }
    a
}

fn bench_size<const H: usize, const M: usize>(c: &mut Criterion) {
    let p = Problem::new(
        model(),
        H,
        H,
        0.4,
        0.7,
        f64::INFINITY,
        0,
        LowerBound::Interval,
    )
    .expect("problem");
    let alts = alternatives::<M>();
    let cs = cases::<H>();
    let warm = [0.0; H];
    let id = format!("H{H}_M{M}");
    let mut ws = BranchAndBound::<f64, H, M>::new();
    // figures: nodes of both solvers and the fraction branch-and-bound pruned
    let (mut nb, mut ne, mut pruned) = (0u64, 0u64, 0u64);
    for c in &cs {
        let a = ws.solve(&p, &make_input(c, &alts, &warm));
        let e = ws.solve_exhaustive(&p, &make_input(c, &alts, &warm));
        assert_eq!(a.cost, e.cost);
        nb += a.stats.nodes as u64;
        ne += e.stats.nodes as u64;
        pruned += a.stats.pruned as u64;
    }
    eprintln!(
        "{id}: nodes per solve bnb {:.1}, exhaustive {:.1}; bnb visits {:.1} % of exhaustive's nodes, prunes {:.1} % of the children it makes",
        nb as f64 / 64.0,
        ne as f64 / 64.0,
        100.0 * nb as f64 / ne as f64,
        100.0 * pruned as f64 / nb as f64
    );
    let mut k = 0usize;
    c.bench_function(&format!("bnb/{id}"), |b| {
        b.iter(|| {
            k = (k + 1) % cs.len();
            ws.solve(&p, black_box(&make_input(&cs[k], &alts, &warm)))
        })
    });
    c.bench_function(&format!("exhaustive/{id}"), |b| {
        b.iter(|| {
            k = (k + 1) % cs.len();
            ws.solve_exhaustive(&p, black_box(&make_input(&cs[k], &alts, &warm)))
        })
    });
}

fn solves(c: &mut Criterion) {
    bench_size::<2, 3>(c);
    bench_size::<3, 5>(c);
    bench_size::<4, 7>(c);
    bench_size::<5, 7>(c);
}

fn mpa_step(c: &mut Criterion) {
    let arm = baptista_predictive::arm();
    let mpa = baptista_predictive::mpa().expect("the paper's MPA");
    let mut state = ForceMpaState::<f64, 2, 3>::new(0.55);
    let q = arm
        .inverse_kinematics(&Vector2::new(0.509, -0.4), true)
        .expect("ik");
    let mut meas = Measurement {
        time: 0.0,
        q,
        qd: Vector2::new(0.05, -0.1),
        wrench: Wrench::from_force(Vector3::new(9.9, 2.0, 0.0)),
    };
    let r = MpaReference {
        f_d: [10.0, 10.0],
        x_d: Vector2::new(0.5, -0.4),
        xd_d: Vector2::new(0.0, -0.1),
        transition: false,
    };
    let mut k = 0u32;
    c.bench_function("mpa_step", |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            meas.wrench.force.x = 9.9 + 0.001 * (k % 13) as f64;
            mpa.update(&mut state, black_box(&meas), black_box(&r))
        })
    });
}

criterion_group!(benches, solves, mpa_step);
criterion_main!(benches);
