"""The examples in python/examples/ run, with a tiny budget (each skipped when its plotting or
optimisation package is not installed)."""

import pathlib
import subprocess
import sys

import numpy as np
import pytest

import yaks
from conftest import RunCli
from yaks import ray_evolve


def run_example(root: pathlib.Path, name: str, *args: object) -> str:
    p = subprocess.run([sys.executable, root / "python" / "examples" / name, *map(str, args)], cwd=root,
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    return p.stdout


def test_cma_es_on_avoid_walls(root: pathlib.Path, tmp_path: pathlib.Path, run_cli: RunCli) -> None:
    pytest.importorskip("cma", reason="the CMA-ES example needs `pip install cma`")
    out = run_example(root, "cma_avoid_walls.py", "--iterations", "2", "--popsize", "6", "--steps", "50",
                      "--out", tmp_path / "cma.net")
    assert "iteration 2/2" in out
    net = yaks.Network.load(tmp_path / "cma.net")
    assert net.layers == [8, 4, 2] and net.experiment == "avoid-walls"
    assert f"{net.fitness:.4f}" in out
    run_cli("run", "worlds/avoid-walls.world", tmp_path / "cma.net", "--steps", "20")


def test_plot_a_run(root: pathlib.Path, tmp_path: pathlib.Path, monkeypatch: pytest.MonkeyPatch) -> None:
    pytest.importorskip("matplotlib", reason="the plotting example needs `pip install matplotlib`")
    monkeypatch.chdir(root)
    evo = ray_evolve.evolve_here("worlds/avoid-walls.world", tmp_path / "run", population=6, generations=2,
                                 steps=30, champions=2)
    out = run_example(root, "plot_run.py", evo.dir, "--out", tmp_path / "run.png", "--steps", "30")
    assert "written to" in out
    assert (tmp_path / "run.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_pool_of_processes_scores_as_one_evaluate_call(root: pathlib.Path, tmp_path: pathlib.Path) -> None:
    out = run_example(root, "pool_evaluate.py", "--genomes", "7", "--processes", "3", "--steps", "40",
                      "--seed", "5", "--save", tmp_path)
    assert "7 genomes on 3 processes" in out and "the same as one yaks.evaluate call: True" in out
    genomes = np.load(tmp_path / "genomes.npy")
    fitness = np.load(tmp_path / "fitness.npy")
    world = yaks.World.load(root / "worlds" / "avoid-walls.world")
    assert genomes.shape == (7, 46) and len(set(fitness.tolist())) > 1
    assert np.array_equal(fitness, yaks.evaluate(world, genomes, seed=5, generation=0, steps=40))


def test_plot_a_path_from_the_package_alone(root: pathlib.Path, tmp_path: pathlib.Path) -> None:
    pytest.importorskip("matplotlib", reason="the plotting example needs `pip install matplotlib`")
    out = subprocess.run([sys.executable, root / "python" / "examples" / "plot_path.py", "--steps", "300",
                          "--out", tmp_path / "path.png"], cwd=tmp_path, capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    # The maze champion from start 0 (seed 1), as the Simulator runs it: no hit in 300 steps.
    assert out.stdout == f"300 steps, zone visits 1, hit False: written to {tmp_path / 'path.png'}\n"
    assert (tmp_path / "path.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
