"""Running a benchmark's jobs on Ray (``lan2cb bench --ray [ADDRESS]``): one Ray task per run.

The driver's ``--out`` folder is the truth: a task gets the job and its mission folder's files
(a tar.gz, so no shared file system is assumed), runs the job in a temporary folder on its node,
and returns the finished run folder's files (a tar.gz); the driver unpacks them at the job's
``out`` as soon as the task ends, exactly where a local run writes them, and reads the run's
summary there (:func:`lan2cb.bench.runner.summary`). Paths of the worker's temporary copy of the
mission in the run folder (result.json's ``source`` and ``oracle``, the session's config, the
report) are rewritten to the driver's before the folder is packed, so a fetched run folder is the
one a local run writes.

A node that dies mid-bench loses nothing: Ray runs the task again elsewhere (``max_retries`` for
system failures; mission errors are not retried); a run that still fails for a cluster reason is
an infrastructure failure (record field ``infra``), not a mission failure, and writes nothing (a
rerun runs it again).

Ray is an optional extra (``pip install 'lan2cb[ray]'``): it is imported here only, and lazily.
"""

from __future__ import annotations

import contextlib
import html
import io
import json
import logging
import shutil
import tarfile
import tempfile
import time
from collections.abc import Callable, Iterator
from dataclasses import replace
from pathlib import Path
from typing import Any

from ..errors import Lan2cbError
from ..runtime.stopping import StopRequest
from .runner import STOP_GRACE_S, Job, failed_record, run_job, split_done, summary

RAY_RETRIES = 3
"""How many times Ray runs a task again after a system failure (its node or worker died)."""

RAY_MISSING = "--ray needs Ray, an optional extra: pip install 'lan2cb[ray]'"
"""The one line ``--ray`` says when Ray is not installed."""

TEXT_SUFFIXES = (".json", ".jsonl", ".html", ".md", ".yaml", ".txt")
"""Run folder files whose text may name the worker's copy of the mission (rewritten)."""


def ray_available() -> bool:
    """Whether Ray can be imported (the ``ray`` extra is installed)."""
    import importlib.util

    return importlib.util.find_spec("ray") is not None


def init_address(address: str) -> str:
    """The ``ray.init`` address of a ``--ray`` value: ``local`` starts a new local instance;
    ``auto``, ``ray://HOST:PORT`` and ``HOST:PORT`` join a running cluster."""
    address = address.strip()
    if not address:
        raise Lan2cbError("--ray takes local, auto, ray://HOST:PORT or HOST:PORT, got ''")
    return address


def describe(address: str) -> str:
    """Where the runs go, for the bench's first line."""
    return "a local Ray instance" if address == "local" else f"the Ray cluster at {address}"


@contextlib.contextmanager
def connected(address: str) -> Iterator[None]:
    """Connected to Ray at ``address`` (:func:`init_address`) for the duration, then
    disconnected (a local instance is stopped); an already connected driver is left as is."""
    import ray

    if ray.is_initialized():
        yield
        return
    options: dict[str, Any] = {"log_to_driver": False, "logging_level": logging.WARNING}
    if address == "local":
        options["include_dashboard"] = False
    try:
        ray.init(address=init_address(address), **options)
    except ImportError as exc:  # ray:// (Ray Client) needs grpcio: ray[client]
        raise Lan2cbError(f"--ray {address}: {exc} (pip install 'ray[client]')") from None
    except (ConnectionError, ValueError, RuntimeError, TimeoutError) as exc:
        raise Lan2cbError(f"--ray {address}: cannot connect to Ray ({exc})") from None
    try:
        yield
    finally:
        ray.shutdown()


# -- the task (on a node) ---------------------------------------------------------------------


def pack_folder(folder: Path) -> bytes:
    """The files of ``folder`` as a tar.gz (names relative to it)."""
    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w:gz", compresslevel=1) as tar:
        for path in sorted(folder.rglob("*")):
            if path.is_file() and not path.is_symlink():
                tar.add(path, arcname=path.relative_to(folder).as_posix(), recursive=False)
    return buf.getvalue()


def unpack_folder(data: bytes, folder: Path) -> None:
    """Unpack a :func:`pack_folder` archive into ``folder`` (regular files only, none outside
    it)."""
    folder.mkdir(parents=True, exist_ok=True)
    with tarfile.open(fileobj=io.BytesIO(data), mode="r:gz") as tar:
        tar.extractall(folder, filter="data")


