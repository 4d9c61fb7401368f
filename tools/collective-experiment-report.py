#!/usr/bin/env python3
"""The tables of EXPERIMENTS.md's collective sections from tools/collective-experiment.sh's CSV
(stdin): per experiment and seed, each placement's measures and whether the seed's champion
passes (at least 3 of its 5 placements do, see the criteria in the script)."""

import csv
import sys
from collections import defaultdict


def passes(e: str, r: dict[str, str]) -> bool:
    if e == "aggregation":
        return float(r["radius_end_mm"]) <= 200
    return float(r["alignment"]) >= 0.7 and float(r["radius_mean_mm"]) <= 300 and float(r["centre_speed"]) >= 0.3


rows: dict[str, dict[str, list[dict[str, str]]]] = defaultdict(lambda: defaultdict(list))
for r in csv.DictReader(sys.stdin):
    rows[r["experiment"]][r["seed"]].append(r)
for e, seeds in rows.items():
    if e == "aggregation":
        print(f"\n#### {e}: group radius at the end of 1000 steps, mm, 5 random placements (start radius)\n")
        print("| seed | placements: end radius (start) | gathered (<= 200 mm) | robot contacts | champion passes |")
        print("|---|---|---|---|---|")
    else:
        print(f"\n#### {e}: over the last 1000 of 3000 steps, starts 0, 2, 4, 6, 8: alignment / mean radius mm / centre speed\n")
        print("| seed | placements | flocking | robot contacts | champion passes |")
        print("|---|---|---|---|---|")
    ok = 0
    for s in sorted(seeds, key=int):
        rs = seeds[s]
        n = sum(passes(e, r) for r in rs)
        ok += n >= 3
        if e == "aggregation":
            cells = ", ".join(f"{float(r['radius_end_mm']):.0f} ({float(r['radius_start_mm']):.0f})" for r in rs)
        else:
            cells = ", ".join(f"{float(r['alignment']):.2f} / {float(r['radius_mean_mm']):.0f} / {float(r['centre_speed']):.2f}"
                              for r in rs)
        contacts = sum(int(r["robot_contacts"]) for r in rs)
        print(f"| {s} | {cells} | {n} of {len(rs)} | {contacts} | {'yes' if n >= 3 else 'no'} |")
    print(f"\n{ok} of {len(seeds)} champions pass.")
