//! Branch-and-bound against exhaustive enumeration, on random problems.

use super::*;

/// SplitMix64: a tiny seeded generator for reproducible random problems.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next() >> 11) as f64 / (1u64 << 53) as f64)
    }
    fn int(&mut self, lo: usize, hi: usize) -> usize {
        lo + (self.next() % (hi - lo + 1) as u64) as usize
    }
}

struct Case {
    problem: Problem<f64>,
    x: f64,
    xdot: f64,
    xv_prev: f64,
    f_ref: [f64; 5],
    alts: [f64; 9],
    n_alt: usize,
    warm: Option<[f64; 5]>,
}

fn random_case(rng: &mut Rng, constrained: bool) -> Case {
    let h_p = rng.int(1, 5);
    let h_c = rng.int(1, h_p);
    let period = rng.uniform(1e-3, 2e-2);
    let model = ForceModel::new(
        rng.uniform(0.5, 5.0),
        rng.uniform(0.0, 100.0),
        rng.uniform(50.0, 2000.0),
        rng.uniform(100.0, 5000.0),
        rng.uniform(0.0, 100.0),
        0.5,
        period,
        rng.int(1, 3) as u32,
    )
    .unwrap()
    .with_contact(if rng.int(0, 1) == 0 {
        ModelContact::Unilateral
    } else {
        ModelContact::Bilateral
    });
    let xv_prev = rng.uniform(0.45, 0.6);
    let (lo, hi, rate) = if constrained {
        (
            xv_prev - rng.uniform(0.0, 0.08),
            xv_prev + rng.uniform(0.0, 0.08),
            rng.uniform(0.01, 0.06),
        )
    } else {
        (f64::NEG_INFINITY, f64::INFINITY, f64::INFINITY)
    };
    let problem = Problem::new(model, h_p, h_c, lo, hi, rate, 0, LowerBound::Interval).unwrap();
    let n_alt = rng.int(3, 9);
    let mut alts = [0.0; 9];
    for a in alts.iter_mut().take(n_alt) {
        *a = rng.uniform(-0.05, 0.05);
    }
    if rng.int(0, 1) == 0 {
        alts[rng.int(0, n_alt - 1)] = 0.0;
    }
    let mut f_ref = [0.0; 5];
    for f in &mut f_ref {
        *f = rng.uniform(0.0, 40.0);
    }
    let warm = if rng.int(0, 2) > 0 {
        let mut w = [0.0; 5];
        for v in &mut w {
            *v = rng.uniform(-0.05, 0.05);
        }
        Some(w)
    } else {
        None
    };
    Case {
        problem,
        x: rng.uniform(0.49, 0.53),
        xdot: rng.uniform(-0.3, 0.3),
        xv_prev,
        f_ref,
        alts,
        n_alt,
        warm,
    }
}

fn input(c: &Case) -> Input<'_, f64> {
    Input {
        x: c.x,
        xdot: c.xdot,
        xv_prev: c.xv_prev,
        f_ref: &c.f_ref,
        alternatives: &c.alts[..c.n_alt],
        warm_start: c.warm.as_ref().map(|w| &w[..]),
    }
}

#[test]
fn branch_and_bound_equals_exhaustive_on_random_problems() {
    let mut rng = Rng(0x5EED_0000);
    let mut bnb = BranchAndBound::<f64, 5, 9>::new();
    let mut ex = BranchAndBound::<f64, 5, 9>::new();
    let (mut nodes_bnb, mut nodes_ex, mut same_seq, mut infeasible) = (0u64, 0u64, 0, 0);
    let n = 4000;
    for k in 0..n {
        let constrained = k % 2 == 1;
        let c = random_case(&mut rng, constrained);
        for bound in [LowerBound::Interval, LowerBound::Zero] {
            let p = c.problem.with_bound(bound);
            let inp = input(&c);
            let a = bnb.solve(&p, &inp);
            let b = ex.solve_exhaustive(&p, &inp);
            assert_eq!(
                a.status, b.status,
                "case {k}: {:?} vs {:?}",
                a.status, b.status
            );
            if b.status == Status::Infeasible {
                infeasible += 1;
                continue;
            }
            assert_eq!(b.status, Status::Optimal);
            // exactly the optimum's cost: the same arithmetic on the same sequence
            assert_eq!(
                a.cost, b.cost,
                "case {k} ({bound:?}): bnb {:?} ex {:?}",
                a.sequence, b.sequence
            );
            let h_c = p.control_horizon();
            if a.sequence[..h_c] == b.sequence[..h_c] {
                same_seq += 1;
            } else {
                // a tie: the other sequence costs exactly the same
                assert_eq!(cost(&p, &inp, &a.sequence[..h_c]), b.cost, "case {k}");
            }
            assert_eq!(cost(&p, &inp, &a.sequence[..h_c]), a.cost);
            if bound == LowerBound::Interval {
                nodes_bnb += a.stats.nodes as u64;
                nodes_ex += b.stats.nodes as u64;
            }
        }
    }
    assert!(same_seq > n, "{same_seq}");
    assert!(infeasible < n / 4, "{infeasible}");
    assert!(nodes_bnb < nodes_ex, "bnb {nodes_bnb} ex {nodes_ex}");
}