def _rewrite_paths(run_dir: Path, pairs: list[tuple[str, str]]) -> None:
    """Replace each ``(old, new)`` path in the run folder's text files (JSON- or HTML-escaped as
    the file has it), in order."""
    for path in run_dir.rglob("*"):
        if not path.is_file() or path.suffix not in TEXT_SUFFIXES:
            continue
        try:
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError):
            continue
        new_text = text
        for old, new in pairs:
            if path.suffix in (".json", ".jsonl"):
                new_text = new_text.replace(json.dumps(old)[1:-1], json.dumps(new)[1:-1])
            elif path.suffix == ".html":
                new_text = new_text.replace(html.escape(old), html.escape(new))
            else:
                new_text = new_text.replace(old, new)
        if new_text != text:
            path.write_text(new_text, encoding="utf-8")


def run_on_node(job: Job, mission_files: bytes, submitted: float) -> dict[str, Any]:
    """The body of a run's Ray task: run ``job`` in a temporary folder of this node with its
    mission unpacked from ``mission_files``, and return the run folder's files (``files``, a
    tar.gz, None if none were written), ``error`` (a :class:`Lan2cbError`'s message, None if
    the run ended), the node's id and the times."""
    import ray

    start = time.time()
    node = ray.get_runtime_context().get_node_id()
    tmp = Path(tempfile.mkdtemp(prefix="lan2cb-ray-"))
    try:
        mission = tmp / "mission" / job.mission.name
        unpack_folder(mission_files, mission)
        local = replace(job, mission=mission, out=tmp / "run")
        error: str | None = None
        try:
            run_job(local)
        except Lan2cbError as exc:
            error = str(exc) or type(exc).__name__
        files = None
        if local.out.is_dir():
            _rewrite_paths(
                local.out,
                [
                    (str(mission / "oracle.py"), str(job.mission / "oracle.py")),
                    (str(mission.resolve()), str(job.mission.resolve())),
                    (str(mission), str(job.mission)),
                ],
            )
            files = pack_folder(local.out)
        return {"files": files, "error": error, "node": node, "submitted": submitted,
                "start": start, "end": time.time()}  # fmt: skip
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


# -- the driver -------------------------------------------------------------------------------


def _finish(job: Job, result: dict[str, Any]) -> dict[str, Any]:
    """Unpack a task's run folder at ``job.out`` and return the run's record (its summary, or an
    error record), with ``node``, ``wait_s`` and ``run_s``."""
    if job.out.exists():  # an interrupted or broken earlier attempt: replaced, as locally
        shutil.rmtree(job.out)
    if result.get("files") is not None:
        unpack_folder(result["files"], job.out)
    timing = {
        "node": result.get("node"),
        "wait_s": round(max(0.0, result["start"] - result["submitted"]), 3),
        "run_s": round(result["end"] - result["start"], 3),
    }
    if result.get("error") is not None or not (job.out / "result.json").is_file():
        return (
            failed_record(job, result.get("error") or "the run wrote no result", "error") | timing
        )
    return summary(job) | timing


