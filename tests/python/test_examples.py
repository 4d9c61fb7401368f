"""The examples in python/examples/ run, with a tiny budget (each skipped when its plotting or
optimisation package is not installed)."""

import subprocess
import sys

import pytest

import yaks
from yaks import ray_evolve


def run_example(root, name, *args):
    p = subprocess.run([sys.executable, root / "python" / "examples" / name, *map(str, args)], cwd=root,
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    return p.stdout


def test_cma_es_on_avoid_walls(root, tmp_path, run_cli):
    pytest.importorskip("cma", reason="the CMA-ES example needs `pip install cma`")
    out = run_example(root, "cma_avoid_walls.py", "--iterations", "2", "--popsize", "6", "--steps", "50",
                      "--out", tmp_path / "cma.net")
    assert "iteration 2/2" in out
    net = yaks.Network.load(tmp_path / "cma.net")
    assert net.layers == [8, 4, 2] and net.experiment == "avoid-walls"
    assert f"{net.fitness:.4f}" in out
    run_cli("run", "worlds/avoid-walls.world", tmp_path / "cma.net", "--steps", "20")


def test_plot_a_run(root, tmp_path, monkeypatch):
    pytest.importorskip("matplotlib", reason="the plotting example needs `pip install matplotlib`")
    monkeypatch.chdir(root)
    evo = ray_evolve.evolve_here("worlds/avoid-walls.world", tmp_path / "run", population=6, generations=2,
                                 steps=30, champions=2)
    out = run_example(root, "plot_run.py", evo.dir, "--out", tmp_path / "run.png", "--steps", "30")
    assert "written to" in out
    assert (tmp_path / "run.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_plot_a_path_from_the_package_alone(root, tmp_path):
    pytest.importorskip("matplotlib", reason="the plotting example needs `pip install matplotlib`")
    out = subprocess.run([sys.executable, root / "python" / "examples" / "plot_path.py", "--steps", "300",
                          "--out", tmp_path / "path.png"], cwd=tmp_path, capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    # The maze champion from start 0 (seed 1), as the Simulator runs it: no hit in 300 steps.
    assert out.stdout == f"300 steps, zone visits 1, hit False: written to {tmp_path / 'path.png'}\n"
    assert (tmp_path / "path.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
