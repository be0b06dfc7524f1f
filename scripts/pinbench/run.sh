#!/usr/bin/env bash
# Native C++ Pinocchio beside forcectl: RNEA, CRBA and forward dynamics of
# the Panda and the UR5 (scripts/pinbench/robots/), same models, same state.
# Not part of the test run. Usage (from anywhere in the repository):
#
#   scripts/pinbench/run.sh            # 3 interleaved rounds (Pinocchio, then criterion), ~6 min
#   scripts/pinbench/run.sh --quick    # 1 short round, a smoke run
#   scripts/pinbench/run.sh --pin-only # Pinocchio alone
#
# env: ROUNDS (3), BATCHES (300) x ITERS (1000) calls per Pinocchio timing
# (short batches: on a loaded machine the fastest ones escape preemption),
# PINBENCH_VENV (.venv-pinbench, ignored by git): `pin` and `cmeel-eigen`
# from PyPI, installed there on first use; PINBENCH_DIR (target/pinbench):
# the model dumps, the binary, results.txt. The first build compiles
# Pinocchio's headers: 2-5 minutes.
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/../.." && pwd)
WORK=${PINBENCH_DIR:-$ROOT/target/pinbench}
VENV=${PINBENCH_VENV:-$ROOT/.venv-pinbench}
QUICK=0
PIN_ONLY=0
for arg in "$@"; do
  case $arg in
    --quick) QUICK=1 ;;
    --pin-only) PIN_ONLY=1 ;;
    *) echo "unknown option $arg (--quick, --pin-only)" >&2; exit 2 ;;
  esac
done
if [ $QUICK = 1 ]; then
  ROUNDS=${ROUNDS:-1}; BATCHES=${BATCHES:-100}; ITERS=${ITERS:-300}
  CRITERION=(--warm-up-time 1 --measurement-time 2)
else
  ROUNDS=${ROUNDS:-3}; BATCHES=${BATCHES:-300}; ITERS=${ITERS:-1000}
  CRITERION=()
fi

mkdir -p "$WORK/out"
cd "$WORK"
if [ ! -x "$VENV/bin/python" ] || ! "$VENV/bin/python" -c 'import pinocchio' 2>/dev/null; then
  echo "== installing pin and cmeel-eigen into $VENV"
  python3 -m venv "$VENV"
  "$VENV/bin/pip" install -q pin cmeel-eigen
fi
PY=$VENV/bin/python
PREFIX=$($PY -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')/cmeel.prefix
for d in pinocchio eigen3 boost; do
  [ -d "$PREFIX/include/$d" ] || { echo "no $PREFIX/include/$d: is the venv's pin (and cmeel-eigen) installed?" >&2; exit 1; }
done

# Pinocchio parses the URDFs (fingers locked on the Panda) and dumps each model, the state and its results
ROBOTS="$HERE/robots"
$PY "$HERE/dump_models.py" out \
  "panda=$ROBOTS/panda.urdf,lock=panda_finger_joint1;panda_finger_joint2" \
  "ur5=$ROBOTS/ur5_robot.urdf"

CXX=${CXX:-g++}
# Pinocchio's cmake target exports these definitions; header-only, nothing linked
FLAGS=(-O3 -march=native -DNDEBUG -std=c++17
  -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30
  -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12
  -I"$PREFIX/include" -I"$PREFIX/include/eigen3")
if [ ! -x bench ] || [ "$HERE/bench.cpp" -nt bench ]; then
  echo "== compiling bench.cpp: $CXX ${FLAGS[*]}"
  # (gcc 12's -Wstringop-overread warnings from Eigen's AVX-512 paths are false positives)
  if ! $CXX "${FLAGS[@]}" "$HERE/bench.cpp" -o bench.tmp > build.log 2>&1; then
    grep -E 'error' build.log | head -20; echo "compiling failed, see $WORK/build.log" >&2; exit 1
  fi
  mv bench.tmp bench
fi

RES=$WORK/results.txt
: > "$RES"
{
  echo "# $(date -u '+%F %T') UTC, $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cpus"
  echo "# $($CXX --version | head -1), pin $($PY -c 'import pinocchio; print(pinocchio.__version__)'), $(cd "$ROOT" && rustc --version)"
} | tee -a "$RES"
for r in $(seq 1 "$ROUNDS"); do
  echo "# round $r/$ROUNDS: load $(cut -d' ' -f1-3 /proc/loadavg)" | tee -a "$RES"
  ./bench --batches "$BATCHES" --iters "$ITERS" out/panda.model out/ur5.model | tee -a "$RES"
  if [ $PIN_ONLY = 0 ]; then
    # the benchmark first checks its results against Pinocchio's in the dumps
    if ! (cd "$ROOT" && PINBENCH_MODELS="$WORK/out" cargo bench -q --bench dynamics -- \
      "${CRITERION[@]}" '^dynamics/(rnea|crba|fd)_(panda|ur5)$') > criterion.log 2>&1; then
      tail -20 criterion.log; echo "cargo bench failed, see $WORK/criterion.log" >&2; exit 1
    fi
    grep -E -A1 '^dynamics/' criterion.log | grep -E '^dynamics/|time:' || true
    $PY "$HERE/summary.py" --collect "$ROOT/target/criterion/dynamics" | tee -a "$RES"
  fi
done
echo "# after: load $(cut -d' ' -f1-3 /proc/loadavg)" | tee -a "$RES"
$PY "$HERE/summary.py" "$RES"
