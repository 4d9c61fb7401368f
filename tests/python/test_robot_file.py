"""robot_file= means what the CLI's --robot-file means: the simulated robot of a robot file
(here tests/data/uneven.robot: sensor floors and gains, unequal wheels, lagging motors, full
speed 8), refused together with the robot's own keywords, with the CLI's messages, and kept
in the run folder of an evolution as `evolve --robot-file` keeps it."""

import csv
import pathlib
import pickle
from collections.abc import Callable, Iterable
from typing import Any

import numpy as np
import numpy.typing as npt
import pytest

import yaks
from conftest import RunCli


ROBOT = "tests/data/uneven.robot"

# The `sim` controller (src/controller/braitenberg.rs), in float32 as there: each wheel is
# the cruise speed plus the readings weighted, summed sensor by sensor, clamped to ±0.5.
CRUISE = np.float32(0.4)
LEFT = np.array([0.3, 0.5, 0.7, -1.6, -1.0, -0.5, 0.0, 0.0], dtype=np.float32)
RIGHT = np.array([-0.5, -1.0, -1.4, 0.7, 0.5, 0.3, 0.0, 0.0], dtype=np.float32)


def braitenberg(readings: npt.ArrayLike) -> tuple[float, float]:
    seen = np.asarray(readings, dtype=np.float32)

    def wheel(weights: npt.NDArray[np.float32]) -> float:
        dot = np.float32(0.0)
        for w, s in zip(weights, seen):
            dot = np.float32(dot + w * s)
        return float(np.clip(np.float32(CRUISE + dot), np.float32(-0.5), np.float32(0.5)))

    return wheel(LEFT), wheel(RIGHT)


def trajectory_rows(sim: yaks.Simulator, steps: int) -> list[dict[str, str]]:
    """The episode driven by the Braitenberg avoider, as `yaks-rs sim --trajectory` rows."""

    def row(step: int, raw: Iterable[int], hit: bool) -> dict[str, str]:
        x, y, heading = sim.pose
        left, right = sim.speed_units
        r = {"step": str(step), "time_s": f"{step * 0.1:.1f}", "x_mm": f"{x:.3f}", "y_mm": f"{y:.3f}",
             "heading_deg": f"{heading:.3f}"}
        r.update({f"ir{k}": str(v) for k, v in enumerate(raw)})
        r.update({"left": str(left), "right": str(right), "hit": str(int(hit)), "zone_visits": str(sim.zone_visits)})
        return r

    readings = sim.reset()
    rows = [row(0, sim.proximity_raw, False)]
    for step in range(1, steps + 1):
        seen = sim.proximity_raw
        readings, hit, _ = sim.step(*braitenberg(readings))
        rows.append(row(step, seen, hit))
    return rows


@pytest.mark.parametrize("world, seed, start", [("avoid-walls.world", 3, 0), ("maze.world", 8, 2)])
def test_a_simulator_with_a_robot_file_is_cli_sim_row_for_row(
    root: pathlib.Path, run_cli: RunCli, tmp_path: pathlib.Path, world: str, seed: int, start: int
) -> None:
    out = tmp_path / "sim.csv"
    run_cli("sim", f"worlds/{world}", "--robot-file", ROBOT, "--seed", seed, "--start", start, "--steps", 300,
            "--trajectory", out)
    with open(out, newline="") as f:
        expected = list(csv.DictReader(f))
    # `sim` moves no zones; the simulator does so only for the maze experiment.
    sim = yaks.Simulator(yaks.World.load(root / "worlds" / world), robot_file=root / ROBOT, seed=seed, start=start,
                         experiment="avoid-walls")
    got = trajectory_rows(sim, 300)
    assert len(got) == len(expected) == 301
    for g, e in zip(got, expected):
        assert g == e, f"step {e['step']}"
    # The robot file is what made them so: full speed 8, and the ideal robot drives elsewhere.
    assert max(abs(int(r["left"])) for r in got) <= 8
    ideal = trajectory_rows(yaks.Simulator(yaks.World.load(root / "worlds" / world), seed=seed, start=start,
                                           experiment="avoid-walls"), 300)
    assert ideal[1:] != got[1:]


def test_max_speed_overrides_the_robot_file_as_on_the_cli(root: pathlib.Path) -> None:
    world = yaks.World.load(root / "worlds" / "avoid-walls.world")
    sim = yaks.Simulator(world, robot_file=root / ROBOT, start=0, max_speed=12)
    sim.step(0.5, 0.5)
    assert sim.speed_units == (12, 12)
    sim = yaks.Simulator(world, robot_file=root / ROBOT, start=0)
    sim.step(0.5, 0.5)
    assert sim.speed_units == (8, 8)


