"""Evolution spread over a Ray cluster, with the result of ``yaks-rs evolve`` on one machine.

    python -m yaks.ray_evolve WORLD [--address ADDR] [evolve's flags] [--batch N] [--task-cpus C]
    python -m yaks.ray_evolve WORLD --seeds 1..8 [--out DIR] [evolve's flags]     # a seed sweep
    python -m yaks.ray_evolve --resume DIR [--generations G] [--address ADDR]     # go on with a run

The genetic algorithm, the champions' post-evaluation candidates and the run folder are the
crate's own (``yaks.Evolution``); only the evaluations travel: each generation's population
is cut into batches, each batch scored by ``yaks.evaluate`` in a Ray task (and the champion
candidates by ``yaks.post_evaluate``). Every episode has its own seed, so the folder is the
one ``yaks-rs evolve`` writes with the same flags, whatever the number of workers, machines
or the batch size: ``config``, ``checkpoint``, ``best.net``, ``last.net``, ``best.svg`` byte
for byte, ``log.csv`` but for its ``seconds`` column (and ``fitness.svg``, which draws nothing
of it but names the run folder).

Only the driver writes run files; workers get the world file's bytes, and the run's robot in
the evaluation options as the ``yaks.Robot`` its ``config`` holds (pickled as its robot
file's text; the tables of the sampled IR model, if any, are read where the worker runs, by
their absolute paths); the run's ``--variation`` travels there too, as the text its ``config``
keeps. With ``--seeds`` every seed
is a whole run in one Ray task (the GA is sequential, so a sweep is what scales over a cluster
of many machines); its run folders are written where the task runs: ``OUT/NAME`` with the
CLI's default NAME (``avoid-walls-3``, ``maze-2``...), so on a cluster of several machines
``--out`` must be a shared folder.

Ray is imported only when a run starts (``pip install 'yaks-rs[ray]'``: Ray with its
dashboard, which ``ray job submit`` needs).
"""

import argparse
import hashlib
import logging
import math
import os
import pathlib
import sys
import time
from collections.abc import Sequence
from types import ModuleType
from typing import Any

import numpy as np
import numpy.typing as npt

import yaks

# The keywords of yaks.Evolution, each a flag of `yaks-rs evolve` (`--mutation-rate` is
# `mutation_rate`).
EVOLVE_FLAGS = (
    "experiment", "population", "generations", "elites", "crossover", "mutation", "mutation_rate",
    "mutation_sigma", "init_range", "steps", "trials", "champions", "champion_trials", "hidden",
    "steepness", "network", "normalize", "seed", "robot", "ir", "wall_table", "cylinder_table", "max_speed",
    "motor_noise", "robots", "robot_file", "variation", "init_network",
)

_worlds: dict[str, yaks.World] = {}

_Genomes = npt.NDArray[np.float32]
_Scores = npt.NDArray[np.float64]
_Path = str | os.PathLike[str]


def _world(data: bytes, name: str) -> yaks.World:
    """The world of these file bytes, parsed once per worker process."""
    key = hashlib.sha256(data).hexdigest()
    if key not in _worlds:
        _worlds[key] = yaks.World.from_bytes(data, name)
    return _worlds[key]


def _evaluate_batch(data: bytes, name: str, genomes: _Genomes, first: int, options: dict[str, Any],
                    threads: int) -> tuple[_Scores, float]:
    t = time.perf_counter()
    fitness = yaks.evaluate(_world(data, name), genomes, first_individual=first, threads=threads, **options)
    return fitness, time.perf_counter() - t


def _post_batch(data: bytes, name: str, genomes: _Genomes, options: dict[str, Any],
                threads: int) -> tuple[_Scores, float]:
    t = time.perf_counter()
    scores = yaks.post_evaluate(_world(data, name), genomes, threads=threads, **options)
    return scores, time.perf_counter() - t


def _batches(n: int, size: int) -> list[tuple[int, int]]:
    return [(start, min(start + size, n)) for start in range(0, n, size)]


