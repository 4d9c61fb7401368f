"""yaks.Khepera against `yaks-rs fake-khepera` on a real pty: the driver of `yaks-rs drive`,
the motors stopped (D,0,0) on close, on an exception, at interpreter exit and on SIGTERM and
SIGHUP; and a network made in Python drives `yaks-rs drive` as it drives the simulator."""

import csv
from collections.abc import Callable, Iterator
import pathlib
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import yaks


QUICK = dict(period_ms=0, reply_margin_ms=50)


class Fake:
    """A lockstep `yaks-rs fake-khepera` in avoid-walls.world from start 0, seed 1, logging
    every command line it executes to a file (RUST_LOG=debug); killed when the test ends."""

    def __init__(self, cli: str, root: pathlib.Path, tmp_path: pathlib.Path) -> None:
        self.log_path = tmp_path / "fake.log"
        self._log = open(self.log_path, "w")
        self.proc = subprocess.Popen(
            [cli, "fake-khepera", root / "worlds" / "avoid-walls.world", "--start", "0", "--seed", "1",
             "--lockstep"],
            stdout=subprocess.PIPE, stderr=self._log, text=True, env={"RUST_LOG": "debug", "PATH": "/usr/bin:/bin"})
        assert self.proc.stdout is not None
        self.port = self.proc.stdout.readline().split()[0]
        assert self.port.startswith("/dev/"), self.port

    def commands(self) -> list[str]:
        text = self.log_path.read_text()
        return re.findall(r"received line=(\S+)", text)

    def wait_for(self, done: Callable[[list[str]], bool], timeout_s: float = 10) -> list[str]:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if done(self.commands()):
                return self.commands()
            time.sleep(0.02)
        raise AssertionError(f"the fake did not get there: {self.commands()}")

    def close(self) -> None:
        self.proc.kill()
        self.proc.wait()
        self._log.close()


@pytest.fixture
def fake(cli: str, root: pathlib.Path, tmp_path: pathlib.Path) -> Iterator[Fake]:
    f = Fake(cli, root, tmp_path)
    yield f
    f.close()


def last_d(commands: list[str]) -> str:
    return [c for c in commands if c.startswith("D,")][-1]


def simulated_rows(root: pathlib.Path, net: yaks.Network,
                   steps: int) -> list[tuple[list[int], tuple[int, int]]]:
    """What the fake's world gives `net` from start 0, seed 1: (raw readings, units) per step."""
    sim = yaks.Simulator(yaks.World.load(root / "worlds" / "avoid-walls.world"), start=0, seed=1)
    rows = []
    readings = sim.reset()
    for _ in range(steps):
        raw = sim.proximity_raw.tolist()
        readings, _, _ = sim.step(*net.speeds(readings))
        rows.append((raw, sim.speed_units))
    return rows


def avoider() -> yaks.Network:
    """A hand-made obstacle avoider (8-4-2), tests/khepera_common's AVOIDER_NET."""
    w = [-2, 20, 20, 20, 0, 0, 0, 0, 0, -2, 0, 0, 0, 20, 20, 20, 0, 0, *[0] * 18, 0.5, 3, -3, 0, 0, 0.5, -3, 3, 0, 0]
    return yaks.Network([8, 4, 2], w)


def test_a_network_drives_the_fake_as_it_drives_the_simulator(root: pathlib.Path, fake: Fake) -> None:
    net = avoider()
    with yaks.Khepera(fake.port, **QUICK) as robot:
        assert robot.version == ("5.02", "5.01") and robot.is_open
        rows = robot.drive(net, 40)
        assert not robot.may_be_moving
        assert robot.stats["commands"] >= 81 and robot.stats["retries"] == 0
    assert not robot.is_open
    assert [(r.tolist(), u) for r, u in rows] == simulated_rows(root, net, 40)
    commands = fake.commands()
    assert commands[0] == "B" and commands.count("N") == 40
    assert any(c != "D,0,0" for c in commands if c.startswith("D,")) and last_d(commands) == "D,0,0"