def test_a_batch_robot_is_the_simulator_with_the_robot_file(root: pathlib.Path) -> None:
    world = yaks.World.load(root / "worlds" / "avoid-walls.world")
    batch = yaks.BatchSimulator(world, 2, robot_file=root / ROBOT, start=1)
    sim = yaks.Simulator(world, robot_file=root / ROBOT, start=1, seed=1)
    speeds = np.array([[0.5, 0.3], [0.4, 0.5]], dtype=np.float32)
    for _ in range(30):
        readings, _, _, _ = batch.step(speeds)
        sim_readings, _, _ = sim.step(0.4, 0.5)
        assert readings[1].tolist() == sim_readings.tolist()


def cli_error(run_cli: RunCli, *args: object) -> str:
    """The CLI's first error line, without the `error: ` the CLI prints before every message."""
    p = run_cli(*args, check=False)
    assert p.returncode == 2
    line = p.stderr.strip().splitlines()[0]
    assert line.startswith("error: ")
    return line.removeprefix("error: ")


def test_robot_file_is_refused_with_the_robot_keywords_and_bad_files_say_what_the_cli_says(
    root: pathlib.Path, run_cli: RunCli, tmp_path: pathlib.Path, robot_takers: list[Callable[..., object]]
) -> None:
    givens: list[dict[str, object]] = [dict(robot="khepera1"), dict(ir="geometric"), dict(motor_noise=0.1),
                                       dict(wall_table="w.sample"), dict(cylinder_table="c.sample")]
    for given in givens:
        (name,) = given
        for make in robot_takers:
            with pytest.raises(ValueError, match=f"^the argument 'robot_file' cannot be used with '{name}'$"):
                make(robot_file=root / ROBOT, **given)
    assert not (tmp_path / "never").exists()
    # The CLI refuses the same pairs.
    assert "cannot be used with" in cli_error(run_cli, "sim", "worlds/avoid-walls.world", "--robot-file", ROBOT,
                                              "--motor-noise", "0.1")
    # A file that is not there, and one that is not a robot: the CLI's words, exactly.
    bad = tmp_path / "bad.robot"
    bad.write_text("yaks-robot 1\nbody khepera3\n")
    for path in [tmp_path / "missing.robot", bad]:
        said = cli_error(run_cli, "sim", "worlds/avoid-walls.world", "--robot-file", path)
        for make in robot_takers:
            with pytest.raises(ValueError) as e:
                make(robot_file=path)
            assert str(e.value) == said
    assert "bad.robot:2:6: unknown body" in said


def run_files(d: pathlib.Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in d.iterdir() if p.name not in ("log.csv", "fitness.svg")}


def evolve_in_python(evo: yaks.Evolution, generations: int) -> None:
    while evo.generation < generations:
        genomes = evo.ask()
        fitness = yaks.evaluate(evo.world, genomes, **evo.evaluate_options)
        picked = evo.candidates(fitness)
        scores = yaks.post_evaluate(evo.world, genomes[picked], **evo.post_options) if picked else None
        evo.tell(fitness, scores)


