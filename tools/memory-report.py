#!/usr/bin/env python3
"""The memory experiment's tables (EXPERIMENTS.md, "Memory") from the run folders of
tools/memory-experiment.sh: for each run, its champion's worst-start coverage and what it
does there, the tuning sweep's settings first, then the held-out seeds, recurrent beside
feedforward.

    tools/memory-report.py [OUT_DIR]      default: runs/memory
"""

import json
import pathlib
import re
import sys

TARGET = 0.80  # coverage from every start that counts as exploring the maze
ROOM_STARTS = (2, 6, 7)  # the starts of worlds/maze-room.world in its open room
KINDS = ("elman", "ctrnn", "feedforward")  # the network kinds, in the tables' order


def champion(path: pathlib.Path) -> dict | None:
    """The analyze report of a run folder's champion, or None when the run is not there."""
    report = path / "analyze.json"
    return json.loads(report.read_text()) if report.is_file() else None


def words(summary: dict) -> str:
    """What the robot does from a start, in a few words."""
    if summary["episodes_in_place"]:
        return "spins in place"
    side = summary["wall_side"]
    if side != "none":
        return f"follows the {side} wall"
    if summary["active_share"] < 0.1:
        return "circles in the open"
    if summary["min_coverage"] >= TARGET:  # explores, on neither side long enough to be a follower
        share, lean = max((summary[f"{k}_contact_share"], k) for k in ("left", "right"))
        return f"explores, the {lean} wall sensed {100 * share:.0f} % of steps"
    return f"wanders, {summary['hits']} hits"


def worst(report: dict) -> tuple[float, int, str]:
    """The worst start's coverage, the start, and what the champion does there."""
    start = min(report["starts"], key=lambda s: s["summary"]["min_coverage"])
    return start["summary"]["min_coverage"], start["start"], words(start["summary"])


def cell(report: dict | None) -> str:
    if report is None:
        return "—"
    coverage, start, what = worst(report)
    good = sum(s["summary"]["min_coverage"] >= TARGET for s in report["starts"])
    return f"{100 * coverage:.1f} % (start {start}: {what}; {good}/{len(report['starts'])} starts >= {TARGET:.0%})"


SWEEP_RUN = re.compile(r"sweep-(\w+)-z(\d+)-s([\d.]+)-(mean|worst-start)-t(\d+)-(\d+)")


def sweep_table(out: pathlib.Path, runs: list[str]) -> None:
    """The tuning sweep: one row per setting (kind, zones, mutation noise, how champions are
    judged), one column per seed, each cell the champion's worst-start coverage (and, below
    the target, what it does there)."""
    found = [m.groups() for n in runs if (m := SWEEP_RUN.fullmatch(n))]
    if not found:
        return
    settings = sorted({(k, int(z), float(s), s, score, int(t)) for k, z, s, score, t, _ in found},
                      key=lambda t: (KINDS.index(t[0]), -t[1], -t[2], t[4], t[5]))
    seeds = sorted({int(seed) for *_, seed in found})
    print("### Sweep (tuning seeds): worst-start coverage of each champion (every start, 3000 steps)\n")
    print("| network | zones | σ | champions by | trials a start | " + " | ".join(f"seed {s}" for s in seeds)
          + " | every start >= 80 % |")
    print("|---|---|---|---|---|" + "---|" * (len(seeds) + 1))
    for kind, zones, _, sigma, score, trials in settings:
        row, reached, ran = [], 0, 0
        for seed in seeds:
            report = champion(out / f"sweep-{kind}-z{zones}-s{sigma}-{score}-t{trials}-{seed}")
            if report is None:
                row.append("—")
                continue
            coverage, start, what = worst(report)
            ran += 1
            reached += coverage >= TARGET
            row.append(f"{100 * coverage:.0f}" + ("" if coverage >= TARGET else f" (start {start}: {what})"))
        print(f"| {kind} | {zones} | {sigma} | {score} | {trials} | " + " | ".join(row) + f" | {reached} of {ran} |")
    print()


def main() -> int:
    out = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "runs/memory")
    runs = sorted(p.name for p in out.iterdir() if p.is_dir() and (p / "analyze.json").is_file())
    sweep_table(out, runs)
    kinds = [k for k in KINDS if any(re.fullmatch(f"{k}-\\d+", n) for n in runs)]
    seeds = sorted({int(n.split("-")[1]) for n in runs if re.fullmatch(r"(elman|ctrnn|feedforward)-\d+", n)})
    if not seeds:
        return 0
    print("### Held-out seeds: worst-start coverage of each champion (every start, 3000 steps)\n")
    print("| seed | " + " | ".join(kinds) + " |\n|---|" + "---|" * len(kinds))
    reached = {k: 0 for k in kinds}
    for seed in seeds:
        row = []
        for k in kinds:
            report = champion(out / f"{k}-{seed}")
            row.append(cell(report))
            if report is not None and worst(report)[0] >= TARGET:
                reached[k] += 1
        print(f"| {seed} | " + " | ".join(row) + " |")
    print()
    runs_of = {k: sum(champion(out / f"{k}-{seed}") is not None for seed in seeds) for k in kinds}
    print("; ".join(f"{k}: {reached[k]} of {runs_of[k]} champions cover >= {TARGET:.0%} from every start"
                    for k in kinds))
    for k in kinds:
        reports = [r for seed in seeds if (r := champion(out / f"{k}-{seed}")) is not None]

        def all_good(report: dict, room: bool) -> bool:
            return all(s["summary"]["min_coverage"] >= TARGET for s in report["starts"]
                       if (s["start"] in ROOM_STARTS) == room)
        print(f"{k}: from every corridor start {sum(all_good(r, False) for r in reports)} of {len(reports)}, "
              f"from every start in the room {sum(all_good(r, True) for r in reports)} of {len(reports)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
