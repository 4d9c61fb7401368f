#!/usr/bin/env python3
"""CMA-ES (the `cma` package) instead of the paper's GA on the avoid-walls task, every
population scored by `yaks.evaluate` (Rust, all cores, the CLI's fitness and episode seeds).

    pip install cma
    python python/examples/cma_avoid_walls.py [--world worlds/avoid-walls.world] [--iterations 60]
                                              [--popsize 40] [--seed 1] [--out cma-best.net]

The best network is written as a `.net` file: `yaks-rs run WORLD cma-best.net` replays it, and
`yaks-rs drive --port PORT cma-best.net` runs it on a robot. CMA-ES minimises, so it is given
the negated fitness; each iteration's episodes are seeded like a generation of `yaks-rs evolve
--seed SEED` (iteration i = generation i).
"""

import argparse

import cma
import numpy as np

import yaks

GENES = (8 + 1) * 4 + (4 + 1) * 2  # the 8-4-2 network of the paper: 46 weights and biases


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--world", default="worlds/avoid-walls.world")
    p.add_argument("--iterations", type=int, default=60)
    p.add_argument("--popsize", type=int, default=40)
    p.add_argument("--sigma", type=float, default=0.5, help="CMA-ES initial step size")
    p.add_argument("--steps", type=int, default=200, help="step limit of an episode (the paper's 200)")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--out", default="cma-best.net")
    args = p.parse_args()

    world = yaks.World.load(args.world)
    es = cma.CMAEvolutionStrategy(np.zeros(GENES), args.sigma,
                                  {"popsize": args.popsize, "seed": args.seed, "verbose": -9})
    best, best_fitness = None, -np.inf
    for i in range(args.iterations):
        genomes = np.array(es.ask())
        fitness = yaks.evaluate(world, genomes, experiment="avoid-walls", seed=args.seed, generation=i,
                                steps=args.steps)
        es.tell(list(genomes), list(-fitness))
        if fitness.max() > best_fitness:
            best, best_fitness = genomes[fitness.argmax()], float(fitness.max())
        print(f"iteration {i + 1}/{args.iterations}: best {fitness.max():.4f}  mean {fitness.mean():.4f}")
    assert best is not None, "no iteration ran"
    net = yaks.Network([8, 4, 2], best.tolist(), experiment="avoid-walls", world=args.world, seed=args.seed,
                       fitness=best_fitness)
    net.save(args.out)
    print(f"best fitness {best_fitness:.4f}, written to {args.out}")


if __name__ == "__main__":
    main()
