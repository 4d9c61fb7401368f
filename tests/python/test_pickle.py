"""Pickling and copying: a World, Network, Simulator or BatchSimulator survives
`pickle.loads(pickle.dumps(x))` whole, and a copied simulator continues exactly as the original."""

import copy
import pathlib
import pickle

import numpy as np
import pytest

import yaks


@pytest.fixture
def maze(root: pathlib.Path) -> yaks.World:
    return yaks.World.load(root / "worlds" / "maze.world")


@pytest.fixture
def champion(root: pathlib.Path) -> yaks.Network:
    return yaks.Network.load(root / "tests" / "data" / "maze-champion.net")


def test_world_pickles_as_its_file(root: pathlib.Path, maze: yaks.World) -> None:
    copied = pickle.loads(pickle.dumps(maze))
    assert isinstance(copied, yaks.World)
    assert copied.to_bytes() == (root / "worlds" / "maze.world").read_bytes()
    assert (copied.path, copied.size_mm) == (maze.path, maze.size_mm)
    assert np.array_equal(copied.starts, maze.starts) and np.array_equal(copied.zones, maze.zones)


def test_network_equality_and_pickle(root: pathlib.Path, champion: yaks.Network) -> None:
    again = yaks.Network.load(root / "tests" / "data" / "maze-champion.net")
    assert champion == again
    copied = pickle.loads(pickle.dumps(champion))
    assert copied == champion and copied.to_text() == champion.to_text()
    assert np.array_equal(copied.weights, champion.weights)
    weights = champion.weights.copy()
    weights[7] = np.nextafter(weights[7], np.float32(1))  # one ulp off: a different network
    other = yaks.Network(champion.layers, weights, steepness=champion.steepness)
    assert other != yaks.Network(champion.layers, champion.weights, steepness=champion.steepness)
    assert yaks.Network.from_text(other.to_text()) == other
    with pytest.raises(yaks.NetError):
        yaks.Network.from_text("not a network")


def simulator_now(sim: yaks.Simulator) -> tuple[object, ...]:
    return (list(sim.readings), sim.pose, sim.steps, sim.zone_visits, sim.zones_entered, sim.speed_units,
            sim.start_index, sim.max_speed)


@pytest.mark.parametrize("start", [0, None])
def test_a_pickled_simulator_continues_bit_identically(maze: yaks.World, champion: yaks.Network,
                                                       start: int | None) -> None:
    # The maze moves visited zones (the episode's generator), "typical" variation strays the
    # robot (sensor gain, offset, wheels, motor lag) and motor noise draws every step.
    sim = yaks.Simulator(maze, seed=8, start=start, experiment="maze", variation="typical", max_speed=12)
    sim.reset(seed=21)
    readings = sim.readings
    for _ in range(300):
        readings, _, _ = sim.step(*champion.speeds(readings))
    assert sim.steps == 300
    copies = [pickle.loads(pickle.dumps(sim)), copy.deepcopy(sim)]
    for c in copies:
        assert isinstance(c, yaks.Simulator)
        assert simulator_now(c) == simulator_now(sim)
    visits = sim.zone_visits
    for _ in range(700):
        speeds = champion.speeds(readings)
        readings, hit, pose = sim.step(*speeds)
        for c in copies:
            got, got_hit, got_pose = c.step(*speeds)
            assert (list(got), got_hit, got_pose) == (list(readings), hit, pose)
            assert simulator_now(c) == simulator_now(sim)
    assert sim.zone_visits > visits  # the copies moved zones as the original did
    # reset() without a seed starts the simulator's own episode again, in the copies too.
    for c in copies:
        assert list(c.reset()) == list(sim.reset()) and simulator_now(c) == simulator_now(sim)


def test_a_pickled_batch_continues_bit_identically(maze: yaks.World) -> None:
    batch = yaks.BatchSimulator(maze, 3, steps=50, variation="typical")
    batch.reset(1, 99, start=2)
    rng = np.random.default_rng(4)
    active = np.array([True, False, True])
    for _ in range(40):
        batch.step(rng.uniform(-0.5, 0.5, (3, 2)).astype(np.float32), active)
    copies = [pickle.loads(pickle.dumps(batch)), copy.deepcopy(batch)]
    for _ in range(20):
        actions = rng.uniform(-0.5, 0.5, (3, 2)).astype(np.float32)
        expected = batch.step(actions)
        for c in copies:
            assert isinstance(c, yaks.BatchSimulator)
            got = c.step(actions)
            for k in range(4):
                assert np.array_equal(got[k], expected[k])
            assert (c.poses, c.steps_taken, c.steps, c.experiment) == (batch.poses, batch.steps_taken, batch.steps,
                                                                       batch.experiment)


def test_a_copied_gym_env_continues_identically(maze: yaks.World) -> None:
    from yaks.gym import KheperaEnv

    env = KheperaEnv(maze, variation="typical")
    env.reset(seed=3)
    for _ in range(30):
        env.step(env.action_space.sample())
    twin = copy.deepcopy(env)
    for _ in range(30):
        action = env.action_space.sample()
        obs, reward, terminated, truncated, info = env.step(action)
        obs2, reward2, terminated2, truncated2, info2 = twin.step(action)
        assert np.array_equal(obs, obs2)
        assert (reward, terminated, truncated, info) == (reward2, terminated2, truncated2, info2)
    # The environments' generators were copied too: the same next episode seed.
    assert env.reset()[1]["seed"] == twin.reset()[1]["seed"]
