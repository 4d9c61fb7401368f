#!/bin/sh
# Instructions per robot-step of the simulator, counted by callgrind: a figure that, unlike
# wall-clock time, does not move with the machine's load. For each world it runs
# `yaks-rs sim WORLD --steps N` (Braitenberg avoider, Khepera II, motor noise 0.05, seed 7)
# for two step counts under valgrind and prints the difference of the instruction totals per
# extra step, so start-up (reading the world, building the scene) cancels out.
# ROBOTS=N runs a team instead (`sim --robots N`) and prints instructions per robot-step
# (for a large team, lower SHORT and LONG, the two step counts: e.g. 20 and 70 for 1000).
# --levels L1,L2,... prints a column per SIMD level of the IR read, each run with YAKS_SIMD=L
# (scalar, sse2, avx2, avx512; a level the CPU lacks, or a yaks-rs that refuses it, prints -);
# a yaks-rs that does not know the variable ignores it, and every column is then the same.
# Without --levels, one column: YAKS_SIMD as this script is given it (unset: the best level).
#
# Usage: [ROBOTS=N] tools/bench-callgrind.sh [--levels L1,L2,...] [WORLD ...]
#   default: worlds/*.world and the 19 KSim worlds in $YAKS_KSIM_WORLDS
#   (default ../shared/worlds-upstream/ksim2/WORLD). Builds `cargo build --release` first;
#   BIN=path skips the build and uses that binary (to compare two builds).
# Needs valgrind (`apt-get install -y valgrind`).
set -eu
cd "$(dirname "$0")/.."
if [ -z "${BIN:-}" ]; then
    cargo build --release --quiet
    BIN=target/release/yaks-rs
fi
SHORT=${SHORT:-1000}
LONG=${LONG:-6000}
ROBOTS=${ROBOTS:-1}
TEAM=""
if [ "$ROBOTS" -gt 1 ]; then TEAM="--robots $ROBOTS"; fi
LEVELS=""
if [ "${1:-}" = "--levels" ]; then
    LEVELS=$(echo "${2:?--levels needs a list, e.g. scalar,sse2,avx2}" | tr , ' ')
    shift 2
fi
KSIM=${YAKS_KSIM_WORLDS:-../shared/worlds-upstream/ksim2/WORLD}
if [ $# -eq 0 ]; then
    set -- worlds/*.world
    for f in "$KSIM"/*.world; do
        case "$f" in */test3.world) ;; *) set -- "$@" "$f" ;; esac   # test3: no room for a robot
    done
fi
# Instructions of `sim WORLD --steps N`, empty when the run fails.
count() {
    valgrind --tool=callgrind --callgrind-out-file=/dev/null "$BIN" -q sim "$1" --steps "$2" --seed 7 $TEAM 2>&1 >/dev/null |
        sed -n 's/.*Collected : \([0-9]*\).*/\1/p'
}
# Instructions per robot-step in world $1.
per_step() {
    a=$(count "$1" "$SHORT")
    b=$(count "$1" "$LONG")
    if [ -n "$a" ] && [ -n "$b" ]; then echo $(( (b - a) / (LONG - SHORT) / ROBOTS )); else echo -; fi
}
if [ -z "$LEVELS" ]; then
    printf '%-28s %14s\n' world instr/robot-step
    for w in "$@"; do
        printf '%-28s %14s\n' "$(basename "$w")" "$(per_step "$w")"
    done
    exit 0
fi
printf '%-28s' 'world (instr/robot-step)'
for l in $LEVELS; do printf ' %10s' "$l"; done
echo
for w in "$@"; do
    printf '%-28s' "$(basename "$w")"
    for l in $LEVELS; do printf ' %10s' "$(export YAKS_SIMD="$l"; per_step "$w")"; done
    echo
done
