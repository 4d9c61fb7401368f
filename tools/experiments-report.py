#!/usr/bin/env python3
"""Tables for EXPERIMENTS.md from the folders tools/experiments.sh writes (stdlib only).

usage: experiments-report.py OUT_DIR SEED...

Reads OUT_DIR/<experiment>-<seed>/log.csv and the `yaks-rs analyze --json` reports beside it.
"""
import csv
import json
import statistics
import sys
from pathlib import Path

out = Path(sys.argv[1])
seeds = sys.argv[2:]
GENERATIONS = [1, 10, 25, 50, 100, 150]
# A wall follower: in contact on one side in at least this share of steps...
FOLLOW = 0.5
# ...and on the other in at most this share (the thresholds `analyze` labels sides with).
OTHER = 0.2
COVERAGE = 0.8


def log(exp, seed):
    with open(out / f"{exp}-{seed}" / "log.csv") as f:
        return {int(r["generation"]): r for r in csv.DictReader(f)}


def report(exp, seed, world):
    path = out / f"{exp}-{seed}" / f"analyze-{world}.json"
    return json.loads(path.read_text()) if path.exists() else None


def side(t):
    r, l = t["right_contact_share"], t["left_contact_share"]
    if r >= FOLLOW and l <= OTHER:
        return "right"
    if l >= FOLLOW and r <= OTHER:
        return "left"
    return "none"


def fitness_table(exp):
    done = [s for s in seeds if (out / f"{exp}-{s}" / "log.csv").exists()]
    if not done:
        return
    logs = {s: log(exp, s) for s in done}
    print(f"### {exp}: fitness per generation, min / median / max over seeds {', '.join(done)}\n")
    print("| generation | best (one evaluation) | mean | champion (post-evaluated) |")
    print("|---|---|---|---|")
    for g in GENERATIONS:
        rows = [logs[s][g] for s in done if g in logs[s]]
        if not rows:
            continue

        def col(k):
            v = sorted(float(r[k]) for r in rows if r.get(k))
            return f"{v[0]:.3f} / {statistics.median(v):.3f} / {v[-1]:.3f}" if v else "-"

        print(f"| {g} | {col('best')} | {col('mean')} | {col('champion')} |")
    print()


def avoid_walls():
    exp = "avoid-walls"
    rows = [(s, report(exp, s, exp)) for s in seeds]
    rows = [(s, r) for s, r in rows if r]
    if not rows:
        return None
    print(f"### {exp}: each champion (best.net) from every start, 3 episodes of 200 steps each\n")
    print("| seed | episodes without a hit | steps lived (mean) | strongest sensor > 50 raw | "
          "wheel speed | both wheels at full speed | forward speed | right / left contact | "
          "distance per episode (m) |")
    print("|---|---|---|---|---|---|---|---|---|")
    pairs = clean = 0
    active, wheel = [], []
    for s, r in rows:
        t = r["totals"]
        # A (seed, start) pair is clean when none of its episodes hit anything.
        starts = r["starts"]
        pairs += len(starts)
        clean += sum(1 for st in starts if st["summary"]["hits"] == 0)
        active.append(t["active_share"])
        wheel.append(t["mean_wheel_speed"])
        print(f"| {s} | {t['episodes_without_hit']}/{t['episodes']} | {t['mean_steps_lived']:.0f} | "
              f"{100 * t['active_share']:.0f} % | {t['mean_wheel_speed']:.2f} | "
              f"{100 * t['full_speed_share']:.0f} % of steps | {t['forward_speed']:.2f} | "
              f"{100 * t['right_contact_share']:.0f} % / {100 * t['left_contact_share']:.0f} % | "
              f"{t['distance_mm'] / 1000 / t['episodes']:.2f} |")
    print(f"\n{exp}: {clean} of {pairs} (seed, start) pairs without a hit in any of their episodes; "
          f"sensors active {100 * min(active):.0f}-{100 * max(active):.0f} % of steps; "
          f"wheel speed {min(wheel):.2f}-{max(wheel):.2f} of full\n")
    population(exp)
    return statistics.fmean(wheel)


