//! The `forcectl` binary: exit codes, messages, outputs (INTERFACE.md, "CLI").

use std::path::PathBuf;
use std::process::{Command, Output};

fn forcectl(args: &[&str], cwd: &std::path::Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_forcectl"))
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("run forcectl")
}

fn experiment() -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../experiments/baptista-predictive/icft.toml")
        .canonicalize()
        .unwrap()
        .display()
        .to_string()
}

fn workdir(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("cli-tests")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn run_writes_default_log_and_prints_json() {
    let dir = workdir("run");
    let o = forcectl(&["run", &experiment(), "--json"], &dir);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let m: serde_json::Value = serde_json::from_slice(&o.stdout).expect("one JSON object");
    for key in [
        "force_error_norm",
        "force_error_max",
        "force_sse",
        "position_error_norm",
        "position_error_max",
        "contact_lost_s",
        "steps",
        "stopped",
    ] {
        assert!(m.get(key).is_some(), "{key} missing in {m}");
    }
    assert_eq!(m["steps"], 3000);
    assert!(m["stopped"].is_null());
    // EXPERIMENT-STEM.mcap in the current folder, and no progress bar on a pipe
    assert!(dir.join("icft.mcap").is_file());
    assert!(stderr(&o).is_empty(), "{}", stderr(&o));
}

#[test]
fn run_prints_a_table_and_honours_set_and_output() {
    let dir = workdir("table");
    let o = forcectl(
        &[
            "run",
            &experiment(),
            "-o",
            "x.mcap",
            "--set",
            "run.duration=0.5",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("force_error_norm"), "{out}");
    assert!(
        out.lines()
            .any(|l| l.starts_with("steps") && l.contains("500")),
        "{out}"
    );
    assert!(dir.join("x.mcap").is_file());
}

/// Runs the experiment with `text_from` replaced; returns the exit code,
/// stderr and the line the replacement is on.
fn bad(text_from: &str, text_to: &str, name: &str) -> (i32, String, usize) {
    let dir = workdir(name);
    let src = std::fs::read_to_string(experiment()).unwrap();
    let at = src.find(text_from).expect(text_from);
    let line = src[..at].matches('\n').count() + 1;
    std::fs::write(dir.join("bad.toml"), src.replacen(text_from, text_to, 1)).unwrap();
    let o = forcectl(&["run", "bad.toml"], &dir);
    (o.status.code().unwrap_or(-1), stderr(&o), line)
}

#[test]
fn misspelt_key_exits_2_with_place() {
    let (code, err, line) = bad(
        "control_period = 0.001",
        "control_perod = 0.001",
        "misspelt",
    );
    assert_eq!(code, 2);
    let want = format!("error: bad.toml:{line}:1: unknown field `control_perod`");
    assert!(err.starts_with(&want), "{err}");
}

#[test]
fn negative_stiffness_exits_2_with_place() {
    let (code, err, line) = bad(
        "stiffness = [250.0, 2500.0]",
        "stiffness = [-250.0, 2500.0]",
        "negative",
    );
    assert_eq!(code, 2);
    let want = format!(
        "error: bad.toml:{line}:14: `controller.impedance.stiffness[0]`: must not be negative"
    );
    assert!(err.starts_with(&want), "{err}");
}

#[test]
fn string_for_number_exits_2_with_place() {
    let (code, err, line) = bad("rho = 45.0", "rho = \"soft\"", "string");
    assert_eq!(code, 2);
    let want = format!("error: bad.toml:{line}:7: invalid type: string \"soft\", expected f64");
    assert!(err.starts_with(&want), "{err}");
}

#[test]
fn missing_file_exits_2() {
    let dir = workdir("missing");
    let o = forcectl(&["run", "nope.toml"], &dir);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).starts_with("error: nope.toml: cannot read experiment"),
        "{}",
        stderr(&o)
    );
    assert!(!dir.join("nope.mcap").exists());
}

#[test]
fn check_validates_without_running() {
    let dir = workdir("check");
    let o = forcectl(&["check", &experiment()], &dir);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        std::fs::read_dir(&dir).unwrap().next().is_none(),
        "check wrote files"
    );
    let o = forcectl(
        &[
            "check",
            &experiment(),
            "--set",
            "sensor.filter.kind=\"butterworth2\"",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(2));
    // the line the flag changed: the error names the flag
    assert!(
        stderr(&o).contains("--set sensor.filter.kind=\"butterworth2\": missing field `cutoff`"),
        "{}",
        stderr(&o)
    );
}

fn fuzzy_fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/fuzzy")
        .join(name)
        .canonicalize()
        .unwrap()
}

