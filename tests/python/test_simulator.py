"""yaks.Simulator driven by a network from Python gives, step for step, the trajectory of
`yaks-rs run --trajectory` for the same world, network, start and seed."""

import csv
import pathlib
from collections.abc import Iterable
from typing import Any

import pytest

import yaks
from conftest import RunCli


def cli_trajectory(run_cli: RunCli, tmp_path: pathlib.Path, world: str, net: str, seed: int, start: int | None,
                   experiment: str) -> list[dict[str, str]]:
    out = tmp_path / "trajectory.csv"
    args: list[object] = ["run", world, net, "--seed", seed, "--trajectory", out, "--experiment", experiment]
    if start is not None:
        args += ["--start", start]
    run_cli(*args)
    with open(out, newline="") as f:
        return list(csv.DictReader(f))


def python_trajectory(world: pathlib.Path, net: pathlib.Path, seed: int, start: int | None, experiment: str,
                      steps: int) -> list[dict[str, str]]:
    """The same episode stepped from Python, as trajectory rows (the CSV's fixed decimals)."""
    sim = yaks.Simulator(yaks.World.load(world), seed=seed, start=start, experiment=experiment)
    network = yaks.Network.load(net)
    readings = sim.reset()

    def row(step: int, raw: Iterable[int], hit: bool) -> dict[str, str]:
        x, y, heading = sim.pose
        left, right = sim.speed_units
        r = {"step": str(step), "time_s": f"{step * 0.1:.1f}", "x_mm": f"{x:.3f}", "y_mm": f"{y:.3f}",
             "heading_deg": f"{heading:.3f}"}
        r.update({f"ir{k}": str(v) for k, v in enumerate(raw)})
        r.update({"left": str(left), "right": str(right), "hit": str(int(hit)), "zone_visits": str(sim.zone_visits)})
        if experiment == "maze":  # zones move: the CSV says where each was entered
            r["zone_entries"] = ";".join(f"{z}:{x:.3f}:{y:.3f}" for z, x, y in (sim.zones_entered if step else []))
        return r

    rows = [row(0, sim.proximity_raw, False)]
    for step in range(1, steps + 1):
        seen = sim.proximity_raw  # the readings the network acts on in this step
        readings, hit, pose = sim.step(*network.speeds(readings))
        assert pose == sim.pose
        rows.append(row(step, seen, hit))
        if hit:
            break
    return rows


@pytest.mark.parametrize(
    "world, net, seed, start, experiment, steps",
    [
        ("worlds/avoid-walls.world", "tests/data/avoid-walls-champion.net", 3, None, "avoid-walls", 200),
        ("worlds/avoid-walls.world", "tests/data/avoid-walls-champion.net", 11, 2, "avoid-walls", 200),
        ("worlds/maze.world", "tests/data/maze-champion.net", 5, 0, "maze", 1000),
    ],
)
def test_simulator_matches_cli_run(root: pathlib.Path, run_cli: RunCli, tmp_path: pathlib.Path, world: str, net: str,
                                   seed: int, start: int | None, experiment: str, steps: int) -> None:
    expected = cli_trajectory(run_cli, tmp_path, world, net, seed, start, experiment)
    got = python_trajectory(root / world, root / net, seed, start, experiment, steps)
    assert len(got) == len(expected)
    for g, e in zip(got, expected):
        assert g == e, f"step {e['step']}"


def test_reset_repeats_and_reseeds(root: pathlib.Path) -> None:
    sim = yaks.Simulator(yaks.World.load(root / "worlds" / "avoid-walls.world"), seed=7)
    first = sim.reset()
    path = [sim.step(0.3, 0.5)[2] for _ in range(20)]
    assert sim.reset().tolist() == first.tolist()
    assert [sim.step(0.3, 0.5)[2] for _ in range(20)] == path
    sim.reset(start=1, seed=8)
    assert sim.start_index == 1 and sim.steps == 0


def test_bad_start_is_a_value_error(root: pathlib.Path) -> None:
    with pytest.raises(ValueError, match="start 99 does not exist"):
        yaks.Simulator(yaks.World.load(root / "worlds" / "avoid-walls.world"), start=99)


def test_odd_speeds_and_options(root: pathlib.Path) -> None:
    world = yaks.World.load(root / "worlds" / "maze.world")
    sim = yaks.Simulator(world, robot="khepera1", start=0, motor_noise=0.0)
    before = sim.pose
    with pytest.raises(ValueError, match="wheel speeds must be finite numbers"):  # not a speed
        sim.step(float("nan"), 0.5)
    readings, hit, pose = sim.step(0.0, 0.0)
    assert pose == before and not hit and readings.shape == (8,)
    sim.step(9.0, 9.0)  # beyond 0.5: clamped to full speed
    assert sim.speed_units == (10, 10)
    bads: list[dict[str, Any]] = [dict(robot="khepera3"), dict(ir="sonar"), dict(motor_noise=1.5), dict(max_speed=0),
                                  dict(ir="sampled"), dict(experiment="fly")]
    for bad in bads:
        with pytest.raises(ValueError):
            yaks.Simulator(world, **bad)
