#!/usr/bin/env python3
"""Notebook-style (run cell by cell in Jupyter/VS Code, or as a script): a run folder of
`yaks-rs evolve` (or `python -m yaks.ray_evolve`): its fitness per generation from `log.csv`,
and the trajectory of its `best.net` from every start of the world, simulated by `yaks.Simulator`,
over the world's walls (drawn by plot_path.py's `draw_world`).

    pip install matplotlib
    python python/examples/plot_run.py RUN_FOLDER [--out run.png] [--steps 200]
"""

# %% Inputs
import argparse
import csv
import pathlib

import matplotlib

matplotlib.use("Agg")  # a file, no window; remove in a notebook
import matplotlib.pyplot as plt  # noqa: E402

import yaks  # noqa: E402
from plot_path import draw_world, path  # noqa: E402  (beside this file)

p = argparse.ArgumentParser(description="fitness and best trajectory of a run folder")
p.add_argument("run", type=pathlib.Path)
p.add_argument("--out", default="run.png")
p.add_argument("--steps", type=int, default=None, help="steps to simulate (default: the run's)")
args = p.parse_args()

config = dict(line.split(" = ", 1) for line in (args.run / "config").read_text().splitlines()
              if " = " in line and not line.startswith("#"))
world = yaks.World.load(args.run / config["world-copy"])
net = yaks.Network.load(args.run / "best.net")
steps = args.steps or int(config["steps"])

# %% Fitness per generation (log.csv)
with open(args.run / "log.csv", newline="") as f:
    log = list(csv.DictReader(f))
generation = [int(r["generation"]) for r in log]
fig, (ax_fit, ax_path) = plt.subplots(1, 2, figsize=(12, 5))
for column in ["best", "mean", "min"]:
    ax_fit.plot(generation, [float(r[column]) for r in log], label=column)
if any(r["champion"] for r in log):
    ax_fit.plot(generation, [float(r["champion"]) if r["champion"] else float("nan") for r in log],
                label="champion (post-evaluated)", linestyle="--")
ax_fit.set(xlabel="generation", ylabel="fitness", title=f"{config['experiment']}, seed {config['seed']}")
ax_fit.legend()

# %% The best network's trajectory from every start (a random place if the world has none), over the walls
draw_world(ax_path, world)
for start in range(len(world.starts)) or [None]:
    sim = yaks.Simulator(world, start=start, seed=int(config["seed"]), experiment=config["experiment"])
    xs, ys, hit = path(sim, net, steps)
    ax_path.plot(xs, ys, label=f"start {start}" + (" (hit)" if hit else ""))
    ax_path.plot(xs[:1], ys[:1], "ko")
ax_path.set(title=f"best.net (fitness {net.fitness:.3f})")
ax_path.legend(fontsize="small")

# %% Save
fig.tight_layout()
fig.savefig(args.out, dpi=100)
print(f"written to {args.out}")
