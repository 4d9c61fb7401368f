#!/usr/bin/env python3
"""Tables of tools/team-experiment.sh's CSV (stdin) for EXPERIMENTS.md."""
import csv
import sys
from collections import defaultdict

rows = list(csv.DictReader(sys.stdin))
cells = defaultdict(list)
per_seed = defaultdict(list)
for r in rows:
    key = (r["evolved"], int(r["robots"]), int(r["steps"]))
    cells[key].append((float(r["zone_visits"]), float(r["coverage"])))
    per_seed[key + (int(r["seed"]),)].append((float(r["zone_visits"]), float(r["coverage"])))

seeds = sorted({int(r["seed"]) for r in rows})
print("| champion evolved | robots in the maze | steps | team zone visits per episode, mean (min-max over seeds) | per robot | coverage, mean (min-max over seeds) |")
print("|---|---|---|---|---|---|")
for evolved in ["solo", "team"]:
    for steps in [300, 1000]:
        for robots in [1, 3]:
            v = cells[(evolved, robots, steps)]
            if not v:
                continue
            z = sum(a for a, _ in v) / len(v)
            c = sum(b for _, b in v) / len(v)
            zs = [sum(a for a, _ in per_seed[(evolved, robots, steps, s)]) / 6 for s in seeds]
            cs = [sum(b for _, b in per_seed[(evolved, robots, steps, s)]) / 6 for s in seeds]
            name = "alone (1 robot)" if evolved == "solo" else "as a team of 3"
            print(f"| {name} | {robots} | {steps} | {z:.2f} ({min(zs):.2f}-{max(zs):.2f}) | {z / robots:.2f} | "
                  f"{100 * c:.0f} % ({100 * min(cs):.0f}-{100 * max(cs):.0f} %) |")
