"""`python -m yaks.ray_evolve` on a Ray cluster of two nodes (both on this machine, one CPU
each, as `ray.cluster_utils.Cluster` starts them), given the cluster's address and as a job of
`ray job submit`, writes the run folder of `yaks-rs evolve` with the same flags; with
`--address auto` and no cluster it fails before writing anything."""

from __future__ import annotations

import os
import pathlib
import socket
import subprocess
import sys
from collections.abc import Iterator
from typing import TYPE_CHECKING

import pytest

from conftest import RunCli
from test_ray_evolve import assert_same_run, cli_flags

if TYPE_CHECKING:
    from ray.cluster_utils import Cluster

# A team of two clones (`--robots`), champions post-evaluated, evaluations on one thread each.
FLAGS = dict(population=6, generations=3, steps=40, seed=4, champions=2, robots=2)


def ray_running() -> bool:
    """Whether a Ray cluster (its GCS server) runs on this machine: `--address auto` finds it."""
    for cmdline in pathlib.Path("/proc").glob("[0-9]*/cmdline"):
        try:
            if b"gcs_server" in cmdline.read_bytes():
                return True
        except OSError:
            pass
    return False


def test_address_auto_with_no_cluster_writes_nothing(root: pathlib.Path, tmp_path: pathlib.Path) -> None:
    # First in the module: before its cluster starts (and the next module's local Ray).
    if ray_running():
        if os.environ.get("CI"):
            pytest.fail("a Ray cluster is running on this machine: `--address auto` would find it")
        pytest.skip("a Ray cluster is running on this machine: `--address auto` would find it")
    pytest.importorskip("ray")
    env = {k: v for k, v in os.environ.items() if k != "RAY_ADDRESS"}
    out = tmp_path / "run"
    p = subprocess.run([sys.executable, "-m", "yaks.ray_evolve", "worlds/avoid-walls.world", "--address", "auto",
                        "--out", str(out), "--generations", "1"], cwd=root, env=env, capture_output=True, text=True,
                       timeout=120)
    assert p.returncode == 1, p.stderr
    assert p.stderr.startswith("error: no Ray cluster at --address auto: "), p.stderr
    assert not out.exists() and list(tmp_path.iterdir()) == []


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port: int = s.getsockname()[1]
        return port


@pytest.fixture(scope="module")
def two_nodes() -> Iterator[tuple[Cluster, str]]:
    """A head and a worker node of one CPU each, with the dashboard on the loopback address
    (`ray job submit` talks to it): (cluster, dashboard URL)."""
    ray = pytest.importorskip("ray")
    from ray.cluster_utils import Cluster

    port = free_port()
    cluster = Cluster(initialize_head=True, head_node_args=dict(
        num_cpus=1, include_dashboard=True, dashboard_host="127.0.0.1", dashboard_port=port))
    try:
        cluster.add_node(num_cpus=1)
        cluster.wait_for_nodes()
        yield cluster, f"http://127.0.0.1:{port}"
    finally:
        ray.shutdown()
        cluster.shutdown()  # type: ignore[no-untyped-call]  # Ray leaves Cluster.shutdown unannotated


@pytest.fixture(scope="module")
def cli_run(root: pathlib.Path, run_cli: RunCli, tmp_path_factory: pytest.TempPathFactory) -> pathlib.Path:
    """The run by the CLI, the world named by its absolute path (a job runs elsewhere)."""
    d = tmp_path_factory.mktemp("cli") / "run"
    run_cli("evolve", root / "worlds" / "avoid-walls.world", *cli_flags(FLAGS), "--threads", 1, "--out", d)
    return d


def test_a_run_over_two_nodes_is_the_cli_run(root: pathlib.Path, two_nodes: tuple[Cluster, str], cli_run: pathlib.Path,
                                             tmp_path: pathlib.Path, monkeypatch: pytest.MonkeyPatch,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    ray = pytest.importorskip("ray")  # a module, as yaks.ray_evolve holds it (ray.nodes is unannotated)

    from yaks import ray_evolve

    cluster, _ = two_nodes
    monkeypatch.chdir(root)
    argv = [str(root / "worlds" / "avoid-walls.world"), *map(str, cli_flags(FLAGS)), "--address", cluster.address,
            "--threads", "1", "--out", str(tmp_path / "run")]
    try:
        assert ray_evolve.main(argv) == 0
        nodes = [n for n in ray.nodes() if n["Alive"]]
        assert len(nodes) == 2 and all(n["Resources"]["CPU"] == 1 for n in nodes)
    finally:
        ray.shutdown()
    assert "on Ray (2 task slots of 1 CPU)" in capsys.readouterr().out
    assert_same_run(cli_run, tmp_path / "run")


def test_ray_job_submit_runs_it_on_the_cluster(root: pathlib.Path, two_nodes: tuple[Cluster, str], cli_run: pathlib.Path,
                                               tmp_path: pathlib.Path) -> None:
    _, dashboard = two_nodes
    out = tmp_path / "job"
    entrypoint = [sys.executable, "-m", "yaks.ray_evolve", str(root / "worlds" / "avoid-walls.world"),
                  *map(str, cli_flags(FLAGS)), "--threads", "1", "--out", str(out)]
    ray_cli = pathlib.Path(sys.executable).with_name("ray")
    p = subprocess.run([str(ray_cli), "job", "submit", "--address", dashboard, "--", *entrypoint],
                       cwd=root, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "on Ray (2 task slots of 1 CPU)" in p.stdout
    assert_same_run(cli_run, out)
