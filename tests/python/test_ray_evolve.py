"""yaks.Evolution and yaks.ray_evolve write the run folder of `yaks-rs evolve` with the same
flags: the same files byte for byte (log.csv but for its seconds column), however the
evaluations are split, on this machine or over Ray workers."""

import pathlib
from collections.abc import Iterator
from typing import Any
import subprocess
import sys
from types import ModuleType

import numpy as np
import pytest

import yaks
from conftest import RunCli
from yaks import ray_evolve


# Small runs: the maze (post-evaluated champions, two trials, moving zones) and avoid-walls.
RUNS: dict[str, tuple[str, dict[str, Any]]] = {
    "maze": ("maze.world", dict(population=10, generations=3, steps=60, seed=5)),
    "avoid-walls": ("avoid-walls.world", dict(population=9, generations=3, steps=50, seed=2, champions=3)),
    # A team of three clones per evaluation (`evolve --robots 3`).
    "maze-team": ("maze.world", dict(population=8, generations=3, steps=40, seed=3, robots=3)),
    # The robot of a robot file (`evolve --robot-file`), kept in the run folder; Ray's workers
    # get its bytes.
    "robot-file": ("avoid-walls.world", dict(population=8, generations=3, steps=40, seed=6, champions=2,
                                              robot_file="tests/data/uneven.robot")),
    # ... and each episode's robot strayed from it (`evolve --variation typical`): Ray's
    # workers get the variation in their options.
    "variation": ("avoid-walls.world", dict(population=8, generations=3, steps=40, seed=7, champions=2,
                                             robot_file="tests/data/uneven.robot", variation="typical")),
}
SAME = ["config", "checkpoint", "best.net", "last.net", "best.svg"]


def cli_flags(flags: dict[str, Any]) -> list[object]:
    return [w for k, v in flags.items() for w in (f"--{k.replace('_', '-')}", v)]


def without_seconds(log: pathlib.Path) -> list[list[str]]:
    rows = [line.split(",") for line in log.read_text().splitlines()]
    assert rows[0][6] == "seconds"
    return [r[:6] + r[7:] for r in rows]


def assert_same_run(cli_dir: pathlib.Path, other: pathlib.Path) -> None:
    for name in SAME:
        assert (other / name).read_bytes() == (cli_dir / name).read_bytes(), name
    for robot in cli_dir.glob("*.robot"):  # the copy of the robot file, if the run has one
        assert (other / robot.name).read_bytes() == robot.read_bytes(), robot.name
    assert without_seconds(other / "log.csv") == without_seconds(cli_dir / "log.csv")
    assert len(without_seconds(cli_dir / "log.csv")) == 4


@pytest.fixture(scope="module")
def cli_runs(root: pathlib.Path, run_cli: RunCli, tmp_path_factory: pytest.TempPathFactory) -> dict[str, pathlib.Path]:
    """Each run, by the CLI, with the world given by the same path as below."""
    out = {}
    for name, (world, flags) in RUNS.items():
        d = tmp_path_factory.mktemp("cli") / name
        run_cli("evolve", f"worlds/{world}", *cli_flags(flags), "--out", d)
        out[name] = d
    return out


@pytest.mark.parametrize("name", RUNS)
def test_stepwise_evolution_in_odd_batches_is_the_cli_run(
    root: pathlib.Path, cli_runs: dict[str, pathlib.Path], tmp_path: pathlib.Path, monkeypatch: pytest.MonkeyPatch,
    name: str,
) -> None:
    monkeypatch.chdir(root)
    world, flags = RUNS[name]
    evo = yaks.Evolution(f"worlds/{world}", tmp_path / "run", **flags)
    assert evo.world_copy == tmp_path / "run" / world
    while not evo.done:
        genomes = evo.ask()
        options = evo.evaluate_options
        fitness = np.concatenate([
            yaks.evaluate(evo.world, genomes[a:b], first_individual=a, threads=1, **options)
            for a, b in [(0, 4), (4, 5), (5, len(genomes))]
        ])
        picked = evo.candidates(fitness)
        assert len(picked) == min(flags.get("champions", 5), len(genomes))
        assert fitness[picked[0]] == fitness.max()
        scores = np.concatenate([yaks.post_evaluate(evo.world, genomes[[i]], **evo.post_options) for i in picked])
        row = evo.tell(fitness, scores)
        assert row["best"] == fitness.max() and row["champion"] == scores.max()
    best = evo.finish()
    assert best is not None and best[2] >= 1
    assert_same_run(cli_runs[name], tmp_path / "run")