#[test]
fn fuzzy_eval_prints_what_the_facade_computes() {
    let dir = workdir("fuzzy-eval");
    let file = fuzzy_fixture("position_interface_fuzzy_pi.toml");
    let mut sys = forcectl::fuzzy::System::from_file(&file).unwrap();
    for (e, de) in [(0.3, -0.2), (-12.5, 1.75), (0.0, 0.0), (100.0, -100.0)] {
        let (a, b) = (e.to_string(), de.to_string());
        let o = forcectl(&["fuzzy", "eval", file.to_str().unwrap(), &a, &b], &dir);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let printed: f64 = String::from_utf8_lossy(&o.stdout).trim().parse().unwrap();
        let want = sys.eval(&[e, de]).unwrap();
        assert_eq!(printed.to_bits(), want.to_bits(), "at ({e}, {de})");
    }
    // --names and --fired
    let o = forcectl(
        &[
            "fuzzy",
            "eval",
            file.to_str().unwrap(),
            "0.3",
            "-0.2",
            "--names",
            "--fired",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.starts_with("u = "), "{out}");
    assert!(
        out.contains("rule ") && out.contains(" then u is "),
        "{out}"
    );
    // the MATLAB .fis loads by extension
    let fis = fuzzy_fixture("marques_direct.fis");
    let o = forcectl(
        &["fuzzy", "eval", fis.to_str().unwrap(), "0.1", "0.2"],
        &dir,
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let printed: f64 = String::from_utf8_lossy(&o.stdout).trim().parse().unwrap();
    let want = forcectl::fuzzy::System::from_file(&fis)
        .unwrap()
        .eval(&[0.1, 0.2])
        .unwrap();
    assert_eq!(printed.to_bits(), want.to_bits());
}

#[test]
fn fuzzy_eval_bad_input_exits_2() {
    let dir = workdir("fuzzy-eval-bad");
    let file = fuzzy_fixture("position_interface_fuzzy_pi.toml");
    let f = file.to_str().unwrap();
    // wrong number of inputs
    let o = forcectl(&["fuzzy", "eval", f, "0.3"], &dir);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("expected 2 input value(s) (e, de), got 1"),
        "{}",
        stderr(&o)
    );
    // not a number
    let o = forcectl(&["fuzzy", "eval", f, "0.3", "abc"], &dir);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("`abc` is not a number"),
        "{}",
        stderr(&o)
    );
    // a bad file: error with FILE:LINE:COL
    let text = std::fs::read_to_string(&file).unwrap();
    let broken = text.replacen("\"triangle\"", "\"triangel\"", 1);
    assert_ne!(broken, text);
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, &broken).unwrap();
    let o = forcectl(&["fuzzy", "eval", "bad.toml", "0", "0"], &dir);
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    let line = broken.lines().position(|l| l.contains("triangel")).unwrap() + 1;
    assert!(
        err.starts_with(&format!("error: bad.toml:{line}:")),
        "{err}"
    );
    // a rule naming an unknown set, in a .fll
    let fll = std::fs::read_to_string(fuzzy_fixture("position_interface_fuzzy_pi.fll")).unwrap();
    let i = fll.find("rule:").unwrap();
    let broken = format!(
        "{}rule: if e is Nowhere and de is Zero then u is Zero\n{}",
        &fll[..i],
        &fll[i..]
    );
    std::fs::write(dir.join("bad.fll"), broken).unwrap();
    let o = forcectl(&["fuzzy", "eval", "bad.fll", "0", "0"], &dir);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).starts_with("error: bad.fll:"), "{}", stderr(&o));
    // a missing file
    let o = forcectl(&["fuzzy", "eval", "missing.toml", "0", "0"], &dir);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("missing.toml"), "{}", stderr(&o));
}

