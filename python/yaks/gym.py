"""The Khepera task as a Gymnasium environment: ``yaks/Khepera-v0`` (the paper's avoid-walls
world and settings) and ``yaks/KheperaMaze-v0`` (its maze), registered when Gymnasium is
imported (``pip install ".[gym]"``; no ``import yaks.gym`` needed).

    import gymnasium as gym
    env = gym.make("yaks/Khepera-v0", render_mode="rgb_array")       # env.render(): H x W x 3 uint8
    env = gym.make("yaks/Khepera-v0", world="my.world")              # a world file, or a shipped world's name
    envs = gym.make_vec("yaks/KheperaMaze-v0", num_envs=64, vectorization_mode="vector_entry_point")
                                                                    # all 64 robots stepped in one Rust call

- observation: the 8 proximity readings normalised to [0, 1] (float32), what a network sees;
- action: the wheel speeds (left, right) in [-0.5, 0.5], as the paper's network outputs;
- reward: the paper's fitness gain of the experiment in the step, over the step limit (plus,
  for the maze, the zones visited in the step), computed by the crate's fitness code: over an
  episode the rewards add up to the fitness ``yaks.evaluate`` gives it (``normalize="max"``);
- terminated on a hit (as the evolution's episodes end), truncated at the step limit ``steps``
  (default: the experiment's, 200 for avoid-walls, 1000 for the maze).

Options: ``world`` (a ``yaks.World``, a shipped world's name as ``yaks.worlds.names()`` lists
them, or a world file; default ``"avoid-walls"``), ``experiment`` (default: maze if the world has
zones), ``render_mode`` (``"rgb_array"``: ``render()`` returns ``yaks.Simulator.frame()``, the
world, the robot and its IR rays; ``"human"``: that frame in a matplotlib window, redrawn at
every step), ``render_size_px`` (the frame's longer side, 480), ``robot``, ``steps``, ``start``
(a world start K; None: random), and ``yaks.Simulator``'s ``ir``, ``max_speed``,
``motor_noise``, ``wall_table``, ``cylinder_table``, ``robot_file``, ``variation``.
``reset(seed=S)`` runs the episode ``yaks.Simulator(world, seed=S)`` runs (so
``yaks.episode_seed`` replays an evolution episode) and seeds the environment's generator;
``reset()`` then draws a fresh episode seed from it, as Gymnasium expects (``info["seed"]``
says which).
"""

import os
from typing import Any, SupportsFloat

import _yaks_gymnasium
import gymnasium
import numpy as np
import numpy.typing as npt
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

import yaks

ENV_ID = "yaks/Khepera-v0"
MAZE_ENV_ID = "yaks/KheperaMaze-v0"
_SEEDS = 2**63

Observation = npt.NDArray[np.float32]
"""The 8 normalised readings of a robot (N x 8 for the vector environment)."""
Action = npt.NDArray[np.float32]
"""The wheel speeds (left, right) of a robot (N x 2 for the vector environment)."""
WorldArg = yaks.World | str | os.PathLike[str]
"""A world: loaded, or its file."""


def _world(world: WorldArg | None) -> yaks.World:
    """A ``yaks.World``; a shipped world's name (``yaks.worlds.names()``); else a file."""
    if world is None:
        world = "avoid-walls"
    if isinstance(world, yaks.World):
        return world
    if isinstance(world, str) and world in yaks.worlds.names():
        return yaks.World.builtin(world)
    return yaks.World.load(world)


def _spaces() -> tuple[spaces.Box, spaces.Box]:
    return (spaces.Box(0.0, 1.0, (8,), np.float32), spaces.Box(-0.5, 0.5, (2,), np.float32))


class KheperaEnv(gymnasium.Env[npt.NDArray[Any], npt.NDArray[Any]]):
    """One simulated Khepera (``yaks.Simulator``) in a world; see the module's text."""

    metadata: dict[str, Any] = {"render_modes": ["rgb_array", "human"], "render_fps": 10}

    def __init__(self, world: WorldArg | None = None, experiment: str | None = None,
                 robot: yaks.Robot | str | None = None, steps: int | None = None, start: int | None = None,
                 render_mode: str | None = None, render_size_px: int = 480, **simulator: Any) -> None:
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode must be None, \"rgb_array\" or \"human\", not {render_mode!r}")
        self.render_mode = render_mode
        self.render_size_px = render_size_px
        self._window: Any = None
        self.world = _world(world)
        self.experiment = experiment or ("maze" if len(self.world.zones) else "avoid-walls")
        # The step limit's default is the experiment's, as evolve's; the batch knows it.
        self.steps = yaks.BatchSimulator(self.world, 0, experiment=self.experiment, steps=steps).steps
        self.start = start
        self._sim = yaks.Simulator(self.world, robot=robot, experiment=self.experiment, start=start, **simulator)
        self.max_speed = self._sim.max_speed
        self.observation_space, self.action_space = _spaces()
        self._readings: Observation | None = None

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[Observation, dict[str, Any]]:
        super().reset(seed=seed)
        episode = int(seed) if seed is not None else int(self.np_random.integers(_SEEDS))
        start = (options or {}).get("start", self.start)
        self._readings = self._sim.reset(start=start, seed=episode)
        if self.render_mode == "human":
            self.render()
        return self._readings.copy(), {"seed": episode, "pose": self._sim.pose}

    def step(self, action: Action) -> tuple[Observation, SupportsFloat, bool, bool, dict[str, Any]]:
        if self._readings is None:
            raise RuntimeError("reset() the environment before step()")
        left, right = np.asarray(action, dtype=np.float32).reshape(2)
        visits = self._sim.zone_visits
        readings, hit, pose = self._sim.step(float(left), float(right))
        reward = yaks.step_reward(self.experiment, self._readings, self._sim.speed_units, max_speed=self.max_speed,
                                  steps=self.steps, new_visits=self._sim.zone_visits - visits)
        self._readings = readings
        truncated = not hit and self._sim.steps >= self.steps
        info = {"pose": pose, "zone_visits": self._sim.zone_visits}
        if self.render_mode == "human":
            self.render()
        return self._readings.copy(), float(reward), bool(hit), bool(truncated), info

    def render(self) -> npt.NDArray[np.uint8] | None:
        """``"rgb_array"``: the frame now (H x W x 3 uint8, see ``yaks.Simulator.frame``);
        ``"human"``: shows it in a matplotlib window (``pip install matplotlib``) and returns
        None; no render mode: None."""
        if self.render_mode is None:
            return None
        frame = self._sim.frame(size_px=self.render_size_px)
        if self.render_mode == "rgb_array":
            return frame
        import matplotlib.pyplot as plt

        if self._window is None:
            plt.ion()
            figure, axes = plt.subplots()
            axes.set_axis_off()
            self._window = (figure, axes.imshow(frame))
        else:
            self._window[1].set_data(frame)
        plt.pause(1 / self.metadata["render_fps"])
        return None

    def close(self) -> None:
        if self._window is not None:
            import matplotlib.pyplot as plt

            plt.close(self._window[0])
            self._window = None