class Timing:
    """What each generation cost: its wall time in the driver, and the time the tasks spent
    inside ``yaks.evaluate``/``yaks.post_evaluate`` (summed over tasks)."""

    def __init__(self, slots: int) -> None:
        self.slots = slots
        self.wall_s: list[float] = []
        self.busy_s: list[float] = []

    def summary(self) -> tuple[float, float, float]:
        """(mean generation s, mean evaluation s, mean overhead s): the evaluation time is the
        tasks' busy time over the slots (the generation's time on a perfectly shared cluster);
        the overhead is the rest (scheduling, transfers, breeding, files)."""
        if not self.wall_s:
            return 0.0, 0.0, 0.0
        wall = float(np.mean(self.wall_s))
        busy = float(np.mean(self.busy_s)) / self.slots
        return wall, busy, wall - busy


def _init(address: str | None, num_cpus: int | None) -> ModuleType:
    """Ray, connected to the cluster at ``address`` (None: the one ``RAY_ADDRESS`` names, as
    in a ``ray job submit`` job, else a local one of ``num_cpus`` CPUs)."""
    try:
        import ray
    except ImportError as e:
        raise ImportError("yaks.ray_evolve needs Ray: pip install 'yaks-rs[ray]'") from e

    if not ray.is_initialized():
        try:
            ray.init(address=address, num_cpus=None if address else num_cpus, include_dashboard=False,
                     logging_level=logging.WARNING, log_to_driver=False)
        except ConnectionError as e:
            raise ConnectionError(f"no Ray cluster at --address {address}: {e}") from None
    return ray


