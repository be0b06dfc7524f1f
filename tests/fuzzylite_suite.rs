//! fuzzylite's own example suite (shipped with pyfuzzylite): every `.fll`
//! loads into forcectl's fuzzylite engine ([`forcectl::fuzzy::Lite`]) and
//! gives what pyfuzzylite computes on the inputs of its `.fld` dataset, to
//! 1e-9 relative (absolute below 1; NaN exactly where fuzzylite gives NaN),
//! or is listed in [`UNSUPPORTED`] with the reason. The `.fld` files
//! themselves (written by fuzzylite's C++ library, 9 decimals) are compared
//! at their printed precision. Every loaded system also round-trips through
//! forcectl's FLL writer with bit-identical outputs.
//!
//! Needs pyfuzzylite 8 in the Python of `FORCECTL_PYTHON` (scripts/test.sh
//! installs it in .venv) or `python3`. Without it the test is skipped with a
//! message, unless `FORCECTL_PYTHON` or `CI` is set: then it fails.

use std::path::{Path, PathBuf};
use std::process::Command;

use forcectl::fuzzy::Lite;

/// Files that cannot be supported, with the reason; each must fail to load
/// with a message containing the fragment.
const UNSUPPORTED: &[(&str, &str, &str)] = &[
    (
        "terms/function.fll",
        "Function",
        "a `Function` term is a formula evaluated by an interpreter at run time: \
         the engine evaluates without allocating and has no expression interpreter",
    ),
    (
        "takagi_sugeno/approximation.fll",
        "Function",
        "outputs defined by `Function` terms (sin(inputX)/inputX, fabs(...))",
    ),
];

/// Where the .fld (C++ fuzzylite) and pyfuzzylite 8 disagree by more than the
/// printed precision, for pyfuzzylite's own reasons (measured: pyfuzzylite
/// against its .fld). forcectl follows pyfuzzylite.
const FLD_DIFFERS: &[(&str, &str)] = &[(
    "terms/discrete.fll",
    "pyfuzzylite 8 interpolates Discrete terms with numpy.interp; the .fld was written by \
     C++ fuzzylite (7.6e-5 apart)",
)];

fn python() -> (String, bool) {
    match std::env::var("FORCECTL_PYTHON") {
        Ok(p) => (p, true),
        Err(_) => ("python3".into(), std::env::var("CI").is_ok()),
    }
}

fn reference() -> Option<serde_json::Value> {
    let (py, required) = python();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/fuzzylite_suite.py");
    let out = Command::new(&py).arg(&script).output();
    let fail = |why: String| {
        let msg = format!(
            "fuzzylite example suite: {why}\n  install it with `{py} -m pip install --no-deps \
             'pyfuzzylite>=8,<9'` (and numpy), or run scripts/test.sh"
        );
        if required {
            panic!("{msg}");
        }
        eprintln!("SKIPPED {msg}");
        None
    };
    match out {
        Err(e) => fail(format!("cannot run `{py}`: {e}")),
        Ok(o) if !o.status.success() => fail(format!(
            "`{py} {}` failed (is pyfuzzylite installed?):\n{}",
            script.display(),
            String::from_utf8_lossy(&o.stderr)
        )),
        Ok(o) => Some(serde_json::from_slice(&o.stdout).expect("suite JSON")),
    }
}

fn num(v: &serde_json::Value) -> f64 {
    let s = v.as_str().expect("numbers as strings");
    match s {
        "nan" => f64::NAN,
        "inf" => f64::INFINITY,
        "-inf" => f64::NEG_INFINITY,
        _ => s.parse().expect("a number"),
    }
}

fn fld(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split_whitespace()
        .map(str::to_string)
        .collect();
    let rows = lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            l.split_whitespace()
                .map(|x| match x {
                    "nan" | "-nan" => f64::NAN,
                    "inf" => f64::INFINITY,
                    "-inf" => f64::NEG_INFINITY,
                    _ => x.parse().unwrap(),
                })
                .collect()
        })
        .collect();
    (header, rows)
}

/// |a − b| ≤ tol·max(1, |b|), and NaN only against NaN.
fn close(a: f64, b: f64, tol: f64) -> bool {
    if a.is_nan() || b.is_nan() {
        return a.is_nan() && b.is_nan();
    }
    if a == b {
        return true;
    }
    (a - b).abs() <= tol * b.abs().max(1.0)
}

fn same_bits(a: f64, b: f64) -> bool {
    (a.is_nan() && b.is_nan()) || a.to_bits() == b.to_bits()
}

