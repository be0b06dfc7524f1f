#!/usr/bin/env bash
# Every test of forcectl, from a fresh machine (Rust, Python 3 with pip, Go):
#   scripts/test.sh
# Installs what it needs (the thumbv7em target, a Python venv in .venv with
# numpy, pytest, mcap, the fuzzy and dynamics reference libraries, and
# maturin for `pip install ./crates/py`), then runs: format check, clippy
# with warnings denied (in the test build), the Rust tests, the no_std
# cross-build of the core, the Python package and its tests, and checks an
# MCAP log with the official Go mcap library.
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TERM_COLOR=${CARGO_TERM_COLOR:-never}
t0=$(date +%s)
# each step's heading says when it starts, in seconds from the start: where CI's time goes
step() { printf '\n== [%4d s] %s\n' "$(( $(date +%s) - t0 ))" "$*"; }

step "toolchain"
rustup component add rustfmt clippy >/dev/null 2>&1 || true
THUMB=ok
if ! rustup target add thumbv7em-none-eabihf; then
  THUMB=missing
  echo "!!! WARNING: could not install the thumbv7em-none-eabihf target: the no_std cross-build is SKIPPED !!!" >&2
fi

step "python environment (.venv), set up in the background while Rust builds"
# pip mostly waits on downloads and disk (--no-compile: no bytecode for
# the whole of scipy and ray up front; Python writes it for what is
# imported). Its output is in target/python-setup.log, shown if it fails.
mkdir -p target
PY=.venv/bin/python
# its own process group (job control on for the launch), so that an early
# exit of this script stops pip too, not only the subshell around it
set -m
(
  set -euo pipefail
  if [ ! -x .venv/bin/python ]; then
    python3 -m venv .venv
  fi
  "$PY" -m pip install --quiet --disable-pip-version-check --no-compile -r scripts/requirements-test.txt
  # pyfuzzylite: the parity tests and fuzzylite's example suite (tests/fuzzylite_suite.rs,
  # which fails rather than skips when FORCECTL_PYTHON is set, as below)
  "$PY" -m pip install --quiet --disable-pip-version-check --no-compile --no-deps "pyfuzzylite>=8,<9"
  # the Ray backend of forcectl.sweep, tested against a local Ray instance
  # (a ~70 MB wheel and its deps; pip's cache keeps it after the first run)
  "$PY" -m pip install --quiet --disable-pip-version-check --no-compile pandas "ray>=2.40" \
    || echo "!!! WARNING: ray could not be installed: the Ray sweep test is SKIPPED !!!" >&2
) > target/python-setup.log 2>&1 &
PYSETUP=$!
set +m
trap 'kill -- -"$PYSETUP" 2>/dev/null || true' EXIT

step "cargo fmt --check"
cargo fmt --all -- --check

step "clippy (warnings denied) and the test build, in one pass"
# `cargo clippy --workspace --all-targets -- -D warnings` is `cargo check`
# with clippy-driver as the workspace's compiler (RUSTC_WORKSPACE_WRAPPER) and
# its arguments in CLIPPY_ARGS (cargo-clippy's encoding of `-- -D warnings`).
# Here the same driver compiles the tests and every other target, benches
# included: each crate is parsed, type-checked and linted once, not once for
# clippy and again for the tests (about a minute less on two cores). A lint
# fails this build as it fails `cargo clippy`; the later builds of this
# script (the no_std targets, the Python module) are linted the same way.
# Dependencies are compiled by rustc as usual (the wrapper is for workspace
# members only).
# (An empty wrapper would mean plain rustc and no lints at all: refuse.)
# The targets of `--all-targets` but the library of crates/py, whose test
# harness (`test = false`, no Rust tests) `--lib` would build anyway: its
# library is compiled, and linted, for the Python step below.
CLIPPY_DRIVER=$(rustup which clippy-driver) || CLIPPY_DRIVER=
if [ ! -x "$CLIPPY_DRIVER" ]; then
  echo "!!! clippy-driver not found (rustup component add clippy): the lints cannot run !!!" >&2
  exit 1
