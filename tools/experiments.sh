#!/usr/bin/env bash
# Reproduce the paper's two experiments (EXPERIMENTS.md): evolve at the paper's settings over
# several seeds, then test each run's last-generation best network from every start.
#
#   tools/experiments.sh [OUT_DIR] [SEEDS...]      default: runs/experiments, seeds 1..5
#
# Writes OUT_DIR/<experiment>-<seed>/ (run folders) and OUT_DIR/trials/ (trajectories), and
# prints the tables of EXPERIMENTS.md. Extra evolve flags: EVOLVE_ARGS="--normalize taken".
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-runs/experiments}"
shift || true
seeds=("$@")
[ ${#seeds[@]} -gt 0 ] || seeds=(1 2 3 4 5)
cargo build --release --quiet
bin=target/release/yaks-rs
mkdir -p "$out/trials"
for exp in avoid-walls maze; do
  world="worlds/$exp.world"
  for seed in "${seeds[@]}"; do
    dir="$out/$exp-$seed"
    rm -rf "$dir"
    # shellcheck disable=SC2086
    "$bin" evolve "$world" --experiment "$exp" --seed "$seed" --out "$dir" ${EVOLVE_ARGS:-} > "$dir.out"
    for start in 0 1 2 3 4 5; do
      "$bin" run "$world" "$dir/last.net" --start "$start" --seed 1 \
        --trajectory "$out/trials/$exp-$seed-$start.csv" > "$out/trials/$exp-$seed-$start.txt"
    done
  done
done
python3 tools/experiments-report.py "$out" "${seeds[@]}"
