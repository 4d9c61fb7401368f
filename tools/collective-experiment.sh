#!/bin/sh
# The collective experiments of EXPERIMENTS.md ("Aggregation" and "Flock"): evolve a team of
# 5 clones in worlds/aggregation.world and worlds/flock.world (or worlds/flock-hall.world:
# EXPERIMENTS=flock-hall) at the experiments' defaults
# (`evolve WORLD --robots 5 --threads 1`), seeds 1-10 (the sweeps used others), then
# measure every champion's behaviour with `analyze --robots 5`:
# - aggregation: 5 random placements (group radius >= 600 mm, the world's `scatter`), 1000
#   steps each; a placement gathers when the group radius at the end is at most 200 mm;
# - flock: starts 0, 2, 4, 6, 8 (each robot 0's, the others on the next starts), 3000 steps,
#   the last 1000 the window; a placement flocks when, over the window, the mean alignment
#   is >= 0.7, the mean group radius <= 300 mm and the centre moves at >= 0.3 of full speed.
# Prints one CSV row per (experiment, seed, placement) on stdout; runs already evolved (a
# best.net in OUT_DIR/EXPERIMENT-SEED) are kept. tools/collective-experiment-report.py makes the
# tables.
#
# Usage: tools/collective-experiment.sh OUT_DIR   (uses target/release/yaks-rs; build it first)
#        EXPERIMENTS="aggregation" SEEDS="1 2" tools/collective-experiment.sh OUT_DIR
set -eu
out=${1:?usage: tools/collective-experiment.sh OUT_DIR}
bin=${YAKS:-target/release/yaks-rs}
seeds=${SEEDS:-1 2 3 4 5 6 7 8 9 10}
experiments=$(echo "${EXPERIMENTS:-aggregation flock}" | tr ',' ' ')
mkdir -p "$out"
for e in $experiments; do
    for s in $seeds; do
        [ -f "$out/$e-$s/best.net" ] ||
            "$bin" -q evolve "worlds/$e.world" --robots 5 --threads 1 --seed "$s" --out "$out/$e-$s" >/dev/null
    done
done
echo "experiment,seed,placement,radius_start_mm,radius_end_mm,radius_mean_mm,alignment,centre_speed,robot_contacts,wall_contacts"
for e in $experiments; do
    case $e in
        aggregation) flags="--random-starts 5 --steps 1000" ;;
        flock*) flags="--start 0,2,4,6,8 --steps 3000 --window-steps 1000" ;;
        *) echo "unknown experiment $e" >&2; exit 2 ;;
    esac
    for s in $seeds; do
        # shellcheck disable=SC2086
        "$bin" analyze "worlds/$e.world" "$out/$e-$s/best.net" --robots 5 $flags --json |
            python3 -c '
import json, sys
keys = ("radius_start_mm", "radius_end_mm", "radius_mean_mm", "alignment_mean", "centre_speed")
for st in json.load(sys.stdin)["starts"]:
    g = st["group"]
    row = sys.argv[1:3] + [str(st["start"])] + ["%.3f" % g[k] for k in keys]
    print(",".join(row + [str(g["robot_contacts"]), str(g["wall_contacts"])]))
' "$e" "$s"
    done
done
