#!/usr/bin/env bash
# Regenerate the figures of docs/evolution.md, the paper's Figures 4.2 and 4.3: the champion of a run at
# the defaults in each of the paper's worlds, and its path.
#   tools/figures.sh        (about 3 minutes; writes worlds/figures/*.svg)
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
bin=target/release/yaks-rs
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p worlds/figures
# Figure 4.2: avoid walls, 400 steps (the evaluation's 200, twice) from start 1.
"$bin" evolve worlds/avoid-walls.world --seed "${AVOID_SEED:-108}" --out "$tmp/aw" > /dev/null
"$bin" run worlds/avoid-walls.world "$tmp/aw/best.net" --start 1 --steps 400 --svg worlds/figures/avoid-walls.svg
# Figure 4.3: the maze, 1500 steps from start 1 (zones move when the robot touches them).
"$bin" evolve worlds/maze.world --seed "${MAZE_SEED:-103}" --out "$tmp/maze" > /dev/null
"$bin" run worlds/maze.world "$tmp/maze/best.net" --start 1 --steps 1500 --svg worlds/figures/maze.svg