def test_evolution_refuses_what_evolve_refuses(
    root: pathlib.Path, tmp_path: pathlib.Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(root)
    evo = yaks.Evolution("worlds/maze.world", tmp_path / "run", population=4, generations=1, steps=10)
    with pytest.raises(ValueError, match="post-evaluates"):
        evo.tell(np.zeros(4))
    with pytest.raises(ValueError, match="3 fitness values for 4"):
        evo.candidates(np.zeros(3))
    with pytest.raises(ValueError, match="finish once"):
        evo.finish()
    with pytest.raises(ValueError, match="already holds a run"):
        yaks.Evolution("worlds/maze.world", tmp_path / "run")
    with pytest.raises(ValueError, match="mutation"):
        yaks.Evolution("worlds/maze.world", tmp_path / "other", mutation=2.0)
    with pytest.raises(ValueError, match="must be 1..="):
        yaks.Evolution("worlds/maze.world", tmp_path / "other", robots=0)
    with pytest.raises(yaks.WorldError):
        yaks.Evolution(tmp_path / "nowhere.world", tmp_path / "third")
    assert yaks.default_run_folder("worlds/maze.world", 3).as_posix() == "runs/maze-3"
    assert yaks.default_run_folder("worlds/maze.world", 3, robots=3).as_posix() == "runs/maze-team3-3"
    # Sizes that would not fit in memory are refused before anything is written, as evolve refuses them.
    sizes: list[dict[str, Any]] = [dict(population=10**9), dict(hidden=[10**8]), dict(champion_trials=10**9)]
    for size in sizes:
        with pytest.raises(ValueError, match="more than the limit of"):
            yaks.Evolution("worlds/maze.world", tmp_path / "big", **size)
        assert not (tmp_path / "big").exists()
    assert ray_evolve.parse_seeds("1..3,7") == [1, 2, 3, 7]


@pytest.fixture(scope="module")
def ray_cluster() -> Iterator[ModuleType]:
    """A local Ray of two worker slots for the module (its start takes seconds)."""
    ray = pytest.importorskip("ray")
    ray.init(num_cpus=2, include_dashboard=False, logging_level="WARNING", log_to_driver=False)
    yield ray
    ray.shutdown()


@pytest.mark.parametrize("name", RUNS)
def test_ray_evolution_is_the_cli_run(
    root: pathlib.Path, cli_runs: dict[str, pathlib.Path], ray_cluster: ModuleType, tmp_path: pathlib.Path,
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], name: str,
) -> None:
    monkeypatch.chdir(root)
    world, flags = RUNS[name]
    # The command line, with its default batches (one per slot)...
    argv = [f"worlds/{world}", *map(str, cli_flags(flags)), "--out", str(tmp_path / "a"), "--timing"]
    assert ray_evolve.main(argv) == 0
    out = capsys.readouterr().out
    assert "on Ray (2 task slots" in out and "timing: 2 slots" in out
    assert_same_run(cli_runs[name], tmp_path / "a")
    # ... and batches of 2 individuals: 5 tasks per generation on the 2 slots.
    evo, timing = ray_evolve.evolve(f"worlds/{world}", tmp_path / "b", batch=2, quiet=True, **flags)
    assert evo.done and len(timing.wall_s) == 3
    assert_same_run(cli_runs[name], tmp_path / "b")


def test_an_interrupted_run_resumed_on_ray_is_the_cli_run(
    root: pathlib.Path, cli_runs: dict[str, pathlib.Path], ray_cluster: ModuleType, tmp_path: pathlib.Path,
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str],
) -> None:
    """A run stopped after its first generation (the object dropped, as by a crash) and taken
    up again with `--resume` ends exactly as the uninterrupted CLI run."""
    monkeypatch.chdir(root)
    world, flags = RUNS["maze"]
    evo = yaks.Evolution(f"worlds/{world}", tmp_path / "r", **flags)
    genomes = evo.ask()
    fitness = yaks.evaluate(evo.world, genomes, **evo.evaluate_options)
    picked = evo.candidates(fitness)
    evo.tell(fitness, yaks.post_evaluate(evo.world, genomes[picked], **evo.post_options))
    del evo
    # A log row written after the checkpoint, as a crash between the two leaves it.
    with open(tmp_path / "r" / "log.csv", "a") as log:
        log.write("2,9,9,9,9,9,9,9\n")
    assert ray_evolve.main(["--resume", str(tmp_path / "r"), "-q"]) == 0
    assert_same_run(cli_runs["maze"], tmp_path / "r")
    assert ray_evolve.main(["--resume", str(tmp_path / "r"), "--seed", "3"]) == 2
    assert "only --generations" in capsys.readouterr().err
    with pytest.raises(ValueError, match="not a run folder"):
        yaks.Evolution.resume(tmp_path / "nothing")


def test_ray_seed_sweep_runs_are_the_cli_runs(
    root: pathlib.Path, run_cli: RunCli, ray_cluster: ModuleType, tmp_path: pathlib.Path,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """`python -m yaks.ray_evolve --seeds`: each seed a Ray task, each run the CLI's."""
    flags = dict(population=6, generations=2, steps=40, champions=2)
    p = subprocess.run([sys.executable, "-m", "yaks.ray_evolve", "worlds/avoid-walls.world", "--seeds", "3..5",
                        "--num-cpus", "2", "--out", tmp_path / "sweep", *map(str, cli_flags(flags))],
                       cwd=root, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    lines = p.stdout.splitlines()
    assert [line.split(":")[0] for line in lines] == ["seed 3", "seed 4", "seed 5"]
    for seed, line in zip([3, 4, 5], lines):
        folder = tmp_path / "sweep" / f"avoid-walls-{seed}"
        assert line.endswith(f" in {folder}")
        cli = tmp_path / f"cli-{seed}"
        run_cli("evolve", "worlds/avoid-walls.world", *cli_flags({**flags, "seed": seed}), "--out", cli)
        for name in SAME:
            assert (folder / name).read_bytes() == (cli / name).read_bytes()
        score = float(line.split("champion score ")[1].split()[0])
        assert yaks.Network.load(cli / "best.net").fitness == pytest.approx(score, abs=5e-5)


def test_bad_flags_exit_2(
    root: pathlib.Path, monkeypatch: pytest.MonkeyPatch, tmp_path: pathlib.Path, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.chdir(root)
    assert ray_evolve.main(["worlds/maze.world", "--mutation", "3", "--out", str(tmp_path / "r")]) == 2
    assert "error:" in capsys.readouterr().err
    assert ray_evolve.main(["worlds/maze.world", "--robots", "0", "--out", str(tmp_path / "r")]) == 2
    assert "must be 1..=" in capsys.readouterr().err
