use super::super::{Fis, FisFiring};
use super::*;

fn ops(defuzzifier: Defuzzifier, implication: Implication, aggregation: Aggregation) -> Operators {
    Operators {
        defuzzifier,
        implication,
        aggregation,
        resolution: 5,
        ..Operators::mamdani()
    }
}

/// One input over [0, 1] whose single set is 1 at x = 1 (so the rule
/// strength is the input value), one output over [0, 4] sampled at 0..4.
fn one_rule(o: Operators, out: Mf<f64>) -> Fis {
    let mut f = Fis::new(Kind::Mamdani, o).unwrap();
    let e = f.add_input(0.0, 1.0, 1.0).unwrap();
    let s = f
        .add_input_set(e, Mf::triangle(0.0, 1.0, 1.0).unwrap())
        .unwrap();
    let u = f.add_output(0.0, 4.0, 1.0, -7.0).unwrap();
    let t = f.add_output_set(u, out).unwrap();
    f.add_rule(
        Rule::new(Connective::And, 1.0)
            .unwrap()
            .when(e, s)
            .unwrap()
            .then(u, t)
            .unwrap(),
    )
    .unwrap();
    f
}

fn close(a: f64, b: f64) {
    assert!((a - b).abs() < 1e-12, "{a} != {b}");
}

#[test]
fn defuzzifiers_by_hand_symmetric() {
    // μ on the grid 0..4 after cutting triangle [0,2,4] at 0.4: 0 .4 .4 .4 0
    let tri = Mf::triangle(0.0, 2.0, 4.0).unwrap();
    let at = |d| {
        one_rule(ops(d, Implication::Min, Aggregation::Max), tri)
            .eval(&[0.4])
            .first()
    };
    close(at(Defuzzifier::Centroid), 2.0);
    // total 1.2, half 0.6: running 0, .4, .8 -> x = 2
    close(at(Defuzzifier::Bisector), 2.0);
    close(at(Defuzzifier::Mom), 2.0);
    close(at(Defuzzifier::Som), 1.0);
    close(at(Defuzzifier::Lom), 3.0);
}

#[test]
fn defuzzifiers_by_hand_skewed() {
    // triangle [0,0,4] on 0..4: 1 .75 .5 .25 0; cut at .5: .5 .5 .5 .25 0
    let tri = Mf::triangle(0.0, 0.0, 4.0).unwrap();
    let at = |d, i| {
        one_rule(ops(d, i, Aggregation::Max), tri)
            .eval(&[0.5])
            .first()
    };
    // (0·.5 + 1·.5 + 2·.5 + 3·.25) / 1.75 = 2.25 / 1.75
    close(at(Defuzzifier::Centroid, Implication::Min), 2.25 / 1.75);
    // total 1.75, half .875: running .5, 1.0 -> x = 1
    close(at(Defuzzifier::Bisector, Implication::Min), 1.0);
    close(at(Defuzzifier::Mom, Implication::Min), 1.0);
    close(at(Defuzzifier::Som, Implication::Min), 0.0);
    close(at(Defuzzifier::Lom, Implication::Min), 2.0);
    // scaled by .5: .5 .375 .25 .125 0 -> (.375 + .5 + .375) / 1.25 = 1
    close(at(Defuzzifier::Centroid, Implication::Product), 1.0);
    // total 1.25, half .625: running .5, .875 -> x = 1
    close(at(Defuzzifier::Bisector, Implication::Product), 1.0);
    close(at(Defuzzifier::Mom, Implication::Product), 0.0);
    close(at(Defuzzifier::Lom, Implication::Product), 0.0);
}

