"""``lan2cb bench --ray``: the runs as Ray tasks on a real multi-node cluster on this machine
(``ray.cluster_utils.Cluster``: a head that runs no task and two 1-CPU worker nodes), against
the local path: the same success table, run folders fetched file by file, the sandbox as
hardened inside a Ray worker, and a node killed mid-bench losing no run.

Ray is an optional extra: without it these tests are skipped, unless ``LAN2CB_REQUIRE_RAY=1``
(CI), which makes a missing Ray a failure."""

from __future__ import annotations

import importlib.util
import json
import os
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

from lan2cb.bench.runner import Config, plan_jobs
from lan2cb.cli import app
from lan2cb.cli.common import LIVE_BARE, RAY_ADDRESS, bare_values

HAVE_RAY = importlib.util.find_spec("ray") is not None
REQUIRE_RAY = os.environ.get("LAN2CB_REQUIRE_RAY") == "1"
needs_ray = pytest.mark.skipif(
    not HAVE_RAY and not REQUIRE_RAY,
    reason="ray is not installed (pip install 'lan2cb[ray]'); LAN2CB_REQUIRE_RAY=1 makes this "
    "a failure",
)
pytestmark = pytest.mark.xdist_group("ray")  # one worker: one cluster, Ray's ports and CPUs

runner = CliRunner()
MISSIONS = Path(__file__).resolve().parent.parent / "data" / "missions"
QUICK = ("B03_star_hold", "A06_four_corner_markers")  # quick with their reference responses
CONFIG = "reference-template"
NODE_MB = 80 * 1024 * 1024
TIMINGS = {"wall_s", "unit_times"}
"""result.json fields that are wall-clock times (differ run to run)."""


@pytest.fixture(scope="module")
def cluster() -> Iterator[Any]:
    """A head node (no CPU: the driver only) and two worker nodes of 1 CPU each."""
    if not HAVE_RAY:
        pytest.fail("LAN2CB_REQUIRE_RAY=1 but ray is not installed (pip install 'lan2cb[ray]')")
    from ray.cluster_utils import Cluster

    made = Cluster(
        initialize_head=True,
        head_node_args={"num_cpus": 0, "object_store_memory": NODE_MB, "include_dashboard": False},
    )
    try:
        for _ in range(2):
            made.add_node(num_cpus=1, object_store_memory=NODE_MB)
        made.wait_for_nodes()
        yield made
    finally:
        _shutdown(made)


def _shutdown(cluster: Any) -> None:
    import ray

    ray.shutdown()
    cluster.shutdown()


def _bench(out: Path, *flags: str) -> tuple[int, list[str]]:
    result = runner.invoke(
        app,
        ["bench", str(MISSIONS), "--template", "on", "--only", ",".join(QUICK), "--jobs", "2",
         "--out", str(out), *flags],
    )  # fmt: skip
    assert "Traceback" not in result.output, result.output
    return result.exit_code, result.output.strip().splitlines()


