"""Types of the native module ``yaks._yaks`` (built from src/python/ by maturin); the text of
each item is its docstring in the module (``help(yaks.Simulator)``).

Conventions: lengths in mm, headings in degrees counter-clockwise from +x, wheel speeds in
[-0.5, 0.5] (0.5 is ``max_speed`` pulse units), proximity readings raw 0..=1023 (uint16) or
normalised to [0, 1] (raw / 1023, float32), genomes float32, fitnesses float64.
"""

import os
import pathlib
from collections.abc import Sequence
from typing import Any, ClassVar, Final, Required, TypedDict, Unpack, final

import numpy as np
import numpy.typing as npt

__all__ = [
    "BatchSimulator",
    "Evolution",
    "KheperaDriver",
    "KheperaError",
    "NetError",
    "Network",
    "Robot",
    "Simulator",
    "World",
    "WorldError",
    "__version__",
    "default_run_folder",
    "episode_seed",
    "evaluate",
    "post_evaluate",
    "step_reward",
]

__version__: Final[str]

_Path = str | os.PathLike[str]
_Pose = tuple[float, float, float]
_Raw = npt.NDArray[np.uint16]
_Readings = npt.NDArray[np.float32]
_Genomes = npt.NDArray[np.float32]
_Fitness = npt.NDArray[np.float64]
_Best = tuple[npt.NDArray[np.float32], float, int]
_RobotName = str  # "khepera2" or "khepera1"
_Experiment = str  # "avoid-walls", "maze", "aggregation" or "flock"
_Ir = str  # "geometric" or "sampled"
_Normalize = str  # "max" or "taken"
_NetworkKind = str  # "feedforward", "elman" or "ctrnn"
_Inputs = str  # "ir", "light" or "both"
_EpisodeState = tuple[int | None, int, bytes]

class _RobotKeywords(TypedDict, total=False):
    """The keywords of the simulated robot, shared by `Simulator`, `BatchSimulator`, `evaluate`
    and `post_evaluate` (None: the CLI's default)."""

    robot: Robot | _RobotName | None
    ir: _Ir | None
    max_speed: int | None
    motor_noise: float | None
    wall_table: _Path | None
    cylinder_table: _Path | None
    robot_file: _Path | None
    variation: str | None

class _EvaluateKeywords(_RobotKeywords, total=False):
    """The keywords `evaluate` and `post_evaluate` share, besides the robot's (the CLI's
    defaults: seed 1, hidden [4], steepness 1.0, network "feedforward", normalize "max",
    robots 1, all threads; inputs None: the experiment's)."""

    experiment: _Experiment | None
    seed: int
    trials: int | None
    steps: int | None
    hidden: Sequence[int]
    steepness: float
    network: _NetworkKind
    normalize: _Normalize
    robots: int
    threads: int | None
    inputs: _Inputs | None
    robot_lamp: float | None
    robot_lamp_range: float | None

class _EvaluateOptions(_EvaluateKeywords, total=False):
    """The keywords of the package's `yaks.evaluate` (which takes any array of genomes)."""

    generation: int
    first_individual: int

class _PostEvaluateOptions(_EvaluateKeywords, total=False):
    """The keywords of the package's `yaks.post_evaluate`."""

    champion_trials: Required[int]

class WorldError(Exception):
    file: str | None
    line: int | None
    column: int | None

class NetError(Exception): ...
class KheperaError(Exception): ...

@final
class World:
    @staticmethod
    def load(path: _Path) -> World: ...
    @staticmethod
    def from_bytes(data: bytes, name: str = "<bytes>") -> World: ...
    def to_bytes(self) -> bytes: ...
    @property
    def path(self) -> str: ...
    @property
    def size_mm(self) -> tuple[float, float]: ...
    @property
    def starts(self) -> npt.NDArray[np.float64]: ...
    @property
    def zones(self) -> npt.NDArray[np.float64]: ...
    # The shipped worlds; the world's parts as arrays (mm, degrees; the columns are in
    # docs/python.md).
    @staticmethod
    def builtin(name: str) -> World: ...
    @property
    def obstacles(self) -> npt.NDArray[np.float64]: ...
    @property
    def arena(self) -> npt.NDArray[np.float64]: ...
    def __reduce__(self) -> tuple[Any, tuple[bytes, str]]: ...

