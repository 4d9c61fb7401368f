"""yaks: the yaks-rs Khepera simulator from Python.

Everything is computed by the Rust library behind the CLI ``yaks-rs``, so the numbers are
the CLI's: ``World`` (a world file), ``Simulator`` (one robot stepped from Python),
``Network`` (``.net`` files), ``Robot`` (a simulated Khepera, every setting), ``evaluate`` (a batch of genomes scored on all cores),
``Evolution`` (``yaks-rs evolve``'s run, one generation at a time, evaluated by the caller;
``python -m yaks.ray_evolve`` spreads it over Ray); ``yaks.worlds`` and ``yaks.champions``:
the shipped worlds (``World.builtin("maze")``) and the paper's champion networks.
Units are in the names: ``_mm``, ``_deg``; wheel speeds are in [-0.5, 0.5] as in the paper.
"""

from typing import TYPE_CHECKING as _TYPE_CHECKING
from typing import Unpack as _Unpack

import numpy as _np
import numpy.typing as _npt

from ._yaks import (
    BatchSimulator,
    Evolution,
    NetError,
    Network,
    Robot,
    Simulator,
    World,
    WorldError,
    __version__,
    default_run_folder,
    episode_seed,
    step_reward,
)
from ._yaks import evaluate as _evaluate
from ._yaks import post_evaluate as _post_evaluate
from . import champions, worlds
from .khepera import Khepera, KheperaError

if _TYPE_CHECKING:
    from ._yaks import _EvaluateOptions, _PostEvaluateOptions

__all__ = [
    "BatchSimulator",
    "Evolution",
    "Khepera",
    "KheperaError",
    "NetError",
    "Network",
    "Robot",
    "Simulator",
    "World",
    "WorldError",
    "default_run_folder",
    "episode_seed",
    "evaluate",
    "post_evaluate",
    "step_reward",
    "__version__",
    "champions",
    "worlds",
]


def _genomes(genomes: _npt.ArrayLike) -> _npt.NDArray[_np.float32]:
    g = _np.ascontiguousarray(genomes, dtype=_np.float32)
    if g.ndim == 1:
        g = g.reshape(1, -1)
    if g.ndim != 2:
        raise ValueError(f"genomes must be a 2-D array (N x genes), not {g.ndim}-D")
    return g


def evaluate(world: World, genomes: _npt.ArrayLike, **options: "_Unpack[_EvaluateOptions]") -> _npt.NDArray[_np.float64]:
    """The fitness of every genome (one per row), as ``yaks-rs evolve`` computes it.

    ``genomes`` is anything NumPy turns into an N x genes array; it is converted to float32,
    the genome type of the CLI. Returns N fitnesses (float64). Keywords: ``experiment``,
    ``seed``, ``generation``, ``first_individual`` (the index of row 0 in the generation),
    ``trials``, ``steps``, ``hidden``, ``steepness``, ``network`` (``"feedforward"``, the default,
    ``"elman"`` or ``"ctrnn"``, as ``--network``), ``normalize``, ``robot`` (a Khepera's name, or
    a whole ``yaks.Robot``, as ``Evolution.evaluate_options`` gives a run's: not with ``ir``, the
    tables or ``motor_noise``), ``ir``,
    ``wall_table``, ``cylinder_table``, ``max_speed``, ``motor_noise``, ``robots``, ``threads``,
    ``robot_file`` (a robot file, as ``--robot-file``: not with ``robot``, ``ir``, the
    tables or ``motor_noise``) and ``variation`` (how far each episode's robot strays, as
    ``--variation``: ``"none"``, the default, ``"typical"`` or ``"gain=F,offset=RAW,wheels=F,lag=F"``).
    """
    return _evaluate(world, _genomes(genomes), **options)


def post_evaluate(world: World, genomes: _npt.ArrayLike,
                  **options: "_Unpack[_PostEvaluateOptions]") -> _npt.NDArray[_np.float64]:
    """The post-evaluation score of every genome, as ``yaks-rs evolve`` scores a generation's
    champion candidates: the mean fitness over one episode from every start of the world (six
    random starts in a world without any), ``champion_trials`` times each, on episodes fixed
    by ``seed`` for the whole run. Keywords: ``champion_trials`` (required) and those of
    ``evaluate`` (``Evolution.post_options`` gives a run's).
    """
    return _post_evaluate(world, _genomes(genomes), **options)
