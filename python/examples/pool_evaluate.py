#!/usr/bin/env python3
"""Genomes scored in parallel by a `multiprocessing.Pool`, with the fitnesses of one
`yaks.evaluate` call on all of them, bit for bit.

Each worker process gets the world once, pickled (as its file's bytes) to the process's
initializer, then scores slices of the genomes with `yaks.evaluate` on one thread, each slice
told its first row (`first_individual`): an episode's seed depends only on the run's seed, the
generation and the individual's index, so any split gives the same numbers. (`yaks.evaluate`
alone already uses every core; a pool is the way to mix it with Python-side work per genome,
or to spread over processes that hold other state.) The "spawn" start method is used, as on
macOS and Windows, so everything a worker gets travels pickled.

    python python/examples/pool_evaluate.py [--world worlds/avoid-walls.world] [--genomes 60]
        [--processes 4] [--steps 200] [--save DIR]
"""

import argparse
import multiprocessing
import pathlib
from typing import Any

import numpy as np
import numpy.typing as npt

import yaks

GENES = (8 + 1) * 4 + (4 + 1) * 2  # the 8-4-2 network of the paper: 46 weights and biases

_world: yaks.World | None = None


def _start(world: yaks.World) -> None:
    """A worker's initializer: keep the world it was sent."""
    global _world
    _world = world


def _score(task: tuple[int, npt.NDArray[np.float32], dict[str, Any]]) -> npt.NDArray[np.float64]:
    first, genomes, options = task
    assert _world is not None, "the pool's initializer sets the world"
    return yaks.evaluate(_world, genomes, first_individual=first, threads=1, **options)


def pool_evaluate(world: yaks.World, genomes: npt.NDArray[np.float32], processes: int,
                  **options: Any) -> npt.NDArray[np.float64]:
    """The fitness of every genome, as `yaks.evaluate(world, genomes, **options)` gives it,
    computed by `processes` worker processes, a slice each."""
    bounds = np.linspace(0, len(genomes), processes + 1).astype(int)
    tasks = [(int(a), genomes[a:b], options) for a, b in zip(bounds[:-1], bounds[1:], strict=True) if b > a]
    with multiprocessing.get_context("spawn").Pool(processes, initializer=_start, initargs=(world,)) as pool:
        return np.concatenate(pool.map(_score, tasks))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--world", default="worlds/avoid-walls.world")
    p.add_argument("--genomes", type=int, default=60)
    p.add_argument("--processes", type=int, default=4)
    p.add_argument("--steps", type=int, default=200, help="step limit of an episode (the paper's 200)")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--save", type=pathlib.Path, help="write genomes.npy and fitness.npy there")
    args = p.parse_args()

    world = yaks.World.load(args.world)
    genomes = np.random.default_rng(args.seed).uniform(-1, 1, (args.genomes, GENES)).astype(np.float32)
    options = dict(seed=args.seed, generation=0, steps=args.steps)
    fitness = pool_evaluate(world, genomes, args.processes, **options)
    same = np.array_equal(fitness, yaks.evaluate(world, genomes, **options))
    print(f"{len(genomes)} genomes on {args.processes} processes: best {fitness.max():.4f}, "
          f"mean {fitness.mean():.4f}; the same as one yaks.evaluate call: {same}")
    if args.save:
        args.save.mkdir(parents=True, exist_ok=True)
        np.save(args.save / "genomes.npy", genomes)
        np.save(args.save / "fitness.npy", fitness)
    if not same:
        raise SystemExit(1)


if __name__ == "__main__":
    main()
