"""Shared fixtures: the repository, its worlds, and the CLI binary the results are compared with."""

import os
import pathlib
import subprocess
from collections.abc import Callable
from typing import Protocol

import numpy as np
import pytest

import yaks

ROOT = pathlib.Path(__file__).resolve().parents[2]


class RunCli(Protocol):
    """The `run_cli` fixture: `yaks-rs ARGS...` in the repository, its output as text; a
    failure raises unless `check=False`."""

    def __call__(self, *args: object, check: bool = True) -> subprocess.CompletedProcess[str]: ...


@pytest.fixture(scope="session")
def root() -> pathlib.Path:
    return ROOT


@pytest.fixture(scope="session")
def cli() -> str:
    """The `yaks-rs` binary: $YAKS_RS, else the debug build (built here if missing)."""
    given = os.environ.get("YAKS_RS")
    if given:
        return given
    subprocess.run(["cargo", "build", "--quiet", "--locked", "--bin", "yaks-rs"], cwd=ROOT, check=True)
    return str(ROOT / "target" / "debug" / "yaks-rs")


@pytest.fixture(scope="session")
def run_cli(cli: str) -> RunCli:
    def run(*args: object, check: bool = True) -> subprocess.CompletedProcess[str]:
        p = subprocess.run([cli, *map(str, args)], cwd=ROOT, capture_output=True, text=True)
        if check and p.returncode != 0:
            raise AssertionError(f"yaks-rs {' '.join(map(str, args))} failed ({p.returncode}):\n{p.stderr}")
        return p

    return run


@pytest.fixture
def robot_takers(root: pathlib.Path, tmp_path: pathlib.Path) -> list[Callable[..., object]]:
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
