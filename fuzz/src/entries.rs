//! The bodies of the fuzz targets: one function a target, bytes in, nothing
//! out. Each feeds its input to the same entry point a user's file reaches
//! (`forcectl check`, `--set`, a URDF robot, `forcectl fuzzy`, `forcectl
//! report`); an error is a fine answer, a panic is the bug.
//!
//! Compiled twice: by the cargo-fuzz crate in `fuzz/` (nightly, libFuzzer),
//! and by the ordinary test suite (`tests/fuzz_regressions.rs`), which feeds
//! every file kept in `tests/fuzz_regressions/TARGET/` to the function of the
//! same name, so CI replays the crashes found without nightly.

use std::path::{Path, PathBuf};

use forcectl_fuzzy::{Lite, System};

/// A target's body.
pub type Target = fn(&[u8]);

/// Every target, by name (the folder names under `tests/fuzz_regressions/`).
pub const TARGETS: &[(&str, Target)] = &[
    ("experiment", experiment),
    ("overrides", overrides),
    ("urdf", urdf),
    ("fll", fll),
    ("fis", fis),
    ("fuzzy_toml", fuzzy_toml),
    ("mcap", mcap),
    ("fuzzy_eval", fuzzy_eval),
];

/// The repository root (this file is compiled from `fuzz/` and from the root).
fn root() -> PathBuf {
    let here = Path::new(env!("CARGO_MANIFEST_DIR"));
    if here.join("experiments").is_dir() {
        here.to_path_buf()
    } else {
        here.join("..")
    }
}

/// An experiment text, as `forcectl check` reads it: loaded, then built
/// (every section validated, the files it names read). The file is placed in
/// the bad-input corpus's folder, so the relative paths of its URDF cases resolve.
pub fn experiment(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let file = root().join("tests/corpus/files/fuzz.toml");
    if let Ok(loaded) = forcectl_experiment::load_str(text, Some(file), &[]) {
        let _ = forcectl_experiment::check_pose(&loaded);
    }
}

/// An experiment text and `--set` overrides: the input is the TOML text, a
/// NUL byte, then one `KEY=VALUE` a line. Parsed, applied, and the result
/// loaded (errors in it are placed back in the original text).
pub fn overrides(data: &[u8]) {
    let Ok(all) = std::str::from_utf8(data) else {
        return;
    };
    let (text, sets) = all.split_once('\0').unwrap_or((all, ""));
    let kvs: Vec<(String, String)> = sets
        .lines()
        .filter_map(|l| forcectl_config::overrides::parse(l).ok())
        .collect();
    if let Ok(resolved) = forcectl_config::overrides::apply(text, &kvs) {
        let _ = forcectl_config::overrides::line_map(text, &resolved);
    }
    let _ = forcectl_experiment::load_str(text, None, &kvs);
}

/// The `name` attributes of the `<link>` elements, in order (a plain scan,
/// so that a mutated file still names the base and tip it has).
fn link_names(text: &str) -> Vec<&str> {
    text.split("<link")
        .skip(1)
        .filter_map(|rest| {
            let (_, after) = rest.split_once("name=\"")?;
            after.split_once('"').map(|(name, _)| name)
        })
        .collect()
}

/// A URDF text: the chain from its first link to its last (and to its
/// second), as 6- and 7-joint chains.
pub fn urdf(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let names = link_names(text);
    let base = names.first().copied().unwrap_or("base_link");
    for tip in [names.last(), names.get(1)].into_iter().flatten() {
        let _ = forcectl_sim::urdf::load_str::<6>(text, base, tip);
        let _ = forcectl_sim::urdf::load_str::<7>(text, base, tip);
    }
}

/// Values to evaluate a loaded system at, after a text: the middle of each
/// input's range is not known here, so a spread of ordinary and odd numbers.
const PROBES: &[f64] = &[
    0.0,
    -0.5,
    0.5,
    1.0,
    -1e3,
    1e3,
    f64::NAN,
    f64::INFINITY,
    -0.0,
];

/// Evaluates a system (and the fuzzylite engine) a few times at [`PROBES`].
fn probe(sys: Option<&mut System>, lite: Option<&mut Lite>) {
    if let Some(sys) = sys {
        let n = sys.core().n_inputs();
        for &x in PROBES {
            let row = vec![x; n];
            let _ = sys.eval_outputs(&row);
        }
    }
    if let Some(lite) = lite {
        let n = lite.names().inputs.len();
        for &x in PROBES {
            let _ = lite.eval(&vec![x; n]);
        }
        let _ = lite.to_fll();
        let _ = lite.to_fis();
    }
}

