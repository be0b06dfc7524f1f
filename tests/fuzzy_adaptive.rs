//! [MarquesFuzzyAdaptive]: the four situations of section 4 and the paper's
//! ranking of their force SSE (Table 3); bad input with its place.

use std::path::PathBuf;

use forcectl::{check, load_file, load_str, run_file, RunOptions};

fn experiment(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("experiments/marques-fuzzy-adaptive")
        .join(format!("{name}.toml"))
}

fn sse(name: &str) -> f64 {
    let r = run_file(&experiment(name), &[], RunOptions::default()).unwrap();
    assert_eq!(r.metrics.steps, 1500, "{name}");
    assert!(
        r.metrics.stopped.is_none(),
        "{name}: {:?}",
        r.metrics.stopped
    );
    r.metrics.force_sse
}

#[test]
fn the_force_sse_ranks_as_table_3_says() {
    let i = sse("i_no_correction");
    let ii = sse("ii_fixed");
    let iii = sse("iii_adaptive");
    let iv = sse("iv_adaptive_zero");
    let table = format!("SSE i) {i:.1}, ii) {ii:.1}, iii) {iii:.1}, iv) {iv:.1} N²");
    // "in situation iii) ... the best performance"; iii) and iv) well below i) and ii):
    // at most half of the better of the two
    let worse = i.min(ii);
    assert!(iii < 0.5 * worse, "{table}");
    assert!(iv < 0.5 * worse, "{table}");
    // "the difference in performance, comparing with situation iii) is not relevant"
    assert!(iv < 2.0 * iii && iii < 2.0 * iv, "{table}");
}

fn err_of(text: &str) -> String {
    load_str(text, Some("e.toml".into()), &[])
        .and_then(|l| check(&l))
        .unwrap_err()
        .to_string()
}

fn iii() -> String {
    std::fs::read_to_string(experiment("iii_adaptive")).unwrap()
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.starts_with(needle)).unwrap() + 1
}

#[test]
fn a_rule_table_of_the_wrong_size_is_placed() {
    let text = iii().replace(
        "initial_rules = \"table_1\"",
        "initial_rules = [[\"NB\", \"NM\", \"ZE\"], [\"NM\", \"ZE\", \"PM\"]]",
    );
    let line = line_of(&text, "initial_rules");
    let e = err_of(&text);
    assert!(
        e.starts_with(&format!("e.toml:{line}:17: `controller.initial_rules`")),
        "{e}"
    );
    assert!(
        e.contains("a rule table of 2 rows") && e.contains("3 rows of 3 labels"),
        "{e}"
    );
    // a short row, placed at the row
    let text = iii().replace(
        "inverse_rules = \"table_2\"",
        "inverse_rules = [[\"NB\", \"NB\", \"NB\", \"NS\", \"ZE\"], [\"NB\", \"NS\"], [\"NS\", \"ZE\", \"ZE\", \"ZE\", \"PS\"], [\"NS\", \"ZE\", \"PS\", \"PB\", \"PB\"], [\"ZE\", \"PS\", \"PB\", \"PB\", \"PB\"]]",
    );
    let e = err_of(&text);
    assert!(
        e.contains("`controller.inverse_rules[1]`: a row of 2 labels"),
        "{e}"
    );
    // a label the table does not have
    let text = iii().replace(
        "initial_rules = \"table_1\"",
        "initial_rules = [[\"NB\", \"NM\", \"ZE\"], [\"NM\", \"ZE\", \"PM\"], [\"ZE\", \"PS\", \"PB\"]]",
    );
    let e = err_of(&text);
    assert!(
        e.contains("`controller.initial_rules[2][1]`: unknown label \"PS\""),
        "{e}"
    );
    let text = iii().replace("initial_rules = \"table_1\"", "initial_rules = \"table_3\"");
    assert!(err_of(&text).contains("unknown rule base \"table_3\""));
}

#[test]
fn a_learning_rate_that_diverges_is_refused_with_its_bound() {
    let text = iii().replace(
        "inverse = { e = 0.25, de = 1.0, out = 0.05 }",
        "inverse = { e = 0.25, de = 1.0, out = 5.0 }",
    );
    let line = line_of(&text, "inverse = ");
    let e = err_of(&text);
    assert!(
        e.starts_with(&format!("e.toml:{line}:39: `controller.inverse.out`")),
        "{e}"
    );
    assert!(e.contains("must stay below"), "{e}");
    // the bound printed is the one the law computes, and the paper's rate is below it
    let at = e.find("must stay below ").unwrap() + "must stay below ".len();
    let bound: f64 = e[at..].split_whitespace().next().unwrap().parse().unwrap();
    assert!(bound > 0.05 && bound < 5.0, "{bound}");
    // and a zero scaling factor
    let text = iii().replace(
        "direct = { e = 0.25, de = 1.0, out = 0.012 }",
        "direct = { e = 0.0, de = 1.0, out = 0.012 }",
    );
    assert!(err_of(&text).contains("`controller.direct.e`: must be a finite, non-zero"));
    // every situation's file checks
    for name in [
        "i_no_correction",
        "ii_fixed",
        "iii_adaptive",
        "iv_adaptive_zero",
    ] {
        check(&load_file(&experiment(name), &[]).unwrap()).unwrap();
    }
}
