#!/usr/bin/env python3
"""The tables of EXPERIMENTS.md's "Across the reality gap", from tools/reality-gap.sh's folder.

    tools/reality-gap-report.py OUT_DIR [ROBOT_FILE]

Behaviour, not fitness: an avoid-walls episode *passes* when it has no hit and its forward
speed is at least half of full; a maze champion *explores* when it follows a wall (in contact
on one side in >= 50 % of steps, on the other in <= 20 %), covers >= 80 % of the free space from
each start, and hits at most once in all (the criterion of the maze section). A champion
*vibrates* when, from some start, the sign of its forward command (left + right) reverses in
at least 30 % of the steps.
"""

import csv
import json
import math
import sys
from pathlib import Path

CONDITIONS = [
    ("ideal", "evolved for the ideal Khepera II (no robot file)"),
    ("calibrated", "evolved with `--robot-file calibrated.robot`"),
    ("varied", "evolved with `--robot-file calibrated.robot --variation typical`"),
]
SEEDS = [301, 302, 303]
VIBRATION_SEEDS = range(311, 321)


def robot_file(path):
    """The numbers of a robot file, by key."""
    values = {}
    for line in Path(path).read_text().splitlines():
        words = line.split("#")[0].split()
        if len(words) >= 2:
            values[words[0]] = words[1:]
    return values


def calibration(out, robot):
    true, got = robot_file(robot), robot_file(out / "calibrated.robot")
    rows = ["| quantity | robot | calibrated | error |", "|---|---|---|---|"]
    worst = {"gain": 0.0, "offset": 0.0, "wheel": 0.0}
    for s in range(8):
        g0, g1 = float(true["sensor-gain"][s]), float(got["sensor-gain"][s])
        o0, o1 = float(true["sensor-offset-raw"][s]), float(got["sensor-offset-raw"][s])
        worst["gain"] = max(worst["gain"], abs(g1 / g0 - 1))
        worst["offset"] = max(worst["offset"], abs(o1 - o0))
        rows.append(f"| sensor {s}: gain, offset | {g0:.3f}, {o0:.1f} | {g1:.3f}, {o1:.1f} | {100 * (g1 / g0 - 1):+.1f} %, {o1 - o0:+.1f} raw |")
    for i, side in enumerate(["left", "right"]):
        w0, w1 = float(true["wheel-gain"][i]), float(got["wheel-gain"][i])
        worst["wheel"] = max(worst["wheel"], abs(w1 / w0 - 1))
        rows.append(f"| {side} wheel gain | {w0:.3f} | {w1:.4f} | {100 * (w1 / w0 - 1):+.2f} % |")
    t0, t1 = float(true["motor-time-constant-s"][0]), float(got["motor-time-constant-s"][0])
    rows.append(f"| motor time constant, ms | {1000 * t0:.0f} | {1000 * t1:.1f} | {1000 * (t1 - t0):+.1f} ms |")
    summary = (
        f"Largest errors: gain {100 * worst['gain']:.1f} %, offset {worst['offset']:.1f} raw, "
        f"wheel gain {100 * worst['wheel']:.2f} %."
    )
    return "\n".join(rows) + "\n\n" + summary


def episodes(path):
    return json.loads(Path(path).read_text())["episodes"]