def evolve(world: _Path | None, out: _Path | None = None, *, resume: _Path | None = None, address: str | None = None,
           num_cpus: int | None = None, batch: int | None = None, task_cpus: int = 1, threads: int | None = None,
           quiet: bool = False, **flags: Any) -> tuple[yaks.Evolution, Timing]:
    """One run of ``yaks-rs evolve`` (``flags`` are its, as ``yaks.Evolution`` keywords), each
    generation's evaluations in Ray tasks of ``batch`` individuals (default: the population
    shared evenly over the cluster's CPUs), each task taking ``task_cpus`` CPUs and
    evaluating on ``threads`` threads (default ``task_cpus``; as ``evolve --threads``, the
    run is the same for any number). Connects to the cluster at ``address`` (None: the one
    ``RAY_ADDRESS`` names, else a local one of ``num_cpus`` CPUs, default all) before
    anything is written. ``resume``: a run folder to go on with from its checkpoint instead
    (as ``yaks-rs evolve --resume``; of ``flags`` only ``generations`` counts, and ``world``
    is not used). Returns (``yaks.Evolution``, ``Timing``)."""
    threads = task_cpus if threads is None else threads
    if address is not None:
        _init(address, num_cpus)  # a cluster that is not there must leave no run folder behind
    if resume is not None:
        evo = yaks.Evolution.resume(resume, generations=flags.get("generations"))
        world = evo.world_copy
    elif world is None:
        raise ValueError("give a world file, or a run folder to resume")
    else:
        evo = yaks.Evolution(world, out, **flags)  # bad flags fail before Ray starts
    ray = _init(address, num_cpus)
    slots = max(1, int(ray.cluster_resources().get("CPU", 1)) // task_cpus)
    evaluate_task = ray.remote(num_cpus=task_cpus)(_evaluate_batch)
    post_task = ray.remote(num_cpus=task_cpus)(_post_batch)
    data = pathlib.Path(evo.world_copy).read_bytes()
    name = str(world)
    data_ref = ray.put(data)
    post_options = evo.post_options
    timing = Timing(slots)
    say = (lambda *a: None) if quiet else print
    say(f"evolving {world} on Ray ({slots} task slots of {task_cpus} CPU) -> {evo.dir}")
    began = time.perf_counter()
    while not evo.done:
        t = time.perf_counter()
        genomes = evo.ask()
        n = len(genomes)
        size = batch or math.ceil(n / slots)
        options = evo.evaluate_options
        parts = ray.get([evaluate_task.remote(data_ref, name, genomes[a:b], a, options, threads)
                         for a, b in _batches(n, size)])
        fitness = np.concatenate([f for f, _ in parts])
        busy = sum(s for _, s in parts)
        picked = evo.candidates(fitness)
        scores: _Scores | None = None
        if picked:
            chosen = genomes[picked]
            k = math.ceil(len(chosen) / slots)
            posts = ray.get([post_task.remote(data_ref, name, chosen[a:b], post_options, threads)
                             for a, b in _batches(len(chosen), k)])
            scores = np.concatenate([s for s, _ in posts])
            busy += sum(s for _, s in posts)
        row = evo.tell(fitness, scores)
        timing.wall_s.append(time.perf_counter() - t)
        timing.busy_s.append(busy)
        say(f"generation {row['generation']}/{evo.generations}: best {row['best']:.4f}  mean {row['mean']:.4f} "
            f"({row['seconds']:.2f} s)")
    best = evo.finish()
    if best is not None:
        print(f"done in {time.perf_counter() - began:.1f} s: champion score {best[1]:.4f} (generation {best[2]}), "
              f"written to {pathlib.Path(evo.dir) / 'best.net'}")
    return evo, timing


def evolve_here(world: _Path, out: _Path | None = None, *, threads: int | None = None,
                **flags: Any) -> yaks.Evolution:
    """The same run without Ray: ``yaks.Evolution`` with ``yaks.evaluate`` on this machine
    (``threads`` threads, default all cores). Returns the finished ``yaks.Evolution``."""
    evo = yaks.Evolution(world, out, **flags)
    post_options = evo.post_options
    while not evo.done:
        genomes = evo.ask()
        fitness = yaks.evaluate(evo.world, genomes, threads=threads, **evo.evaluate_options)
        picked = evo.candidates(fitness)
        scores = yaks.post_evaluate(evo.world, genomes[picked], threads=threads, **post_options) if picked else None
        evo.tell(fitness, scores)
    evo.finish()
    return evo


def _sweep_run(world: str, out: str, threads: int, flags: dict[str, Any]) -> tuple[int, str, float | None]:
    evo = evolve_here(world, out, threads=threads, **flags)
    best = evo.best
    return flags["seed"], str(evo.dir), None if best is None else best[1]


def sweep(world: _Path, seeds: Sequence[int], out: _Path | None = None, *, address: str | None = None,
          num_cpus: int | None = None, task_cpus: int = 1, threads: int | None = None,
          **flags: Any) -> list[tuple[int, str, float | None]]:
    """Independent runs, one Ray task each (``task_cpus`` CPUs, ``threads`` threads, default
    ``task_cpus``): seed ``s`` in
    ``OUT/NAME`` where NAME is the CLI's default run folder name (``out`` None: ``runs``, as
    the CLI). Returns [(seed, run folder, champion score)] in the order of ``seeds``."""
    ray = _init(address, num_cpus)
    parent = pathlib.Path("runs" if out is None else out)
    task = ray.remote(num_cpus=task_cpus)(_sweep_run)
    world = str(pathlib.Path(world))
    jobs = []
    for s in seeds:
        folder = parent / pathlib.Path(yaks.default_run_folder(world, s, flags.get("experiment"), flags.get("robots", 1))).name
        jobs.append(task.remote(world, str(folder), task_cpus if threads is None else threads, {**flags, "seed": s}))
    done: list[tuple[int, str, float | None]] = ray.get(jobs)
    return done


def parse_seeds(text: str) -> list[int]:
    """``1..4`` (inclusive), ``1,3,7`` or a mix: ``1..3,10``."""
    seeds: list[int] = []
    for part in text.split(","):
        part = part.strip()
        if ".." in part:
            a, b = part.split("..", 1)
            lo, hi = int(a), int(b)
            if hi < lo:
                raise ValueError(f"empty seed range {part}")
            seeds.extend(range(lo, hi + 1))
        elif part:
            seeds.append(int(part))
    if not seeds:
        raise ValueError("no seeds")
    return seeds


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m yaks.ray_evolve",
        description="yaks-rs evolve with each generation's evaluations spread over Ray workers; the run folder "
                    "is the CLI's with the same flags (see `yaks-rs evolve --help` for them).")
    p.add_argument("world", nargs="?", help="the world file (Yaks-style or KSim 2.0)")
    p.add_argument("--resume", metavar="DIR",
                   help="go on with the run in DIR from its checkpoint (no WORLD; --generations may lengthen it)")
    p.add_argument("--address", help="the Ray cluster (default: the one running, else a local one)")
    p.add_argument("--num-cpus", type=int, help="CPUs of the local Ray started without --address (default: all)")
    p.add_argument("--batch", type=int, help="individuals per Ray task (default: the population over the CPUs)")
    p.add_argument("--task-cpus", type=int, default=1, help="CPUs per task (default 1)")
    p.add_argument("--threads", type=int,
                   help="evaluation threads of each task (default: --task-cpus); the run is the same for any number")
    p.add_argument("--seeds", help="a seed sweep: one whole run per seed, each a Ray task (1..8, or 1,4,9)")
    p.add_argument("--out", help="run folder (with --seeds: the folder of the runs); default: the CLI's")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress lines")
    p.add_argument("--timing", action="store_true",
                   help="print the mean time per generation, its evaluation part and the rest (Ray overhead)")
    p.add_argument("--experiment", choices=["avoid-walls", "maze", "aggregation", "flock"])
    p.add_argument("--population", type=int, help="population size (default 150)")
    p.add_argument("--generations", type=int, help="generations to run (default 150)")
    for flag, kind in [("elites", int), ("crossover", float), ("mutation", float), ("mutation-rate", float),
                       ("mutation-sigma", float), ("init-range", float), ("steps", int), ("trials", int),
                       ("champions", int), ("champion-trials", int), ("steepness", float), ("seed", int),
                       ("max-speed", int), ("motor-noise", float), ("robots", int)]:
        p.add_argument(f"--{flag}", type=kind)
    p.add_argument("--hidden", type=lambda s: [int(h) for h in s.split(",")], help="hidden layer sizes, e.g. 4 or 6,4")
    p.add_argument("--network", choices=["feedforward", "elman", "ctrnn"],
                   help="the kind of network (default feedforward, the paper's)")
    p.add_argument("--normalize", choices=["taken", "max"])
    p.add_argument("--robot", choices=["khepera2", "khepera1"])
    p.add_argument("--ir", choices=["geometric", "sampled"])
    p.add_argument("--wall-table")
    p.add_argument("--cylinder-table")
    p.add_argument("--robot-file", help="the robot of a robot file (not with --robot, --ir, the tables, --motor-noise)")
    p.add_argument("--variation", help="how far each episode's robot strays: none (default), typical, or "
                                       "gain=F,offset=RAW,wheels=F,lag=F")
    p.add_argument("--init-network", metavar="FILE",
                   help="start from this network (.net): generation 0 is it and mutated copies of it")
    return p