@pytest.fixture(scope="module")
def benches(cluster: Any, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """The same bench run locally (``--jobs 2``) and on the cluster (``--ray ADDRESS``)."""
    base = tmp_path_factory.mktemp("benches")
    outs = {"local": base / "local", "ray": base / "ray"}
    code, lines = _bench(outs["local"])
    assert code == 0, lines
    code, lines = _bench(outs["ray"], "--ray", cluster.address)
    assert code == 0, lines
    assert lines[0].endswith(f"2 in parallel on the Ray cluster at {cluster.address}"), lines
    assert lines[-1].startswith("2/2 runs succeeded"), lines
    return outs


def _bench_json(out: Path) -> dict[str, Any]:
    return json.loads((out / "bench.json").read_text(encoding="utf-8"))


# -- the option -------------------------------------------------------------------------------


def test_a_bare_ray_is_a_local_instance_and_its_values_are_kept() -> None:
    bare, match = {"--ray": "local"}, {"--ray": RAY_ADDRESS}
    assert bare_values(["--ray"], bare, match) == ["--ray", "local"]
    assert bare_values(["--ray", "data/missions"], bare, match) == ["--ray", "local", "data/missions"]  # fmt: skip
    for value in ("auto", "local", "ray://10.0.0.1:10001", "10.0.0.1:6379", "[::1]:6379"):
        assert bare_values(["--ray", value], bare, match) == ["--ray", value]
    # --live still takes addresses only: a bare one before a word gets the default
    assert bare_values(["--live", "auto"], LIVE_BARE) == ["--live", LIVE_BARE["--live"], "auto"]
    assert bare_values(["--live", ":9000"], LIVE_BARE) == ["--live", ":9000"]


def test_ray_missing_is_one_line_and_exit_2(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import lan2cb.bench.cluster as cluster_module

    monkeypatch.setattr(cluster_module, "ray_available", lambda: False)
    code, lines = _bench(tmp_path / "out", "--ray")
    assert code == 2
    assert lines == [f"error: {cluster_module.RAY_MISSING}"]
    assert not (tmp_path / "out").exists()


# -- on the cluster ---------------------------------------------------------------------------


@needs_ray
def test_ray_gives_the_local_success_table(benches: dict[str, Path]) -> None:
    local, ray = _bench_json(benches["local"]), _bench_json(benches["ray"])
    keep = ("config", "category", "runs", "success_rate", "calls", "errors", "cost_usd")
    assert [{k: e.get(k) for k in keep} for e in ray["entries"]] == [
        {k: e.get(k) for k in keep} for e in local["entries"]
    ]
    runs = {(r["mission"], r["run"]): r for r in ray["runs"]}
    for rec in local["runs"]:
        got = runs[(rec["mission"], rec["run"])]
        assert (got["success"], got["verdict"]) == (rec["success"], rec["verdict"])
        assert got["folder"] == str(benches["ray"] / CONFIG / rec["mission"] / "run1")
        assert got["node"] and got["wait_s"] >= 0 and got["run_s"] > 0
        assert "node" not in rec  # the local path's records are as they were


@needs_ray
def test_a_fetched_run_folder_matches_a_local_one(benches: dict[str, Path]) -> None:
    for mission in QUICK:
        local, ray = (benches[k] / CONFIG / mission / "run1" for k in ("local", "ray"))
        files = sorted(p.relative_to(local).as_posix() for p in local.rglob("*"))
        assert sorted(p.relative_to(ray).as_posix() for p in ray.rglob("*")) == files
        a, b = (json.loads((d / "result.json").read_text(encoding="utf-8")) for d in (local, ray))
        assert {k: v for k, v in b.items() if k not in TIMINGS} == {
            k: v for k, v in a.items() if k not in TIMINGS
        }
        assert b["source"] == str((MISSIONS / mission).resolve())  # the driver's, not the node's
        with np.load(local / "trajectory.npz") as ta, np.load(ray / "trajectory.npz") as tb:
            assert sorted(ta.files) == sorted(tb.files)
            for name in ta.files:
                np.testing.assert_array_equal(ta[name], tb[name], err_msg=name)
        for name in ("mission.yaml", "plan/bt.json"):
            assert (ray / name).read_bytes() == (local / name).read_bytes()
        session = (ray / "session.jsonl").read_text(encoding="utf-8")
        assert "lan2cb-ray-" not in session and "lan2cb-ray-" not in (ray / "report.html").read_text(encoding="utf-8")  # fmt: skip


@needs_ray
def test_the_sandbox_is_as_hardened_in_a_ray_worker(benches: dict[str, Path]) -> None:
    for mission in QUICK:
        local, ray = (
            json.loads((benches[k] / CONFIG / mission / "run1" / "result.json").read_text("utf-8"))
            for k in ("local", "ray")
        )
        assert ray["sandbox"] == local["sandbox"]
        assert ray["sandbox"].get("seccomp") == local["sandbox"].get("seccomp")


@needs_ray
def test_a_rerun_on_ray_skips_the_finished_runs(benches: dict[str, Path], cluster: Any) -> None:
    code, lines = _bench(benches["ray"], "--ray", cluster.address)
    assert code == 0, lines
    assert any(line.startswith("skipped 2 finished runs") for line in lines), lines


def test_doctor_checks_every_node_of_the_cluster(cluster: Any) -> None:
    """``lan2cb doctor --ray ADDRESS``: one line per node with CPUs (the two workers; the head
    has none), each from a sandbox worker started on that node, as the local doctor sees it."""
    from lan2cb.sandbox.doctor import layers, machine_offers, worker_report

    result = runner.invoke(app, ["doctor", "--ray", cluster.address])
    assert result.exit_code == 0, result.output
    lines = result.output.strip().splitlines()
    assert len(lines) == 2 and len({line.split()[1] for line in lines}) == 2, lines
    local = ", ".join(f"{x.name} {x.status}" for x in layers(worker_report(), machine_offers()))
    for line in lines:
        assert line.startswith("node ") and line.split(": ", 1)[1].startswith(local), (line, local)


def _running_on(node: Any) -> bool:
    """Whether a run's task is running on ``node`` (a worker process of its raylet whose title
    is the task's)."""
    from ray._private import ray_constants

    raylet = node.all_processes[ray_constants.PROCESS_TYPE_RAYLET][0].process.pid
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            stat = (proc / "stat").read_text()
            cmdline = (proc / "cmdline").read_bytes()
        except OSError:
            continue
        ppid = int(stat.rsplit(")", 1)[1].split()[1])
        if ppid == raylet and b"run_on_node" in cmdline:
            return True
    return False


def _kill_mid_bench(cluster: Any, tmp_path: Path, retries: int) -> tuple[list[dict], str, list]:
    """A bench of 4 runs (2 in flight) during which a worker node running one is killed (a node
    is added first, to take its place); returns the records, the killed node's id and the
    jobs."""
    from lan2cb.bench.cluster import execute_jobs_ray

    jobs = plan_jobs([MISSIONS / m for m in QUICK], [Config(None, True)], 2, tmp_path / "out")
    victim = list(cluster.worker_nodes)
    cluster.add_node(num_cpus=1, object_store_memory=NODE_MB)  # in its place (main thread only)
    cluster.wait_for_nodes()
    killed: dict[str, str] = {}

    def kill() -> None:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not killed:
            for node in victim:
                if _running_on(node):
                    killed["id"] = node.node_id
                    cluster.remove_node(node, allow_graceful=False)
                    return
            time.sleep(0.05)

    watcher = threading.Thread(target=kill, daemon=True)
    watcher.start()
    records = list(execute_jobs_ray(jobs, address=cluster.address, workers=2, retries=retries))
    watcher.join(timeout=30)
    assert killed, "no run was seen on a worker node"
    return records, killed["id"], jobs


@needs_ray
def test_a_node_killed_mid_bench_loses_no_run(cluster: Any, tmp_path: Path) -> None:
    records, killed, jobs = _kill_mid_bench(cluster, tmp_path, retries=3)
    assert sorted((r["mission"], r["run"]) for r in records) == sorted(
        (j.mission.name, j.run) for j in jobs
    )  # every run exactly once
    assert all(r["success"] and not r.get("infra") for r in records), records
    assert killed not in {r["node"] for r in records}  # the killed node's run ended elsewhere
    for job in jobs:
        assert json.loads((job.out / "result.json").read_text("utf-8"))["success"]


@needs_ray
def test_a_run_the_cluster_cannot_finish_is_an_infrastructure_failure(
    cluster: Any, tmp_path: Path
) -> None:
    records, _killed, jobs = _kill_mid_bench(cluster, tmp_path, retries=0)
    assert len(records) == len(jobs)
    infra = [r for r in records if r.get("infra")]
    assert infra, records
    for rec in infra:
        assert not rec["success"] and "infrastructure failure" in rec["verdict"]
        assert rec["stop_reason"] == "infra"
        assert not Path(rec["folder"]).exists()  # nothing written: a rerun runs it again
    assert all(r["success"] for r in records if not r.get("infra"))