#[test]
fn sum_aggregation_is_capped_at_one() {
    // Two rules on the same output set, both at strength .8, sum-of-min:
    // min(1, .8 + .8) = 1 wherever the set is 1.
    let mut f = Fis::new(
        Kind::Mamdani,
        ops(Defuzzifier::Mom, Implication::Min, Aggregation::Sum),
    )
    .unwrap();
    let e = f.add_input(0.0, 1.0, 1.0).unwrap();
    let s = f
        .add_input_set(e, Mf::triangle(0.0, 1.0, 1.0).unwrap())
        .unwrap();
    let u = f.add_output(0.0, 4.0, 1.0, 0.0).unwrap();
    let a = f
        .add_output_set(u, Mf::trapezoid(0.0, 0.0, 1.0, 2.0).unwrap())
        .unwrap();
    let b = f
        .add_output_set(u, Mf::trapezoid(1.0, 3.0, 4.0, 4.0).unwrap())
        .unwrap();
    for t in [a, a, b] {
        f.add_rule(
            Rule::new(Connective::And, 1.0)
                .unwrap()
                .when(e, s)
                .unwrap()
                .then(u, t)
                .unwrap(),
        )
        .unwrap();
    }
    // grid 0..4: a -> 1 1 0 0 0 cut .8 twice -> 1 1 0 0 0 (capped);
    // b -> 0 0 .5 1 1 cut .8 -> 0 0 .5 .8 .8. Max 1 at x = 0, 1 -> mom .5
    close(f.eval(&[0.8]).first(), 0.5);
    // with max aggregation the plateau is .8 everywhere a or b reach it.
    let mut g = f.clone();
    g.ops.aggregation = Aggregation::Max;
    // .8 .8 .5 .8 .8 -> mean of 0, 1, 3, 4 = 2
    close(g.eval(&[0.8]).first(), 2.0);
}

#[test]
fn sugeno_weighted_average_by_hand() {
    let mut f = Fis::new(Kind::Sugeno, Operators::sugeno()).unwrap();
    let e = f.add_input(-1.0, 1.0, 2.0).unwrap();
    let n = f
        .add_input_set(e, Mf::triangle(-1.0, -1.0, 1.0).unwrap())
        .unwrap();
    let p = f
        .add_input_set(e, Mf::triangle(-1.0, 1.0, 1.0).unwrap())
        .unwrap();
    let u = f.add_output(-1.0, 1.0, 10.0, 0.0).unwrap();
    let lo = f.add_output_set(u, Mf::constant(-1.0).unwrap()).unwrap();
    let hi = f.add_output_set(u, Mf::constant(0.5).unwrap()).unwrap();
    f.add_rule(
        Rule::new(Connective::And, 1.0)
            .unwrap()
            .when(e, n)
            .unwrap()
            .then(u, lo)
            .unwrap(),
    )
    .unwrap();
    f.add_rule(
        Rule::new(Connective::And, 0.5)
            .unwrap()
            .when(e, p)
            .unwrap()
            .then(u, hi)
            .unwrap(),
    )
    .unwrap();
    // x = 0.25·2 = 0.5: μ_N = .25, μ_P = .75·.5 = .375
    // (.25·(−1) + .375·.5) / .625 = −.0625/.625 = −.1, × gain 10 = −1
    let mut firing = FisFiring::new();
    close(f.evaluate(&[0.25], &mut firing).first(), -1.0);
    assert_eq!(firing.as_slice(), &[(0, 0.25), (1, 0.375)]);
    // clamped: 3·2 = 6 -> 1: only P fires, output .5·10
    close(f.eval(&[3.0]).first(), 5.0);
    close(f.eval(&[f64::INFINITY]).first(), 5.0);
    // [MarquesFuzzyAdaptive] eq. (10): shift the consequent of the rules that fired.
    for &(r, _) in firing.as_slice() {
        f.shift_rule_output(r, u, 0.1).unwrap();
    }
    // (.25·(−.9) + .375·.6) / .625 = 0
    close(f.evaluate(&[0.25], &mut firing).first(), 0.0);
    close(f.rule_output_centre(0, u).unwrap(), -0.9);
    f.set_rule_offset(0, u, 0.0).unwrap();
    f.set_rule_offset(1, u, 0.0).unwrap();
    f.shift_output_set(u, lo, 0.1).unwrap();
    close(f.rule_output_centre(0, u).unwrap(), -0.9);
    close(f.rule_output_centre(1, u).unwrap(), 0.5);
}