def execute_jobs_ray(
    jobs: list[Job],
    *,
    address: str = "local",
    workers: int = 1,
    max_cost: float | None = None,
    on_done: Callable[[dict[str, Any]], None] | None = None,
    stop: StopRequest | None = None,
    retries: int = RAY_RETRIES,
) -> Iterator[dict[str, Any]]:
    """:func:`lan2cb.bench.runner.execute_jobs` on Ray at ``address`` (:func:`init_address`):
    the jobs not done yet run as Ray tasks, ``workers`` of them in flight, each summary yielded
    as its task ends (its run folder already unpacked under the driver's ``job.out``); finished
    jobs are yielded first without rerunning. New tasks stop being submitted once the spent cost
    reaches ``max_cost`` (the runs in flight still count), or once ``stop`` is requested: the
    tasks in flight are then cancelled (their records: ``stop_reason`` "interrupted"; a rerun
    runs them again).

    A task Ray could not finish for a cluster reason (after ``retries`` new attempts) is an
    infrastructure failure: its record has ``infra`` True and says so in its verdict."""
    finished, todo = split_done(jobs)
    spent = sum(rec["cost_usd"] or 0.0 for rec in finished)
    yield from finished
    if not todo:
        return
    import ray
    from ray.exceptions import RayError, RayTaskError, TaskCancelledError

    n = max(1, workers)
    with connected(address):
        task = ray.remote(run_on_node).options(
            num_cpus=1, max_retries=retries, retry_exceptions=False, scheduling_strategy="SPREAD"
        )
        pending: dict[Any, Job] = {}
        queue = list(todo)
        stopped_at: float | None = None
        try:
            while queue or pending:
                stopping = stop is not None and stop.requested
                while queue and len(pending) < n and not stopping and (max_cost is None or spent < max_cost):  # fmt: skip
                    job = queue.pop(0)
                    mission_files = pack_folder(job.mission)
                    pending[task.remote(job, mission_files, time.time())] = job
                if not pending:
                    break
                if stopping and stopped_at is None:
                    stopped_at = time.monotonic()
                    for ref in pending:
                        ray.cancel(ref, force=False)
                elif stopped_at is not None and time.monotonic() - stopped_at > STOP_GRACE_S:
                    for ref in pending:  # they did not stop: end them
                        with contextlib.suppress(Exception):
                            ray.cancel(ref, force=True)
                    stopped_at = float("inf")  # once
                done, _ = ray.wait(list(pending), num_returns=1, timeout=0.2)
                for ref in done:
                    job = pending.pop(ref)
                    try:
                        result = ray.get(ref)
                    except TaskCancelledError:
                        rec = failed_record(job, "cancelled", "interrupted")
                    except RayTaskError as exc:  # an exception of the run itself: not retried
                        cause = exc.cause if exc.cause is not None else exc
                        rec = failed_record(job, f"{type(cause).__name__}: {cause}", "error")
                    except RayError as exc:  # the cluster's fault, even after the retries
                        if stopped_at is not None:  # a forced cancel ends the worker
                            rec = failed_record(job, "cancelled", "interrupted")
                        else:
                            rec = failed_record(job, f"infrastructure failure (not the mission's): "
                                          f"{type(exc).__name__}: {exc}", "infra", infra=True)  # fmt: skip
                    else:
                        rec = _finish(job, result)
                        if stopped_at is not None and rec.get("stop_reason") == "error":
                            rec["stop_reason"] = "interrupted"
                    spent += rec.get("cost_usd") or 0.0
                    if on_done is not None:
                        on_done(rec)
                    yield rec
        finally:
            for ref in pending:  # the generator was closed early: nothing keeps running
                with contextlib.suppress(Exception):
                    ray.cancel(ref, force=True)


# -- lan2cb doctor --ray ----------------------------------------------------------------------


def _node_doctor() -> tuple[str, list[tuple[str, str]], int]:
    """On a node: its host name, each protection's (name, status) for a real sandbox worker
    started there, and the number of the worker's warnings."""
    import socket

    from ..sandbox.doctor import layers, machine_offers, worker_report

    report = worker_report()
    found = [(layer.name, layer.status) for layer in layers(report, machine_offers())]
    return socket.gethostname(), found, len(report.get("warnings") or ())


def doctor_nodes(address: str) -> list[str]:
    """``lan2cb doctor --ray ADDRESS``: one line per alive Ray node with CPUs, the sandbox's
    protections a worker started on that node has (``node 3f2a91c0 (host): seccomp active,
    landlock active, ...``), or why the check failed there.

    Raises:
        Lan2cbError: Ray is missing, or the cluster cannot be reached (one line).
    """
    if not ray_available():
        raise Lan2cbError(RAY_MISSING.replace("--ray needs", "doctor --ray needs"))
    import ray
    from ray.util.scheduling_strategies import NodeAffinitySchedulingStrategy

    with connected(address):
        nodes = [n for n in ray.nodes() if n.get("Alive") and n.get("Resources", {}).get("CPU")]
        check = ray.remote(num_cpus=1, max_retries=0)(_node_doctor)
        refs = {
            n["NodeID"]: check.options(
                scheduling_strategy=NodeAffinitySchedulingStrategy(n["NodeID"], soft=False)
            ).remote()
            for n in nodes
        }
        lines = []
        for node_id, ref in refs.items():
            try:
                host, found, warnings = ray.get(ref, timeout=300)
            except Exception as exc:  # a node that cannot start a worker: its line says why
                lines.append(f"node {node_id[:8]}: the check failed: {type(exc).__name__}: "
                             f"{str(exc).splitlines()[0][:200] if str(exc) else ''}")  # fmt: skip
                continue
            layers_text = ", ".join(f"{name} {status}" for name, status in found)
            extra = f"; {warnings} warning{'s' if warnings != 1 else ''}" if warnings else ""
            lines.append(f"node {node_id[:8]} ({host}): {layers_text}{extra}")
        return lines or ["no alive Ray node with CPUs"]