def _report(e: Exception) -> str:
    """The error as the CLI prints it: `error: ` and the message, or a located report (a world
    file's `FILE:LINE:COL: error: ...` lines, which label themselves) as it is."""
    text = str(e)
    return text if ": error: " in text.split("\n", 1)[0] else f"error: {text}"

def main(argv: Sequence[str] | None = None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    if args.threads is not None and args.threads < 0:
        parser.error(f"argument --threads: invalid value '{args.threads}': must be a whole number, 0 or more")
    flags = {k: v for k, v in vars(args).items() if k in EVOLVE_FLAGS and v is not None}
    try:
        if (args.world is None) == (args.resume is None):
            raise ValueError("give a world file, or --resume DIR to go on with a run (not both)")
        if args.resume and (args.seeds or set(flags) - {"generations"}):
            raise ValueError("--resume takes only --generations of evolve's flags: the run's config has the rest")
        if args.seeds:
            seeds = parse_seeds(args.seeds)
            for seed, folder, score in sweep(args.world, seeds, args.out, address=args.address,
                                             num_cpus=args.num_cpus, task_cpus=args.task_cpus, threads=args.threads,
                                             **flags):
                print(f"seed {seed}: champion score {score:.4f} in {folder}")
        else:
            _, timing = evolve(args.world, args.out, resume=args.resume, address=args.address, num_cpus=args.num_cpus, batch=args.batch,
                               task_cpus=args.task_cpus, threads=args.threads, quiet=args.quiet, **flags)
            if args.timing:
                wall, busy, overhead = timing.summary()
                print(f"timing: {timing.slots} slots, {wall:.3f} s per generation, evaluation {busy:.3f} s, "
                      f"overhead {overhead:.3f} s")
    except (ValueError, yaks.WorldError, yaks.NetError) as e:
        print(_report(e), file=sys.stderr)
        return 2
    except OSError as e:
        print(_report(e), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    # Through the module by its name, so Ray workers import it rather than receive copies.
    from yaks import ray_evolve

    sys.exit(ray_evolve.main())