/// Every rule's strength from its public record, antecedent by antecedent as
/// written (the first one's μ, then the connective with each further one):
/// the reference of the evaluation's packed rule loop.
fn reference_strengths(f: &Fis, x: &[f64]) -> ([(usize, f64); 128], usize) {
    let ops = *f.operators();
    let mut out = [(0, 0.0); 128];
    let mut n = 0;
    for r in 0..f.n_rules() {
        let rule = f.rule(r).unwrap();
        let mut acc: Option<f64> = None;
        for (i, a) in rule.antecedents().iter().enumerate() {
            let (s, not) = match *a {
                Antecedent::Any => continue,
                Antecedent::Is(s) => (s, false),
                Antecedent::IsNot(s) => (s, true),
            };
            let var = f.input(i).unwrap();
            let (lo, hi) = var.range();
            let xi = (x[i] * var.gain()).clamp(lo, hi);
            let m = var.sets()[usize::from(s)].membership(xi);
            let m = if not { 1.0 - m } else { m };
            acc = Some(match (acc, rule.connective(), ops.and, ops.or) {
                (None, ..) => m,
                (Some(a), Connective::And, AndOp::Min, _) => min(a, m),
                (Some(a), Connective::And, AndOp::Product, _) => a * m,
                (Some(a), Connective::Or, _, OrOp::Max) => max(a, m),
                (Some(a), Connective::Or, _, OrOp::ProbSum) => a + m - a * m,
            });
        }
        let w = acc.unwrap() * rule.weight();
        if w > 0.0 {
            out[n] = (r, w);
            n += 1;
        }
    }
    (out, n)
}