class KheperaVectorEnv(VectorEnv[npt.NDArray[Any], npt.NDArray[Any], npt.NDArray[Any]]):
    """``num_envs`` Kheperas in one world, all stepped by one ``yaks.BatchSimulator.step`` call.

    Robot i is the single environment reset with seed ``seed + i`` (``reset(seed=[...])``
    gives each its own), step for step, with Gymnasium's next-step autoreset: the step after
    an episode ends resets that robot (reward 0), drawing its episode seed from robot i's
    own generator as a single environment's ``reset()`` does.
    """

    metadata: dict[str, Any] = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int, world: WorldArg | None = None, experiment: str | None = None,
                 robot: yaks.Robot | str | None = None, steps: int | None = None, start: int | None = None,
                 render_mode: str | None = None, **simulator: Any) -> None:
        if render_mode is not None:
            raise ValueError("yaks/Khepera-v0 draws nothing: render_mode must be None")
        self.world = _world(world)
        self.num_envs = int(num_envs)
        self._batch = yaks.BatchSimulator(self.world, self.num_envs, experiment=experiment, steps=steps, robot=robot,
                                          start=start, **simulator)
        self.experiment, self.steps, self.start = self._batch.experiment, self._batch.steps, start
        self.single_observation_space, self.single_action_space = _spaces()
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._rngs: list[np.random.Generator | None] = [None] * self.num_envs
        self._ended = np.zeros(self.num_envs, dtype=bool)
        self._started = False

    def _reset_one(self, i: int, seed: int | None, start: int | None) -> tuple[Observation, int]:
        rng = self._rngs[i]
        if seed is not None:
            rng, _ = seeding.np_random(int(seed))
            episode = int(seed)
        else:
            if rng is None:
                rng, _ = seeding.np_random()
            episode = int(rng.integers(_SEEDS))
        self._rngs[i] = rng
        return self._batch.reset(i, episode, start), episode

    def reset(self, *, seed: int | list[int | None] | None = None,
              options: dict[str, Any] | None = None) -> tuple[Observation, dict[str, Any]]:
        super().reset(seed=seed)  # type: ignore[arg-type]  # a list seeds the generator too (NumPy's SeedSequence)
        n = self.num_envs
        seeds: list[int | None]
        if seed is None:
            seeds = [None] * n
        elif isinstance(seed, int | np.integer):
            seeds = [int(seed) + i for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(f"{len(seeds)} seeds for {n} environments")
        options = options or {}
        mask = np.asarray(options.get("reset_mask", np.ones(n, dtype=bool)), dtype=bool)
        start = options.get("start", self.start)
        obs = self._batch.readings
        episodes = np.full(n, -1, dtype=np.int64)
        for i in np.flatnonzero(mask).tolist():
            obs[i], episodes[i] = self._reset_one(i, seeds[i], start)
            self._ended[i] = False
        self._started = True
        return obs, {"seed": episodes}

    def step(self, actions: Action) -> tuple[Observation, npt.NDArray[np.float64], npt.NDArray[np.bool_],
                                             npt.NDArray[np.bool_], dict[str, Any]]:
        if not self._started:
            raise RuntimeError("reset() the environments before step()")
        actions = np.asarray(actions).reshape(self.num_envs, 2)  # float32 or float64
        ended = self._ended
        obs, reward, terminated, truncated = self._batch.step(actions, ~ended)
        for i in np.flatnonzero(ended).tolist():
            obs[i], _ = self._reset_one(i, None, self.start)
        self._ended = terminated | truncated
        return obs, reward, terminated, truncated, {}


# Registered already if Gymnasium was imported in an installed yaks' interpreter; else now.
_yaks_gymnasium.register()
