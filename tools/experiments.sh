#!/usr/bin/env bash
# Reproduce the paper's two experiments as measured behaviours (EXPERIMENTS.md): evolve at the
# defaults over several seeds, then measure each run's champion (best.net, post-evaluated)
# with `yaks-rs analyze`, in the world it was evolved in and, for the maze, in mazes it never
# saw (the mirror image of maze.world and freshly generated perfect mazes).
#
#   tools/experiments.sh [OUT_DIR] [SEEDS...]      default: runs/experiments, seeds 101..110
#
# Seeds 101..110 were not used while the defaults were chosen (the sweep used 1..5).
# Extra evolve flags for both experiments: EVOLVE_ARGS="--steps 200 --trials 1" (the paper's literal setting).
# Only one experiment: EXPERIMENTS="maze". About 15 minutes on 2 cores for 10 seeds.
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-runs/experiments}"
shift || true
seeds=("$@")
[ ${#seeds[@]} -gt 0 ] || seeds=(101 102 103 104 105 106 107 108 109 110)
cargo build --release --quiet
bin=target/release/yaks-rs
mkdir -p "$out/worlds"
# Worlds the maze robots never saw: the mirror image, and three perfect mazes on the same
# grid (5 x 5 cells of 200 mm, walls as thick as maze.world's).
"$bin" world mirror worlds/maze.world -o "$out/worlds/maze-mirror.world" > /dev/null
thickness=$(awk '$1 == "wall" && $6 == "thickness" { print $7; exit }' worlds/maze.world)
for m in 1 2 3; do
  "$bin" world maze --columns 5 --rows 5 --cell-mm 200 --thickness "${thickness:-10}" --seed "$m" \
    -o "$out/worlds/perfect-$m.world" > /dev/null
done
for exp in ${EXPERIMENTS:-avoid-walls maze}; do
  world="worlds/$exp.world"
  for seed in "${seeds[@]}"; do
    dir="$out/$exp-$seed"
    rm -rf "$dir"
    # shellcheck disable=SC2086
    "$bin" evolve "$world" --experiment "$exp" --seed "$seed" --out "$dir" ${EVOLVE_ARGS:-} > "$dir.out"
    if [ "$exp" = avoid-walls ]; then
      "$bin" analyze "$world" "$dir/best.net" --steps 200 --trials 3 --json > "$dir/analyze-$exp.json"
      # The whole last population, for the paper's "no robot from the last generation".
      "$bin" analyze "$world" "$dir" --population --steps 200 --trials 3 --csv > "$dir/population.csv"
    else
      for w in "$world" "$out"/worlds/*.world; do
        name=$(basename "$w" .world)
        "$bin" analyze "$w" "$dir/best.net" --steps 3000 --json > "$dir/analyze-$name.json"
      done
    fi
  done
done
python3 tools/experiments-report.py "$out" "${seeds[@]}"