/// Sugeno's sums formed as the rules fire equal those over the firing record to the
/// bit, and the firing record's strengths those of [`reference_strengths`]: random
/// systems whose consequents move between evaluations (1 to 4 inputs, 2 outputs, every and/or, negated antecedents, rules
/// without a consequent on an output, weights, rule offsets), random inputs.
#[test]
fn sugeno_fused_sums_equal_the_firing_record_s() {
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut next = move || {
        seed = seed
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    for case in 0..200 {
        let mut ops = Operators::sugeno();
        ops.and = if case % 2 == 0 {
            AndOp::Min
        } else {
            AndOp::Product
        };
        ops.or = if case % 4 < 2 {
            OrOp::Max
        } else {
            OrOp::ProbSum
        };
        let mut f = Fis::new(Kind::Sugeno, ops).unwrap();
        // 1 to 4 inputs (the rule loop is compiled per input count)
        let n_in = 1 + case % 4;
        for _ in 0..n_in {
            let i = f.add_input(-1.0, 1.0, 1.0 + next()).unwrap();
            for k in 0..4 {
                let m = -1.0 + 2.0 * k as f64 / 3.0;
                let mf = if k % 2 == 0 {
                    Mf::gaussian(m, 0.2 + 0.3 * next()).unwrap()
                } else {
                    Mf::triangle(m - 0.7, m, m + 0.7).unwrap()
                };
                f.add_input_set(i, mf).unwrap();
            }
        }
        for o in 0..2 {
            let u = f
                .add_output(-1.0, 1.0, 0.5 + next(), 0.25 * o as f64)
                .unwrap();
            for _ in 0..3 {
                f.add_output_set(u, Mf::constant(2.0 * next() - 1.0).unwrap())
                    .unwrap();
            }
        }
        for r in 0..16usize {
            let conn = if next() < 0.3 {
                Connective::Or
            } else {
                Connective::And
            };
            let mut rule = Rule::new(conn, 0.2 + 0.8 * next()).unwrap();
            rule = if r % 5 == 0 {
                rule.when_not(0, r % 4).unwrap()
            } else {
                rule.when(0, r % 4).unwrap()
            };
            for i in 1..n_in {
                if (r + i) % 3 != 0 {
                    rule = if (r + i) % 7 == 0 {
                        rule.when_not(i, (r / 4 + i) % 4).unwrap()
                    } else {
                        rule.when(i, (r / 4 + i) % 4).unwrap()
                    };
                }
            }
            rule = rule.then(0, r % 3).unwrap();
            if r % 4 != 1 {
                rule = rule.then(1, (r + 1) % 3).unwrap();
            }
            let r = f.add_rule(rule).unwrap();
            if r % 2 == 0 {
                f.shift_rule_output(r, 1, 0.1 * next()).unwrap();
            }
        }
        let mut firing = FisFiring::new();
        for step in 0..20 {
            // the consequents move between evaluations, as the adaptive laws move them
            match step % 5 {
                1 => f
                    .shift_output_set(step % 2, step % 3, 0.2 * next() - 0.1)
                    .unwrap(),
                2 => f.set_rule_offset(step % 16, 0, 0.3 * next()).unwrap(),
                3 => f.shift_rule_output(step % 16, 1, 0.1 * next()).unwrap(),
                4 => f
                    .set_output_set(1, step % 3, Mf::constant(2.0 * next() - 1.0).unwrap())
                    .unwrap(),
                _ => {}
            }
            let x: [f64; 4] = core::array::from_fn(|_| 2.4 * next() - 1.2);
            let y = f.evaluate(&x, &mut firing);
            let (expect_firing, n) = reference_strengths(&f, &x);
            assert_eq!(firing.as_slice().len(), n, "case {case}");
            for (&(r, w), &(re, we)) in firing.as_slice().iter().zip(&expect_firing[..n]) {
                assert_eq!((r, w.to_bits()), (re, we.to_bits()), "case {case} rule {r}");
            }
            for o in 0..2 {
                let var = f.output(o).unwrap();
                let expect = f
                    .weighted_average(o, var, &firing)
                    .map_or(var.default, |v| v * var.gain);
                assert_eq!(y.get(o).to_bits(), expect.to_bits(), "case {case}");
            }
        }
    }
}

#[test]
fn mamdani_rule_shift_moves_the_output() {
    let tri = Mf::triangle(0.0, 2.0, 4.0).unwrap();
    let mut f = one_rule(
        ops(Defuzzifier::Mom, Implication::Product, Aggregation::Max),
        tri,
    );
    close(f.eval(&[1.0]).first(), 2.0);
    f.shift_rule_output(0, 0, 1.0).unwrap();
    close(f.eval(&[1.0]).first(), 3.0);
    f.set_rule_offset(0, 0, 0.0).unwrap();
    f.shift_output_set(0, 0, -1.0).unwrap();
    close(f.eval(&[1.0]).first(), 1.0);
}

#[test]
fn nan_and_nothing_fired_give_the_default() {
    let tri = Mf::triangle(0.0, 2.0, 4.0).unwrap();
    let f = one_rule(
        Operators {
            resolution: 5,
            ..Operators::mamdani()
        },
        tri,
    );
    let mut firing = FisFiring::new();
    assert_eq!(f.evaluate(&[f64::NAN], &mut firing).first(), -7.0);
    assert!(firing.as_slice().is_empty());
    // x = 0: the input set is 0, nothing fires
    assert_eq!(f.evaluate(&[0.0], &mut firing).first(), -7.0);
    assert!(firing.as_slice().is_empty());
    // too few inputs
    assert_eq!(f.eval(&[]).first(), -7.0);
    // NaN × gain 0 = NaN too
    let mut g = f.clone();
    if let Some(v) = g.inputs[0].as_mut() {
        v.gain = 0.0;
    }
    assert_eq!(g.eval(&[f64::INFINITY]).first(), -7.0);
}

#[test]
fn connectives_and_negation() {
    let mut f = Fis::new(Kind::Sugeno, Operators::sugeno()).unwrap();
    let a = f.add_input(0.0, 1.0, 1.0).unwrap();
    let b = f.add_input(0.0, 1.0, 1.0).unwrap();
    let sa = f
        .add_input_set(a, Mf::triangle(0.0, 1.0, 1.0).unwrap())
        .unwrap();
    let sb = f
        .add_input_set(b, Mf::triangle(0.0, 1.0, 1.0).unwrap())
        .unwrap();
    let u = f.add_output(0.0, 1.0, 1.0, 0.0).unwrap();
    let z = f.add_output_set(u, Mf::constant(1.0).unwrap()).unwrap();
    let r = Rule::new(Connective::Or, 1.0).unwrap();
    f.add_rule(
        r.when(a, sa)
            .unwrap()
            .when_not(b, sb)
            .unwrap()
            .then(u, z)
            .unwrap(),
    )
    .unwrap();
    let r = Rule::new(Connective::And, 1.0).unwrap();
    f.add_rule(
        r.when(a, sa)
            .unwrap()
            .when(b, sb)
            .unwrap()
            .then(u, z)
            .unwrap(),
    )
    .unwrap();
    let mut firing = FisFiring::new();
    f.evaluate(&[0.5, 0.8], &mut firing);
    // or = probsum(.5, 1 − .8) = .5 + .2 − .1 = .6; and = product .4
    let s = firing.as_slice();
    assert_eq!(s.len(), 2);
    close(s[0].1, 0.6);
    close(s[1].1, 0.4);
    f.ops.and = AndOp::Min;
    f.ops.or = OrOp::Max;
    f.evaluate(&[0.5, 0.8], &mut firing);
    let s = firing.as_slice();
    close(s[0].1, 0.5);
    close(s[1].1, 0.5);
}

#[test]
fn construction_errors() {
    assert_eq!(
        Fis::<f64>::new(Kind::Sugeno, Operators::mamdani()).err(),
        Some(FuzzyError::WrongDefuzzifier)
    );
    assert_eq!(
        Fis::<f64>::new(
            Kind::Mamdani,
            Operators {
                resolution: 1,
                ..Operators::mamdani()
            }
        )
        .err(),
        Some(FuzzyError::Resolution)
    );
    let mut f = Fis::<f64>::new(Kind::Mamdani, Operators::mamdani()).unwrap();
    assert_eq!(f.add_input(1.0, 1.0, 1.0), Err(FuzzyError::EmptyRange));
    assert_eq!(f.add_input(1.0, -1.0, 1.0), Err(FuzzyError::EmptyRange));
    assert_eq!(f.add_input(f64::NAN, 1.0, 1.0), Err(FuzzyError::EmptyRange));
    let e = f.add_input(-1.0, 1.0, 1.0).unwrap();
    for k in 0..11 {
        f.add_input_set(e, Mf::gaussian(k as f64 / 10.0, 0.1).unwrap())
            .unwrap();
    }
    assert_eq!(
        f.add_input_set(e, Mf::gaussian(0.0, 0.1).unwrap()),
        Err(FuzzyError::Capacity {
            what: "sets",
            capacity: 11
        })
    );
    assert_eq!(
        f.add_input_set(e, Mf::constant(0.0).unwrap()),
        Err(FuzzyError::WrongSetKind(MfKind::Constant))
    );
    let u = f.add_output(-1.0, 1.0, 1.0, 0.0).unwrap();
    assert_eq!(
        f.add_output_set(u, Mf::constant(0.0).unwrap()),
        Err(FuzzyError::WrongSetKind(MfKind::Constant))
    );
    let z = f
        .add_output_set(u, Mf::triangle(-1.0, 0.0, 1.0).unwrap())
        .unwrap();
    let r = Rule::new(Connective::And, 1.0).unwrap();
    assert_eq!(
        f.add_rule(r.when(e, 11).unwrap().then(u, z).unwrap()),
        Err(FuzzyError::NoSuchSet(11))
    );
    assert_eq!(
        f.add_rule(r.when(1, 0).unwrap().then(u, z).unwrap()),
        Err(FuzzyError::NoSuchInput(1))
    );
    assert_eq!(
        f.add_rule(r.when(e, 0).unwrap()),
        Err(FuzzyError::EmptyRule)
    );
    assert_eq!(r.when(4, 0).err(), Some(FuzzyError::NoSuchInput(4)));
    assert!(Rule::<f64, 4, 2>::new(Connective::And, 1.5).is_err());
    assert!(Rule::<f64, 4, 2>::new(Connective::And, -0.1).is_err());
    let mut g = Fis::<f64>::new(Kind::Sugeno, Operators::sugeno()).unwrap();
    let u = g.add_output(-1.0, 1.0, 1.0, 0.0).unwrap();
    assert_eq!(
        g.add_output_set(u, Mf::triangle(-1.0, 0.0, 1.0).unwrap()),
        Err(FuzzyError::WrongSetKind(MfKind::Triangle))
    );
    for _ in 0..2 {
        let _ = g.add_output(-1.0, 1.0, 1.0, 0.0);
    }
    assert_eq!(
        g.add_output(-1.0, 1.0, 1.0, 0.0),
        Err(FuzzyError::Capacity {
            what: "outputs",
            capacity: 2
        })
    );
}

/// The grid loop skips the points outside the active sets' supports:
/// bit for bit the full-grid sum (every skipped term is an exact 0).
#[test]
fn support_skipping_is_bit_identical_to_the_full_grid() {
    let tri = |a, b, c| Mf::triangle(a, b, c).unwrap();
    let third = 1.0 / 3.0;
    let sets = [
        tri(-1.0, -1.0, -2.0 * third),
        tri(-1.0, -2.0 * third, -third),
        tri(-2.0 * third, -third, 0.0),
        tri(-third, 0.0, third),
        Mf::trapezoid(0.0, third, 0.4, 2.0 * third).unwrap(),
        tri(third, 2.0 * third, 1.0),
        tri(2.0 * third, 1.0, 1.0),
    ];
    for (imp, agg) in [
        (Implication::Min, Aggregation::Max),
        (Implication::Product, Aggregation::Max),
        (Implication::Product, Aggregation::Sum),
    ] {
        let o = Operators {
            implication: imp,
            aggregation: agg,
            resolution: 101,
            ..Operators::mamdani()
        };
        let mut f = Fis::new(Kind::Mamdani, o).unwrap();
        let e = f.add_input(-1.0, 1.0, 1.0).unwrap();
        let u = f.add_output(-1.0, 1.0, 1.0, 0.0).unwrap();
        for &mf in &sets {
            let s = f.add_input_set(e, mf).unwrap();
            let t = f.add_output_set(u, mf).unwrap();
            let r = Rule::new(Connective::And, 1.0).unwrap();
            f.add_rule(r.when(e, s).unwrap().then(u, t).unwrap())
                .unwrap();
        }
        let mut firing = FisFiring::new();
        for k in 0..=200 {
            let x = -1.0 + k as f64 / 100.0;
            let got = f.evaluate(&[x], &mut firing).first();
            // the full grid, as before the skipping
            let (mut num, mut den) = (0.0f64, 0.0f64);
            let step = 2.0 / 100.0;
            for i in 0..101 {
                let xi = if i == 100 { 1.0 } else { i as f64 * step - 1.0 };
                let mut y = 0.0f64;
                for &(r, w) in firing.as_slice() {
                    let m = sets[r].membership(xi);
                    let v = match imp {
                        Implication::Min => min(w, m),
                        Implication::Product => w * m,
                    };
                    y = match agg {
                        Aggregation::Max => max(y, v),
                        Aggregation::Sum => y + v,
                    };
                }
                if agg == Aggregation::Sum {
                    y = min(y, 1.0);
                }
                num += xi * y;
                den += y;
            }
            let want = if den > 0.0 { num / den } else { 0.0 };
            assert_eq!(got.to_bits(), want.to_bits(), "{imp:?} {agg:?} x = {x}");
        }
    }
}

#[test]
fn works_in_f32() {
    let mut f = FuzzySystem::<f32, 1, 1, 3, 3>::new(Kind::Sugeno, Operators::sugeno()).unwrap();
    let e = f.add_input(-1.0, 1.0, 1.0).unwrap();
    let n = f
        .add_input_set(e, Mf::gaussian(-1.0, 0.5).unwrap())
        .unwrap();
    let p = f.add_input_set(e, Mf::gaussian(1.0, 0.5).unwrap()).unwrap();
    let u = f.add_output(-1.0, 1.0, 1.0, 0.0).unwrap();
    let lo = f.add_output_set(u, Mf::constant(-1.0).unwrap()).unwrap();
    let hi = f.add_output_set(u, Mf::constant(1.0).unwrap()).unwrap();
    f.add_rule(
        Rule::new(Connective::And, 1.0)
            .unwrap()
            .when(e, n)
            .unwrap()
            .then(u, lo)
            .unwrap(),
    )
    .unwrap();
    f.add_rule(
        Rule::new(Connective::And, 1.0)
            .unwrap()
            .when(e, p)
            .unwrap()
            .then(u, hi)
            .unwrap(),
    )
    .unwrap();
    assert!(f.eval(&[0.0]).first().abs() < 1e-6);
    assert!(f.eval(&[1.0]).first() > 0.9);
}
