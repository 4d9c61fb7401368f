"""The worlds and champions shipped in the package (one copy in the repository, linked into
python/yaks/data/), and a world's walls, starts and zones as NumPy arrays."""

import pathlib

import subprocess
import sys

import numpy as np
import pytest

import yaks


def test_every_world_of_the_repository_is_shipped_and_read_from_the_package(root: pathlib.Path) -> None:
    assert yaks.worlds.names() == sorted(p.stem for p in (root / "worlds").glob("*.world"))
    for name in yaks.worlds.names():
        path = yaks.worlds.path(name)
        assert path.read_bytes() == (root / "worlds" / f"{name}.world").read_bytes()
        w = yaks.World.builtin(name)
        assert w.path == str(path) and w.size_mm == yaks.World.load(root / "worlds" / f"{name}.world").size_mm


def test_the_champions_are_the_repository_s(root: pathlib.Path) -> None:
    assert yaks.champions.names() == ["avoid-walls", "maze"]
    for name in yaks.champions.names():
        path = yaks.champions.path(name)
        assert path.read_bytes() == (root / "tests" / "data" / f"{name}-champion.net").read_bytes()
        assert yaks.Network.load(path).experiment == name


def test_unknown_names_say_what_is_shipped() -> None:
    with pytest.raises(ValueError, match="no shipped world 'mase': the worlds are aggregation, arena, avoid-walls"):
        yaks.worlds.path("mase")
    with pytest.raises(ValueError, match="no shipped world"):
        yaks.World.builtin("../worlds/maze")
    with pytest.raises(ValueError, match="the champions are avoid-walls, maze"):
        yaks.champions.path("arena")


def test_nothing_is_read_from_the_checkout(root: pathlib.Path, tmp_path: pathlib.Path) -> None:
    """The installed package runs from another folder with the checkout off the path: the
    done-when command of a fresh install."""
    code = ("import gymnasium as g, yaks, pathlib; e = g.make('yaks/Khepera-v0', render_mode='rgb_array'); "
            "e.reset(seed=0); print(e.render().shape); "
            "print(*(pathlib.Path(p).resolve() for p in [yaks.__file__, yaks.worlds.path('maze'), "
            "yaks.champions.path('maze')]), sep='\\n')")
    pytest.importorskip("gymnasium")
    out = subprocess.run([sys.executable, "-I", "-c", code], cwd=tmp_path, capture_output=True, text=True,
                         check=True).stdout.splitlines()
    assert out[0] == "(402, 480, 3)"
    for used in out[1:]:
        assert root not in __import__("pathlib").Path(used).parents, used


def test_arrays_of_the_maze(root: pathlib.Path) -> None:
    w = yaks.World.builtin("maze")
    assert w.arena.dtype == np.float64 and w.arena.tolist() == [1000.0, 1000.0]
    assert w.starts.shape == (6, 3) and w.starts.dtype == np.float64
    assert w.starts[0].tolist() == [100.0, 300.0, 90.0]
    assert w.zones.tolist() == [[500.0, 900.0, 55.0], [900.0, 100.0, 55.0]]
    assert w.obstacles.shape[1] == 6 and w.obstacles.dtype == np.float64
    assert (w.obstacles[:, 5] == 0).all(), "the maze's walls are all rectangles"


def test_obstacles_columns(tmp_path: pathlib.Path) -> None:
    f = tmp_path / "t.world"
    f.write_text("arena 400 300\nwall 0 100 200 100 thickness 10\nbox 300 200 40 20 angle 30\ncylinder 50 250 15\n")
    w = yaks.World.load(f)
    assert w.obstacles.tolist() == [
        [100.0, 100.0, 200.0, 10.0, 0.0, 0.0],   # the wall: a 200 x 10 mm rectangle on its centre line
        [300.0, 200.0, 40.0, 20.0, 30.0, 0.0],
        [50.0, 250.0, 30.0, 30.0, 0.0, 1.0],     # the cylinder: a disc of diameter 30 mm
    ]
    assert w.starts.shape == (0, 3) and w.zones.shape == (0, 3) and w.arena.tolist() == [400.0, 300.0]
