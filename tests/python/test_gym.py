"""yaks.gym: the Gymnasium environment passes Gymnasium's checker, its rewards add up to the
crate's fitness, and the vector form (one Rust call per step) is N single environments."""

import pathlib
from typing import Any, SupportsFloat

import numpy as np
import pytest


gym = pytest.importorskip("gymnasium")
import subprocess  # noqa: E402
import sys  # noqa: E402

import yaks  # noqa: E402
import yaks.gym  # noqa: E402,F401  (registered already when gymnasium was imported; see test_ids_need_no_import)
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
    with pytest.raises(ValueError, match="^actions row 2: wheel speeds must be finite numbers"):
        batch.step(np.array([[0.1, 0.1], [0.1, 0.1], [np.nan, 0.0]], dtype=np.float32))
    assert batch.steps_taken == [0, 0, 0]
    # An inactive robot's speeds are not used, and so not checked.
    obs, reward, terminated, truncated = batch.step(np.array([[0.1, 0.1], [np.nan, np.nan], [0.1, 0.1]]),
                                                    np.array([True, False, True]))
    assert obs.shape == (3, 8) and reward[1] == 0.0 and batch.steps_taken == [1, 0, 1]
    assert batch.steps == 200 and len(batch) == 3
    with pytest.raises(ValueError, match="render_mode must be None, \"rgb_array\" or \"human\", not 'ansi'"):
        yaks.gym.KheperaEnv(w, render_mode="ansi")


def test_ids_need_no_import_nor_arguments(tmp_path: pathlib.Path) -> None:
    """In a fresh interpreter, ``gymnasium.make`` knows both ids before anything of yaks is
    imported, and makes them with no argument: the paper's avoid-walls world and maze."""
    code = ("import sys, gymnasium as g\n"
            "assert 'yaks' not in sys.modules\n"
            "for i in ['yaks/Khepera-v0', 'yaks/KheperaMaze-v0']:\n"
            "    e = g.make(i).unwrapped\n"
            "    print(i, e.world.path.rsplit('/', 1)[-1], e.experiment, e.steps)\n")
    out = subprocess.run([sys.executable, "-I", "-c", code], cwd=tmp_path, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.splitlines() == ["yaks/Khepera-v0 avoid-walls.world avoid-walls 200",
                                       "yaks/KheperaMaze-v0 maze.world maze 1000"]
    assert "Overriding" not in out.stderr


@pytest.mark.parametrize("env_id", ["yaks/Khepera-v0", "yaks/KheperaMaze-v0"])
def test_rendering_passes_the_checker(env_id: str) -> None:
    env = gym.make(env_id, render_mode="rgb_array")
    check_env(env.unwrapped)
    env.reset(seed=2)
    frame = env.render()
    width, height = env.unwrapped.world.size_mm
    assert frame.dtype == np.uint8 and frame.shape == (round(480 * height / max(width, height)),
                                                       round(480 * width / max(width, height)), 3)


def test_the_frame_shows_the_robot_where_it_is() -> None:
    env = yaks.gym.KheperaEnv(render_mode="rgb_array", render_size_px=400)
    _, info = env.reset(seed=4)
    before = env.render()
    assert before is not None
    floor = before[before.shape[0] // 2, 3].tolist()   # the left corridor, next to the outer wall
    for _ in range(5):
        _, _, _, _, info = env.step(np.array([0.3, 0.3], dtype=np.float32))
    frame = env.render()
    assert frame is not None
    scale = 400 / max(env.world.size_mm)
    x, y, _ = info["pose"]
    behind_centre = frame[frame.shape[0] - 1 - int(y * scale), int(x * scale)].tolist()
    red, _, blue = behind_centre
    assert behind_centre != floor and blue > red + 50, f"the (blue) body at the pose: {behind_centre}"
    assert not np.array_equal(frame, before), "the robot moved"
    assert not np.array_equal(frame, env._sim.frame(size_px=400, rays=False)), "its rays are drawn"


def test_human_mode_draws_in_a_matplotlib_window() -> None:
    matplotlib = pytest.importorskip("matplotlib", reason="render_mode='human' needs matplotlib")
    matplotlib.use("Agg")
    env = gym.make("yaks/Khepera-v0", render_mode="human")
    env.reset(seed=1)
    env.step(np.zeros(2, dtype=np.float32))
    assert env.render() is None
    figure = env.unwrapped._window[0]
    assert figure.axes[0].images[0].get_array().shape == (402, 480, 3)
    env.close()


@pytest.mark.parametrize("env_id, experiment, steps", [("yaks/Khepera-v0", "avoid-walls", 200),
                                                        ("yaks/KheperaMaze-v0", "maze", 1000)])
def test_vector_ids_need_no_argument(env_id: str, experiment: str, steps: int) -> None:
    envs = gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point")
    assert (envs.experiment, envs.steps) == (experiment, steps)
    assert envs.reset(seed=1)[0].shape == (2, 8)


def test_readings_are_numpy_arrays_and_actions_either_float(root: pathlib.Path) -> None:
    w = yaks.World.load(root / "worlds" / "avoid-walls.world")
    sim = yaks.Simulator(w, start=0)
    readings = sim.reset()
    assert readings.dtype == np.float32 and readings.shape == (8,)
    assert sim.proximity_raw.dtype == np.uint16 and sim.proximity_raw.shape == (8,)
    assert sim.step(0.2, 0.3)[0].dtype == np.float32
    single, double = yaks.BatchSimulator(w, 4, start=0), yaks.BatchSimulator(w, 4, start=0)
    assert single.readings.dtype == np.float32 and single.readings.shape == (4, 8)
    assert single.proximity_raw.dtype == np.uint16 and single.proximity_raw.shape == (4, 8)
    speeds = np.random.default_rng(1).uniform(-0.5, 0.5, (4, 2))  # float64, NumPy's default
    for _ in range(10):
        a, b = single.step(speeds.astype(np.float32)), double.step(speeds)
        assert all(np.array_equal(a[i], b[i]) for i in range(len(a)))  # observations, rewards, hits, truncations
    assert np.array_equal(single.proximity_raw, double.proximity_raw)
    assert np.array_equal(single.readings, single.proximity_raw / np.float32(1023))
