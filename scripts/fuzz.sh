#!/usr/bin/env bash
# Runs the cargo-fuzz targets of fuzz/ (issue 18), one at a time.
#
#   scripts/fuzz.sh TARGET SECONDS     one target
#   scripts/fuzz.sh all SECONDS        every target in turn, SECONDS each
#   scripts/fuzz.sh list               the targets
#
# Needs the nightly toolchain and cargo-fuzz. Each target runs as one libFuzzer
# job (-jobs=1) under `nice -n 10`, built with optimisations and debug
# assertions (overflow checks on), no sanitizer (the code under test is safe
# Rust; a panic is what we look for).
#
# The fll target also takes fuzzylite's 61 examples when pyfuzzylite is
# installed, or from FUZZYLITE_EXAMPLES (a folder of .fll files).
#
# FUZZ_NO_BUILD=1 runs the binaries already built in FUZZ_OUT/bin.
#
# FUZZ_OUT (default /tmp/fuzz18) holds, per target: corpus/TARGET (kept
# between runs, seeded from the repository's own files the first time),
# TARGET.log (libFuzzer's output: the `cov:` and `exec/s` lines) and
# artifacts/TARGET/ (crash-*, timeout-*, oom-* inputs). A crash input belongs
# in tests/fuzz_regressions/TARGET/, which the ordinary test suite replays.
set -euo pipefail

ROOT="$(cd "$(dirname "$0")/.." && pwd)"
OUT="${FUZZ_OUT:-/tmp/fuzz18}"
TARGETS=(experiment overrides urdf fll fis fuzzy_toml mcap fuzzy_eval)

usage() {
    sed -n '2,7p' "$0" | sed 's/^# \{0,1\}//'
    exit 2
}

