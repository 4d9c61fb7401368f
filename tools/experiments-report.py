#!/usr/bin/env python3
"""Tables for EXPERIMENTS.md from the folders tools/experiments.sh writes (stdlib only).

usage: experiments-report.py OUT_DIR SEED...
"""
import csv
import statistics
import sys
from pathlib import Path

out = Path(sys.argv[1])
seeds = sys.argv[2:]
GENERATIONS = [1, 10, 25, 50, 100, 150]


def log(exp, seed):
    with open(out / f"{exp}-{seed}" / "log.csv") as f:
        return {int(r["generation"]): r for r in csv.DictReader(f)}


def trial(exp, seed, start):
    txt = (out / "trials" / f"{exp}-{seed}-{start}.txt").read_text()
    fields = dict(line.split(":", 1) for line in txt.splitlines() if ":" in line)
    steps = int(fields["steps"].split()[0])
    hit = "hit" in fields["steps"]
    with open(out / "trials" / f"{exp}-{seed}-{start}.csv") as f:
        rows = list(csv.DictReader(f))[1:]
    # Mean activity of the right-side (4, 5) and left-side (0, 1) sensors, raw units.
    right = statistics.fmean(int(r["ir4"]) + int(r["ir5"]) for r in rows) / 2 if rows else 0
    left = statistics.fmean(int(r["ir0"]) + int(r["ir1"]) for r in rows) / 2 if rows else 0
    speed = statistics.fmean((abs(int(r["left"])) + abs(int(r["right"]))) / 2 for r in rows) if rows else 0
    return {
        "fitness": float(fields["fitness"]),
        "steps": steps,
        "hit": hit,
        "zones": int(fields["zone visits"]),
        "right": right,
        "left": left,
        "speed": speed,
        "distance": float(fields["distance"].split()[0]),
    }


def mmm(values):
    return f"{min(values):.3f} / {statistics.median(values):.3f} / {max(values):.3f}"


for exp in ["avoid-walls", "maze"]:
    logs = {s: log(exp, s) for s in seeds}
    print(f"\n### {exp}: fitness per generation, min / median / max over seeds {', '.join(seeds)}\n")
    print("| generation | best | mean |")
    print("|---|---|---|")
    for g in GENERATIONS:
        if all(g in logs[s] for s in seeds):
            best = [float(logs[s][g]["best"]) for s in seeds]
            mean = [float(logs[s][g]["mean"]) for s in seeds]
            print(f"| {g} | {mmm(best)} | {mmm(mean)} |")
    print(f"\n### {exp}: the last generation's best network, one evaluation from each start (seed 1)\n")
    print("| run seed | starts without a hit (200 steps) | fitness per start 0..5 | mean speed (units) | right / left sensor activity | zone visits per start |")
    print("|---|---|---|---|---|---|")
    total = 0
    for s in seeds:
        t = [trial(exp, s, k) for k in range(6)]
        clean = sum(1 for x in t if not x["hit"] and x["steps"] == 200)
        total += clean
        fit = " ".join(f"{x['fitness']:.2f}" for x in t)
        speed = statistics.fmean(x["speed"] for x in t)
        right = statistics.fmean(x["right"] for x in t)
        left = statistics.fmean(x["left"] for x in t)
        zones = " ".join(str(x["zones"]) for x in t)
        print(f"| {s} | {clean}/6 | {fit} | {speed:.1f} | {right:.0f} / {left:.0f} | {zones} |")
    print(f"\n{exp}: {total} of {6 * len(seeds)} (seed, start) pairs ran 200 steps without a hit")
