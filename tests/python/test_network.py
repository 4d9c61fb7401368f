"""yaks.Network: `.net` files read and written by both sides."""

import pathlib
import re

import numpy as np
import pytest

import yaks
from conftest import RunCli


def test_round_trip_of_an_evolved_network(root: pathlib.Path, tmp_path: pathlib.Path) -> None:
    net = yaks.Network.load(root / "tests" / "data" / "avoid-walls-champion.net")
    assert net.layers == [8, 4, 2] and net.experiment == "avoid-walls"
    copy = tmp_path / "copy.net"
    net.save(copy)
    again = yaks.Network.load(copy)
    assert again.to_text() == net.to_text()
    assert np.array_equal(again.weights, net.weights) and again.weights.dtype == np.float32


def test_a_network_made_in_python_runs_in_the_cli(root: pathlib.Path, tmp_path: pathlib.Path, run_cli: RunCli) -> None:
    """A random network saved from Python drives `yaks-rs run`, which scores it as
    yaks.evaluate does the same genome on the same episode."""
    world = yaks.World.load(root / "worlds" / "avoid-walls.world")
    genome = np.random.default_rng(5).uniform(-1, 1, 46).astype(np.float32)
    path = tmp_path / "made.net"
    yaks.Network([8, 4, 2], genome, experiment="avoid-walls").save(path)
    seed = yaks.episode_seed(9, 0, 0, 0)
    out = run_cli("run", root / "worlds" / "avoid-walls.world", path, "--seed", seed).stdout
    found = re.search(r"^fitness:\s+(\S+)$", out, re.M)
    assert found is not None, out
    fitness = found.group(1)
    assert fitness == f"{yaks.evaluate(world, [genome], seed=9)[0]:.4f}"


def test_a_recurrent_network_keeps_its_state_until_reset(root: pathlib.Path, tmp_path: pathlib.Path,
                                                         run_cli: RunCli) -> None:
    """An Elman network remembers between `speeds` calls, `reset` forgets; its `.net` is
    version 2, and `yaks-rs run` scores it as `yaks.evaluate(network="elman")` does."""
    genome = np.random.default_rng(6).uniform(-2, 2, 62).astype(np.float32)
    net = yaks.Network([8, 4, 2], genome, kind="elman", experiment="avoid-walls")
    assert net.kind == "elman" and repr(net) == "yaks.Network(8-4-2 elman, steepness 1)"
    assert net.to_text().startswith("yaks-net 2\nlayers 8 4 2\nsteepness 1\nnetwork elman\n")
    assert yaks.Network.from_text(net.to_text()) == net
    near = [0.9, 0.1, 0.0, 0.0, 0.0, 0.0, 0.3, 0.0]
    assert not net.state.any()
    first, second = net.speeds(near), net.speeds(near)
    assert first != second and net.state.shape == (4,)
    net.reset()
    assert not net.state.any() and net.speeds(near) == first
    with pytest.raises(ValueError, match="62 weights; got 46"):
        yaks.Network([8, 4, 2], genome[:46], kind="elman")
    with pytest.raises(ValueError, match='"feedforward", "elman" or "ctrnn", not "lstm"'):
        yaks.Network([8, 4, 2], genome, kind="lstm")
    path = tmp_path / "elman.net"
    net.save(path)
    world = yaks.World.load(root / "worlds" / "avoid-walls.world")
    seed = yaks.episode_seed(9, 0, 0, 0)
    out = run_cli("run", root / "worlds" / "avoid-walls.world", path, "--seed", seed).stdout
    found = re.search(r"^fitness:\s+(\S+)$", out, re.M)
    assert found is not None, out
    assert found.group(1) == f"{yaks.evaluate(world, [genome], seed=9, network='elman')[0]:.4f}"


def test_bad_files_and_shapes(tmp_path: pathlib.Path) -> None:
    bad = tmp_path / "bad.net"
    bad.write_text("yaks-net 1\nlayers 8 2\nweights\n1 2\n")
    with pytest.raises(yaks.NetError, match=r"bad\.net"):
        yaks.Network.load(bad)
    with pytest.raises(yaks.NetError, match="cannot read"):
        yaks.Network.load(tmp_path / "missing.net")
    with pytest.raises(ValueError):
        yaks.Network([8, 2], [0.0] * 5)
    with pytest.raises(ValueError, match="8 readings"):
        yaks.Network([8, 2], [0.0] * 18).speeds([0.0] * 7)


def test_a_recurrent_maze_run_has_its_own_default_mutation_noise(root: pathlib.Path, tmp_path: pathlib.Path) -> None:
    """In the maze a recurrent genome's mutation noise is 1 unless given, a feed-forward
    one's 1.5, as `yaks-rs evolve` has them."""
    world = root / "worlds" / "maze-room.world"
    for network, given, sigma in [("elman", None, "1"), ("feedforward", None, "1.5"), ("ctrnn", 2.0, "2")]:
        evo = yaks.Evolution(world, tmp_path / network, population=4, generations=1, steps=10, network=network,
                             mutation_sigma=given)
        assert f"mutation-sigma = {sigma}" in evo.config.splitlines(), evo.config


def test_a_world_s_champion_trials_are_the_run_s_default(root: pathlib.Path, tmp_path: pathlib.Path) -> None:
    """`worlds/maze-room.world` asks for 5 post-evaluation episodes a start (the maze's
    default is 2); `champion_trials` still overrides it, as `--champion-trials` does."""
    world = root / "worlds" / "maze-room.world"
    for name, given, trials in [("world", None, "5"), ("given", 3, "3")]:
        evo = yaks.Evolution(world, tmp_path / name, population=4, generations=1, steps=10, champion_trials=given)
        assert f"champion-trials = {trials}" in evo.config.splitlines(), evo.config
    maze = yaks.Evolution(root / "worlds" / "maze.world", tmp_path / "maze", population=4, generations=1, steps=10)
    assert "champion-trials = 2" in maze.config.splitlines(), maze.config