def avoid_walls(out):
    rows = [
        "| champions | measured on | episodes without a hit | forward speed >= half of full | both (pass) | forward speed, mean | hits, all episodes |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, label in CONDITIONS:
        for where, file in [
            ("its simulator", "in-sim.json"),
            ("the robot", "on-robot.json"),
            ("the robot, drifted", "on-drifted.json"),
        ]:
            eps = [e for seed in SEEDS for e in episodes(out / f"avoid-walls-{name}-{seed}" / file)]
            clean = sum(e["hits"] == 0 for e in eps)
            moving = sum(e["forward_speed"] >= 0.5 for e in eps)
            passing = sum(e["hits"] == 0 and e["forward_speed"] >= 0.5 for e in eps)
            mean = sum(e["forward_speed"] for e in eps) / len(eps)
            hits = sum(e["hits"] for e in eps)
            rows.append(f"| {label} | {where} | {clean}/{len(eps)} | {moving}/{len(eps)} | **{passing}/{len(eps)}** | {mean:.2f} | {hits} |")
    return "\n".join(rows)


def explores(eps):
    follows = lambda e: (e["right_contact_share"] >= 0.5 and e["left_contact_share"] <= 0.2) or (
        e["left_contact_share"] >= 0.5 and e["right_contact_share"] <= 0.2
    )
    return all(follows(e) for e in eps) and min(e["coverage"] for e in eps) >= 0.8 and sum(e["hits"] for e in eps) <= 1


def maze(out):
    rows = [
        "| champions | seed | in its simulator: coverage min / mean | explores | on the robot: coverage min / mean | hits | explores | drifted: coverage min / mean | explores |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    counts = {}
    for name, label in CONDITIONS:
        for seed in SEEDS:
            d = out / f"maze-{name}-{seed}"
            robot, sim = episodes(d / "on-robot.json"), episodes(d / "in-sim.json")
            drifted = episodes(d / "on-drifted.json")
            cov = lambda eps: f"{100 * min(e['coverage'] for e in eps):.0f} / {100 * sum(e['coverage'] for e in eps) / len(eps):.0f} %"
            er, es, ed = explores(robot), explores(sim), explores(drifted)
            yes = lambda b: "yes" if b else "no"
            c = counts.setdefault(name, [0, 0, 0])
            c[0], c[1], c[2] = c[0] + es, c[1] + er, c[2] + ed
            rows.append(
                f"| {label} | {seed} | {cov(sim)} | {yes(es)} | {cov(robot)} | {sum(e['hits'] for e in robot)} | {yes(er)} | {cov(drifted)} | {yes(ed)} |"
            )
    summary = "; ".join(
        f"{name}: {c[0]} of {len(SEEDS)} explore in their simulator, {c[1]} on the robot, {c[2]} on the drifted robot"
        for name, c in counts.items()
    )
    return "\n".join(rows) + "\n\n" + summary


def trajectory(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    x0, y0 = float(rows[0]["x_mm"]), float(rows[0]["y_mm"])
    farthest = max(math.hypot(float(r["x_mm"]) - x0, float(r["y_mm"]) - y0) for r in rows)
    signs = [(int(r["left"]) + int(r["right"])) for r in rows[1:]]
    signs = [(s > 0) - (s < 0) for s in signs]
    reversals = sum(a * b < 0 for a, b in zip(signs, signs[1:]))
    return reversals / max(len(signs) - 1, 1), farthest, any(r["hit"] == "1" for r in rows)


def vibration(out):
    rows = [
        "| motors | champions that vibrate (reversals in >= 30 % of steps from some start) | episodes that vibrate | episodes that stay within a body diameter of their start | episodes with a hit |",
        "|---|---|---|---|---|",
    ]
    for name, label in [("instant", "instantaneous (today's default)"), ("lagged", "first-order lag, 40 ms")]:
        champions = eps_vib = eps_still = eps_hit = total = 0
        for seed in VIBRATION_SEEDS:
            d = out / f"avoid-walls-{name}-{seed}"
            runs = [trajectory(d / f"start-{s}.csv") for s in range(6)]
            champions += any(r[0] >= 0.3 for r in runs)
            eps_vib += sum(r[0] >= 0.3 for r in runs)
            eps_still += sum(r[1] < 70.0 for r in runs)
            eps_hit += sum(r[2] for r in runs)
            total += len(runs)
        rows.append(f"| {label} | {champions} of {len(VIBRATION_SEEDS)} | {eps_vib}/{total} | {eps_still}/{total} | {eps_hit}/{total} |")
    return "\n".join(rows)


def drives(out):
    lines = []
    for name, _ in CONDITIONS:
        d = out / f"avoid-walls-{name}-301"
        if not (d / "drive.csv").exists():
            continue
        cols = lambda p, skip: [
            ",".join(r[k] for k in ["ir0", "ir1", "ir2", "ir3", "ir4", "ir5", "ir6", "ir7", "left", "right"])
            for r in csv.DictReader(open(p))
            if not (skip and r["step"] == "0")
        ]
        same = cols(d / "run-on-robot.csv", True) == cols(d / "drive.csv", False)
        lines.append(f"- {name}, seed 301, start 0: `drive` over the pty {'logs exactly' if same else 'DIFFERS FROM'} what `run --robot-file` logs ({len(cols(d / 'drive.csv', False))} steps)")
    return "\n".join(lines)


def main():
    out = Path(sys.argv[1])
    robot = sys.argv[2] if len(sys.argv) > 2 else "tests/data/odd-khepera.robot"
    parts = []
    if (out / "calibrated.robot").exists():
        parts += ["### Calibration on the fake robot (`yaks-rs calibrate`, lockstep)", calibration(out, robot)]
    if (out / "avoid-walls-varied-303" / "on-robot.json").exists():
        parts += ["### Avoid walls on the robot, seeds 301-303, every start, 200 steps", avoid_walls(out), drives(out)]
    if (out / "maze-varied-303" / "on-robot.json").exists():
        parts += ["### Maze on the robot, seeds 301-303, every start, 3000 steps", maze(out)]
    if (out / "avoid-walls-lagged-320" / "start-5.csv").exists():
        parts += ["### Vibrating champions, avoid walls, seeds 311-320, every start, 200 steps", vibration(out)]
    print("\n\n".join(parts))


if __name__ == "__main__":
    main()
