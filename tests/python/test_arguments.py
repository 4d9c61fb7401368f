"""Every value the CLI refuses for an option Python also takes is refused by Python with a
`ValueError` giving the same reason: the checks are the core's, shared by both (the CLI prints
`error: ` before its message; a refused flag value is worded `invalid value 'V' for '--flag
<FLAG>': WHY`, a refused keyword `invalid value 'V' for 'keyword': WHY`)."""

import math
import pathlib
from collections.abc import Callable

import numpy as np
import pytest

import yaks
from conftest import RunCli

WORLD = "worlds/avoid-walls.world"
NET = "tests/data/avoid-walls-champion.net"
GENES = 46
GENOMES = np.zeros((2, GENES), dtype=np.float32)


# A call that should be refused, given the world: each a lambda, so mypy checks its keywords.
# An Evolution's folder "never-written" is never written: every case is refused before the
# folder exists (checked below).
Call = Callable[[yaks.World], object]


def evolve(*flags: str) -> list[str]:
    return ["evolve", WORLD, "--generations", "1", *flags]


def run(*flags: str) -> list[str]:
    return ["run", WORLD, NET, *flags]


# (Python call, the CLI command refusing the same value, the reason both give)
SAME_AS_CLI: dict[str, tuple[Call, list[str], str]] = {
    "steps=0": (lambda w: yaks.evaluate(w, GENOMES, steps=0),
                evolve("--steps", "0"), "--steps, --trials and --champion-trials must be at least 1"),
    "trials=0": (lambda w: yaks.evaluate(w, GENOMES, trials=0),
                 evolve("--trials", "0"), "--steps, --trials and --champion-trials must be at least 1"),
    "post steps=0": (lambda w: yaks.post_evaluate(w, GENOMES, champion_trials=1, steps=0),
                     evolve("--steps", "0"), "must be at least 1"),
    "champion_trials=0": (lambda w: yaks.post_evaluate(w, GENOMES, champion_trials=0),
                          evolve("--champion-trials", "0"), "must be at least 1"),
    "champion_trials big": (lambda w: yaks.post_evaluate(w, GENOMES, champion_trials=10_001),
                            evolve("--champion-trials", "10001"),
                            "--champion-trials 10001 is more than the limit of 10000"),
    "trials big": (lambda w: yaks.evaluate(w, GENOMES, trials=10_001),
                   evolve("--trials", "10001"), "--trials 10001 is more than the limit of 10000"),
    "hidden big": (lambda w: yaks.evaluate(w, GENOMES, hidden=[100_001]),
                   evolve("--hidden", "100001"), "--hidden 100001 is more than the limit"),
    "steepness=0": (lambda w: yaks.evaluate(w, GENOMES, steepness=0.0),
                    evolve("--steepness", "0"), "--steepness must be positive, not 0"),
    "steepness=nan": (lambda w: yaks.evaluate(w, GENOMES, steepness=math.nan),
                      evolve("--steepness", "NaN"), "--steepness must be positive, not NaN"),
    "robots=0": (lambda w: yaks.evaluate(w, GENOMES, robots=0), evolve("--robots", "0"), "must be 1..=100000, not 0"),
    "robots big": (lambda w: yaks.post_evaluate(w, GENOMES, champion_trials=1, robots=100_001),
                   evolve("--robots", "100001"), "must be 1..=100000, not 100001"),
    "max_speed=0": (lambda w: yaks.evaluate(w, GENOMES, max_speed=0),
                    evolve("--max-speed", "0"), "full speed must be 1 to 127 pulse units, not 0"),
    "max_speed=200": (lambda w: yaks.Simulator(w, max_speed=200), run("--max-speed", "200"),
                      "full speed must be 1 to 127 pulse units, not 200"),
    "motor_noise=1": (lambda w: yaks.evaluate(w, GENOMES, motor_noise=1.0),
                      evolve("--motor-noise", "1"), "motor noise must be in [0, 1), not 1"),
    "motor_noise<0": (lambda w: yaks.Simulator(w, motor_noise=-0.5),
                      run("--motor-noise=-0.5"), "motor noise must be in [0, 1), not -0.5"),
    "population=0": (lambda w: yaks.Evolution(WORLD, "never-written", population=0),
                     evolve("--population", "0"), "the population must have at least 1 individual"),
    "elites": (lambda w: yaks.Evolution(WORLD, "never-written", population=4, elites=5),
               evolve("--population", "4", "--elites", "5"),
               "5 elites do not fit in a population of 4"),
    "batch steps=0": (lambda w: yaks.BatchSimulator(w, 2, steps=0),
                      evolve("--steps", "0"), "--steps, --trials and --champion-trials must be at least 1"),
    "evolution steps=0": (lambda w: yaks.Evolution(WORLD, "never-written", steps=0),
                          evolve("--steps", "0"), "must be at least 1"),
    "evolution robots=0": (lambda w: yaks.Evolution(WORLD, "never-written", robots=0),
                           evolve("--robots", "0"), "must be 1..=100000, not 0"),
    "start=99": (lambda w: yaks.Simulator(w, start=99),
                 run("--start", "99"), "start 99 does not exist: the world has 6 starts, numbered 0 to 5"),
}


