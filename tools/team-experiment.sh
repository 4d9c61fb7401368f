#!/bin/sh
# The team experiment of EXPERIMENTS.md ("Several robots: a team of 3 in the maze"): evolve
# the maze at the defaults (but 50 generations) with 1 robot and with 3 (`--robots 3`), seeds 101-105, then measure
# every champion alone (`analyze`) and as a team of 3 clones (`run --robots 3`) from each of
# the six starts, for 300 and 1000 steps. Prints one CSV row per (champion, team size, start,
# steps) on stdout; tools/team-experiment-report.py makes the tables.
#
# Usage: tools/team-experiment.sh OUT_DIR   (uses target/release/yaks-rs; build it first)
set -eu
out=${1:?usage: tools/team-experiment.sh OUT_DIR}
bin=${YAKS:-target/release/yaks-rs}
seeds=${SEEDS:-101 102 103 104 105}
# 50 generations, not the default 150: a team run costs three times a lone one (see EXPERIMENTS.md).
generations=${GENERATIONS:-50}
mkdir -p "$out"
for s in $seeds; do
    [ -f "$out/solo-$s/best.net" ] || "$bin" -q evolve worlds/maze.world --seed "$s" --generations "$generations" --out "$out/solo-$s" >/dev/null
    [ -f "$out/team-$s/best.net" ] || "$bin" -q evolve worlds/maze.world --seed "$s" --generations "$generations" --robots 3 --out "$out/team-$s" >/dev/null
done
echo "evolved,seed,robots,start,steps,zone_visits,coverage"
for s in $seeds; do
    for kind in solo team; do
        net="$out/$kind-$s/best.net"
        for steps in 300 1000; do
            for k in 0 1 2 3 4 5; do
                solo=$("$bin" analyze worlds/maze.world "$net" --start "$k" --steps "$steps" --trials 1 --json |
                    python3 -c 'import json,sys; t=json.load(sys.stdin)["starts"][0]["summary"]; print(t["zone_visits"], t["mean_coverage"])')
                echo "$kind,$s,1,$k,$steps,$(echo "$solo" | cut -d' ' -f1),$(echo "$solo" | cut -d' ' -f2)"
                team=$("$bin" run worlds/maze.world "$net" --robots 3 --start "$k" --steps "$steps")
                z=$(echo "$team" | sed -n 's/^zone visits: \([0-9]*\).*/\1/p')
                c=$(echo "$team" | sed -n 's/^coverage: *\([0-9.]*\) %.*/\1/p')
                echo "$kind,$s,3,$k,$steps,$z,$(python3 -c "print($c / 100)")"
            done
        done
    done
done
