//! By-hand checks of the fuzzylite engine (the suite test compares with pyfuzzylite).

use super::eval::sanitise;
use super::*;

type E = Engine<f64, 2, 2, 4, 8, 16>;
type S = State<f64, 2, 2, 8>;

fn tri(a: f64, b: f64, c: f64) -> Term<f64> {
    Term::new(TermKind::Triangle, &[a, b, c], 1.0).unwrap()
}

fn prop(var: Var, term: u8, hedges: &[Hedge]) -> Token {
    let mut h = [Hedge::Not; MAX_HEDGES];
    h[..hedges.len()].copy_from_slice(hedges);
    Token::Is {
        var,
        term,
        hedges: h,
        n_hedges: hedges.len() as u8,
    }
}

fn then(output: u8, term: u8) -> Conclusion {
    Conclusion {
        output,
        term,
        hedges: [Hedge::Not; MAX_HEDGES],
        n_hedges: 0,
    }
}

/// One input over [0, 1] with "low" (1 at 0) and "high" (1 at 1); a
/// Takagi-Sugeno output with constants 10 and a Linear 2x + 1.
fn sugeno(activation: Activation<f64>, default: f64) -> E {
    let mut e = E::new();
    e.add_input(Input {
        min: 0.0,
        max: 1.0,
        lock_range: false,
    })
    .unwrap();
    e.add_term(Var::Input(0), tri(-1.0, 0.0, 1.0)).unwrap();
    e.add_term(Var::Input(0), tri(0.0, 1.0, 2.0)).unwrap();
    e.add_output(Output {
        min: 0.0,
        max: 20.0,
        lock_range: false,
        lock_previous: false,
        default,
        aggregation: None,
        defuzzifier: Defuzzifier::WeightedAverage(WeightedType::Automatic),
        grid: Grid::Midpoints,
    })
    .unwrap();
    e.add_term(
        Var::Output(0),
        Term::new(TermKind::Constant, &[10.0], 1.0).unwrap(),
    )
    .unwrap();
    e.add_linear(Var::Output(0), &[2.0, 1.0]).unwrap();
    e.add_block(Block {
        conjunction: Some(TNorm::AlgebraicProduct),
        disjunction: Some(SNorm::Maximum),
        implication: None,
        activation,
    })
    .unwrap();
    for (t, c) in [(0u8, 0u8), (1, 1)] {
        let mut r = Rule::new(1.0);
        r.push(prop(Var::Input(0), t, &[])).unwrap();
        r.conclude(then(0, c)).unwrap();
        e.add_rule(0, r).unwrap();
    }
    e
}

#[test]
fn first_order_sugeno_by_hand() {
    let e = sugeno(Activation::General, f64::NAN);
    let mut s = S::new();
    // x = 0.25: low .75 -> 10, high .25 -> 2·.25 + 1 = 1.5
    let y = e.evaluate(&[0.25], &mut s)[0];
    assert!((y - (0.75 * 10.0 + 0.25 * 1.5)).abs() < 1e-12);
    // outside both terms: nothing fires, 0/0 = NaN, as fuzzylite
    assert!(e.evaluate(&[3.0], &mut s)[0].is_nan());
    assert!(e.evaluate(&[f64::NAN], &mut s)[0].is_nan());
    let d = sugeno(Activation::General, 7.0);
    assert_eq!(d.evaluate(&[3.0], &mut s)[0], 7.0);
}

#[test]
fn activations_by_hand() {
    let mut s = S::new();
    // x = 0.25: degrees .75 (rule 0) and .25 (rule 1)
    let only = |a| {
        let e = sugeno(a, f64::NAN);
        let mut s = S::new();
        e.evaluate(&[0.25], &mut s)[0]
    };
    assert_eq!(only(Activation::Highest { rules: 1 }), 10.0);
    assert_eq!(only(Activation::Lowest { rules: 1 }), 1.5);
    assert_eq!(
        only(Activation::First {
            rules: 1,
            threshold: 0.0
        }),
        10.0
    );
    assert_eq!(
        only(Activation::Last {
            rules: 1,
            threshold: 0.0
        }),
        1.5
    );
    assert_eq!(
        only(Activation::Threshold {
            comparator: Comparator::Lt,
            threshold: 0.5
        }),
        1.5
    );
    let p = only(Activation::Proportional);
    assert!((p - (0.75 * 10.0 + 0.25 * 1.5)).abs() < 1e-12);
    let e = sugeno(Activation::Highest { rules: 1 }, f64::NAN);
    e.evaluate(&[0.25], &mut s);
    assert!(s.triggered(0) && !s.triggered(1));
}

#[test]
fn lock_previous_keeps_the_last_value() {
    let mut e = sugeno(Activation::General, f64::NAN);
    if let Some(o) = e.outputs[0].as_mut() {
        o.lock_previous = true;
    }
    let mut s = S::new();
    let a = e.evaluate(&[0.25], &mut s)[0];
    assert_eq!(e.evaluate(&[3.0], &mut s)[0], a);
    s.restart();
    assert!(e.evaluate(&[3.0], &mut s)[0].is_nan());
}