def reason(message: str) -> str:
    """What is wrong, without the words that name the option (`invalid value 'V' for 'x': `,
    `motor_noise: `, `genome 0: `), which a keyword and a flag spell differently."""
    return message.split(": ")[-1]


@pytest.mark.parametrize("case", SAME_AS_CLI, ids=list(SAME_AS_CLI))
def test_python_refuses_what_the_cli_refuses_with_its_words(root: pathlib.Path, run_cli: RunCli,
                                                             monkeypatch: pytest.MonkeyPatch, case: str) -> None:
    monkeypatch.chdir(root)
    call, args, why = SAME_AS_CLI[case]
    world = yaks.World.load(WORLD)
    with pytest.raises(ValueError) as python:
        call(world)
    message = str(python.value)
    assert why in message
    cli = run_cli(*args, "--out", "never-written", check=False) if args[0] == "evolve" else run_cli(*args, check=False)
    assert cli.returncode == 2, cli.stderr
    first = cli.stderr.splitlines()[0]
    assert first.startswith("error: ") and reason(message) in first, (message, first)
    assert not (root / "never-written").exists()


# A whole number out of its type's range is a ValueError saying what is allowed, not an
# OverflowError; the CLI refuses the same value of its flag with the same reason.
U64 = "must be a whole number from 0 to 18446744073709551615"
WHOLE: dict[str, tuple[Call, str, list[str] | None]] = {
    "evaluate steps": (lambda w: yaks.evaluate(w, GENOMES, steps=-1),
                       "invalid value '-1' for 'steps': " + U64, evolve("--steps=-1")),
    "evaluate seed": (lambda w: yaks.evaluate(w, GENOMES, seed=-3),
                      "invalid value '-3' for 'seed': " + U64, evolve("--seed=-3")),
    "evaluate seed 2**64": (lambda w: yaks.evaluate(w, GENOMES, seed=2**64),
                            "invalid value '18446744073709551616' for 'seed': " + U64, None),
    "evaluate trials": (lambda w: yaks.evaluate(w, GENOMES, trials=-1),
                        "invalid value '-1' for 'trials': must be a whole number from 0 to 4294967295",
                        evolve("--trials=-1")),
    "evaluate hidden": (lambda w: yaks.evaluate(w, GENOMES, hidden=[-4]),
                        "invalid value '-4' for 'hidden'", evolve("--hidden=-4")),
    "evaluate robots": (lambda w: yaks.evaluate(w, GENOMES, robots=-1),
                        "invalid value '-1' for 'robots'", evolve("--robots=-1")),
    "evaluate threads": (lambda w: yaks.evaluate(w, GENOMES, threads=-2),
                         "invalid value '-2' for 'threads'", evolve("--threads=-2")),
    "evaluate generation": (lambda w: yaks.evaluate(w, GENOMES, generation=-1),
                            "invalid value '-1' for 'generation'", None),
    "evaluate max_speed": (lambda w: yaks.evaluate(w, GENOMES, max_speed=2**40),
                           "invalid value '1099511627776' for 'max_speed'", None),
    "post champion_trials": (lambda w: yaks.post_evaluate(w, GENOMES, champion_trials=-1),
                             "invalid value '-1' for 'champion_trials'",
                             evolve("--champion-trials=-1")),
    "simulator seed": (lambda w: yaks.Simulator(w, seed=-1), "invalid value '-1' for 'seed': " + U64, run("--seed=-1")),
    "simulator start": (lambda w: yaks.Simulator(w, start=-1), "invalid value '-1' for 'start'", run("--start=-1")),
    "batch count": (lambda w: yaks.BatchSimulator(w, -1), "invalid value '-1' for 'count'", None),
    "evolution population": (lambda w: yaks.Evolution(WORLD, "never-written", population=-5),
                             "invalid value '-5' for 'population'", evolve("--population=-5")),
    "evolution generations": (lambda w: yaks.Evolution(WORLD, "never-written", generations=-1),
                              "invalid value '-1' for 'generations'", None),
    "network layers": (lambda w: yaks.Network([8, -4, 2], [0.0] * 46), "invalid value '-4' for 'layers'", None),
    "network seed": (lambda w: yaks.Network([8, 2], [0.0] * 18, seed=-1), "invalid value '-1' for 'seed'", None),
}


