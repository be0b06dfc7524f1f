#!/usr/bin/env bash
# Sweep throughput (README, "Sweeps"): 1,000 runs of the seed-000 ICFT
# experiment over K_d (the impedance stiffness along the force axis) and the
# wall's location (environment.offset, m along its normal; + is farther),
# release build, with 1 job and with J jobs (default 2), and the speed-up.
#   scripts/sweep_bench.sh [JOBS]
set -euo pipefail
cd "$(dirname "$0")/.."
J=${1:-2}
cargo build --release --quiet -p forcectl-cli
bin=target/release/forcectl
out=target/sweep-bench
mkdir -p "$out"
grid=(--grid 'controller.impedance.stiffness[0]=100:1000:40' --grid 'environment.offset=-0.002:0.002:25')
for j in 1 "$J"; do
  s=$(date +%s.%N)
  "$bin" sweep experiments/baptista-predictive/icft.toml "${grid[@]}" --jobs "$j" -q -o "$out/icft-$j.csv"
  e=$(date +%s.%N)
  echo "jobs $j: $(echo "$e - $s" | bc) s wall"
done
# the same table from 1 and J jobs (but for the wall time column)
cut -d, -f1-6,8- "$out/icft-1.csv" > "$out/a.csv"
cut -d, -f1-6,8- "$out/icft-$J.csv" > "$out/b.csv"
cmp "$out/a.csv" "$out/b.csv" && echo "tables of 1 and $J jobs equal (wall_s aside)"
