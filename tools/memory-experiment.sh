#!/usr/bin/env bash
# The memory experiment (EXPERIMENTS.md, "Memory"): evolve recurrent (Elman, CTRNN) and
# reactive (feedforward) maze controllers in worlds/maze-room.world, a maze with an open room
# where no wall is in sensor range, and measure every champion (best.net) with `yaks-rs
# analyze` from every start, one episode of 3000 steps each.
#
#   tools/memory-experiment.sh [OUT_DIR]      default: runs/memory
#
# Phases (PHASES="sweep heldout" by default): `sweep` evolves elman and ctrnn on the tuning
# seeds (SWEEP_SEEDS, default 1 2 3); `heldout` evolves KINDS (default "elman feedforward")
# on the held-out seeds (SEEDS, default 301..310), never used while choosing. Every run is
# at the maze defaults; extra evolve flags: EVOLVE_ARGS. About 2 minutes a run on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-runs/memory}"
world=worlds/maze-room.world
cargo build --release --quiet
bin=target/release/yaks-rs
mkdir -p "$out"
one() { # KIND SEED NAME: evolve, then analyze from every start
  local dir="$out/$3"
  rm -rf "$dir"
  # shellcheck disable=SC2086
  "$bin" evolve "$world" --experiment maze --network "$1" --seed "$2" --out "$dir" -q ${EVOLVE_ARGS:-} > "$dir.out"
  "$bin" analyze "$world" "$dir/best.net" --steps 3000 --json > "$dir/analyze.json"
}
for phase in ${PHASES:-sweep heldout}; do
  if [ "$phase" = sweep ]; then
    for kind in elman ctrnn; do
      for seed in ${SWEEP_SEEDS:-1 2 3}; do one "$kind" "$seed" "sweep-$kind-$seed"; done
    done
  else
    for seed in ${SEEDS:-301 302 303 304 305 306 307 308 309 310}; do
      for kind in ${KINDS:-elman feedforward}; do one "$kind" "$seed" "$kind-$seed"; done
    done
  fi
done
python3 tools/memory-report.py "$out"