def test_an_evolution_with_a_robot_file_is_the_cli_run_and_keeps_the_robot(
    root: pathlib.Path, run_cli: RunCli, tmp_path: pathlib.Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(root)
    flags: dict[str, Any] = dict(population=8, generations=3, steps=40, seed=6, champions=2)
    cli_flags = [w for k, v in flags.items() for w in (f"--{k.replace('_', '-')}", str(v))]
    cli = tmp_path / "cli"
    run_cli("evolve", "worlds/avoid-walls.world", *cli_flags, "--robot-file", ROBOT, "--out", cli)
    # Two generations, the object dropped (as by a crash), then resumed for the third.
    evo = yaks.Evolution("worlds/avoid-walls.world", tmp_path / "py", robot_file=ROBOT, **flags)
    assert "robot-file = uneven.robot" in evo.config
    assert "max-speed = 8" in evo.config and "motor-noise = 0.03" in evo.config
    # The evaluations get the run's robot whole, as its config holds it.
    assert evo.evaluate_options["robot"] == evo.robot == yaks.Robot(robot_file=ROBOT)
    assert not {"robot_file", "ir", "motor_noise", "max_speed"} & set(evo.evaluate_options)
    evolve_in_python(evo, 2)
    del evo
    evo = yaks.Evolution.resume(tmp_path / "py")
    assert evo.evaluate_options["robot"] == evo.robot == yaks.Robot(robot_file=ROBOT)
    evolve_in_python(evo, 3)
    evo.finish()
    files = run_files(tmp_path / "py")
    assert "uneven.robot" in files and files == run_files(cli)
    # The copy is the robot: a simulator of it is one of the original file.
    w = yaks.World.load(root / "worlds" / "avoid-walls.world")
    a = yaks.Simulator(w, robot_file=tmp_path / "py" / "uneven.robot", start=0, seed=2)
    b = yaks.Simulator(w, robot_file=ROBOT, start=0, seed=2)
    steps = [(a.step(0.5, 0.2), b.step(0.5, 0.2)) for _ in range(20)]
    assert all(ra.tolist() == rb.tolist() and rest_a == rest_b for (ra, *rest_a), (rb, *rest_b) in steps)


def tiny_table() -> str:
    """A small `.sample` table: 8 sensors, 4 orientations, 3 gaps of 5 + 10k mm."""
    rows = ["8 4 3 5 10"]
    for k in range(3):
        rows.append(f"TURN {k}")
        rows += [" ".join(str(0.8 / (k + 1)) if s // 2 == i else "0" for s in range(8)) for i in range(4)]
    return "\n".join(rows + ["END", ""])


def test_a_resumed_evolution_has_the_robot_it_was_created_with(
    root: pathlib.Path, tmp_path: pathlib.Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Sampled IR with its tables (in a folder with a blank) and sensor units, from a robot
    file or from the keywords: `Evolution.robot` and the evaluation options' `robot` are the
    robot the run was created with, after `Evolution.resume` too, and after a pickle."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "my tables").mkdir()
    for name in ["w.sample", "c.sample"]:
        (tmp_path / "my tables" / name).write_text(tiny_table())
    (tmp_path / "sampled.robot").write_text(
        'body khepera1\nmax-speed 9\nir sampled "my tables/w.sample" "my tables/c.sample"\n'
        "sensor-gain 1 1.1 0.9 1 1.05 0.95 1 1\nsensor-offset-raw 30 25 40 35 30 20 15 15\nwheel-gain 1 0.95\n")
    from_file = yaks.Robot(robot_file=tmp_path / "sampled.robot")
    assert from_file.ir == "sampled" and from_file.max_speed == 9
    assert from_file.tables == (tmp_path / "my tables" / "w.sample", tmp_path / "my tables" / "c.sample")
    keywords: dict[str, Any] = dict(robot="khepera1", ir="sampled", max_speed=12, motor_noise=0.02)
    from_keywords = yaks.Robot(wall_table=tmp_path / "my tables" / "w.sample",
                               cylinder_table=tmp_path / "my tables" / "c.sample", **keywords)
    world = root / "worlds" / "avoid-walls.world"
    small: dict[str, Any] = dict(population=6, generations=1, steps=30, champions=0, seed=3)
    cases: list[tuple[str, dict[str, Any], yaks.Robot]] = [("file", dict(robot_file="sampled.robot"), from_file),
             ("keywords", dict(wall_table="my tables/w.sample", cylinder_table="my tables/c.sample", **keywords),
              from_keywords)]
    for out, given, robot in cases:
        evo = yaks.Evolution(world, tmp_path / out, **small, **given)
        assert evo.robot == robot and evo.evaluate_options["robot"] == robot, out
        evolve_in_python(evo, 1)
        del evo
        evo = yaks.Evolution.resume(tmp_path / out, generations=2)
        assert evo.robot == robot and evo.post_options["robot"] == robot, out
        assert pickle.loads(pickle.dumps(evo.robot)) == robot
        evolve_in_python(evo, 2)
        assert yaks.Evolution.resume(tmp_path / out).robot == robot, out
    # The robot as `robot=` is the robot file's, and describes the robot whole.
    w = yaks.World.load(world)
    genomes = np.random.default_rng(1).uniform(-1, 1, (4, 46))
    assert np.array_equal(yaks.evaluate(w, genomes, robot=from_file, steps=30),
                          yaks.evaluate(w, genomes, robot_file=tmp_path / "sampled.robot", steps=30))
    assert from_file != from_keywords and yaks.Robot() == yaks.Robot.from_text("body khepera2\n")
    with pytest.raises(ValueError, match="^the argument 'robot' cannot be used with 'ir'$"):
        yaks.evaluate(w, genomes, robot=from_file, ir="geometric")