def population(exp):
    """The last population of each run (`analyze --population`): the paper's "no robot from
    the last generation was moving at full speed" is about all of them, not the champion."""
    robots = []
    for s in seeds:
        path = out / f"{exp}-{s}" / "population.csv"
        if path.exists():
            with open(path) as f:
                robots += list(csv.DictReader(f))
    if not robots:
        return
    wheel = [float(r["mean_wheel_speed"]) for r in robots]
    full = [float(r["full_speed_share"]) for r in robots]
    always = sum(1 for x in full if x >= 1.0)
    print(f"{exp}, the last population of every run ({len(robots)} robots, each from every start, "
          f"3 episodes of 200 steps): {always} of {len(robots)} have both wheels at full speed forward "
          f"in every step; median wheel speed {statistics.median(wheel):.2f} of full; both wheels at full "
          f"speed in a median {100 * statistics.median(full):.0f} % of steps; "
          f"{sum(1 for x in wheel if x <= 0.95)} robots at most 0.95\n")


def maze(avoid_wheel):
    exp = "maze"
    worlds = ["maze", "maze-mirror", "perfect-1", "perfect-2", "perfect-3"]
    rows = [(s, {w: report(exp, s, w) for w in worlds}) for s in seeds]
    rows = [(s, r) for s, r in rows if r["maze"]]
    if not rows:
        return
    print(f"### {exp}: each champion (best.net) from every start, one episode of 3000 steps each\n")
    print("In `maze.world`; a champion *explores* when it follows a wall (in contact on one side "
          f"in ≥ {100 * FOLLOW:.0f} % of steps, on the other in ≤ {100 * OTHER:.0f} %), covers "
          f"≥ {100 * COVERAGE:.0f} % of the free space from each of the six starts, and hits "
          "at most once in all.\n")
    print("| seed | side | right / left contact | coverage min / mean | hits | zones | wheel speed | "
          "forward speed | explores | explores in: mirror, perfect 1, 2, 3 |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    explorers = followers = right = 0
    general = {w: 0 for w in worlds[1:]}
    wheel, zones = [], []

    def explores(t):
        return side(t) != "none" and t["min_coverage"] >= COVERAGE and t["hits"] <= 1

    for s, r in rows:
        t = r["maze"]["totals"]
        sd = side(t)
        ok = explores(t)
        followers += sd != "none"
        right += sd == "right"
        explorers += ok
        wheel.append(t["mean_wheel_speed"])
        zones.append(t["zone_visits"] / t["episodes"])
        gen = []
        for w in worlds[1:]:
            g = r.get(w)
            good = bool(g) and explores(g["totals"])
            general[w] += good
            gen.append(("yes" if good else "no") + (f" ({side(g['totals'])})" if g else ""))
        print(f"| {s} | {sd} | {100 * t['right_contact_share']:.0f} % / {100 * t['left_contact_share']:.0f} % | "
              f"{100 * t['min_coverage']:.0f} / {100 * t['mean_coverage']:.0f} % | {t['hits']} | "
              f"{t['zone_visits'] / t['episodes']:.1f} | {t['mean_wheel_speed']:.2f} | {t['forward_speed']:.2f} | "
              f"{'yes' if ok else 'no'} | {', '.join(gen)} |")
    n = len(rows)
    print(f"\nmaze: {followers} of {n} champions follow a wall ({right} the right one); {explorers} of {n} "
          f"explore maze.world; in unseen mazes: mirror {general['maze-mirror']}, perfect mazes "
          f"{general['perfect-1']}, {general['perfect-2']}, {general['perfect-3']} of {n}; "
          f"zone visits per 3000 steps {min(zones):.1f}-{max(zones):.1f} (mean {statistics.fmean(zones):.1f}); "
          f"wheel speed {statistics.fmean(wheel):.2f} of full"
          + (f" (avoid-walls champions: {avoid_wheel:.2f})" if avoid_wheel else "") + "\n")


for exp in ["avoid-walls", "maze"]:
    fitness_table(exp)
w = avoid_walls()
maze(w)
