#!/usr/bin/env python3
"""yaks.evaluate against the CLI's evolution: evaluations per second on the same genomes.

Usage (from the repository root, with `yaks` installed by `pip install .` and the release CLI
built by `cargo build --release`):

    python tools/bench-python.py [WORLD ...]      # default: worlds/maze.world worlds/avoid-walls.world

For each world it runs `yaks-rs evolve` (population 150, --champions 0) for 12 generations,
keeping each generation's checkpoint; then, for generations 1 to 11, it times the CLI's
evaluation of that population (`evolve --resume` for one generation: `log.csv`'s seconds) and
`yaks.evaluate` on the same genomes and episode seeds, interleaved, best of 3 each, and checks
that both give the same mean fitness.
"""

import csv
import pathlib
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

import yaks

CLI = "target/release/yaks-rs"
SEED = 2


def population(checkpoint):
    rows = [line.split()[1:] for line in checkpoint.read_text().splitlines() if line.startswith("individual ")]
    return np.array(rows, dtype=np.float32)


def bench(world_path, tmp):
    run = tmp / "run"
    subprocess.run([CLI, "evolve", world_path, "--population", "150", "--generations", "1", "--seed", str(SEED),
                    "--champions", "0", "--out", run], check=True, capture_output=True)
    checkpoints = {}  # generation -> the checkpoint whose population is that generation
    for k in range(1, 12):
        if k > 1:
            subprocess.run([CLI, "evolve", "--resume", run, "--generations", str(k)], check=True, capture_output=True)
        checkpoints[k] = shutil.copy(run / "checkpoint", tmp / f"ck{k}")
    trials = int(next(line.split("=")[1] for line in (run / "config").read_text().splitlines()
                      if line.startswith("trials")))
    world = yaks.World.load(world_path)
    cli_s = py_s = 0.0
    evaluations = 0
    for gen in range(1, 12):
        pop = population(pathlib.Path(checkpoints[gen]))
        cli_t, py_t = [], []
        for _ in range(3):
            d = tmp / "again"
            shutil.rmtree(d, ignore_errors=True)
            shutil.copytree(run, d)
            shutil.copy(checkpoints[gen], d / "checkpoint")
            log = (d / "log.csv").read_text().splitlines()[: gen + 1]
            (d / "log.csv").write_text("\n".join(log) + "\n")
            subprocess.run([CLI, "evolve", "--resume", d, "--generations", str(gen + 1)], check=True,
                           capture_output=True)
            row = list(csv.DictReader(open(d / "log.csv")))[gen]
            cli_t.append(float(row["seconds"]))
            t = time.perf_counter()
            fitness = yaks.evaluate(world, pop, seed=SEED, generation=gen)
            py_t.append(time.perf_counter() - t)
            assert row["mean"] == f"{fitness.mean():.6f}", (row["mean"], fitness.mean())
        cli_s += min(cli_t)
        py_s += min(py_t)
        evaluations += len(pop) * trials
    print(f"{world_path}: {evaluations} evaluations; CLI {evaluations / cli_s:.0f}/s, "
          f"yaks.evaluate {evaluations / py_s:.0f}/s ({py_s / cli_s:.2f} x the CLI's time)")


if __name__ == "__main__":
    for w in sys.argv[1:] or ["worlds/maze.world", "worlds/avoid-walls.world"]:
        with tempfile.TemporaryDirectory() as tmp:
            bench(w, pathlib.Path(tmp))