#[test]
fn budget_exhaustion_is_a_status_with_the_best_so_far() {
    let model = ForceModel::new(2.5, 50.0, 250.0, 1000.0, 45.0, 0.5, 1e-3, 1).unwrap();
    let p = Problem::new(
        model,
        5,
        5,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::INFINITY,
        7,
        LowerBound::Zero,
    )
    .unwrap();
    let alts = [-0.05, -0.02, 0.0, 0.02, 0.05];
    let f_ref = [12.0; 5];
    let warm = [0.0; 5];
    let inp = Input {
        x: 0.51,
        xdot: 0.0,
        xv_prev: 0.55,
        f_ref: &f_ref,
        alternatives: &alts,
        warm_start: Some(&warm),
    };
    let mut s = BranchAndBound::<f64, 5, 5>::new();
    let sol = s.solve(&p, &inp);
    assert_eq!(sol.status, Status::BudgetExhausted);
    assert!(sol.cost <= cost(&p, &inp, &warm));
    assert!(sol.stats.nodes >= 7);
}

#[test]
fn constraints_prune_and_infeasible_is_reported() {
    let model = ForceModel::new(2.5, 50.0, 250.0, 1000.0, 45.0, 0.5, 1e-3, 1).unwrap();
    // x_v = 0.7 lies outside [0.4, 0.6] and no increment within the rate brings it back
    let p = Problem::new(model, 2, 2, 0.4, 0.6, 0.01, 0, LowerBound::Interval).unwrap();
    let alts = [-0.01, 0.0, 0.01];
    let f_ref = [10.0; 2];
    let inp = Input {
        x: 0.51,
        xdot: 0.0,
        xv_prev: 0.7,
        f_ref: &f_ref,
        alternatives: &alts,
        warm_start: None,
    };
    let mut s = BranchAndBound::<f64, 2, 3>::new();
    let sol = s.solve(&p, &inp);
    assert_eq!(sol.status, Status::Infeasible);
    assert_eq!(sol.sequence, [0.0; 2]);
    // too few references, more alternatives than the capacity
    let short = Input {
        f_ref: &f_ref[..1],
        ..inp
    };
    assert_eq!(s.solve(&p, &short).status, Status::InvalidInput);
    let many = [0.0; 4];
    let wide = Input {
        alternatives: &many,
        xv_prev: 0.5,
        ..inp
    };
    assert_eq!(s.solve(&p, &wide).status, Status::InvalidInput);
}

#[test]
fn interval_bound_prunes_more_than_zero_on_the_papers_problems() {
    // The [BaptistaPredictive] problem: 1 ms steps, so every sequence predicts nearly the
    // same forces; the zero bound can hardly prune, the interval bound can.
    let model = ForceModel::new(2.5, 50.0, 250.0, 1000.0, 45.0, 0.5, 1e-3, 1).unwrap();
    let p = Problem::new(
        model,
        5,
        5,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::INFINITY,
        0,
        LowerBound::Interval,
    )
    .unwrap();
    let alts = [-0.05, -0.03, -0.01, 0.0, 0.01, 0.03, 0.05];
    let f_ref = [10.2, 10.4, 10.6, 10.8, 11.0];
    let inp = Input {
        x: 0.51,
        xdot: 0.01,
        xv_prev: 0.55,
        f_ref: &f_ref,
        alternatives: &alts,
        warm_start: Some(&[0.0; 5]),
    };
    let mut s = BranchAndBound::<f64, 5, 7>::new();
    let a = s.solve(&p, &inp);
    let z = s.solve(&p.with_bound(LowerBound::Zero), &inp);
    let e = s.solve_exhaustive(&p, &inp);
    assert_eq!(a.cost, e.cost);
    assert_eq!(z.cost, e.cost);
    assert!(
        a.stats.nodes * 10 < e.stats.nodes,
        "{:?} vs {:?}",
        a.stats,
        e.stats
    );
    assert!(
        a.stats.nodes < z.stats.nodes,
        "{:?} vs {:?}",
        a.stats,
        z.stats
    );
}

#[test]
fn scaling_machine_eq27_28() {
    let fsm = FuzzyScalingMachine {
        small_error: Mf::<f64>::triangle(-1.0, 0.0, 1.0).unwrap(),
        small_change: Mf::trapezoid(-0.5, -0.1, 0.1, 0.5).unwrap(),
    };
    assert_eq!(fsm.gamma(0.0, 0.0), 0.0);
    // μ_e(0.5) = 0.5, μ_Δe(0) = 1: γ = 1 − 0.5
    assert!((fsm.gamma(0.5, 0.0) - 0.5).abs() < 1e-15);
    // μ_e(0) = 1, μ_Δe(0.3) = 0.5: γ = 0.5
    assert!((fsm.gamma(0.0, 0.3) - 0.5).abs() < 1e-15);
    assert_eq!(fsm.gamma(3.0, 0.0), 1.0);
    assert_eq!(fsm.gamma(f64::NAN, 0.0), 1.0);
}

#[test]
fn domain_alternatives_eq23() {
    let a = Alternatives::<f64, 5>::domain(&[0.1, 0.5]).unwrap();
    let mut out = [0.0; 5];
    // X = [0.4, 0.7], x_v(k−1) = 0.5: x⁺ = 0.2, x⁻ = −0.1
    let n = a.scaled(0.5, 0.5, (0.4, 0.7), &mut out);
    assert_eq!(n, 5);
    let want = [
        0.0,
        0.5 * 0.1 * 0.2,
        0.5 * 0.1 * -0.1,
        0.5 * 0.5 * 0.2,
        0.5 * 0.5 * -0.1,
    ];
    for (o, w) in out.iter().zip(want) {
        assert!((o - w).abs() < 1e-15);
    }
    assert!(Alternatives::<f64, 4>::domain(&[0.1, 0.5]).is_err());
    assert!(Alternatives::<f64, 5>::domain(&[1.5]).is_err());
}