@pytest.mark.parametrize("case", WHOLE, ids=list(WHOLE))
def test_a_whole_number_out_of_range_is_a_value_error(root: pathlib.Path, run_cli: RunCli,
                                                      monkeypatch: pytest.MonkeyPatch, case: str) -> None:
    monkeypatch.chdir(root)
    call, why, args = WHOLE[case]
    with pytest.raises(ValueError) as e:
        call(yaks.World.load(WORLD))
    assert why in str(e.value)
    if args is not None:
        cli = run_cli(*args, check=False)
        assert cli.returncode == 2 and cli.stderr.startswith("error: invalid value"), cli.stderr
        if "': must be" in why:
            assert why.split("': ", 1)[1] in cli.stderr.splitlines()[0], (why, cli.stderr)


def test_nan_genomes_and_weights_are_refused(root: pathlib.Path) -> None:
    world = yaks.World.load(root / WORLD)
    genomes = np.zeros((3, GENES), dtype=np.float32)
    genomes[2, 5] = math.nan
    with pytest.raises(ValueError, match=r"^genome 2: weight 5 is NaN; weights must be finite numbers$"):
        yaks.evaluate(world, genomes)
    genomes[2, 5] = math.inf
    with pytest.raises(ValueError, match=r"^genome 2: weight 5 is inf; weights must be finite numbers$"):
        yaks.post_evaluate(world, genomes, champion_trials=1)
    with pytest.raises(ValueError, match=r"^weight 0 is NaN; weights must be finite numbers$"):
        yaks.Network([8, 2], [math.nan] + [0.0] * 17)


@pytest.mark.parametrize("left,right", [(math.nan, math.nan), (0.1, math.inf), (-math.inf, 0.0)])
def test_wheel_speeds_that_are_not_numbers_are_refused(root: pathlib.Path, left: float, right: float) -> None:
    world = yaks.World.load(root / WORLD)
    sim = yaks.Simulator(world, start=0)
    before = sim.pose
    with pytest.raises(ValueError, match=r"^wheel speeds must be finite numbers, not \("):
        sim.step(left, right)
    assert sim.pose == before and sim.steps == 0
    sims = yaks.BatchSimulator(world, 2, start=0)
    with pytest.raises(ValueError, match=r"^actions row 1: wheel speeds must be finite numbers"):
        sims.step(np.array([[0.1, 0.1], [left, right]]))
    assert sims.steps_taken == [0, 0]
