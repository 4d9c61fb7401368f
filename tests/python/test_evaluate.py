"""yaks.evaluate scores genomes bit for bit as `yaks-rs evolve` does."""

import csv
import pathlib
from typing import Any

import numpy as np
import numpy.typing as npt
import pytest

import yaks
from conftest import RunCli


def read_checkpoint(
    path: pathlib.Path
) -> tuple[int, tuple[int, float, npt.NDArray[np.float32]], npt.NDArray[np.float32]]:
    best = None
    population: list[npt.NDArray[np.float32]] = []
    generation = -1
    for line in path.read_text().splitlines():
        words = line.split()
        if words[0] == "generation":
            generation = int(words[1])
        elif words[0] == "best":
            best = (int(words[1]), float(words[2]), np.array(words[3:], dtype=np.float32))
        elif words[0] == "individual":
            population.append(np.array(words[1:], dtype=np.float32))
    assert best is not None, path
    return generation, best, np.array(population)


@pytest.mark.parametrize("world, extra, options", [
    ("avoid-walls.world", [], dict(trials=1)),
    ("maze.world", ["--trials", "2"], dict(trials=2)),
    ("maze.world", ["--robots", "3"], dict(trials=2, robots=3)),  # a team of clones
    # The collective experiments: the world's own, and one named.
    ("aggregation.world", ["--robots", "3"], dict(robots=3, experiment="aggregation")),
    ("flock.world", ["--robots", "3", "--experiment", "flock"], dict(robots=3)),
])
def test_evaluate_equals_the_cli_evolution(root: pathlib.Path, tmp_path: pathlib.Path, run_cli: RunCli,
                                          world: str, extra: list[str], options: dict[str, Any]) -> None:
    """Generation 1 of a CLI run, evaluated by yaks.evaluate, has the statistics the CLI logs
    for it, and the best fitness bit for bit."""
    run = tmp_path / "run"
    path = root / "worlds" / world
    flags = ["--population", "8", "--seed", "4", "--champions", "0", "--steps", "60", *extra]
    run_cli("evolve", path, "--generations", "1", *flags, "--out", run)
    generation, (_, best_before, _), population = read_checkpoint(run / "checkpoint")
    # 8-4-2 networks: 46 weights; the collective experiments read IR and light by default,
    # 16-4-2: 78.
    genes = 78 if world in ("aggregation.world", "flock.world") else 46
    assert generation == 1 and population.shape == (8, genes)
    fitness = yaks.evaluate(yaks.World.load(path), population, seed=4, generation=1, steps=60, **options)
    assert fitness.dtype == np.float64 and fitness.shape == (8,)
    # The same generation, evaluated by the CLI.
    run_cli("evolve", "--resume", run, "--generations", "2")
    with open(run / "log.csv", newline="") as f:
        row = list(csv.DictReader(f))[1]
    assert row["generation"] == "2"
    assert row["best"] == f"{fitness.max():.6f}"
    assert row["mean"] == f"{fitness.mean():.6f}"
    assert row["min"] == f"{fitness.min():.6f}"
    _, (best_generation, best, weights), _ = read_checkpoint(run / "checkpoint")
    assert best == max(best_before, fitness.max())
    if best_generation == 1:
        assert np.array_equal(weights, population[fitness.argmax()])