# Copies the repository's files that suit TARGET into DIR.
seed() {
    local t="$1" dir="$2" f
    shopt -s nullglob
    case "$t" in
        experiment)
            for f in "$ROOT"/experiments/*/*.toml "$ROOT"/tests/corpus/files/*.toml; do
                cp "$f" "$dir/$(basename "$(dirname "$f")")_$(basename "$f")"
            done ;;
        overrides)
            # TOML text, a NUL, then one KEY=VALUE a line
            local i=0
            for f in "$ROOT"/experiments/*/*.toml; do
                i=$((i + 1))
                { cat "$f"; printf '\0run.duration=0.5\ncontroller.pd.kd=300\n'; } >"$dir/set_$i"
                { cat "$f"; printf '\0robot.q0=[0.1, 0.2]\nsensor.noise="x"\nrun=1\n'; } >"$dir/set_bad_$i"
            done
            while IFS=$'\t' read -r name args; do
                case "$args" in *--set*) ;; *) continue ;; esac
                f="$ROOT/tests/corpus/$(echo "$args" | grep -o 'files/[^ ]*\.toml\|\.\./\.\./experiments/[^ ]*\.toml' | head -1 || true)"
                [ -f "$f" ] || continue
                { cat "$f"; printf '\0'; echo "$args" | grep -o "\-\-set [^ ']*\|--set '[^']*'" |
                    sed "s/^--set //; s/^'//; s/'\$//"; } >"$dir/case_$name"
            done <"$ROOT/tests/corpus/cases.txt" ;;
        urdf)
            for f in "$ROOT"/crates/sim/tests/data/*.urdf "$ROOT"/tests/corpus/files/*.urdf; do
                cp "$f" "$dir/"
            done ;;
        fll)
            for f in "$ROOT"/tests/fuzzy/*.fll "$ROOT"/tests/corpus/files/*.fll; do
                cp "$f" "$dir/"
            done
            # fuzzylite's example suite, if pyfuzzylite is installed (or FUZZYLITE_EXAMPLES names it)
            local ex="${FUZZYLITE_EXAMPLES:-$(python3 -c 'import fuzzylite, os; print(os.path.dirname(fuzzylite.__file__) + "/examples")' 2>/dev/null || true)}"
            if [ -n "$ex" ] && [ -d "$ex" ]; then
                find "$ex" -name '*.fll' | while read -r f; do
                    cp "$f" "$dir/fuzzylite_$(basename "$(dirname "$f")")_$(basename "$f")"
                done
            fi ;;
        fis)
            for f in "$ROOT"/tests/fuzzy/*.fis "$ROOT"/tests/corpus/files/*.fis; do
                cp "$f" "$dir/"
            done ;;
        fuzzy_toml)
            for f in "$ROOT"/tests/fuzzy/*.toml "$ROOT"/tests/fuzzy/*.json "$ROOT"/tests/corpus/files/*fuzzy*.toml; do
                cp "$f" "$dir/"
            done ;;
        mcap)
            cp "$ROOT"/fuzz/seeds/mcap/*.mcap "$dir/" ;;
        fuzzy_eval)
            # a system index, then (tag, i16) triples: ordinary values, then odd ones
            for i in $(seq 0 15); do
                printf "\\x$(printf %02x "$i")\\x0c\\x10\\x00\\x0a\\xf0\\xff\\x0b\\x32\\x00\\x00\\x00\\x00\\x01\\x00\\x00\\x0d\\x01\\x01" >"$dir/sys_$i"
            done ;;
    esac
    shopt -u nullglob
}

run() {
    local t="$1" secs="$2"
    local corpus="$OUT/corpus/$t" art="$OUT/artifacts/$t" work="$OUT/work/$t"
    mkdir -p "$corpus" "$art" "$work"
    if [ -z "$(ls -A "$corpus")" ]; then
        seed "$t" "$corpus"
    fi
    # the regression inputs are seeds too
    [ -d "$ROOT/tests/fuzz_regressions/$t" ] && cp "$ROOT/tests/fuzz_regressions/$t"/* "$corpus/" 2>/dev/null || true
    echo "== $t: ${secs}s, $(ls "$corpus" | wc -l) corpus files, $(date -u +%FT%TZ)" | tee -a "$OUT/summary.log"
    cd "$work"
    rm -f fuzz-0.log
    set +e
    nice -n 10 "$OUT/bin/$t" "$corpus" \
        -jobs=1 -max_total_time="$secs" -timeout=20 -rss_limit_mb=2048 \
        -artifact_prefix="$art/" -print_final_stats=1 >"$OUT/$t.stdout.log" 2>&1
    local rc=$?
    set -e
    cat fuzz-0.log >"$OUT/$t.log" 2>/dev/null || true
    local last
    last="$(grep -E '^#[0-9]+' "$OUT/$t.log" | tail -1 || true)"
    echo "   rc=$rc last: $last" | tee -a "$OUT/summary.log"
    grep -E 'stat::number_of_executed_units|stat::peak_rss_mb' "$OUT/$t.log" | sed 's/^/   /' | tee -a "$OUT/summary.log" || true
    ls "$art" | sed 's/^/   artifact: /' | tee -a "$OUT/summary.log" || true
    cd "$ROOT"
}

# Builds the targets and copies them to $OUT/bin, so that editing the
# sources while the fuzzers run changes nothing under them.
build() {
    # FUZZ_NO_BUILD=1: run the binaries already in $OUT/bin
    if [ -n "${FUZZ_NO_BUILD:-}" ] && [ -d "$OUT/bin" ]; then return; fi
    (cd "$ROOT/fuzz" && nice -n 10 cargo +nightly fuzz build -O -a -s none "$@")
    mkdir -p "$OUT/bin"
    local t
    for t in "${TARGETS[@]}"; do
        local b="$ROOT/fuzz/target/x86_64-unknown-linux-gnu/release/$t"
        if [ -x "$b" ]; then cp "$b" "$OUT/bin/$t"; fi
    done
}

case "${1:-}" in
    list) printf '%s\n' "${TARGETS[@]}" ;;
    all)
        [ $# -eq 2 ] || usage
        build
        for t in "${TARGETS[@]}"; do run "$t" "$2"; done ;;
    "") usage ;;
    *)
        [ $# -eq 2 ] || usage
        printf '%s\n' "${TARGETS[@]}" | grep -qx "$1" || { echo "unknown target $1 (scripts/fuzz.sh list)"; exit 2; }
        build "$1"
        run "$1" "$2" ;;
esac
