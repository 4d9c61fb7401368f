#!/usr/bin/env bash
# The memory experiment (EXPERIMENTS.md, "Memory"): evolve recurrent (Elman, CTRNN) and
# reactive (feedforward) maze controllers in worlds/maze-room.world, a maze with an open room
# where no wall is in sensor range, and measure every champion (best.net) with `yaks-rs
# analyze` from every start, one episode of 3000 steps each.
#
#   tools/memory-experiment.sh [OUT_DIR]      default: runs/memory
#
# Phases (PHASES="sweep heldout" by default):
# - `sweep` runs each setting of SWEEP on the tuning seeds (SWEEP_SEEDS, default 1..6). A
#   setting is KIND:ZONES:SIGMA, e.g. elman:6:0.75: the network kind, the world's zones (6:
#   the shipped world; 2: the world with its first two zones only) and the mutation noise.
#   Its runs are sweep-KIND-zZONES-sSIGMA-SEED.
# - `heldout` evolves KINDS (default "elman ctrnn feedforward") on the held-out seeds (SEEDS,
#   default 301..310), never used while choosing, at the defaults (the mutation noise is
#   the network kind's default, see docs/evolution.md).
# Extra evolve flags: EVOLVE_ARGS. Every run uses one thread (THREADS) and takes about a
# minute on a quiet machine; the whole (90 runs) about an hour and a half.
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-runs/memory}"
world=worlds/maze-room.world
cargo build --release --quiet
bin=target/release/yaks-rs
mkdir -p "$out"
# The world with its first two zones only: the sweep's "2 zones".
awk '/^zone /{ if (++zones > 2) next } 1' "$world" > "$out/maze-room-2-zones.world"
one() { # WORLD KIND SEED NAME [FLAGS...]: evolve, then analyze from every start
  local w=$1 kind=$2 seed=$3 dir="$out/$4"
  shift 4
  rm -rf "$dir"
  # shellcheck disable=SC2086
  "$bin" evolve "$w" --experiment maze --network "$kind" --seed "$seed" --out "$dir" --threads "${THREADS:-1}" \
    -q "$@" ${EVOLVE_ARGS:-} > "$dir.out"
  "$bin" analyze "$w" "$dir/best.net" --steps 3000 --json > "$dir/analyze.json"
}
sweep="${SWEEP:-elman:2:1.5 elman:2:0.75 ctrnn:2:0.75 elman:6:1.5 elman:6:1.0 elman:6:0.75 elman:6:0.5 ctrnn:6:0.75
  ctrnn:6:1.0 feedforward:6:1.5}"
for phase in ${PHASES:-sweep heldout}; do
  if [ "$phase" = sweep ]; then
    for setting in $sweep; do
      IFS=: read -r kind zones sigma <<< "$setting"
      case $zones in
        6) w=$world ;;
        2) w=$out/maze-room-2-zones.world ;;
        *) echo "a sweep setting has 2 or 6 zones, not $zones ($setting)" >&2; exit 2 ;;
      esac
      for seed in ${SWEEP_SEEDS:-1 2 3 4 5 6}; do
        one "$w" "$kind" "$seed" "sweep-$kind-z$zones-s$sigma-$seed" --mutation-sigma "$sigma"
      done
    done
  else
    for seed in ${SEEDS:-301 302 303 304 305 306 307 308 309 310}; do
      for kind in ${KINDS:-elman ctrnn feedforward}; do one "$world" "$kind" "$seed" "$kind-$seed"; done
    done
  fi
done
python3 tools/memory-report.py "$out"
