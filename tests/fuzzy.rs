//! Fuzzy systems through the facade: the papers' systems, parity vectors from
//! scikit-fuzzy and pyfuzzylite, FLL and .fis import, errors with places.

use std::path::{Path, PathBuf};

use forcectl::fuzzy::System;
use forcectl_core::fuzzy::FisFiring;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fuzzy")
        .join(name)
}

fn load(name: &str) -> System {
    System::from_file(&fixture(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Points over [-1.2, 1.2]² (beyond the ranges, to exercise clamping).
fn square(n: usize) -> Vec<[f64; 2]> {
    let mut v = Vec::new();
    for i in 0..n {
        for j in 0..n {
            let a = -1.2 + 2.4 * i as f64 / (n - 1) as f64;
            let b = -1.2 + 2.4 * j as f64 / (n - 1) as f64;
            v.push([a, b]);
        }
    }
    v
}

#[test]
fn parity_with_scikit_fuzzy_and_fuzzylite() {
    // tests/fuzzy/parity.json is written by tests/python/gen_fuzzy_parity.py.
    let text = std::fs::read_to_string(fixture("parity.json")).unwrap();
    let data: serde_json::Value = serde_json::from_str(&text).unwrap();
    let cases = data["cases"].as_array().unwrap();
    assert!(cases.len() >= 28);
    let mut points = 0;
    for case in cases {
        let name = case["name"].as_str().unwrap();
        let toml = case["toml"].as_str().unwrap();
        let mut fis = System::from_toml(toml).unwrap_or_else(|e| panic!("{name}: {e}\n{toml}"));
        let inputs = case["inputs"].as_array().unwrap();
        let expected = case["expected"].as_array().unwrap();
        let mut worst: f64 = 0.0;
        for (x, y) in inputs.iter().zip(expected) {
            // numbers as strings: Rust's parse is exact, serde_json's default may be 1 ulp off
            let num = |v: &serde_json::Value| v.as_str().unwrap().parse::<f64>().unwrap();
            let x: Vec<f64> = x.as_array().unwrap().iter().map(num).collect();
            let got = fis.eval(&x).unwrap();
            let want = num(y);
            worst = worst.max((got - want).abs());
            assert!(
                (got - want).abs() <= 1e-9,
                "{name} at {x:?}: forcectl {got}, {} {want}",
                case["refs"]
            );
            points += 1;
        }
        eprintln!(
            "{name}: max |forcectl − ref| = {worst:.1e} over {} points ({})",
            inputs.len(),
            case["refs"]
        );
    }
    assert!(points >= 3000);
    // the JSON path builds the same systems
    let first = &cases[0];
    let a = System::from_json(&first["spec"].to_string()).unwrap();
    let b = System::from_toml(first["toml"].as_str().unwrap()).unwrap();
    assert_eq!(a.names(), b.names());
    assert_eq!(a.core().n_rules(), b.core().n_rules());
}

#[test]
fn the_papers_systems_load_and_behave() {
    let mut pi = load("position_interface_fuzzy_pi.toml");
    assert_eq!(pi.core().n_rules(), 49);
    assert!(pi.eval(&[0.0, 0.0]).unwrap().abs() < 1e-15);
    // antisymmetric table and symmetric sets: u(−e, −de) = −u(e, de)
    for [e, de] in square(21) {
        let (e, de) = (e / 0.0167, de / 0.3333);
        let a = pi.eval(&[e, de]).unwrap();
        let b = pi.eval(&[-e, -de]).unwrap();
        assert!((a + b).abs() < 1e-12, "{a} {b}");
    }
    // a large positive error with no change asks for the largest positive step
    let big = pi.eval(&[100.0, 0.0]).unwrap();
    assert!(big > 0.8 * 0.009 && big < 0.009, "{big}");

    let mut d = load("marques_direct.toml");
    assert_eq!(d.core().n_rules(), 9);
    assert!(d.eval(&[0.0, 0.0]).unwrap().abs() < 1e-15);
    let up = d.eval(&[0.1, 0.2]).unwrap();
    assert!(up > 0.0);
    assert!(!d.fired().is_empty());
    let inv = load("marques_inverse.toml");
    assert_eq!(inv.core().n_rules(), 25);
}

#[test]
fn self_organising_shift_of_fired_rules() {
    // [MarquesFuzzyAdaptive] eq. (10): shift the consequents of the rules that fired.
    let mut d = load("marques_direct.toml");
    let before = d.eval(&[0.05, 0.0]).unwrap();
    let fired: Vec<usize> = d.fired().iter().map(|&(r, _)| r).collect();
    assert_eq!(fired.len(), 9); // Gaussians: every rule fires a little
    for r in fired {
        d.core_mut().shift_rule_output(r, 0, 0.1).unwrap();
    }
    // every centre moved by 0.1, so the weighted average moves by 0.1 × gain
    let after = d.eval(&[0.05, 0.0]).unwrap();
    assert!((after - before - 0.1 * 0.012).abs() < 1e-12);
    d.shift_output_set("d", "ZE", 0.5).unwrap();
    assert!(d.shift_output_set("d", "XX", 0.5).is_err());
    assert_eq!(
        d.rule_text(4).unwrap(),
        "if e is ZE and de is ZE then d is ZE"
    );
}

#[test]
fn evaluation_allocates_nothing() {
    let pi = load("position_interface_fuzzy_pi.toml");
    let d = load("marques_direct.toml");
    let mut firing = FisFiring::new();
    let before = crate::counting::allocations();
    let mut acc = 0.0;
    for [e, de] in [[1.0, 2.0], [-3.0, 0.5], [f64::NAN, 1.0]] {
        acc += pi.core().evaluate(&[e, de], &mut firing).first();
        acc += d.core().evaluate(&[e, de], &mut firing).first();
    }
    assert_eq!(crate::counting::allocations(), before);
    assert!(acc.is_finite());
}

#[test]
fn fll_exported_by_pyfuzzylite_matches_the_toml_system() {
    // The FLL file is [PositionInterface]'s PI at resolution 129 as pyfuzzylite exports it
    // (no gains in FLL; fuzzylite's midpoint grid over the widened range).
    let mut fll = load("position_interface_fuzzy_pi.fll");
    let text = std::fs::read_to_string(fixture("position_interface_fuzzy_pi.toml")).unwrap();
    let mut toml =
        System::from_toml(&text.replace("resolution = 101", "resolution = 129")).unwrap();
    assert_eq!(fll.core().n_rules(), 49);
    let (lo, hi) = fll.core().output(0).unwrap().range();
    assert_eq!((lo, hi), (-1.0, 1.0));
    for [e, de] in square(41) {
        let a = 0.009 * fll.eval(&[e, de]).unwrap();
        let b = toml.eval(&[e / 0.0167, de / 0.3333]).unwrap();
        assert!((a - b).abs() < 1e-9, "{e} {de}: {a} {b}");
    }
}

#[test]
fn hand_written_fis_matches_the_toml_system() {
    let mut fis = load("marques_direct.fis");
    let mut toml = load("marques_direct.toml");
    for [e, de] in square(41) {
        let a = 0.012 * fis.eval(&[4.0 * e, de]).unwrap();
        let b = toml.eval(&[e, de]).unwrap();
        assert!((a - b).abs() < 1e-12, "{e} {de}: {a} {b}");
    }
}

const GOOD: &str = r#"kind = "mamdani"
[[inputs]]
name = "e"
range = [-1.0, 1.0]
sets = [
  { name = "N", mf = "triangle", params = [-1.0, -1.0, 0.0] },
  { name = "P", mf = "gaussian", params = [1.0, 0.3] },
]
[[outputs]]
name = "u"
range = [-1.0, 1.0]
sets = [ { name = "NB", mf = "triangle", params = [-1.0, -1.0, 0.0] },
         { name = "PB", mf = "triangle", params = [0.0, 1.0, 1.0] } ]
rules = [ "if e is N then u is NB", "if e is P then u is PB with 0.5" ]
"#;

fn toml_err(text: &str) -> String {
    System::from_toml_in(text, Some("f.toml".into()))
        .map(|_| ())
        .unwrap_err()
        .to_string()
}

#[test]
fn toml_errors_have_their_place() {
    if let Err(e) = System::from_toml(GOOD) {
        panic!("{e}");
    }
    // unknown set in a rule: the column of the set's name in the string
    let e = toml_err(&GOOD.replace("then u is NB\"", "then u is ZZ\""));
    assert_eq!(
        e,
        "f.toml:14:32: `outputs[0].rules[0]`: output `u` has no set `ZZ`; its sets are NB, PB"
    );
    // unknown variable
    let e = toml_err(&GOOD.replace("if e is P", "if x is P"));
    assert!(
        e.starts_with("f.toml:14:41: `outputs[0].rules[1]`: unknown input `x`"),
        "{e}"
    );
    // mixed connectives, hedges, parentheses
    let e = toml_err(&GOOD.replace("if e is N then", "if e is N and e is P or e is N then"));
    assert!(e.contains("appears twice"), "{e}");
    let e = toml_err(&GOOD.replace("if e is N then", "if e is very N then"));
    assert!(e.contains("hedge `very`"), "{e}");
    // reversed and empty ranges
    let e = toml_err(&GOOD.replacen("range = [-1.0, 1.0]", "range = [1.0, -1.0]", 1));
    assert_eq!(
        e,
        "f.toml:4:9: `inputs[0].range`: empty or reversed range [1, -1]: need lo < hi"
    );
    let e = toml_err(&GOOD.replacen(
        "range = [-1.0, 1.0]\nsets = [ {",
        "range = [1.0, 1.0]\nsets = [ {",
        1,
    ));
    assert!(
        e.starts_with("f.toml:11:9: `outputs[0].range`: empty"),
        "{e}"
    );
    // sigma <= 0: at the parameter itself
    let e = toml_err(&GOOD.replace("[1.0, 0.3]", "[1.0, 0.0]"));
    assert_eq!(
        e,
        "f.toml:7:49: `inputs[0].sets[1].params[1]`: `gaussian`: `sigma` must be greater than zero"
    );
    let e = toml_err(&GOOD.replace("[1.0, 0.3]", "[1.0, -0.3]"));
    assert!(e.contains("`sigma` must be greater than zero"), "{e}");
    // more sets than the capacity (11)
    let many: Vec<String> = (0..12)
        .map(|k| format!("  {{ name = \"S{k}\", mf = \"gaussian\", params = [0.0, 0.1] }},\n"))
        .collect();
    let text = GOOD.replace(
        "  { name = \"N\", mf = \"triangle\", params = [-1.0, -1.0, 0.0] },\n",
        &many.concat(),
    );
    let e = toml_err(&text);
    assert!(
        e.starts_with("f.toml:17:3: `inputs[0].sets[11]`: too many sets: the capacity is 11"),
        "{e}"
    );
    // unknown key (deny_unknown_fields), unknown mf, wrong arity
    let e = toml_err(&GOOD.replace("kind = \"mamdani\"", "kind = \"mamdani\"\nspeed = 3"));
    assert!(e.starts_with("f.toml:2:1: unknown field `speed`"), "{e}");
    let e = toml_err(&GOOD.replace("mf = \"gaussian\"", "mf = \"gauss\""));
    assert!(
        e.contains("`inputs[0].sets[1].mf`: unknown membership function `gauss`"),
        "{e}"
    );
    let e = toml_err(&GOOD.replace("[1.0, 0.3]", "[1.0]"));
    assert!(e.contains("`gaussian` takes 2 parameters"), "{e}");
    // constant in a mamdani output, weighted_average in a mamdani system
    let e = toml_err(&GOOD.replace("kind = \"mamdani\"", "defuzzifier = \"weighted_average\""));
    assert!(e.starts_with("f.toml:1:15: `defuzzifier`"), "{e}");
}

#[test]
fn table_rules_and_their_errors() {
    let table = r#"
[[rules]]
[rules.table]
rows = "e"
cols = "f"
output = "u"
cells = [["NB", "-"], ["PB", "NB"]]
"#;
    let base = GOOD.replace(
        "rules = [ \"if e is N then u is NB\", \"if e is P then u is PB with 0.5\" ]\n",
        "",
    );
    let two = base.replacen(
        "[[outputs]]",
        "[[inputs]]\nname = \"f\"\nrange = [-1.0, 1.0]\nsets = [ { name = \"A\", mf = \"bell\", params = [0.5, 2.0, -1.0] }, { name = \"B\", mf = \"sigmoid\", params = [5.0, 0.0] } ]\n[[outputs]]",
        1,
    );
    let ok = System::from_toml(&format!("{two}{table}")).unwrap();
    assert_eq!(ok.core().n_rules(), 3);
    assert_eq!(
        ok.rule_text(1).unwrap(),
        "if e is P and f is A then u is PB"
    );
    let e = toml_err(&format!(
        "{two}{}",
        table.replace("[\"PB\", \"NB\"]", "[\"PB\", \"QQ\"]")
    ));
    assert!(
        e.contains("`rules[0].table.cells[1][1]`: output `u` has no set `QQ`"),
        "{e}"
    );
    let e = toml_err(&format!(
        "{two}{}",
        table.replace("rows = \"e\"", "rows = \"g\"")
    ));
    assert!(
        e.contains("`rules[0].table.rows`: unknown input `g`"),
        "{e}"
    );
}

#[test]
fn fll_and_fis_errors_name_the_line() {
    let fll = std::fs::read_to_string(fixture("position_interface_fuzzy_pi.fll")).unwrap();
    let err = |t: &str| {
        System::from_fll(t, Some("s.fll".into()))
            .map(|_| ())
            .unwrap_err()
            .to_string()
    };
    let e = err(&fll.replacen("  lock-range: true\n", "  lock-range true\n", 1));
    assert!(
        e.starts_with("s.fll:5:3: malformed FLL line `lock-range true`"),
        "{e}"
    );
    let e = err(&fll.replacen("NL Triangle", "NL Cosine", 1));
    assert!(
        e.starts_with("s.fll:6:9: FLL term type `Cosine` is not supported"),
        "{e}"
    );
    let e = err(&fll.replacen("conjunction: Minimum", "conjunction: EinsteinProduct", 1));
    assert!(
        e.contains("FLL `conjunction: EinsteinProduct` is not supported"),
        "{e}"
    );
    let e = err(&fll.replacen("then u is PS", "then u is QQ", 1));
    assert!(e.contains("output `u` has no set `QQ`"), "{e}");
    assert!(e.starts_with("s.fll:"), "{e}");
    let e = err(&fll.replacen("aggregation: Maximum", "aggregation: AlgebraicSum", 1));
    assert!(
        e.contains("aggregation `AlgebraicSum` is not supported"),
        "{e}"
    );

    let fis = std::fs::read_to_string(fixture("marques_direct.fis")).unwrap();
    let err = |t: &str| {
        System::from_fis(t, Some("s.fis".into()))
            .map(|_| ())
            .unwrap_err()
            .to_string()
    };
    let e = err(&fis.replacen("'gaussmf',[0.424661 -1]", "'zmf',[0 1]", 1));
    assert!(
        e.starts_with("s.fis:21:1: .fis MF type `zmf` is not supported"),
        "{e}"
    );
    let e = err(&fis.replacen("3 3, 5 (1) : 1", "3 3, 6 (1) : 1", 1));
    assert!(
        e.starts_with("s.fis:52:1: output `d` has no MF number 6"),
        "{e}"
    );
    let e = err(&fis.replacen("'gaussmf',[0.424661 0]", "'gaussmf',[0 0]", 1));
    assert!(
        e.contains("`sigma` must be greater than zero") && e.starts_with("s.fis:22:1"),
        "{e}"
    );
    let e = err(&fis
        .replacen("Type='sugeno'", "Type='mamdani'", 1)
        .replacen("wtaver", "centroid", 1));
    assert!(e.contains("AggMethod='sum' is not supported"), "{e}");
    assert!(System::from_file(Path::new("x.json")).is_err());
}

#[test]
fn eval_checks_arity_and_handles_nan() {
    let mut d = load("marques_direct.toml");
    assert!(d.eval(&[1.0]).is_err());
    assert_eq!(d.eval(&[f64::NAN, 0.0]).unwrap(), 0.0);
    assert!(d.fired().is_empty());
    let ys = d.eval_many(&[0.0, 0.0, 0.1, 0.2, 0.3, -0.1], 2).unwrap();
    assert_eq!(ys.len(), 3);
    assert!(d.eval_many(&[0.0, 0.0, 0.1], 2).is_err());
}

// ---- MATLAB .fis onto the fuzzylite engine (forcectl::fuzzy::Lite) ----

mod matlab {
    //! MATLAB's membership functions and operators, written out here from
    //! the Fuzzy Logic Toolbox documentation, to check the `.fis` mapping.
    pub fn gbell(x: f64, a: f64, b: f64, c: f64) -> f64 {
        1.0 / (1.0 + ((x - c) / a).abs().powf(2.0 * b))
    }
    pub fn gauss(x: f64, s: f64, c: f64) -> f64 {
        (-(x - c).powi(2) / (2.0 * s * s)).exp()
    }
    pub fn sig(x: f64, a: f64, c: f64) -> f64 {
        1.0 / (1.0 + (-a * (x - c)).exp())
    }
    pub fn smf(x: f64, a: f64, b: f64) -> f64 {
        if x <= a {
            0.0
        } else if x <= (a + b) / 2.0 {
            2.0 * ((x - a) / (b - a)).powi(2)
        } else if x <= b {
            1.0 - 2.0 * ((x - b) / (b - a)).powi(2)
        } else {
            1.0
        }
    }
    pub fn zmf(x: f64, a: f64, b: f64) -> f64 {
        1.0 - smf(x, a, b)
    }
    pub fn trimf(x: f64, a: f64, b: f64, c: f64) -> f64 {
        let l = if b > a {
            (x - a) / (b - a)
        } else if x >= a {
            1.0
        } else {
            0.0
        };
        let r = if c > b {
            (c - x) / (c - b)
        } else if x <= c {
            1.0
        } else {
            0.0
        };
        l.min(r).max(0.0)
    }
    pub fn gauss2(x: f64, s1: f64, c1: f64, s2: f64, c2: f64) -> f64 {
        let a = if x < c1 { gauss(x, s1, c1) } else { 1.0 };
        let b = if x > c2 { gauss(x, s2, c2) } else { 1.0 };
        a * b
    }
    pub fn probor(a: f64, b: f64) -> f64 {
        a + b - a * b
    }
}

fn grid_points(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
        .collect()
}

#[test]
fn first_order_sugeno_fis_as_anfis_writes_it() {
    use forcectl::fuzzy::Lite;
    use matlab::*;
    let mut lite = Lite::from_file(&fixture("anfis_linear.fis")).unwrap();
    assert_eq!(lite.core().n_rules(), 4);
    let mut worst: f64 = 0.0;
    for &x in &grid_points(-2.5, 2.5, 41) {
        for &y in &grid_points(-1.2, 1.2, 41) {
            // MATLAB clamps the inputs to their ranges
            let (xc, yc) = (x.clamp(-2.0, 2.0), y.clamp(-1.0, 1.0));
            let (xl, xh) = (gbell(xc, 2.0, 2.5, -2.0), gbell(xc, 2.0, 2.5, 2.0));
            let (yl, yh) = (gauss(yc, 0.6, -1.0), gauss(yc, 0.6, 1.0));
            let w = [xl * yl, xl * yh, 0.5 * (xh * yl), probor(xh, 1.0 - yl)];
            let z = [
                1.5 * xc - 0.5 * yc + 0.25,
                -0.75 * xc + 2.0 * yc + 1.0,
                0.3 * xc + 0.3 * yc - 2.0,
                4.0,
            ];
            let want = w.iter().zip(z).map(|(w, z)| w * z).sum::<f64>() / w.iter().sum::<f64>();
            let got = lite.eval(&[x, y])[0];
            worst = worst.max((got - want).abs());
            assert!((got - want).abs() <= 1e-12, "({x}, {y}): {got} vs {want}");
        }
    }
    eprintln!("anfis_linear.fis: max |forcectl − by hand| = {worst:.1e}");
}

#[test]
fn matlab_membership_functions_and_sum_aggregation() {
    use forcectl::fuzzy::Lite;
    use matlab::*;
    let mut lite = Lite::from_file(&fixture("mamdani_shapes.fis")).unwrap();
    let xs = grid_points(0.0, 1.0, 101);
    for &a in &grid_points(0.0, 10.0, 23) {
        for &b in &grid_points(0.0, 10.0, 23) {
            let low = zmf(a, 1.0, 5.0);
            let mid = smf(a, 2.0, 4.0) * zmf(a, 6.0, 8.0);
            let high = smf(a, 5.0, 9.0);
            let band = sig(b, 3.0, 3.0) - sig(b, 3.0, 7.0);
            let bump = sig(b, 2.0, 4.0) * sig(b, -2.0, 6.0);
            let w = [
                low.min(band),
                mid,
                probor(high, bump),
                (1.0 - low).min(bump),
                1.0 - bump,
            ];
            let sets = [0usize, 1, 2, 1, 0];
            let mu = |x: f64, s: usize| match s {
                0 => trimf(x, 0.0, 0.0, 0.5),
                1 => gauss2(x, 0.1, 0.4, 0.1, 0.6),
                _ => gbell(x, 0.2, 2.0, 1.0),
            };
            let weight = [1.0, 1.0, 1.0, 0.7, 1.0];
            let (mut num, mut den) = (0.0, 0.0);
            for &x in &xs {
                // prod implication, MATLAB's unbounded sum aggregation
                let y: f64 = (0..5).map(|r| weight[r] * w[r] * mu(x, sets[r])).sum();
                num += x * y;
                den += y;
            }
            let want = if den > 0.0 { num / den } else { 0.5 };
            let got = lite.eval(&[a, b])[0];
            assert!((got - want).abs() <= 1e-9, "({a}, {b}): {got} vs {want}");
        }
    }
}

#[test]
fn fis_on_the_fuzzylite_engine_agrees_with_the_matlab_engine() {
    use forcectl::fuzzy::Lite;
    let mut lite = Lite::from_file(&fixture("marques_direct.fis")).unwrap();
    let mut sys = load("marques_direct.fis");
    for [e, de] in square(41) {
        let a = lite.eval(&[e, de])[0];
        let b = sys.eval(&[e, de]).unwrap();
        assert!((a - b).abs() <= 1e-12, "({e}, {de}): {a} vs {b}");
    }
}

#[test]
fn fis_round_trip_through_the_writer() {
    use forcectl::fuzzy::Lite;
    for name in [
        "marques_direct.fis",
        "anfis_linear.fis",
        "mamdani_shapes.fis",
    ] {
        let mut a = Lite::from_file(&fixture(name)).unwrap();
        let text = a.to_fis().unwrap_or_else(|e| panic!("{name}: {e}"));
        let mut b = Lite::from_fis(&text, None).unwrap_or_else(|e| panic!("{name}: {e}\n{text}"));
        assert_eq!(
            text,
            b.to_fis().unwrap(),
            "{name}: the writer is a fixed point"
        );
        for [x, y] in square(31) {
            let (x, y) = (5.0 * (x + 1.0), 5.0 * (y + 1.0) - 4.0);
            let (p, q) = (a.eval(&[x, y]), b.eval(&[x, y]));
            assert!(
                p.iter().zip(&q).all(|(p, q)| p.to_bits() == q.to_bits()),
                "{name} at ({x}, {y}): {p:?} vs {q:?}"
            );
        }
        // FLL cannot express MATLAB's endpoint grid; weighted outputs are fine
        let fll = a.to_fll();
        if name == "mamdani_shapes.fis" {
            assert!(fll.unwrap_err().contains("MATLAB's grid"));
        } else {
            let mut c = Lite::from_fll(&fll.unwrap(), None).unwrap();
            assert_eq!(c.eval(&[0.3, -0.2]), a.eval(&[0.3, -0.2]));
        }
    }
}

#[test]
fn lite_errors_name_the_file_line_and_column() {
    use forcectl::fuzzy::Lite;
    let text = std::fs::read_to_string(fixture("anfis_linear.fis")).unwrap();
    let e = Lite::from_fis(&text.replace("2 -1, 4 (1) : 2", "2 -1, 4 (1) : 7"), None)
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("<string>:44:1: malformed .fis rule"), "{e}");
    let e = Lite::from_fis(
        &text.replace("'gbellmf',[2 2.5 -2]", "'gbellmf',[2 2.5]"),
        Some("a.fis".into()),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.starts_with("a.fis:20:5:") && e.contains("`gbellmf` takes 3"),
        "{e}"
    );
    let fll = "Engine: x\nInputVariable: a\n  range: 0 1\n  term: t Triangle 0 0.5 1\n\
               OutputVariable: u\n  range: 0 1\n  aggregation: Maximum\n  defuzzifier: Centroid\n  \
               term: s Triangle 0 0.5 1\nRuleBlock: b\n  conjunction: Minimum\n  implication: Minimum\n  \
               rule: if a is t and a is q then u is s\n";
    let e = Lite::from_fll(fll, Some("x.fll".into()))
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("x.fll:13:28: `a` has no term `q`"), "{e}");
    let e = Lite::from_fll(
        &fll.replace("Triangle 0 0.5 1\nOutput", "Function x*2\nOutput"),
        None,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.starts_with("<string>:4:9:") && e.contains("`Function` terms"),
        "{e}"
    );
}

#[test]
fn fuzzylite_engine_evaluation_allocates_nothing() {
    use forcectl::fuzzy::Lite;
    use forcectl_core::fuzzy::fl::LiteState;
    let lin = Lite::from_file(&fixture("sugeno_linear_5x5.fll")).unwrap();
    let shapes = Lite::from_file(&fixture("mamdani_shapes.fis")).unwrap();
    let mut state = Box::new(LiteState::new());
    let mut other = Box::new(LiteState::new());
    let before = crate::counting::allocations();
    let mut acc = 0.0;
    for x in [[0.1, 0.2], [-3.0, 0.5], [f64::NAN, 1.0], [4.0, 6.0]] {
        acc += lin.core().evaluate(&x, &mut state)[0];
        acc += shapes.core().evaluate(&x, &mut other)[0];
    }
    assert_eq!(crate::counting::allocations(), before);
    // the NaN input fires nothing: the defaults (0 and the middle of the range)
    assert!(acc.is_finite());
}
