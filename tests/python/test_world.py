"""yaks.World: both formats, and the CLI's located errors."""

import pathlib

import pytest

import yaks
from conftest import RunCli


def test_yaks_style_world(root: pathlib.Path) -> None:
    w = yaks.World.load(root / "worlds" / "maze.world")
    assert w.size_mm[0] > 0 and w.size_mm[1] > 0
    assert len(w.starts) > 0 and len(w.zones) > 0
    for x, y, heading in w.starts:
        assert 0 < x < w.size_mm[0] and 0 < y < w.size_mm[1]
    for x, y, r in w.zones:
        assert r > 0


def test_ksim_world(tmp_path: pathlib.Path, run_cli: RunCli) -> None:
    # An empty KSim 2.0 world: the header, then the 8000-word obstacle bitmap, no objects.
    ksim = tmp_path / "empty.ksim"
    ksim.write_text("0,0\nbrick\n0\nlamp\n0\ncork\n0\n" + "0," * 8000 + "\n")
    w = yaks.World.load(ksim)
    shown = run_cli("world", "show", ksim).stdout
    assert "Khepera Simulator 2.0" in shown
    width, height = w.size_mm
    assert f"arena:     {width:g} x {height:g}" in shown
    assert w.starts.shape == (0, 3) and w.zones.shape == (0, 3)


def test_located_error_is_the_cli_report(tmp_path: pathlib.Path, run_cli: RunCli) -> None:
    bad = tmp_path / "bad.world"
    bad.write_text("arena 800 600\nwall 0 0 100\n")
    with pytest.raises(yaks.WorldError) as info:
        yaks.World.load(bad)
    e = info.value
    assert (e.file, e.line) == (str(bad), 2)
    assert e.column is not None and e.column >= 1
    cli = run_cli("world", "show", bad, check=False)
    assert cli.returncode == 2
    assert str(e) == cli.stderr.rstrip("\n")


def test_missing_file(tmp_path: pathlib.Path, run_cli: RunCli) -> None:
    missing = tmp_path / "nope.world"
    with pytest.raises(yaks.WorldError) as info:
        yaks.World.load(missing)
    assert info.value.line is None and info.value.column is None
    assert f"error: {info.value}" == run_cli("world", "show", missing, check=False).stderr.rstrip("\n")
