#!/usr/bin/env bash
# Regenerate the README's figures: an evolved robot's path in each of the paper's worlds.
#   tools/figures.sh        (about 5 s; writes worlds/figures/*.svg)
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
bin=target/release/yaks-rs
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p worlds/figures
# §4.1 at the paper's settings.
"$bin" evolve worlds/avoid-walls.world --seed 2 --out "$tmp/aw" > /dev/null
"$bin" run worlds/avoid-walls.world "$tmp/aw/last.net" --start 1 --steps 400 --svg worlds/figures/avoid-walls.svg
# §4.2: the paper's settings evolve a robot that turns in place (EXPERIMENTS.md); with 3
# trials per evaluation this seed evolves one that travels and finds zones.
"$bin" evolve worlds/maze.world --trials 3 --seed 2 --out "$tmp/maze" > /dev/null
"$bin" run worlds/maze.world "$tmp/maze/last.net" --start 1 --steps 400 --svg worlds/figures/maze.svg