def test_a_team_with_lamps_and_light_inputs_evaluates_as_the_cli_evolves(root: pathlib.Path, tmp_path: pathlib.Path,
                                                                        run_cli: RunCli) -> None:
    """`inputs`, `robot_lamp` and `robot_lamp_range` are `evolve`'s flags: the same run's
    generation 1, in the CLI and in `yaks.Evolution` + `yaks.evaluate`, has the same best."""
    path = root / "worlds" / "arena.world"
    flags = ["--population", "8", "--seed", "4", "--champions", "0", "--steps", "60", "--robots", "3",
             "--inputs", "both", "--robot-lamp", "0.8", "--robot-lamp-range", "400"]
    run_cli("evolve", path, "--generations", "1", *flags, "--out", tmp_path / "cli")
    evo = yaks.Evolution(path, tmp_path / "py", population=8, generations=1, seed=4, champions=0, steps=60,
                         robots=3, inputs="both", robot_lamp=0.8, robot_lamp_range=400)
    options = evo.evaluate_options
    assert (options["inputs"], options["robot_lamp"], options["robot_lamp_range"]) == ("both", 0.8, 400.0)
    genomes = evo.ask()
    assert genomes.shape == (8, 17 * 4 + 5 * 2), "16 inputs"
    evo.tell(yaks.evaluate(evo.world, genomes, **options))
    evo.finish()
    assert (tmp_path / "py" / "config").read_text() == (tmp_path / "cli" / "config").read_text().replace(
        str(tmp_path / "cli"), str(tmp_path / "py"))
    assert (tmp_path / "py" / "best.net").read_text() == (tmp_path / "cli" / "best.net").read_text()
    assert "inputs both\n" in (tmp_path / "py" / "best.net").read_text()
    with pytest.raises(ValueError, match="inputs must be"):
        yaks.evaluate(evo.world, genomes, inputs="sonar")


def test_any_batch_split_and_thread_count_give_the_same(root: pathlib.Path) -> None:
    world = yaks.World.load(root / "worlds" / "avoid-walls.world")
    genomes = np.random.default_rng(1).uniform(-1, 1, (12, 46))
    whole = yaks.evaluate(world, genomes, seed=3, generation=2)
    parts = np.concatenate(
        [yaks.evaluate(world, genomes[:5], seed=3, generation=2, threads=1),
         yaks.evaluate(world, genomes[5:], seed=3, generation=2, first_individual=5)]
    )
    assert np.array_equal(whole, parts)
    assert len(set(whole.tolist())) > 1


def test_shape_errors(root: pathlib.Path) -> None:
    world = yaks.World.load(root / "worlds" / "avoid-walls.world")
    with pytest.raises(ValueError, match="46"):
        yaks.evaluate(world, np.zeros((2, 45)))
    assert yaks.evaluate(world, np.zeros((0, 46))).shape == (0,)
    with pytest.raises(ValueError, match="experiment"):
        yaks.evaluate(world, np.zeros((1, 46)), experiment="fly")


def test_a_run_grown_from_a_network_is_the_clis(root: pathlib.Path, tmp_path: pathlib.Path, run_cli: RunCli) -> None:
    """`init_network` is `evolve --init-network`: generation 0 is the network and mutated
    copies of it, the folder keeps its copy, and the run is the CLI's; a network of another
    shape is refused with the flags that fit it."""
    path = root / "worlds" / "avoid-walls.world"
    net = root / "tests" / "data" / "avoid-walls-champion.net"
    flags = ["--population", "6", "--seed", "4", "--champions", "0", "--steps", "40"]
    run_cli("evolve", path, "--generations", "1", *flags, "--init-network", net, "--out", tmp_path / "cli")
    evo = yaks.Evolution(path, tmp_path / "py", population=6, generations=1, seed=4, champions=0, steps=40,
                         init_network=net)
    genomes = evo.ask()
    assert np.array_equal(genomes[0], yaks.Network.load(net).weights)
    assert not any(np.array_equal(g, genomes[0]) for g in genomes[1:])
    evo.tell(yaks.evaluate(evo.world, genomes, **evo.evaluate_options))
    evo.finish()
    assert (tmp_path / "py" / "init.net").read_bytes() == net.read_bytes()
    assert (tmp_path / "py" / "best.net").read_text() == (tmp_path / "cli" / "best.net").read_text()
    with pytest.raises(ValueError, match="give --hidden 4 to evolve from it"):
        yaks.Evolution(path, tmp_path / "never", hidden=[6], init_network=net)
    assert not (tmp_path / "never").exists()