@final
class Robot:
    def __new__(
        cls,
        *,
        robot_file: _Path | None = None,
        robot: str | None = None,
        ir: _Ir | None = None,
        wall_table: _Path | None = None,
        cylinder_table: _Path | None = None,
        max_speed: int | None = None,
        motor_noise: float | None = None,
    ) -> Robot: ...
    @classmethod
    def from_text(cls, text: str) -> Robot: ...
    def to_text(self) -> str: ...
    @property
    def ir(self) -> str: ...
    @property
    def tables(self) -> tuple[pathlib.Path, pathlib.Path] | None: ...
    @property
    def max_speed(self) -> int: ...
    def __eq__(self, value: object, /) -> bool: ...
    __hash__: ClassVar[None]  # type: ignore[assignment]  # equal by value, so not hashable
    def __reduce__(self) -> tuple[Any, tuple[str]]: ...

@final
class Network:
    def __new__(
        cls,
        layers: Sequence[int],
        weights: Sequence[float] | npt.NDArray[np.floating[Any]],
        *,
        kind: _NetworkKind = "feedforward",
        steepness: float = 1.0,
        experiment: _Experiment | None = None,
        world: str | None = None,
        seed: int | None = None,
        generation: int | None = None,
        fitness: float | None = None,
    ) -> Network: ...
    @staticmethod
    def load(path: _Path) -> Network: ...
    @staticmethod
    def from_text(text: str) -> Network: ...
    def save(self, path: _Path) -> None: ...
    def to_text(self) -> str: ...
    @property
    def layers(self) -> list[int]: ...
    @property
    def steepness(self) -> float: ...
    @property
    def kind(self) -> _NetworkKind: ...
    @property
    def state(self) -> npt.NDArray[np.float32]: ...
    def reset(self) -> None: ...
    @property
    def weights(self) -> npt.NDArray[np.float32]: ...
    @property
    def experiment(self) -> str | None: ...
    @property
    def fitness(self) -> float | None: ...
    def speeds(self, readings: Sequence[float] | npt.NDArray[np.floating[Any]]) -> tuple[float, float]: ...
    def __eq__(self, value: object, /) -> bool: ...
    __hash__: ClassVar[None]  # type: ignore[assignment]  # equal by value, so not hashable
    def __reduce__(self) -> tuple[Any, tuple[str]]: ...

@final
class Simulator:
    def __new__(
        cls,
        world: World,
        *,
        seed: int = 0,
        start: int | None = None,
        experiment: _Experiment | None = None,
        **robot: Unpack[_RobotKeywords],
    ) -> Simulator: ...
    def reset(self, start: int | None = None, seed: int | None = None) -> _Readings: ...
    def step(self, left: float, right: float) -> tuple[_Readings, bool, _Pose]: ...
    @property
    def readings(self) -> _Readings: ...
    @property
    def proximity_raw(self) -> _Raw: ...
    @property
    def pose(self) -> _Pose: ...
    @property
    def zone_visits(self) -> int: ...
    @property
    def zones_entered(self) -> list[tuple[int, float, float]]: ...
    @property
    def steps(self) -> int: ...
    @property
    def start_index(self) -> int | None: ...
    @property
    def max_speed(self) -> int: ...
    @property
    def speed_units(self) -> tuple[int, int]: ...
    def frame(self, size_px: int = 480, rays: bool = True) -> npt.NDArray[np.uint8]: ...
    def __getnewargs_ex__(self) -> tuple[tuple[World], dict[str, Any]]: ...
    def __getstate__(self) -> _EpisodeState: ...
    def __setstate__(self, state: _EpisodeState) -> None: ...

@final
class BatchSimulator:
    def __new__(
        cls,
        world: World,
        count: int,
        *,
        experiment: _Experiment | None = None,
        steps: int | None = None,
        start: int | None = None,
        **robot: Unpack[_RobotKeywords],
    ) -> BatchSimulator: ...
    def __len__(self) -> int: ...
    @property
    def steps(self) -> int: ...
    @property
    def experiment(self) -> str: ...
    def reset(self, index: int, seed: int, start: int | None = None) -> _Readings: ...
    @property
    def readings(self) -> _Readings: ...
    @property
    def proximity_raw(self) -> _Raw: ...
    @property
    def poses(self) -> list[_Pose]: ...
    @property
    def steps_taken(self) -> list[int]: ...
    def step(
        self, actions: npt.NDArray[np.floating[Any]], active: npt.NDArray[np.bool_] | None = None
    ) -> tuple[_Readings, npt.NDArray[np.float64], npt.NDArray[np.bool_], npt.NDArray[np.bool_]]: ...
    def __getnewargs_ex__(self) -> tuple[tuple[World, int], dict[str, Any]]: ...
    def __getstate__(self) -> list[_EpisodeState]: ...
    def __setstate__(self, state: Sequence[_EpisodeState]) -> None: ...

