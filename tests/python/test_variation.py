"""variation= means what `evolve --variation` means: each episode's robot strays from the one
described (here the robot file tests/data/uneven.robot), drawn from the episode's seed. An
Evolution keeps it in its config as the CLI does, resuming a CLI run keeps it, and a bad
string is refused with the CLI's words."""

import pathlib
from typing import Any
from collections.abc import Callable

import numpy as np
import pytest

import yaks
from conftest import RunCli


ROBOT = "tests/data/uneven.robot"
FLAGS: dict[str, Any] = dict(population=8, generations=3, steps=40, seed=6, champions=2)


def cli_flags(flags: dict[str, object]) -> list[str]:
    return [w for k, v in flags.items() for w in (f"--{k.replace('_', '-')}", str(v))]


def run_files(d: pathlib.Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in d.iterdir() if p.name not in ("log.csv", "fitness.svg")}


def evolve_in_python(evo: yaks.Evolution) -> None:
    while not evo.done:
        genomes = evo.ask()
        fitness = yaks.evaluate(evo.world, genomes, **evo.evaluate_options)
        picked = evo.candidates(fitness)
        scores = yaks.post_evaluate(evo.world, genomes[picked], **evo.post_options) if picked else None
        evo.tell(fitness, scores)
    evo.finish()


def test_an_evolution_with_variation_is_the_cli_run_and_resuming_a_cli_run_keeps_it(
    root: pathlib.Path, run_cli: RunCli, tmp_path: pathlib.Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(root)
    cli = tmp_path / "cli"
    run_cli("evolve", "worlds/avoid-walls.world", *cli_flags(FLAGS), "--robot-file", ROBOT, "--variation", "typical",
            "--out", cli)
    assert "variation = gain=0.15,offset=15,wheels=0.03,lag=0.5\n" in (cli / "config").read_text()

    evo = yaks.Evolution("worlds/avoid-walls.world", tmp_path / "py", robot_file=ROBOT, variation="typical", **FLAGS)
    assert evo.config == (cli / "config").read_text()
    assert evo.evaluate_options["variation"] == evo.post_options["variation"] == "gain=0.15,offset=15,wheels=0.03,lag=0.5"
    # The variation is what the workers evaluate with: the same genomes score otherwise without it.
    genomes = evo.ask()
    plain: dict[str, Any] = {**evo.evaluate_options, "variation": None}
    assert not np.array_equal(yaks.evaluate(evo.world, genomes, **evo.evaluate_options),
                              yaks.evaluate(evo.world, genomes, **plain))
    evolve_in_python(evo)
    assert run_files(tmp_path / "py") == run_files(cli)

    # A CLI run of two generations, resumed from Python for the third: the three-generation run.
    part = tmp_path / "part"
    run_cli("evolve", "worlds/avoid-walls.world", *cli_flags({**FLAGS, "generations": 2}), "--robot-file", ROBOT,
            "--variation", "typical", "--out", part)
    evo = yaks.Evolution.resume(part, generations=3)
    assert evo.evaluate_options["variation"] == "gain=0.15,offset=15,wheels=0.03,lag=0.5"
    evolve_in_python(evo)
    assert run_files(part) == run_files(cli)


def test_no_variation_is_left_out_of_the_config_as_the_cli_leaves_it(
    root: pathlib.Path, tmp_path: pathlib.Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(root)
    givens: list[dict[str, Any]] = [{}, dict(variation=None), dict(variation="none")]
    for i, given in enumerate(givens):
        evo = yaks.Evolution("worlds/avoid-walls.world", tmp_path / str(i), population=4, generations=1, **given)
        assert "variation" not in evo.config and evo.evaluate_options["variation"] == "none"


def test_a_bad_variation_is_refused_with_the_cli_message(
    run_cli: RunCli, tmp_path: pathlib.Path, robot_takers: list[Callable[..., object]]
) -> None:
    for bad in ["bogus", "gain=2", "speed=0.1", "lag=x"]:
        p = run_cli("evolve", "worlds/avoid-walls.world", "--variation", bad, "--out", tmp_path / "never", check=False)
        assert p.returncode == 2
        said = p.stderr.strip().splitlines()[0].replace("'--variation <VARIATION>'", "'variation'")
        assert said.startswith(f"error: invalid value '{bad}' for 'variation': ")
        said = said.removeprefix("error: ")
        for make in robot_takers:
            with pytest.raises(ValueError) as e:
                make(variation=bad)
            assert str(e.value) == said
    assert not (tmp_path / "never").exists()