#[test]
fn fuzzy_plot_writes_png_and_svg() {
    let dir = workdir("fuzzy-plot");
    let file = fuzzy_fixture("position_interface_fuzzy_pi.toml");
    let f = file.to_str().unwrap();
    let o = forcectl(
        &["fuzzy", "plot", f, "-o", "surface.png", "--grid", "41"],
        &dir,
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let png = std::fs::read(dir.join("surface.png")).unwrap();
    assert!(png.len() > 10_000, "{} bytes", png.len());
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    // one-input and sugeno systems, and SVG by extension
    let o = forcectl(
        &[
            "fuzzy",
            "plot",
            fuzzy_fixture("marques_direct.fis").to_str().unwrap(),
            "-o",
            "direct.svg",
            "--grid",
            "21",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let svg = std::fs::read_to_string(dir.join("direct.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("control surface"));
    // a bad file: exit 2 with the place, no image
    std::fs::write(dir.join("bad.toml"), "kind = \"mamdani\"\nbogus = 1\n").unwrap();
    let o = forcectl(&["fuzzy", "plot", "bad.toml", "-o", "bad.png"], &dir);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).starts_with("error: bad.toml:2:1: "),
        "{}",
        stderr(&o)
    );
    assert!(!dir.join("bad.png").exists());
}

/// Runs `forcectl` in the background.
fn spawn(args: &[&str], cwd: &std::path::Path) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_forcectl"))
        .args(args)
        .current_dir(cwd)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn forcectl")
}

/// Waits until the log file has grown past `bytes` (the run is under way).
fn wait_for_log(path: &std::path::Path, bytes: u64) {
    for _ in 0..600 {
        if std::fs::metadata(path)
            .map(|m| m.len() > bytes)
            .unwrap_or(false)
        {
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    panic!("{} never grew past {bytes} bytes", path.display());
}

fn signal(child: &std::process::Child, sig: &str) {
    let ok = Command::new("kill")
        .args([sig, &child.id().to_string()])
        .status()
        .expect("kill")
        .success();
    assert!(ok, "kill {sig}");
}

#[test]
fn safety_stop_exits_3_with_reason_and_a_readable_log() {
    let dir = workdir("safety");
    let o = forcectl(
        &[
            "run",
            &experiment(),
            "--json",
            "-o",
            "s.mcap",
            "--set",
            "faults=[{ kind = \"spike\", start = 1.0, duration = 0.001, value = [150.0, 0.0] }]",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let m: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let reason = m["stopped"].as_str().expect("a reason");
    assert!(
        reason.starts_with("contact force limit on axis 0 at t = 1.000 s"),
        "{reason}"
    );
    assert!(
        stderr(&o).contains("stopped: contact force limit"),
        "{}",
        stderr(&o)
    );
    // the reaction ran for safety.stop_after = 0.5 s, then the run ended
    assert_eq!(m["steps"], 1500);
    let log = forcectl::log::read_log(&dir.join("s.mcap")).unwrap();
    assert!(!log.truncated);
    assert_eq!(log.messages["/safety"].len(), 1);
    assert_eq!(log.messages["/metrics"][0].1["stopped"], reason);
}

#[test]
fn ctrl_c_finishes_the_log_cleanly() {
    let dir = workdir("sigint");
    let child = spawn(
        &[
            "run",
            &experiment(),
            "-o",
            "i.mcap",
            "--set",
            "run.realtime=true",
            "--set",
            "run.duration=20",
        ],
        &dir,
    );
    wait_for_log(&dir.join("i.mcap"), 300_000);
    signal(&child, "-INT");
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    let log = forcectl::log::read_log(&dir.join("i.mcap")).unwrap();
    assert!(!log.truncated, "the log must be finished");
    let n = log.messages["/robot/joint_state"].len();
    assert!(n > 100 && n < 20_000, "{n}");
    assert_eq!(log.messages["/metrics"][0].1["stopped"], "interrupted");
    assert_eq!(log.messages["/metrics"][0].1["steps"], n as u64);
}

#[test]
fn sigkill_leaves_every_complete_chunk_readable() {
    // auto is zstd (compressed on the log's thread, the messages still queued lost
    // with the process); lz4 is the other compressor
    for compression in ["auto", "lz4"] {
        sigkill_leaves_every_complete_chunk_readable_with(compression);
    }
}

fn sigkill_leaves_every_complete_chunk_readable_with(compression: &str) {
    let dir = workdir(&format!("sigkill-{compression}"));
    let mut child = spawn(
        &[
            "run",
            &experiment(),
            "-o",
            "k.mcap",
            "--set",
            "run.realtime=true",
            "--set",
            "run.duration=20",
            "--compression",
            compression,
        ],
        &dir,
    );
    let path = dir.join("k.mcap");
    // a few chunks (256 KiB each before compression) written, then killed mid-run
    wait_for_log(&path, 400_000);
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let log = forcectl::log::read_log(&path).unwrap();
    assert!(log.truncated, "a killed writer leaves no footer");
    // every message of the complete chunks: one per step from t = 0, no gap
    let js = &log.messages["/robot/joint_state"];
    assert!(js.len() > 500, "{}", js.len());
    for (k, (t, _)) in js.iter().enumerate() {
        assert_eq!(*t, k as u64 * 1_000_000, "gap at message {k}");
    }
    assert!(log.metadata["experiment"]["toml"].contains("baptista-predictive/icft"));
    // Python's official reader recovers the same messages (non-seekable
    // stream, no time ordering: the documented recovery path)
    let python = std::env::var("FORCECTL_PYTHON").unwrap_or_else(|_| "python3".into());
    let script = r#"
import io, sys
from mcap.exceptions import McapError
from mcap.reader import make_reader

class Stream(io.RawIOBase):
    """The file as a non-seekable stream: the reader then reads linearly."""
    def __init__(self, data):
        self.b = io.BytesIO(data)
    def readable(self):
        return True
    def seekable(self):
        return False
    def readinto(self, buf):
        chunk = self.b.read(len(buf))
        buf[: len(chunk)] = chunk
        return len(chunk)

n = 0
try:
    stream = Stream(open(sys.argv[1], "rb").read())
    for schema, channel, message in make_reader(stream).iter_messages(log_time_order=False):
        if channel.topic == "/robot/joint_state":
            n += 1
except McapError:
    pass  # the truncated end
print(n)
"#;
    match Command::new(&python)
        .args(["-c", script, path.to_str().unwrap()])
        .output()
    {
        Ok(o) if o.status.success() => {
            let n: usize = String::from_utf8_lossy(&o.stdout).trim().parse().unwrap();
            assert_eq!(n, js.len(), "Python's mcap reader");
        }
        Ok(o) => {
            let err = String::from_utf8_lossy(&o.stderr);
            assert!(
                err.contains("No module named 'mcap'"),
                "python failed: {err}"
            );
            eprintln!("SKIPPED: the Python mcap reader is not installed for {python}");
        }
        Err(_) => eprintln!("SKIPPED: no {python}"),
    }
}

#[test]
fn every_log_compression_gives_the_same_report() {
    let dir = workdir("compression");
    let mut sizes = Vec::new();
    let mut reports = Vec::new();
    for c in ["zstd", "lz4", "none"] {
        let log = format!("{c}.mcap");
        let args = ["run", &experiment(), "-q", "-o", &log, "--compression", c];
        let o = forcectl(&[&args[..], &["--set", "run.duration=0.5"]].concat(), &dir);
        assert_eq!(o.status.code(), Some(0), "{c}: {}", stderr(&o));
        sizes.push(std::fs::metadata(dir.join(&log)).unwrap().len());
        let o = forcectl(&["report", &log, "--json", "-o", &format!("{c}.png")], &dir);
        assert_eq!(o.status.code(), Some(0), "{c}: {}", stderr(&o));
        reports.push(String::from_utf8(o.stdout).unwrap());
    }
    assert!(reports.iter().all(|r| *r == reports[0]), "{reports:?}");
    // zstd < lz4 < none (and the default is zstd: the same file as --compression zstd)
    assert!(sizes[0] < sizes[1] && sizes[1] < sizes[2], "{sizes:?}");
    let o = forcectl(
        &[
            "run",
            &experiment(),
            "-q",
            "-o",
            "default.mcap",
            "--set",
            "run.duration=0.5",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(
        std::fs::metadata(dir.join("default.mcap")).unwrap().len(),
        sizes[0]
    );
    let o = forcectl(&["run", &experiment(), "--compression", "gzip"], &dir);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("zstd"), "{}", stderr(&o));
}

#[test]
fn report_recomputes_the_metrics_and_plots() {
    let dir = workdir("report");
    let o = forcectl(
        &[
            "run",
            &experiment(),
            "--json",
            "-o",
            "r.mcap",
            "--set",
            "run.duration=1.0",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let ran: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let o = forcectl(&["report", "r.mcap", "--json", "-o", "r.png"], &dir);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let rep: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    // the same samples, the same arithmetic: the same metrics to the bit
    assert_eq!(ran, rep);
    let png = std::fs::read(dir.join("r.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG\r\n\x1a\n") && png.len() > 10_000);
    let o = forcectl(&["report", "r.mcap", "-o", "r.svg"], &dir);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("force_error_norm"));
    assert!(std::fs::read_to_string(dir.join("r.svg"))
        .unwrap()
        .contains("<svg"));
    let o = forcectl(&["report", "missing.mcap"], &dir);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).starts_with("error: missing.mcap: cannot read log"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn report_overlays_runs_in_a_figure_of_the_stated_size_naming_every_series() {
    let dir = workdir("report_overlay");
    let mpa = experiment().replace("icft.toml", "mpa.toml");
    for (file, out, set) in [
        (experiment(), "icft.mcap", "run.duration=0.6"),
        (mpa, "mpa.mcap", "run.duration=0.6"),
        (
            experiment(),
            "stiff.mcap",
            "controller.impedance.stiffness=[250, 5000]",
        ),
    ] {
        let args = ["run", &file, "-q", "-o", out, "--set", set];
        let o = forcectl(&args, &dir);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    }
    let o = forcectl(&["report", "icft.mcap", "mpa.mcap", "-o", "f.png"], &dir);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    // the metrics side by side, a column per run headed by its label
    let head = text.lines().find(|l| l.starts_with("metric")).unwrap();
    assert!(
        head.contains("baptista-predictive/icft") && head.contains("baptista-predictive/mpa"),
        "{text}"
    );
    let row = text.lines().find(|l| l.starts_with("gamma_mean")).unwrap();
    assert_eq!(row.split_whitespace().nth(1), Some("-"), "{row}");
    // the PNG is as large as the command says (two columns, three rows)
    let size = text
        .lines()
        .find_map(|l| l.strip_prefix("plot: f.png ("))
        .unwrap();
    assert_eq!(size, "1400×1140 px)", "{text}");
    let png = std::fs::read(dir.join("f.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG\r\n\x1a\n"));
    let dim = |i: usize| u32::from_be_bytes(png[i..i + 4].try_into().unwrap());
    assert_eq!((&png[12..16], dim(16), dim(20)), (&b"IHDR"[..], 1400, 1140));
    // the SVG names every series: a shared reference once, the rest per run
    let o = forcectl(&["report", "icft.mcap", "mpa.mcap", "-o", "f.svg"], &dir);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let svg = std::fs::read_to_string(dir.join("f.svg")).unwrap();
    assert!(svg.contains(r#"width="1400" height="1140""#));
    let mut names = vec!["desired f_d".to_string(), "desired".to_string()];
    for run in ["icft", "mpa"] {
        for s in ["normal f_n", "friction", "actual", "e_f", "e_p", "x_v"] {
            names.push(format!("{s}, baptista-predictive/{run}"));
        }
    }
    names.push("gamma, baptista-predictive/mpa".into());
    for n in &names {
        assert!(
            svg.contains(&format!(">\n{n}\n<")),
            "the SVG does not name {n}"
        );
    }
    assert!(!svg.contains("gamma, baptista-predictive/icft"));
    assert_eq!(svg.matches(">\ndesired f_d\n<").count(), 1);
    // two runs of one experiment are told apart by the values that differ
    let o = forcectl(&["report", "icft.mcap", "stiff.mcap", "--json"], &dir);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let runs: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let label = |i: usize| runs[i]["label"].as_str().unwrap().to_string();
    assert_eq!(
        label(0),
        "baptista-predictive/icft (controller.impedance.stiffness=[250.0, 2500.0], run.duration=0.6)"
    );
    assert_eq!(
        label(1),
        "baptista-predictive/icft (controller.impedance.stiffness=[250, 5000], run.duration=3.0)"
    );
    assert_eq!(runs[1]["log"], "stiff.mcap");
    assert!(runs[1]["metrics"]["force_error_norm"].as_f64().unwrap() > 0.0);
}

// Issue 16's findings, one regression test each.

#[test]
fn a_blown_up_simulation_exits_3_with_a_reason() {
    // kp = 5e9 with the supervisor off: the arm's state turns NaN within a
    // few periods; the run stops there (exit 3) and no metric is NaN
    let dir = workdir("blowup");
    let o = forcectl(
        &[
            "run",
            &experiment(),
            "--json",
            "-q",
            "--set",
            "controller.pd.kp=5e9",
            "--set",
            "safety.enabled=false",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let m: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let stopped = m["stopped"].as_str().unwrap();
    assert!(
        stopped.starts_with("non-finite plant state at t = "),
        "{stopped}"
    );
    for (k, v) in m.as_object().unwrap() {
        if let Some(x) = v.as_f64() {
            assert!(x.is_finite(), "{k} = {x}");
        } else {
            assert!(v.is_string() || v.is_u64(), "{k} = {v}");
        }
    }
    // the log holds no null: every message before the stop is finite
    let o = forcectl(&["report", "icft.mcap", "--json"], &dir);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

#[test]
fn a_metrics_window_outside_the_run_exits_2() {
    let dir = workdir("window");
    for (set, says) in [
        ("metrics.window=[5, 9]", "starts at 5 s, after the run's last sample"),
        ("metrics.window=[1, 9]", "ends at 9 s, after the run (3 s)"),
        (
            "environment.stiffness=[{until = -1, kind = \"constant\", value = 1000}, {kind = \"constant\", value = 1}]",
            "`environment.stiffness[0].until`: must be a time after the run's start",
        ),
    ] {
        let o = forcectl(&["check", &experiment(), "--set", set], &dir);
        assert_eq!(o.status.code(), Some(2), "{set}: {}", stderr(&o));
        assert!(stderr(&o).contains(says), "{set}: {}", stderr(&o));
    }
}

#[test]
fn report_on_a_file_that_is_not_mcap_exits_2() {
    let dir = workdir("notmcap");
    std::fs::write(dir.join("x.mcap"), "hello\n").unwrap();
    let o = forcectl(&["report", "x.mcap"], &dir);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("x.mcap: not an MCAP file"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn report_on_a_log_with_a_flipped_bit_recovers_the_other_chunks() {
    let dir = workdir("flip");
    let o = forcectl(
        &["run", &experiment(), "-q", "--json", "-o", "r.mcap"],
        &dir,
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let mut bytes = std::fs::read(dir.join("r.mcap")).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0x10;
    std::fs::write(dir.join("r.mcap"), &bytes).unwrap();
    let o = forcectl(&["report", "r.mcap", "--json"], &dir);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("warning: r.mcap: left out a chunk"),
        "{}",
        stderr(&o)
    );
    let m: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let steps = m["steps"].as_u64().unwrap();
    assert!(steps > 2000 && steps < 3000, "{m}");
}

#[test]
fn an_output_folder_that_does_not_exist_exits_2() {
    let dir = workdir("nofolder");
    let o = forcectl(
        &[
            "run",
            &experiment(),
            "-q",
            "-o",
            "r.mcap",
            "--set",
            "run.duration=0.1",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    for args in [
        vec!["report", "r.mcap", "-o", "nosuch/r.png"],
        vec!["run", &experiment(), "-o", "nosuch/r.mcap"],
    ] {
        let o = forcectl(&args, &dir);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("the folder nosuch does not exist"),
            "{args:?}: {}",
            stderr(&o)
        );
    }
}

#[test]
fn fuzzy_input_that_was_accepted_silently_is_refused() {
    let dir = workdir("fuzzy-silent");
    let fis = fuzzy_fixture("marques_direct.fis");
    let fis = fis.to_str().unwrap();
    let o = forcectl(&["fuzzy", "eval", fis, "nan", "0.1"], &dir);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("`nan` is not a finite number"),
        "{}",
        stderr(&o)
    );
    let o = forcectl(&["fuzzy", "plot", fis, "--grid", "0", "-o", "s.png"], &dir);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("--grid: must be between 2 and 1000"),
        "{}",
        stderr(&o)
    );
    // a .fis that declares more inputs than it defines
    let text = std::fs::read_to_string(fis).unwrap();
    let line = 1 + text
        .lines()
        .position(|l| l.starts_with("NumInputs="))
        .unwrap();
    let bad = text.replacen("NumInputs=2", "NumInputs=5", 1);
    assert_ne!(bad, text);
    std::fs::write(dir.join("bad.fis"), bad).unwrap();
    let o = forcectl(&["fuzzy", "eval", "bad.fis", "0", "0"], &dir);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(&format!(
            "bad.fis:{line}:1: .fis NumInputs=5, but the file defines 2 [InputK] sections"
        )),
        "{}",
        stderr(&o)
    );
}

#[test]
fn check_shows_where_the_tool_starts_and_warns_inside_or_far() {
    let dir = workdir("check-pose");
    let pa10 = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../experiments/llama-pa10/pa10_polish.toml")
        .canonicalize()
        .unwrap();
    let pa10 = pa10.to_str().unwrap();
    let o = forcectl(&["check", pa10], &dir);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("tool at the start: base [0.6002, 0.0000, 0.2500] m"),
        "{out}"
    );
    assert!(out.contains("distance to the surface: 0.0020 m"), "{out}");
    assert!(stderr(&o).is_empty(), "{}", stderr(&o));
    // the slab raised through the tool: inside; lowered 20 cm: far
    for (top, says) in [
        ("0.26", "inside the material"),
        ("0.048", "more than --max-gap"),
    ] {
        let set = format!("environment.surface.point=[0.0, 0.0, {top}]");
        let o = forcectl(&["check", pa10, "--set", &set], &dir);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        assert!(stderr(&o).contains(says), "{top}: {}", stderr(&o));
    }
}

/// `ARGS` of a corpus line: split at spaces, except inside single quotes.
fn split_args(s: &str) -> Vec<String> {
    let (mut out, mut cur, mut quoted, mut any) = (Vec::new(), String::new(), false, false);
    for c in s.chars() {
        match c {
            '\'' => {
                quoted = !quoted;
                any = true;
            }
            ' ' if !quoted => {
                if any || !cur.is_empty() {
                    out.push(std::mem::take(&mut cur));
                }
                any = false;
            }
            c => cur.push(c),
        }
    }
    if any || !cur.is_empty() {
        out.push(cur);
    }
    out
}

#[test]
fn the_bad_input_corpus_ends_in_0_2_or_3_with_a_place_and_finite_metrics() {
    // Issue 16: every case of tests/corpus/cases.txt (experiments, --set,
    // URDF, D-H, fuzzy files, logs, CLI arguments) ends within seconds with
    // exit 0, 2 or 3, never a panic; an exit 2 names its place (FILE:LINE:COL,
    // the file, the flag or the argument); an exit 0 of `run` has finite metrics.
    let corpus = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/corpus")
        .canonicalize()
        .unwrap();
    let text = std::fs::read_to_string(corpus.join("cases.txt")).unwrap();
    let out = workdir("corpus");
    let mut table: std::collections::BTreeMap<(String, i32), usize> = Default::default();
    let mut failures = Vec::new();
    let mut n = 0;
    for line in text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
    {
        let (name, args) = line.split_once('\t').unwrap_or((line, ""));
        let mut args = split_args(args);
        // logs a case writes go to the test's folder
        for a in args.iter_mut() {
            if a.ends_with(".mcap") && !a.contains('/') {
                *a = out.join(&*a).display().to_string();
            }
        }
        n += 1;
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let mut child = Command::new(env!("CARGO_BIN_EXE_forcectl"))
            .args(&args)
            .current_dir(&corpus)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let start = std::time::Instant::now();
        let status = loop {
            if let Some(s) = child.try_wait().unwrap() {
                break Some(s);
            }
            // a generous bound for a loaded 2-core machine: a hang, not a speed check
            if start.elapsed() > std::time::Duration::from_secs(60) {
                let _ = child.kill();
                break None;
            }
            std::thread::sleep(std::time::Duration::from_millis(5));
        };
        let o = child.wait_with_output().unwrap();
        let (err, stdout) = (stderr(&o), String::from_utf8_lossy(&o.stdout).into_owned());
        let code = status.and_then(|s| s.code()).unwrap_or(-1);
        let kind = match name {
            n if n.starts_with("set_") => "--set values",
            n if n.starts_with("run_") => "runs (--set)",
            n if n.starts_with("pa10_urdf") => "URDF",
            n if n.starts_with("pa10_dh") => "D-H",
            n if n.starts_with("pa10_") => "chain experiments",
            n if n.starts_with("fuzzy_") => "fuzzy CLI arguments",
            n if n.starts_with("report_") => "logs",
            n if n.starts_with("cli_") => "CLI arguments",
            _ if line.contains("fuzzy eval files/") => "fuzzy files",
            _ => "experiment files",
        }
        .to_string();
        *table.entry((kind, code)).or_default() += 1;
        let placed = err.contains("--set ")
            || err.contains("Usage:")
            || err.contains("files/")
            || err.contains(".toml")
            || err.contains(".mcap")
            || err.contains(".fis")
            || err.contains(".fll")
            || err.contains(".urdf")
            || err.contains("--grid")
            || err.contains(".png")
            || err.contains("'--");
        let problem = if status.is_none() {
            Some("did not end within 60 s".to_string())
        } else if err.contains("panicked") {
            Some(format!("panicked: {err}"))
        } else if ![0, 2, 3].contains(&code) {
            Some(format!("exit {code}: {err}"))
        } else if code == 2 && !placed {
            Some(format!("exit 2 without a place: {err}"))
        } else if code == 0 && args.first() == Some(&"run") {
            match serde_json::from_str::<serde_json::Value>(&stdout) {
                Ok(m) => m
                    .as_object()
                    .unwrap()
                    .iter()
                    .find(|(_, v)| v.as_f64().is_some_and(|x| !x.is_finite()))
                    .map(|(k, v)| format!("non-finite metric {k} = {v}")),
                Err(e) => Some(format!("no metrics JSON: {e}: {stdout}")),
            }
        } else {
            None
        };
        if let Some(p) = problem {
            failures.push(format!("{name} ({}): {p}", args.join(" ")));
        }
    }
    eprintln!("bad-input corpus: {n} cases");
    eprintln!("| kind | exit | cases |");
    eprintln!("|---|---|---|");
    for ((kind, code), count) in &table {
        eprintln!("| {kind} | {code} | {count} |");
    }
    assert!(n >= 100, "{n} cases");
    assert!(
        failures.is_empty(),
        "{} of {n} cases:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn hardware_sensor_fault_exits_3_and_unknown_device_exits_2() {
    let dir = workdir("hardware");
    let exp = dir.join("hil.toml");
    let text = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../../experiments/baptista-predictive/icft.toml"),
    )
    .unwrap();
    std::fs::write(
        &exp,
        format!(
            "{text}\n[hardware.sensor]\ndevice = \"netft\"\naddress = \"rehearse\"\nrehearse_fault = {{ kind = \"silent\", at = 0.2 }}\n"
        ),
    )
    .unwrap();
    let e = exp.to_str().unwrap();
    let o = forcectl(
        &[
            "run",
            e,
            "--quiet",
            "--json",
            "--set",
            "run.duration=0.5",
            "-o",
            "f.mcap",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("hardware.sensor (netft 127.0.0.1:") && out.contains("no sample for"),
        "{out}"
    );
    assert!(dir.join("f.mcap").exists());
    let o = forcectl(&["check", e, "--set", "hardware.sensor.device=gamma"], &dir);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("unknown device `gamma`: one of netft, ft300"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn sim_device_prints_where_it_listens() {
    let dir = workdir("sim-device");
    let o = forcectl(
        &["sim-device", "ur", "--port", "0", "--duration", "0.1"],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.starts_with("ur listening on tcp 127.0.0.1:"), "{out}");
    let o = forcectl(&["sim-device", "netft", "--wrench", "1,2,3"], &dir);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("six values"), "{}", stderr(&o));
}

#[test]
fn every_command_the_readme_shows_runs_as_printed() {
    // Issue 16: the README's own `--set sensor.filter.kind=...` example
    // failed. Every complete `forcectl` command in the README's sh blocks
    // and backticks (placeholders like EXPERIMENT.toml and long-running
    // sim-device servers aside) is run as printed, through `sh`, from a
    // folder that sees the repository's experiments/, tests/ and crates/;
    // every `--set ...` fragment must be accepted by `check` of one of the
    // shipped experiments.
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap();
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let dir = workdir("readme");
    for d in ["experiments", "tests", "crates"] {
        std::os::unix::fs::symlink(root.join(d), dir.join(d)).unwrap();
    }
    let bin = env!("CARGO_BIN_EXE_forcectl");
    let mut commands = Vec::new();
    let mut in_sh = false;
    for line in readme.lines() {
        if line.starts_with("```") {
            in_sh = line.starts_with("```sh");
            continue;
        }
        let code = line.split("  #").next().unwrap_or("").trim();
        if in_sh {
            for prefix in ["target/release/forcectl ", "forcectl "] {
                if let Some(rest) = code.strip_prefix(prefix) {
                    commands.push(rest.to_string());
                }
            }
        }
        for (i, piece) in line.split('`').enumerate() {
            if i % 2 == 1 {
                if let Some(rest) = piece.strip_prefix("forcectl ") {
                    commands.push(rest.to_string());
                }
            }
        }
    }
    let placeholder = |c: &str| {
        c.split_whitespace()
            .any(|w| w.chars().any(|ch| ch.is_ascii_uppercase()) && !w.contains('='))
            || c.contains("...")
            || c.contains('|')
            || c.starts_with("sim-device")
            || c.split_whitespace().count() < 2
    };
    let sh = |cmd: &str| {
        Command::new("sh")
            .arg("-c")
            .arg(cmd)
            .current_dir(&dir)
            .output()
            .unwrap()
    };
    let mut ran = 0;
    let mut failures = Vec::new();
    for c in commands.iter().filter(|c| !placeholder(c)) {
        let o = sh(&format!("{bin} {c}"));
        let code = o.status.code();
        // valid as printed: it runs (0), or a safety limit stops it as the
        // README says some do (3: wood's impact, injected faults); never a
        // bad input (2) or anything else
        if !(code == Some(0) || code == Some(3)) {
            failures.push(format!("forcectl {c}: exit {code:?}: {}", stderr(&o)));
        }
        ran += 1;
    }
    let experiments = [
        "experiments/baptista-predictive/icft.toml",
        "experiments/baptista-predictive/mpa.toml",
        "experiments/llama-pa10/pa10_polish.toml",
        "experiments/robust-adaptive-impedance/force_p_wall.toml",
    ];
    for (i, piece) in readme.split('`').enumerate() {
        if i % 2 == 0 || !piece.starts_with("--set ") || piece.contains("KEY=") {
            continue;
        }
        // a fragment naming a log the reader is expected to have written
        if piece.contains(".mcap") {
            continue;
        }
        let ok = experiments
            .iter()
            .any(|e| sh(&format!("{bin} check {e} {piece}")).status.success());
        if !ok {
            failures.push(format!("`{piece}`: no shipped experiment accepts it"));
        }
        ran += 1;
    }
    assert!(ran >= 10, "only {ran} commands found");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn fuzzy_eval_lite_runs_first_order_sugeno_fis() {
    let dir = workdir("fuzzy-eval-lite");
    let fis = fuzzy_fixture("anfis_linear.fis");
    let mut lite = forcectl::fuzzy::Lite::from_file(&fis).unwrap();
    let want = lite.eval(&[0.5, -0.25])[0];
    let o = forcectl(
        &[
            "fuzzy",
            "eval",
            "--lite",
            fis.to_str().unwrap(),
            "0.5",
            "-0.25",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let got: f64 = String::from_utf8_lossy(&o.stdout).trim().parse().unwrap();
    assert_eq!(got.to_bits(), want.to_bits());
    // without --lite the MATLAB-semantics engine refuses linear outputs and says so
    let o = forcectl(
        &["fuzzy", "eval", fis.to_str().unwrap(), "0.5", "-0.25"],
        &dir,
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--lite"));
}

/// Width and height of a PNG file (its IHDR chunk).
fn png_size(path: &std::path::Path) -> (u32, u32) {
    let b = std::fs::read(path).unwrap();
    assert_eq!(
        &b[..8],
        b"\x89PNG\r\n\x1a\n",
        "{} is not a PNG",
        path.display()
    );
    assert_eq!(&b[12..16], b"IHDR");
    let be = |s: &[u8]| u32::from_be_bytes([s[0], s[1], s[2], s[3]]);
    (be(&b[16..20]), be(&b[20..24]))
}

#[cfg(feature = "parquet")]
#[test]
fn a_sweeps_parquet_table_equals_its_csv_table() {
    use parquet::file::reader::{FileReader, SerializedFileReader};
    use parquet::record::Field;
    let dir = workdir("sweep_parquet");
    let o = forcectl(
        &[
            "sweep",
            &experiment(),
            "--grid",
            "controller.pd.kd=300,500",
            "--grid",
            "environment.stiffness=1e3:1e5:2:log",
            "--set",
            "run.duration=0.3",
            "-o",
            "t.csv",
            "-o",
            "t.parquet",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let csv = std::fs::read_to_string(dir.join("t.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 4);
    let file = std::fs::File::open(dir.join("t.parquet")).unwrap();
    let reader = SerializedFileReader::new(file).unwrap();
    let names: Vec<String> = reader
        .metadata()
        .file_metadata()
        .schema_descr()
        .columns()
        .iter()
        .map(|c| c.name().to_string())
        .collect();
    assert_eq!(names, header);
    let mut n = 0;
    for (row, csv_row) in reader.get_row_iter(None).unwrap().zip(&rows) {
        let row = row.unwrap();
        for ((name, field), text) in row.get_column_iter().zip(csv_row) {
            // the same value: numbers to the bit, text as written, null as empty
            let same = match field {
                Field::Null => text.is_empty(),
                Field::Long(i) => text.parse::<i64>() == Ok(*i),
                Field::Double(x) => text.parse::<f64>().map(f64::to_bits) == Ok(x.to_bits()),
                Field::Str(s) => s == text,
                other => panic!("{name}: unexpected {other:?}"),
            };
            assert!(same, "{name}: parquet {field:?}, csv {text:?}");
        }
        n += 1;
    }
    assert_eq!(n, 4);
}

#[test]
fn sweep_writes_a_row_per_run_and_a_map() {
    let dir = workdir("sweep");
    let o = forcectl(
        &[
            "sweep",
            &experiment(),
            "--grid",
            "environment.stiffness=1e3:1e7:2:log",
            "--grid",
            "controller.impedance.stiffness[0]=100,1000",
            "--set",
            "run.duration=0.25",
            "--map",
            "environment.stiffness",
            "controller.impedance.stiffness[0]",
            "-o",
            "t.csv",
            "-o",
            "map.png",
            "--logs",
            "logs",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let table = std::fs::read_to_string(dir.join("t.csv")).unwrap();
    let lines: Vec<&str> = table.lines().collect();
    assert_eq!(lines.len(), 5, "{table}");
    assert!(lines[0].starts_with(
        "run,environment.stiffness,controller.impedance.stiffness[0],status,exit_code,reason,wall_s,force_error_norm,"
    ));
    assert!(lines[0].ends_with(",log"));
    assert!(stderr(&o).contains("4 of 4 runs in "), "{}", stderr(&o));
    assert_eq!(png_size(&dir.join("map.png")), (1000, 760));
    for i in 0..4 {
        assert!(dir.join(format!("logs/run-{i:05}.mcap")).is_file());
    }
    // each row is `forcectl run` with its overrides: status, exit code and
    // force_error_norm to the last digit; the printed map says the same
    let header: Vec<&str> = lines[0].split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    for l in &lines[1..] {
        let c: Vec<&str> = l.split(',').collect();
        let r = forcectl(
            &[
                "run",
                &experiment(),
                "--json",
                "-o",
                "one.mcap",
                "--set",
                "run.duration=0.25",
                "--set",
                &format!("environment.stiffness={}", c[1]),
                "--set",
                &format!("controller.impedance.stiffness[0]={}", c[2]),
            ],
            &dir,
        );
        assert_eq!(r.status.code().unwrap().to_string(), c[col("exit_code")]);
        let m: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
        let norm = m["force_error_norm"].as_f64().unwrap();
        assert_eq!(
            c[col("force_error_norm")].parse::<f64>().unwrap().to_bits(),
            norm.to_bits()
        );
    }
    assert!(text.starts_with("map of status: rows controller.impedance.stiffness[0] (y), columns environment.stiffness (x)"), "{text}");
    // bad input: exit 2 with the flag
    for (args, says) in [
        (
            vec!["--grid", "controller.pd.kd=1:2:0"],
            "--grid controller.pd.kd=1:2:0: N `0`",
        ),
        (
            vec!["--grid", "controller.pd.kdd=1,2"],
            "unknown field `kdd`",
        ),
        (
            vec!["--sample", "controller.pd.kd=uniform:1:2"],
            "--samples N",
        ),
        (
            vec![
                "--grid",
                "controller.pd.kd=1,2",
                "--map",
                "controller.pd.kd",
                "run.duration",
                "-o",
                "m.png",
            ],
            "`run.duration` is not a --grid key",
        ),
        (
            vec!["--grid", "controller.pd.kd=1,2", "-o", "t.xlsx"],
            "expected a .csv or .parquet table",
        ),
    ] {
        let mut a = vec!["sweep", experiment().leak() as &str];
        a.extend(args.iter().copied());
        let o = forcectl(&a, &dir);
        assert_eq!(o.status.code(), Some(2), "{a:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(says), "{a:?}: {}", stderr(&o));
    }
    // the metric map as SVG
    let o = forcectl(
        &[
            "sweep",
            &experiment(),
            "--grid",
            "environment.stiffness=1e3,1e4",
            "--grid",
            "controller.pd.kd=300,500",
            "--set",
            "run.duration=0.1",
            "--map",
            "controller.pd.kd",
            "environment.stiffness",
            "--metric",
            "force_error_max",
            "-o",
            "map.svg",
            "-q",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let svg = std::fs::read_to_string(dir.join("map.svg")).unwrap();
    assert!(svg.contains("width=\"1000\"") && svg.contains("height=\"760\""));
    assert!(svg.contains("force_error_max") && svg.contains("controller.pd.kd"));
}