def evaluate(
    world: World,
    genomes: _Genomes,
    *,
    generation: int = 0,
    first_individual: int = 0,
    **options: Unpack[_EvaluateKeywords],
) -> _Fitness: ...
def post_evaluate(
    world: World, genomes: _Genomes, *, champion_trials: int, **options: Unpack[_EvaluateKeywords]
) -> _Fitness: ...
def episode_seed(seed: int, generation: int, individual: int, trial: int) -> int: ...
def step_reward(
    experiment: _Experiment,
    readings: Sequence[float] | npt.NDArray[np.floating[Any]],
    speed_units: tuple[int, int],
    *,
    max_speed: int = 10,
    steps: int,
    new_visits: int = 0,
) -> float: ...
def default_run_folder(
    world: _Path, seed: int = 1, experiment: _Experiment | None = None, robots: int = 1
) -> pathlib.Path: ...

@final
class Evolution:
    def __new__(
        cls,
        world: _Path,
        out: _Path | None = None,
        *,
        experiment: _Experiment | None = None,
        population: int = 150,
        generations: int | None = None,
        elites: int = 2,
        crossover: float = 0.7,
        mutation: float = 0.7,
        mutation_rate: float = 1.0,
        mutation_sigma: float | None = None,
        init_range: float = 1.0,
        steps: int | None = None,
        trials: int | None = None,
        champions: int | None = None,
        champion_trials: int | None = None,
        hidden: Sequence[int] = ...,
        steepness: float = 1.0,
        network: _NetworkKind = "feedforward",
        normalize: _Normalize = "max",
        seed: int = 1,
        robot: _RobotName | None = None,
        ir: _Ir | None = None,
        wall_table: _Path | None = None,
        cylinder_table: _Path | None = None,
        max_speed: int | None = None,
        motor_noise: float | None = None,
        robots: int = 1,
        robot_file: _Path | None = None,
        variation: str | None = None,
        inputs: _Inputs | None = None,
        robot_lamp: float | None = None,
        robot_lamp_range: float | None = None,
        init_network: _Path | None = None,
    ) -> Evolution: ...
    @staticmethod
    def resume(dir: _Path, generations: int | None = None) -> Evolution: ...
    @property
    def dir(self) -> pathlib.Path: ...
    @property
    def world(self) -> World: ...
    @property
    def world_copy(self) -> pathlib.Path: ...
    @property
    def generation(self) -> int: ...
    @property
    def generations(self) -> int: ...
    @property
    def done(self) -> bool: ...
    @property
    def seed(self) -> int: ...
    @property
    def robot(self) -> Robot: ...
    @property
    def config(self) -> str: ...
    @property
    def evaluate_options(self) -> dict[str, Any]: ...
    @property
    def post_options(self) -> dict[str, Any]: ...
    def ask(self) -> _Genomes: ...
    def candidates(self, fitness: _Fitness) -> list[int]: ...
    def tell(self, fitness: _Fitness, scores: _Fitness | None = None) -> dict[str, Any]: ...
    @property
    def best(self) -> _Best | None: ...
    def finish(self) -> _Best | None: ...

@final
class KheperaDriver:
    def __new__(
        cls,
        port: str,
        *,
        baud: int = 38400,
        one_stop_bit: bool = False,
        max_speed: int = 10,
        reply_margin_ms: int = 100,
        retries: int = 3,
        period_ms: int = 100,
    ) -> KheperaDriver: ...
    @property
    def port(self) -> str: ...
    @property
    def is_open(self) -> bool: ...
    @property
    def version(self) -> tuple[str, str]: ...
    @property
    def may_be_moving(self) -> bool: ...
    @property
    def stats(self) -> dict[str, int]: ...
    def proximity_raw(self) -> _Raw: ...
    def readings(self) -> _Readings: ...
    def ambient_raw(self) -> _Raw: ...
    def set_speeds(self, left: float, right: float) -> tuple[int, int]: ...
    def set_speed_units(self, left: int, right: int) -> None: ...
    def wait(self) -> None: ...
    def control_step(self, network: Network) -> tuple[_Raw, tuple[int, int]]: ...
    def read_speed(self) -> tuple[int, int]: ...
    def read_position(self) -> tuple[int, int]: ...
    def set_position(self, left: int, right: int) -> None: ...
    def set_led(self, led: int, action: str) -> None: ...
    def stop(self) -> None: ...
    def close(self) -> None: ...
