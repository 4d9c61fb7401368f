"""yaks.gym: the Gymnasium environment passes Gymnasium's checker, its rewards add up to the
crate's fitness, and the vector form (one Rust call per step) is N single environments."""

import pathlib
from typing import Any, SupportsFloat

import numpy as np
import pytest


gym = pytest.importorskip("gymnasium")
import yaks  # noqa: E402
import yaks.gym  # noqa: E402,F401  (registers yaks/Khepera-v0)
from gymnasium.utils.env_checker import check_env  # noqa: E402


@pytest.mark.parametrize("world", ["avoid-walls.world", "maze.world"])
def test_passes_the_environment_checker(root: pathlib.Path, world: str) -> None:
    env = gym.make("yaks/Khepera-v0", world=root / "worlds" / world)
    check_env(env.unwrapped, skip_render_check=True)
    obs, info = env.reset(seed=3)
    assert env.observation_space.contains(obs) and obs.dtype == np.float32
    assert env.action_space.shape == (2,) and env.action_space.high.tolist() == [0.5, 0.5]


def test_reset_without_a_seed_is_a_new_episode_and_a_seed_replays(root: pathlib.Path) -> None:
    env = yaks.gym.KheperaEnv(root / "worlds" / "avoid-walls.world")
    _, a = env.reset(seed=7)
    _, b = env.reset()
    _, c = env.reset()
    assert a["seed"] == 7 and len({a["seed"], b["seed"], c["seed"]}) == 3
    assert len({a["pose"], b["pose"], c["pose"]}) == 3
    # The same seed again: the same episode, and the same episodes after it.
    assert env.reset(seed=7)[1] == a and env.reset()[1] == b


def network_episode(env: yaks.gym.KheperaEnv, net: yaks.Network, seed: int) -> tuple[float, int, bool]:
    obs, _ = env.reset(seed=seed)
    total, steps = 0.0, 0
    while True:
        obs, reward, terminated, truncated, info = env.step(np.array(net.speeds(obs), dtype=np.float32))
        total += float(reward)
        steps += 1
        if terminated or truncated:
            return total, steps, terminated


@pytest.mark.parametrize("world, steps, robot", [
    ("avoid-walls.world", 200, {}),
    ("maze.world", 300, {}),
    # A robot file's robot, full speed 8 (the rewards are in its units).
    ("avoid-walls.world", 200, {"robot_file": "tests/data/uneven.robot"}),
])
def test_rewards_add_up_to_the_evolution_fitness(root: pathlib.Path, world: str, steps: int,
                                                 robot: dict[str, str]) -> None:
    """A network's episode in the environment, seeded as evolve seeds individual i's, earns
    in all the fitness yaks.evaluate (the CLI's evaluation) gives that individual."""
    w = yaks.World.load(root / "worlds" / world)
    files: dict[str, Any] = {k: root / v for k, v in robot.items()}
    env = yaks.gym.KheperaEnv(w, steps=steps, **files)
    genomes = np.random.default_rng(5).uniform(-2, 2, (6, 46)).astype(np.float32)
    fitness = yaks.evaluate(w, genomes, seed=9, generation=4, trials=1, steps=steps, **files)
    for i, g in enumerate(genomes):
        net = yaks.Network([8, 4, 2], g.tolist())
        total, taken, hit = network_episode(env, net, yaks.episode_seed(9, 4, i, 0))
        assert total == pytest.approx(fitness[i], rel=1e-9, abs=1e-12)
        assert taken == steps or hit
    assert len(set(fitness.tolist())) > 1


@pytest.mark.parametrize("world", ["avoid-walls.world", "maze.world"])
def test_vector_form_is_n_single_environments(root: pathlib.Path, world: str) -> None:
    n, steps = 4, 40
    path = root / "worlds" / world
    envs = gym.make_vec("yaks/Khepera-v0", num_envs=n, vectorization_mode="vector_entry_point", world=path,
                        steps=steps)
    assert isinstance(envs.unwrapped, yaks.gym.KheperaVectorEnv)
    singles = [yaks.gym.KheperaEnv(path, steps=steps) for _ in range(n)]
    obs, info = envs.reset(seed=20)
    single = [e.reset(seed=20 + i) for i, e in enumerate(singles)]
    assert np.array_equal(obs, np.stack([o for o, _ in single]))
    assert info["seed"].tolist() == [20 + i for i in range(n)]
    rng = np.random.default_rng(0)
    ends = 0
    ended = [False] * n
    for _ in range(150):
        actions = rng.uniform(-0.5, 0.5, (n, 2)).astype(np.float32)
        obs, reward, terminated, truncated, _ = envs.step(actions)
        for i, e in enumerate(singles):
            if ended[i]:  # next-step autoreset: this step is the reset
                o, _ = e.reset()
                r: SupportsFloat = 0.0
                te, tr = False, False
            else:
                o, r, te, tr, _ = e.step(actions[i])
            assert np.array_equal(obs[i], o)
            assert reward[i] == r and terminated[i] == te and truncated[i] == tr
            ended[i] = te or tr
            ends += te or tr
    assert ends > n  # episodes ended (hits and truncations) and restarted on the way
    envs.close()


def test_batch_simulator_checks_its_input(root: pathlib.Path) -> None:
    w = yaks.World.load(root / "worlds" / "avoid-walls.world")
    batch = yaks.BatchSimulator(w, 3)
    with pytest.raises(ValueError, match="3 x 2"):
        batch.step(np.zeros((2, 2), dtype=np.float32))
    with pytest.raises(ValueError, match="out of range"):
        batch.reset(3, 0)
    obs, reward, terminated, truncated = batch.step(np.full((3, 2), np.nan, dtype=np.float32),
                                                    np.array([True, False, True]))
    assert obs.shape == (3, 8) and reward[1] == 0.0 and batch.steps_taken == [1, 0, 1]
    assert batch.steps == 200 and len(batch) == 3
    with pytest.raises(ValueError, match="render_mode"):
        yaks.gym.KheperaEnv(w, render_mode="human")