def test_close_and_an_exception_stop_the_motors(fake: Fake) -> None:
    robot = yaks.Khepera(fake.port, **QUICK)
    assert robot.set_speeds(0.3, 0.3) == (6, 6) and robot.may_be_moving
    robot.close()
    robot.close()  # again: nothing
    assert last_d(fake.wait_for(lambda c: c[-1] == "D,0,0")) == "D,0,0"
    with pytest.raises(yaks.KheperaError, match="closed"):
        robot.readings()
    with pytest.raises(RuntimeError, match="bump"):
        with yaks.Khepera(fake.port, **QUICK) as robot:
            robot.set_speed_units(4, -4)
            raise RuntimeError("bump")
    commands = fake.wait_for(lambda c: c[-1] == "D,0,0" and "D,4,-4" in c)
    assert commands.index("D,4,-4") < len(commands) - 1


def test_interpreter_exit_stops_the_motors(fake: Fake) -> None:
    code = f"import yaks; k = yaks.Khepera({fake.port!r}, period_ms=0, reply_margin_ms=50); k.set_speeds(0.4, 0.2)"
    subprocess.run([sys.executable, "-c", code], check=True, timeout=30)
    commands = fake.wait_for(lambda c: "D,8,4" in c and c[-1] == "D,0,0")
    assert commands.index("D,8,4") < len(commands) - 1


def test_no_robot_is_a_khepera_error(tmp_path: pathlib.Path) -> None:
    with pytest.raises(yaks.KheperaError, match="nowhere"):
        yaks.Khepera(tmp_path / "nowhere", **QUICK)
    with pytest.raises(ValueError, match="baud"):
        yaks.Khepera(tmp_path / "nowhere", baud=12345)


def test_a_python_network_drives_yaks_rs_drive(
    root: pathlib.Path, fake: Fake, cli: str, tmp_path: pathlib.Path
) -> None:
    """A network made and saved in Python runs on the (fake) robot through `yaks-rs drive`
    exactly as yaks.Simulator runs it."""
    genome = np.random.default_rng(3).uniform(-1, 1, 46).astype(np.float32)
    net = yaks.Network([8, 4, 2], genome.tolist(), experiment="avoid-walls")
    net.save(tmp_path / "py.net")
    steps = 30
    subprocess.run([cli, "-q", "drive", "--port", fake.port, tmp_path / "py.net", "--steps", str(steps),
                    "--period-ms", "0", "--log", tmp_path / "drive.csv"], check=True, timeout=60, capture_output=True)
    with open(tmp_path / "drive.csv", newline="") as f:
        logged = [([int(r[f"ir{i}"]) for i in range(8)], (int(r["left"]), int(r["right"]))) for r in csv.DictReader(f)]
    assert logged == simulated_rows(root, yaks.Network.load(tmp_path / "py.net"), steps)
    assert last_d(fake.commands()) == "D,0,0"


# Opens the robot, sets D,5,5, says so and waits to be signalled. With "chain", a handler of
# the program's own comes first: it is called after the stop and exits 3.
SIGNALLED = """
import signal, sys, time, yaks
# SIGHUP at its default, as in a program started from a shell, whatever runs this test: under
# nohup it is inherited ignored, and yaks leaves an ignored signal ignored.
signal.signal(signal.SIGHUP, signal.SIG_DFL)
if sys.argv[2] == "chain":
    def mine(signum: int, frame: object) -> None:
        print("mine", signum, flush=True)
        sys.exit(3)
    signal.signal(signal.SIGTERM, mine)
    signal.signal(signal.SIGHUP, mine)
robot = yaks.Khepera(sys.argv[1], period_ms=0, reply_margin_ms=50)
robot.set_speed_units(5, 5)
print("driving", flush=True)
while True:
    time.sleep(0.05)
"""


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGHUP])
@pytest.mark.parametrize("chain", ["default", "chain"])
def test_sigterm_and_sighup_stop_the_motors(fake: Fake, signum: int, chain: str) -> None:
    proc = subprocess.Popen([sys.executable, "-c", SIGNALLED, fake.port, chain], stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout is not None and proc.stdout.readline() == "driving\n"
        fake.wait_for(lambda c: "D,5,5" in c)
        proc.send_signal(signum)
        out = proc.communicate(timeout=10)[0]
    finally:
        proc.kill()
    if chain == "chain":
        assert (proc.returncode, out) == (3, f"mine {int(signum)}\n")
    else:
        assert proc.returncode == -signum, "the process ends by the signal, as without the handler"
    commands = fake.wait_for(lambda c: c[-1] == "D,0,0")
    assert commands.index("D,5,5") < len(commands) - 1