#[test]
fn fuzzylite_example_suite() {
    let Some(data) = reference() else { return };
    let root = PathBuf::from(data["root"].as_str().unwrap());
    let cases = data["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 61, "pyfuzzylite 8 ships 61 .fll examples");
    let (mut loaded, mut reproduced, mut fld_ok, mut listed) = (0, 0, 0, 0);
    let mut failures = Vec::new();
    for case in cases {
        let file = case["file"].as_str().unwrap();
        let path = root.join(file);
        assert!(
            case.get("error").is_none(),
            "pyfuzzylite: {file}: {}",
            case["error"]
        );
        let listed_as = UNSUPPORTED.iter().find(|u| u.0 == file);
        let sys = Lite::from_file(&path);
        let mut sys = match (sys, listed_as) {
            (Err(e), Some(u)) => {
                let msg = e.to_string();
                assert!(
                    msg.contains(u.1),
                    "{file} is listed as unsupported ({}), but fails with: {msg}",
                    u.2
                );
                assert!(
                    msg.contains(file.rsplit('/').next().unwrap()),
                    "the error names the file: {msg}"
                );
                listed += 1;
                continue;
            }
            (Ok(_), Some(u)) => panic!("{file} is listed as unsupported ({}) but loads", u.2),
            (Err(e), None) => {
                failures.push(format!("{file}: does not load: {e}"));
                continue;
            }
            (Ok(s), None) => s,
        };
        loaded += 1;
        let (_, rows) = fld(&path.with_extension("fld"));
        let expected = case["expected"].as_array().unwrap();
        let ni = sys.core().n_inputs();
        let no = sys.core().n_outputs();
        let mut again = Lite::from_fll(&sys.to_fll().unwrap(), None)
            .unwrap_or_else(|e| panic!("{file} rewritten: {e}\n{}", sys.to_fll().unwrap()));
        let (mut worst_py, mut worst_fld) = (0.0f64, 0.0f64);
        let mut first_bad: Option<String> = None;
        let mut fld_bad: Option<String> = None;
        for (row, want) in rows.iter().zip(expected) {
            let got = sys.eval(&row[..ni]);
            let back = again.eval(&row[..ni]);
            for o in 0..no {
                assert!(
                    same_bits(got[o], back[o]),
                    "{file}: FLL round trip changes output {o} at {:?}: {} vs {}",
                    &row[..ni],
                    got[o],
                    back[o]
                );
                let w = num(&want[o]);
                if !close(got[o], w, 1e-9) && first_bad.is_none() {
                    first_bad = Some(format!(
                        "{file}: output {o} at {:?}: forcectl {} pyfuzzylite {w}",
                        &row[..ni],
                        got[o]
                    ));
                }
                if !(got[o].is_nan() || w.is_nan()) {
                    worst_py = worst_py.max((got[o] - w).abs() / w.abs().max(1.0));
                }
                let f = row[ni + o];
                if !close(got[o], f, 1e-7) && fld_bad.is_none() {
                    fld_bad = Some(format!(
                        "{file}: output {o} at {:?}: forcectl {} .fld {f}",
                        &row[..ni],
                        got[o]
                    ));
                }
                if !(got[o].is_nan() || f.is_nan()) {
                    worst_fld = worst_fld.max((got[o] - f).abs() / f.abs().max(1.0));
                }
            }
        }
        eprintln!(
            "{file}: {} rows, max rel. diff vs pyfuzzylite {worst_py:.1e}, vs .fld {worst_fld:.1e}",
            rows.len()
        );
        match first_bad {
            None => reproduced += 1,
            Some(m) => failures.push(m),
        }
        match (fld_bad, FLD_DIFFERS.iter().find(|d| d.0 == file)) {
            (None, None) => fld_ok += 1,
            (None, Some(d)) => panic!(
                "{file} is listed as differing from its .fld ({}) but agrees",
                d.1
            ),
            (Some(_), Some(_)) => {}
            (Some(m), None) => failures.push(m),
        }
    }
    eprintln!(
        "fuzzylite example suite: {} files, {loaded} load, {reproduced} reproduce pyfuzzylite to \
         1e-9, {fld_ok} their .fld to its printed precision, {listed} listed as unsupported",
        cases.len()
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert_eq!(loaded + listed, cases.len());
}

/// Every t-norm, s-norm, integral defuzzifier, activation method, hedge and
/// output lock on copies of two examples (pyfuzzylite changes them and writes
/// the FLL), row by row with NaN inputs among them: forcectl reproduces
/// pyfuzzylite to 1e-9.
#[test]
fn fuzzylite_operators_activations_hedges() {
    let Some(data) = reference() else { return };
    let variants = data["variants"].as_array().unwrap();
    assert!(variants.len() >= 40);
    let mut failures = Vec::new();
    for v in variants {
        let name = v["name"].as_str().unwrap();
        let text = v["fll"].as_str().unwrap();
        let mut sys = Lite::from_fll(text, None).unwrap_or_else(|e| panic!("{name}: {e}\n{text}"));
        let mut again = Lite::from_fll(&sys.to_fll().unwrap(), None).unwrap();
        let mut bad = None;
        let (mut fired, mut nans) = (0, 0);
        for (x, want) in v["inputs"]
            .as_array()
            .unwrap()
            .iter()
            .zip(v["expected"].as_array().unwrap())
        {
            let x: Vec<f64> = x.as_array().unwrap().iter().map(num).collect();
            let got = sys.eval(&x);
            let back = again.eval(&x);
            for (o, w) in want.as_array().unwrap().iter().enumerate() {
                let w = num(w);
                assert!(same_bits(got[o], back[o]), "{name}: round trip");
                if w.is_nan() {
                    nans += 1;
                } else {
                    fired += 1;
                }
                if !close(got[o], w, 1e-9) && bad.is_none() {
                    bad = Some(format!(
                        "{name} at {x:?}: forcectl {} pyfuzzylite {w}",
                        got[o]
                    ));
                }
            }
        }
        assert!(
            fired > 0,
            "{name}: every output NaN, the case tests nothing"
        );
        eprintln!("{name}: {fired} values, {nans} NaN");
        if let Some(b) = bad {
            failures.push(b);
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