fi
export RUSTC_WORKSPACE_WRAPPER="$CLIPPY_DRIVER"
export CLIPPY_ARGS="-D__CLIPPY_HACKERY__warnings__CLIPPY_HACKERY__"
cargo test --workspace --bins --tests --benches --examples --no-run --quiet

step "waiting for the python environment"
if ! wait "$PYSETUP"; then
  cat target/python-setup.log >&2
  echo "!!! the python environment could not be set up (above) !!!" >&2
  exit 1
fi
trap - EXIT
cat target/python-setup.log

step "cargo test"
FORCECTL_PYTHON="$PWD/$PY" cargo test --workspace --quiet 2>&1 | tee target/cargo-test.log
# doc tests of the no_std core are covered by the run above

step "no_std builds of forcectl-core and the drivers' codecs for thumbv7em-none-eabihf"
if [ "$THUMB" = ok ]; then
  cargo build -p forcectl-core --target thumbv7em-none-eabihf --quiet
  echo "forcectl-core builds for thumbv7em-none-eabihf"
  cargo build -p forcectl-drivers --no-default-features --target thumbv7em-none-eabihf --quiet
  echo "forcectl-drivers' codecs (proto) build for thumbv7em-none-eabihf"
else
  echo "!!! SKIPPED: thumbv7em-none-eabihf target not installed !!!" >&2
fi

step "python package (the test build's library) and pytest"
# The package as maturin lays it out (pyproject.toml's `python-source` plus
# the extension module at `module-name`, as `_forcectl.abi3.so`), the
# module taken from the build `cargo test` just made: `--workspace --tests`
# resolves the same features, so only crates/py itself is compiled (and
# linted) and linked here, not a second (release) build of everything; the
# tests run it at opt-level 1 with debug assertions. The release wheel users
# install (`pip install ./crates/py`) is the same sources packaged by maturin.
cargo build --workspace --lib --tests --quiet
TARGET_DIR=${CARGO_TARGET_DIR:-target}
PYPKG=target/pytest-package
rm -rf "$PYPKG" && mkdir -p "$PYPKG"
LAYOUT=$("$PY" - <<'PYEOF'
import tomllib
with open("crates/py/pyproject.toml", "rb") as f:
    m = tomllib.load(f)["tool"]["maturin"]
src = m.get("python-source", ".")
parts = m["module-name"].split(".")
print(src, parts[0], "/".join(parts[1:]))
PYEOF
)
read -r PYSRC PYTOP PYMOD <<<"$LAYOUT"
cp -R "crates/py/$PYSRC/$PYTOP" "$PYPKG/"
LIB="$TARGET_DIR/debug/lib_forcectl.so"
[ -f "$LIB" ] || LIB="$TARGET_DIR/debug/lib_forcectl.dylib"
cp "$LIB" "$PYPKG/$PYTOP/$PYMOD.abi3.so"
export PYTHONPATH="$PWD/$PYPKG${PYTHONPATH:+:$PYTHONPATH}"
# the tests must see this build, not a wheel installed in .venv earlier
"$PY" -c 'import sys, forcectl; f = forcectl.__file__; print("forcectl from", f); sys.exit(0 if f.startswith(sys.argv[1]) else "forcectl is imported from elsewhere: " + f)' "$PWD/$PYPKG/"
"$PY" -m pytest -q crates/py/tests $(ls -d tests/python 2>/dev/null || true)

step "MCAP log checked with the official Go mcap library"
# the forcectl binary `cargo test` built for the CLI's tests (opt-level 1):
# one 3 s run needs no release build of its own
"$TARGET_DIR/debug/forcectl" run experiments/baptista-predictive/icft.toml -o target/icft.mcap --quiet --json >/dev/null
if command -v go >/dev/null 2>&1; then
  (cd tools/mcapcheck && go run . ../../target/icft.mcap)
else
  echo "!!! SKIPPED: go not found, MCAP not checked with the Go library !!!" >&2
fi

echo
echo "all tests passed in $(( $(date +%s) - t0 )) s"
