#!/usr/bin/env bash
# The memory experiment (EXPERIMENTS.md, "Memory"): evolve recurrent (Elman, CTRNN) and
# reactive (feedforward) maze controllers in worlds/maze-room.world, a maze with an open room
# where no wall is in sensor range, and measure every champion (best.net) with `yaks-rs
# analyze` from every start, one episode of 3000 steps each.
#
#   tools/memory-experiment.sh [OUT_DIR]      default: runs/memory
#
# Phases (PHASES="sweep heldout" by default):
# - `sweep` runs each setting of SWEEP on the tuning seeds (SWEEP_SEEDS, default 1..12). A
#   setting is KIND:ZONES:SIGMA:SCORE:TRIALS, e.g. elman:6:0.75:mean:2: the network kind,
#   the world's zones (6: the shipped world's; 2: its first two only), the mutation noise,
#   and how champions are judged, the world's `champion-score` (mean or worst-start) and
#   `champion-trials` (the shipped world's: worst-start, 5). Its runs are
#   sweep-KIND-zZONES-sSIGMA-SCORE-tTRIALS-SEED.
# - `heldout` evolves KINDS (default "elman feedforward ctrnn") on the held-out seeds (SEEDS,
#   default 311..320), never used while choosing, at the defaults (the mutation noise is
#   the network kind's default, see docs/evolution.md).
# Extra evolve flags: EVOLVE_ARGS. Every run uses one thread (THREADS) and takes about a
# minute on a quiet machine; the whole (102 runs) about an hour and three quarters.
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-runs/memory}"
world=worlds/maze-room.world
cargo build --release --quiet
bin=target/release/yaks-rs
mkdir -p "$out"
variant() { # ZONES SCORE TRIALS: the path of the world with these zones and champions
  local w=$out/maze-room-z$1-$2-t$3.world
  awk -v zones="$1" -v score="$2" -v trials="$3" \
    '/^zone /{ if (++z > zones) next } /^champion-score /{ $2 = score } /^champion-trials /{ $2 = trials } 1' \
    "$world" > "$w"
  echo "$w"
}
one() { # WORLD KIND SEED NAME [FLAGS...]: evolve, then analyze from every start
  local w=$1 kind=$2 seed=$3 dir="$out/$4"
  shift 4
  rm -rf "$dir"
  # shellcheck disable=SC2086
  "$bin" evolve "$w" --experiment maze --network "$kind" --seed "$seed" --out "$dir" --threads "${THREADS:-1}" \
    -q "$@" ${EVOLVE_ARGS:-} > "$dir.out"
  "$bin" analyze "$w" "$dir/best.net" --steps 3000 --json > "$dir/analyze.json"
}
sweep="${SWEEP:-elman:6:1.0:mean:2 elman:6:1.0:worst-start:2 elman:6:1.0:worst-start:5 feedforward:6:1.5:worst-start:2
  feedforward:6:1.5:worst-start:5 ctrnn:6:1.0:worst-start:5}"
for phase in ${PHASES:-sweep heldout}; do
  if [ "$phase" = sweep ]; then
    for setting in $sweep; do
      IFS=: read -r kind zones sigma score trials <<< "$setting"
      case $zones:$score:$trials in
        [26]:mean:[1-9]* | [26]:worst-start:[1-9]*) w=$(variant "$zones" "$score" "$trials") ;;
        *) echo "a sweep setting is KIND:ZONES:SIGMA:SCORE:TRIALS, 2 or 6 zones, mean or worst-start, not $setting" >&2
          exit 2 ;;
      esac
      for seed in ${SWEEP_SEEDS:-1 2 3 4 5 6 7 8 9 10 11 12}; do
        one "$w" "$kind" "$seed" "sweep-$kind-z$zones-s$sigma-$score-t$trials-$seed" --mutation-sigma "$sigma"
      done
    done
  else
    for seed in ${SEEDS:-311 312 313 314 315 316 317 318 319 320}; do
      for kind in ${KINDS:-elman feedforward ctrnn}; do one "$world" "$kind" "$seed" "$kind-$seed"; done
    done
  fi
done
python3 tools/memory-report.py "$out"
