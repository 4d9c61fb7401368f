#!/usr/bin/env bash
# Across the reality gap (EXPERIMENTS.md): how champions evolved in simulation do on a robot
# that is not the simulator's ideal Khepera, without and with that robot's calibration.
#
#   tools/reality-gap.sh [OUT_DIR]          default: runs/reality-gap
#
# "The robot" is ROBOT (default tests/data/odd-khepera.robot: floor 65-95 raw, gains
# 0.85-1.15, wheels 0.97/1.02, a 40 ms motor lag), played by `fake-khepera --robot-file`.
# 1. `calibrate` measures it on the fake (lockstep), giving OUT/calibrated.robot.
# 2. Avoid walls, seeds 301-303, at the defaults: evolved for the ideal robot, for the
#    calibrated one, and for the calibrated one with `--variation typical`; each champion
#    measured on the robot from every start (200 steps). `run --robot-file ROBOT` is what
#    `drive` against `fake-khepera --robot-file ROBOT --lockstep` sees, step for step (tested
#    in tests/robot_file.rs); one drive per condition is rerun here over the pty to show it.
#    Each champion is measured again on DRIFTED (default tests/data/odd-khepera-drifted.robot:
#    the same robot some weeks later, no longer what was calibrated).
# 3. Maze, seeds 301-303: the same three conditions, 3000 steps from every start.
# 4. Vibrating champions: avoid walls, seeds 311-320, with instantaneous motors and with a
#    40 ms lag (worlds/khepera2.robot plus `motor-time-constant-s 0.04`).
# About 25 minutes on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-runs/reality-gap}"
robot="${ROBOT:-tests/data/odd-khepera.robot}"
drifted="${DRIFTED:-tests/data/odd-khepera-drifted.robot}"
cargo build --release --quiet
bin=target/release/yaks-rs
mkdir -p "$out"

# 1. Calibrate the robot: a fake playing it in the calibration world, in lockstep.
"$bin" fake-khepera worlds/calibration.world --start 0 --lockstep --robot-file "$robot" > "$out/fake.txt" &
fake=$!
trap 'kill $fake 2>/dev/null || true' EXIT
for _ in $(seq 50); do [ -s "$out/fake.txt" ] && break; sleep 0.1; done
port=$(head -1 "$out/fake.txt")
"$bin" calibrate --port "$port" --period-ms 0 -o "$out/calibrated.robot" --force --svg "$out/calibration.svg" \
  > "$out/calibrate.txt"
kill $fake 2>/dev/null || true
wait $fake 2>/dev/null || true

lag="$out/lag.robot"
{ grep -v '^motor-time-constant-s' worlds/khepera2.robot; echo "motor-time-constant-s 0.04"; } > "$lag"

evolve() { # experiment seed name extra-flags...
  local exp=$1 seed=$2 name=$3
  shift 3
  local dir="$out/$exp-$name-$seed"
  rm -rf "$dir"
  "$bin" -q evolve "worlds/$exp.world" --seed "$seed" --out "$dir" "$@" > "$dir.out"
}

for exp in avoid-walls maze; do
  steps=200
  [ "$exp" = maze ] && steps=3000
  for seed in 301 302 303; do
    evolve "$exp" "$seed" ideal
    evolve "$exp" "$seed" calibrated --robot-file "$out/calibrated.robot"
    evolve "$exp" "$seed" varied --robot-file "$out/calibrated.robot" --variation typical
    for name in ideal calibrated varied; do
      dir="$out/$exp-$name-$seed"
      "$bin" analyze "worlds/$exp.world" "$dir/best.net" --steps "$steps" --json --robot-file "$robot" \
        > "$dir/on-robot.json"
      "$bin" analyze "worlds/$exp.world" "$dir/best.net" --steps "$steps" --json --robot-file "$drifted" \
        > "$dir/on-drifted.json"
      "$bin" analyze "worlds/$exp.world" "$dir/best.net" --steps "$steps" --json \
        $([ "$name" = ideal ] || echo "--robot-file $out/calibrated.robot") > "$dir/in-sim.json"
    done
  done
done

# One drive over the pty per avoid-walls condition: the log equals `run --robot-file ROBOT`.
for name in ideal calibrated varied; do
  dir="$out/avoid-walls-$name-301"
  "$bin" run worlds/avoid-walls.world "$dir/best.net" --start 0 --seed 1 --steps 200 --robot-file "$robot" \
    --trajectory "$dir/run-on-robot.csv" > /dev/null
  "$bin" fake-khepera worlds/avoid-walls.world --start 0 --seed 1 --lockstep --robot-file "$robot" \
    > "$out/fake.txt" &
  fake=$!
  for _ in $(seq 50); do [ -s "$out/fake.txt" ] && break; sleep 0.1; done
  flags=()
  [ "$name" = ideal ] || flags=(--robot-file "$out/calibrated.robot")
  rows=$(($(wc -l < "$dir/run-on-robot.csv") - 2))
  "$bin" drive --port "$(head -1 "$out/fake.txt")" "$dir/best.net" --steps "$rows" --period-ms 0 \
    --log "$dir/drive.csv" "${flags[@]}" > "$dir/drive.txt"
  kill $fake 2>/dev/null || true
  wait $fake 2>/dev/null || true
done

for seed in $(seq 311 320); do
  evolve avoid-walls "$seed" instant
  evolve avoid-walls "$seed" lagged --robot-file "$lag"
  for name in instant lagged; do
    dir="$out/avoid-walls-$name-$seed"
    for start in 0 1 2 3 4 5; do
      flags=()
      [ "$name" = lagged ] && flags=(--robot-file "$lag")
      "$bin" run worlds/avoid-walls.world "$dir/best.net" --start "$start" --seed 1 --steps 200 \
        --trajectory "$dir/start-$start.csv" "${flags[@]}" > /dev/null
    done
  done
done
python3 tools/reality-gap-report.py "$out"
