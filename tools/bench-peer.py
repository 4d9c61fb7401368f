#!/usr/bin/env python3
"""The peer benchmark: yaks-rs against Enki on the same layouts, one core, CPU time.

For each layout, `yaks-rs sim WORLD --seed 7 [--robots N]` (release, one thread) and
`tools/enki-bench/` (Enki's Khepera with its 8 IR sensors, 100 ms steps, the same
Braitenberg avoider, the same obstacles and first poses, from `examples/enki_layout.rs`) run in
turns, A B A B ..., each pinned to one core with `taskset`. A run's figure is robot-steps per
second of CPU time (user + system, the operating system's own accounting of the finished
process), less the CPU time of a one-step run of the same command (reading the world, placing
the robots), the median of three. Prints per layout each side's median, minimum and maximum, and
the ratio yaks-rs / Enki taken pair by pair (median, minimum, maximum), with the load average;
and each side's mean robot speed over its runs (mm/s), to show both avoiders on the move.
`YAKS_SIMD` in the environment reaches yaks-rs (the IR read's SIMD level; a yaks-rs that does
not know it ignores it).

Usage: tools/bench-peer.py [--rounds N] [--cpu K] [--robot khepera|epuck]
                           [--yaks-robot khepera1|khepera2] [--only NAME ...]
Needs Enki (`apt-get install -y libenki-dev`), g++ and taskset; builds both first.
"""

import argparse
import os
import re
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "target" / "enki-bench"
YAKS = ROOT / "target" / "release" / "yaks-rs"
ENKI = OUT / "enki-bench"

# name, world, robots, yaks-rs steps, Enki steps: each run about a second on a quiet core.
LAYOUTS = [
    ("avoid-walls", "worlds/avoid-walls.world", 1, 1_000_000, 200_000),
    ("maze", "worlds/maze.world", 1, 1_000_000, 50_000),
    ("hall-1000", "worlds/swarm.world", 1000, 1_000, 50),
]


def build():
    subprocess.run(["cargo", "build", "--release", "--quiet"], cwd=ROOT, check=True)
    subprocess.run(["cargo", "build", "--release", "--quiet", "--example", "enki_layout"], cwd=ROOT, check=True)
    OUT.mkdir(parents=True, exist_ok=True)
    src = ROOT / "tools" / "enki-bench" / "enki_bench.cpp"
    subprocess.run(["g++", "-O2", "-o", str(ENKI), str(src), "-lenki"], check=True)


def layout_file(name, world, robots):
    path = OUT / f"{name}.layout"
    text = subprocess.run(
        [str(ROOT / "target" / "release" / "examples" / "enki_layout"), world, str(robots), "7"],
        cwd=ROOT, check=True, capture_output=True, text=True,
    ).stdout
    path.write_text(text)
    return path


def run(cmd, cpu):
    """CPU seconds (user + system) of one run of `cmd` pinned to core `cpu`, and what it printed."""
    proc = subprocess.Popen(["taskset", "-c", str(cpu), *cmd], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    out, err = proc.stdout.read().decode(), proc.stderr.read().decode()
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    proc.stdout.close()
    proc.stderr.close()
    if proc.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed: {err}")
    return usage.ru_utime + usage.ru_stime, out


def travel_mm(out):
    """The distance a run printed: yaks-rs's `distance:` (all robots), Enki's `mean_travel_mm`."""
    m = re.search(r"^distance:\s+(\d+) mm", out, re.M) or re.search(r"mean_travel_mm (\S+)", out)
    return float(m.group(1))


def spread(xs, unit=1.0, fmt="{:.3g}"):
    return "{} [{}-{}]".format(*(fmt.format(v / unit) for v in (statistics.median(xs), min(xs), max(xs))))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5, help="A B turns per layout (default 5)")
    ap.add_argument("--cpu", type=int, default=1, help="the core to pin both to (default 1)")
    ap.add_argument("--robot", choices=["khepera", "epuck"], default="khepera",
                    help="Enki's robot (default khepera; the e-puck's IR sensors see farther)")
    ap.add_argument("--yaks-robot", choices=["khepera1", "khepera2"],
                    help="yaks-rs's robot (`sim --robot`; default sim's, the Khepera II)")
    ap.add_argument("--only", nargs="*", help="layouts to run (default all: %s)" % ", ".join(l[0] for l in LAYOUTS))
    args = ap.parse_args()
    build()
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print(f"YAKS_SIMD={os.environ.get('YAKS_SIMD', '(unset)')}; yaks-rs's robot: {args.yaks_robot or 'khepera2'}; "
          f"Enki's robot: {args.robot}; robot-steps per CPU second, median [min-max] of {args.rounds} turns")
    print(f"{'layout':<12} {'yaks-rs':>24} {'Enki':>22} {'yaks-rs/Enki':>18} {'speeds, mm/s':>14}")
    for name, world, robots, yaks_steps, enki_steps in LAYOUTS:
        if args.only and name not in args.only:
            continue
        layout = layout_file(name, world, robots)
        model = ["--robot", args.yaks_robot] if args.yaks_robot else []
        yaks = lambda steps: [str(YAKS), "-q", "sim", world, *model, "--seed", "7", "--robots", str(robots), "--steps", str(steps)]
        enki = lambda steps: [str(ENKI), str(layout), str(steps), args.robot]
        yaks0 = statistics.median(run(yaks(1), args.cpu)[0] for _ in range(3))
        enki0 = statistics.median(run(enki(1), args.cpu)[0] for _ in range(3))
        a, b, a_mm_s, b_mm_s = [], [], [], []
        for _ in range(args.rounds):
            cpu, out = run(yaks(yaks_steps), args.cpu)
            a.append(robots * (yaks_steps - 1) / (cpu - yaks0))
            a_mm_s.append(travel_mm(out) / robots / (0.1 * yaks_steps))
            cpu, out = run(enki(enki_steps), args.cpu)
            b.append(robots * (enki_steps - 1) / (cpu - enki0))
            b_mm_s.append(travel_mm(out) / (0.1 * enki_steps))
        ratios = [x / y for x, y in zip(a, b)]
        print(f"{name:<12} {spread(a, 1e6) + ' M':>24} {spread(b, 1e3) + ' k':>22} "
              f"{spread(ratios, fmt='{:.1f}') + 'x':>18} {statistics.median(a_mm_s):>7.0f} {statistics.median(b_mm_s):>6.0f}")
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