#[test]
fn norms_hedges_and_nan() {
    let n = f64::NAN;
    assert!(TNorm::Minimum.compute(n, 0.5).is_nan());
    assert!(SNorm::Maximum.compute(0.5, n).is_nan());
    assert_eq!(TNorm::DrasticProduct.compute(1.0, 0.3), 0.3);
    assert_eq!(TNorm::DrasticProduct.compute(0.9, 0.3), 0.0);
    assert_eq!(SNorm::DrasticSum.compute(0.0, 0.3), 0.3);
    assert_eq!(SNorm::DrasticSum.compute(0.2, 0.3), 1.0);
    assert_eq!(TNorm::HamacherProduct.compute(0.0, 0.0), 0.0);
    assert_eq!(TNorm::NilpotentMinimum.compute(0.4, 0.5), 0.0);
    assert_eq!(TNorm::NilpotentMinimum.compute(0.6, 0.5), 0.5);
    assert_eq!(SNorm::NilpotentMaximum.compute(0.6, 0.5), 1.0);
    assert!((TNorm::EinsteinProduct.compute(0.5f64, 0.5) - 0.25 / 1.25).abs() < 1e-15);
    assert!((SNorm::EinsteinSum.compute(0.5f64, 0.5) - 0.8).abs() < 1e-15);
    assert_eq!(SNorm::BoundedSum.compute(0.7, 0.7), 1.0);
    assert_eq!(TNorm::BoundedDifference.compute(0.3, 0.3), 0.0);
    assert_eq!(Hedge::Very.hedge(0.5), 0.25);
    assert_eq!(Hedge::Somewhat.hedge(0.25), 0.5);
    assert_eq!(Hedge::Extremely.hedge(0.25), 0.125);
    assert_eq!(Hedge::Seldom.hedge(0.5), 0.5);
    assert_eq!(Hedge::Any.hedge(n), 1.0);
    assert_eq!(sanitise(n), 0.0);
    assert_eq!(sanitise(f64::INFINITY), 1.0);
    assert_eq!(sanitise(f64::NEG_INFINITY), 0.0);
}

#[test]
fn terms_by_hand() {
    let e = E::new();
    let m = |k, p: &[f64], x| e.membership(&Term::new(k, p, 1.0).unwrap(), x, &[]);
    assert_eq!(m(TermKind::Ramp, &[0.0, 2.0], 1.0), 0.5);
    assert_eq!(m(TermKind::Ramp, &[2.0, 0.0], 0.5), 0.75);
    assert!(m(TermKind::Ramp, &[1.0, 1.0], 0.5).is_nan());
    assert_eq!(m(TermKind::SShape, &[0.0, 2.0], 0.5), 0.125);
    assert_eq!(m(TermKind::ZShape, &[0.0, 2.0], 0.5), 0.875);
    assert_eq!(m(TermKind::Rectangle, &[2.0, 1.0], 1.5), 1.0);
    assert_eq!(m(TermKind::Binary, &[1.0, f64::INFINITY], 1.0), 1.0);
    assert_eq!(m(TermKind::Binary, &[1.0, f64::NEG_INFINITY], 1.5), 0.0);
    assert!((m(TermKind::Cosine, &[0.0, 2.0], 0.5) - 0.5).abs() < 1e-15);
    assert_eq!(m(TermKind::Concave, &[0.0, 1.0], 0.0), 0.5);
    assert!((m(TermKind::Spike, &[0.0, 10.0], 1.0) - (-1.0f64).exp()).abs() < 1e-15);
    assert_eq!(
        m(TermKind::Triangle, &[f64::NEG_INFINITY, 0.0, 1.0], -5.0),
        1.0
    );
    assert!(m(TermKind::Gaussian, &[0.0, 1.0], f64::NAN).is_nan());
    let ramp = Term::new(TermKind::Ramp, &[0.0, 2.0], 1.0).unwrap();
    assert_eq!(e.tsukamoto(&ramp, 0.5), 1.0);
    let s = Term::new(TermKind::SShape, &[0.0, 2.0], 1.0).unwrap();
    assert!((e.tsukamoto(&s, e.membership(&s, 0.7, &[])) - 0.7).abs() < 1e-12);
    let mut d = E::new();
    d.add_input(Input {
        min: 0.0,
        max: 1.0,
        lock_range: false,
    })
    .unwrap();
    let k = d
        .add_discrete(Var::Input(0), &[(0.0, 0.0), (1.0, 1.0), (2.0, 0.0)], 0.5)
        .unwrap();
    let t = d.terms(Var::Input(0))[k];
    assert_eq!(d.membership(&t, 0.5, &[]), 0.25);
    assert_eq!(d.membership(&t, 9.0, &[]), 0.0);
}

#[test]
fn construction_errors() {
    let mut e = sugeno(Activation::General, 0.0);
    let mut r = Rule::new(1.0);
    r.push(prop(Var::Input(0), 0, &[])).unwrap();
    r.push(prop(Var::Input(0), 1, &[])).unwrap();
    r.push(Token::Or).unwrap();
    r.push(Token::Or).unwrap();
    r.conclude(then(0, 0)).unwrap();
    assert_eq!(e.add_rule(0, r), Err(LiteError::Malformed));
    let mut r = Rule::new(1.0);
    r.push(prop(Var::Input(0), 3, &[])).unwrap();
    r.conclude(then(0, 0)).unwrap();
    assert_eq!(e.add_rule(0, r), Err(LiteError::NoSuch("input term", 3)));
    let mut r = Rule::new(1.0);
    r.push(prop(Var::Input(0), 0, &[Hedge::Any])).unwrap();
    assert_eq!(e.add_rule(0, r), Err(LiteError::NoConclusion));
    // a Linear term with 3 coefficients on a 1-input engine
    let k = e.add_linear(Var::Output(0), &[1.0, 2.0, 3.0]).unwrap();
    let mut r = Rule::new(1.0);
    r.push(prop(Var::Input(0), 0, &[])).unwrap();
    r.conclude(then(0, k as u8)).unwrap();
    assert_eq!(
        e.add_rule(0, r),
        Err(LiteError::LinearArity {
            given: 3,
            inputs: 1
        })
    );
    assert_eq!(
        Term::new(TermKind::Triangle, &[0.0, 1.0], 1.0),
        Err(LiteError::Arity {
            kind: TermKind::Triangle,
            expected: 3,
            given: 2
        })
    );
}
