"""Shared fixtures: the repository, its worlds, and the CLI binary the results are compared with."""

import os
import pathlib
import subprocess

import numpy as np
import pytest

import yaks

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def root():
    return ROOT


@pytest.fixture(scope="session")
def cli():
    """The `yaks-rs` binary: $YAKS_RS, else the debug build (built here if missing)."""
    given = os.environ.get("YAKS_RS")
    if given:
        return given
    subprocess.run(["cargo", "build", "--quiet", "--locked", "--bin", "yaks-rs"], cwd=ROOT, check=True)
    return str(ROOT / "target" / "debug" / "yaks-rs")


@pytest.fixture(scope="session")
def run_cli(cli):
    def run(*args, check=True):
        p = subprocess.run([cli, *map(str, args)], cwd=ROOT, capture_output=True, text=True)
        if check and p.returncode != 0:
            raise AssertionError(f"yaks-rs {' '.join(map(str, args))} failed ({p.returncode}):\n{p.stderr}")
        return p

    return run


@pytest.fixture
def robot_takers(root, tmp_path):
    """Every function that takes the robot keywords, over avoid-walls.world: each called with
    the keywords under test (an `Evolution` would write `tmp_path / "never"`)."""
    world = yaks.World.load(root / "worlds" / "avoid-walls.world")
    genomes = np.zeros((1, 46), dtype=np.float32)
    return [
        lambda **k: yaks.Simulator(world, **k),
        lambda **k: yaks.BatchSimulator(world, 1, **k),
        lambda **k: yaks.evaluate(world, genomes, **k),
        lambda **k: yaks.post_evaluate(world, genomes, champion_trials=1, **k),
        lambda **k: yaks.Evolution(root / "worlds" / "avoid-walls.world", tmp_path / "never", **k),
    ]