/// A fuzzylite FLL text, onto forcectl's engine and onto the fuzzylite
/// engine; each then evaluated, and the engine written back out.
pub fn fll(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let mut sys = System::from_fll(text, None).ok();
    let mut lite = Lite::from_fll(text, None).ok();
    probe(sys.as_mut(), lite.as_mut());
}

/// A MATLAB `.fis` text, as [`fll`].
pub fn fis(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let mut sys = System::from_fis(text, None).ok();
    let mut lite = Lite::from_fis(text, None).ok();
    probe(sys.as_mut(), lite.as_mut());
}

/// forcectl's fuzzy TOML schema, and the same spec as JSON (the dict the
/// Python binding passes).
pub fn fuzzy_toml(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let mut sys = System::from_toml(text).ok();
    probe(sys.as_mut(), None);
    let mut sys = System::from_json(text).ok();
    probe(sys.as_mut(), None);
}

/// An MCAP log as `forcectl report` reads it: read (CRCs checked, a cut file
/// tolerated), then its metrics recomputed.
pub fn mcap(data: &[u8]) {
    let path = Path::new("fuzz.mcap");
    let Ok(log) = forcectl_log::read_from(data, data.len() as u64, path) else {
        return;
    };
    let _ = forcectl_experiment::report::from_log(path, &log);
}

/// The systems [`fuzzy_eval`] evaluates: the repository's fuzzy test files.
fn systems() -> (Vec<System>, Vec<Lite>) {
    let dir = root().join("tests/fuzzy");
    let mut systems = Vec::new();
    let mut lites = Vec::new();
    let mut names: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map(|d| d.filter_map(|e| e.ok().map(|e| e.path())).collect())
        .unwrap_or_default();
    names.sort();
    for p in names {
        if let Ok(s) = System::from_file(&p) {
            systems.push(s);
        }
        if let Ok(l) = Lite::from_file(&p) {
            lites.push(l);
        }
    }
    (systems, lites)
}

thread_local! {
    static SYSTEMS: (Vec<System>, Vec<Lite>) = systems();
}

/// One number from the input: a tag byte, then two bytes. Tags 0..8 are
/// special values (NaN, infinities, zeros, extremes, a subnormal); otherwise
/// a 16-bit integer scaled by a power of ten from 1e-4 to 1e3.
fn number(b: &[u8]) -> f64 {
    let tag = b.first().copied().unwrap_or(0);
    let v = f64::from(i16::from_le_bytes([
        b.get(1).copied().unwrap_or(0),
        b.get(2).copied().unwrap_or(0),
    ]));
    match tag {
        0 => f64::NAN,
        1 => f64::INFINITY,
        2 => f64::NEG_INFINITY,
        3 => -0.0,
        4 => f64::MAX,
        5 => f64::MIN,
        6 => f64::MIN_POSITIVE,
        7 => 5e-324,
        t => v * 10f64.powi(i32::from(t % 8) - 4) / 100.0,
    }
}

/// Evaluation on arbitrary inputs: the first byte picks a system of
/// `tests/fuzzy` (on forcectl's engine or on the fuzzylite one), the rest are
/// the values of a sequence of evaluations (see [`number`]), each one value
/// per input (a short last row is given as it is: an arity error, or, for the
/// fuzzylite engine, missing values as NaN).
pub fn fuzzy_eval(data: &[u8]) {
    let Some((&pick, rest)) = data.split_first() else {
        return;
    };
    let values: Vec<f64> = rest.chunks(3).map(number).collect();
    SYSTEMS.with(|(systems, lites)| {
        let n = systems.len() + lites.len();
        if n == 0 {
            return;
        }
        let i = usize::from(pick) % n;
        if let Some(sys) = systems.get(i) {
            let mut sys = sys.clone();
            let k = sys.core().n_inputs().max(1);
            for row in values.chunks(k) {
                let _ = sys.eval_outputs(row);
                for (r, _) in sys.fired().to_vec() {
                    let _ = sys.rule_text(r);
                }
            }
            let _ = sys.eval_many(&values, k);
        } else if let Some(lite) = lites.get(i - systems.len()) {
            let mut lite = lite.clone();
            let k = lite.names().inputs.len().max(1);
            for row in values.chunks(k) {
                let _ = lite.eval(row);
            }
        }
    });
}
