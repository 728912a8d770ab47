"""The benchmark: missions x runs x configurations, in parallel processes, resumable, with a cost
cap; results aggregated into the paper's Table I (``bench.json``, ``bench.md``)."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import time
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from ..errors import Lan2cbError, Problem, ValidationError
from ..mission import load_mission
from ..runtime.stopping import StopRequest


@dataclass(frozen=True)
class Config:
    """One configuration: model (None = each mission's reference responses), template, faithful,
    and when code is written (``code``: ``"tree"``, or ``"ready"``, the paper's per-batch calls)."""

    model: str | None
    template: bool
    faithful: bool = False
    base_url: str | None = None
    code: str = "tree"
    api_key_env: str | None = None
    """NAME of the environment variable holding the model's key (None: the preset's variable,
    then LAN2CB_API_KEY); never the key itself. Not part of :attr:`name`."""

    @property
    def name(self) -> str:
        model = (self.model or "reference").replace("/", "_")
        return (
            f"{model}-{'template' if self.template else 'no-template'}"
            + ("-faithful" if self.faithful else "")
            + ("-ready" if self.code == "ready" else "")
        )


@dataclass(frozen=True)
class Job:
    """One run: a mission folder under a configuration, repetition ``run``."""

    mission: Path
    config: Config
    run: int
    out: Path
    max_wall: float | None = None
    """Wall-clock limit of the run's executive, seconds (None: no limit)."""
    llm_timeout: float | None = None
    """Longest time of one LLM call, retries included (``--llm-timeout``), seconds (None: the
    provider's default)."""
    packs: tuple[str, ...] = ()
    """Behavior packs added to the mission's own (``--pack``)."""


def discover(dataset: Path, only: list[str] | tuple[str, ...] = ()) -> list[Path]:
    """The mission folders of a dataset (folders holding a mission.yaml), sorted by id.

    ``only``: keep the missions whose id contains any of these texts (blank ones are ignored; none:
    keep all); a text that matches no mission is a :class:`ValidationError` naming it.
    """
    if not dataset.is_dir():
        raise ValidationError([Problem("", "not a dataset folder", str(dataset))])
    missions = sorted(p for p in dataset.iterdir() if (p / "mission.yaml").is_file())
    if not missions:
        raise ValidationError(
            [Problem("", "no mission folders (with mission.yaml) here", str(dataset))]
        )
    texts = list(dict.fromkeys(t.strip() for t in only if t.strip()))
    if not texts:
        return missions
    unmatched = [t for t in texts if not any(t in m.name for m in missions)]
    if unmatched:
        raise ValidationError(
            [Problem("", f"--only {t!r} matches no mission id", str(dataset)) for t in unmatched]
        )
    return [m for m in missions if any(t in m.name for t in texts)]


def plan_jobs(missions: list[Path], configs: list[Config], runs: int, out: Path,
              max_wall: float | None = None, llm_timeout: float | None = None,
              packs: tuple[str, ...] = ()) -> list[Job]:  # fmt: skip
    """Every (mission, configuration, run) with its run folder ``out/<config>/<mission>/run<k>``
    (``max_wall``: each run's wall-clock limit, seconds; ``llm_timeout``: the longest time of one
    LLM call, seconds, None for the provider's default; ``packs``: behavior packs every run adds
    to its mission's)."""
    return [
        Job(m, c, k, out / c.name / m.name / f"run{k}", max_wall, llm_timeout, tuple(packs))
        for c in configs
        for m in missions
        for k in range(1, runs + 1)
    ]


def is_done(job: Job) -> bool:
    """True if the job's run folder already has its result (a rerun skips it); an interrupted
    run is not done (a rerun runs it again)."""
    path = job.out / "result.json"
    if not path.is_file():
        return False
    try:
        return json.loads(path.read_text(encoding="utf-8")).get("stop_reason") != "interrupted"
    except (OSError, ValueError, AttributeError):
        return False


def run_job(job: Job) -> dict[str, Any]:
    """Run one job (in a worker process) and return its summary record."""
    from ..llm import ScriptedProvider, make_provider
    from ..planner.pipeline import PipelineOptions, run_mission

    mission = load_mission(job.mission)
    if job.config.model is None:
        reference = job.mission / "reference.yaml"
        if not reference.is_file():
            raise ValidationError(
                [Problem("", "no reference.yaml (and no --model)", str(job.mission))]
            )
        provider: Any = ScriptedProvider(reference)
    else:
        limit = {} if job.llm_timeout is None else {"total_timeout_s": job.llm_timeout}
        provider = make_provider(
            job.config.model,
            base_url=job.config.base_url,
            api_key_env=job.config.api_key_env,
            **limit,
        )
    oracle = job.mission / "oracle.py"
    run_mission(
        mission,
        provider,
        job.out,
        options=PipelineOptions(
            template=job.config.template, faithful=job.config.faithful, code=job.config.code
        ),  # type: ignore[arg-type]
        oracle=oracle if oracle.is_file() else None,
        gif=True,
        max_wall=job.max_wall,
        force=True,  # the job's own folder: an interrupted or broken earlier attempt is replaced
        source=job.mission,
        packs=job.packs,
    )
    return summary(job)


def summary(job: Job) -> dict[str, Any]:
    """The per-run record of a finished job, read from its result.json."""
    record = json.loads((job.out / "result.json").read_text(encoding="utf-8"))
    mission = load_mission(job.mission)
    llm = record.get("llm") or {}
    verdict = record.get("verdict") or record.get("message") or record.get("stop_reason", "")
    if record.get("fault_decided"):  # as for lan2cb run's exit status: a fault is never a success
        verdict = f"a unit's fault decided the outcome ({verdict})"
    return {
        "mission": mission.id,
        "category": mission.category or "?",
        "config": job.config.name,
        "model": job.config.model or "reference",
        "template": job.config.template,
        "faithful": job.config.faithful,
        "code": job.config.code,
        "run": job.run,
        "success": bool(record.get("success")) and not record.get("fault_decided"),
        "verdict": verdict,
        "stop_reason": record.get("stop_reason"),
        "input_tokens": llm.get("input_tokens", 0),
        "output_tokens": llm.get("output_tokens", 0),
        "cost_usd": llm.get("cost_usd"),
        "errors": llm.get("errors", 0),
        "calls": llm.get("calls", 0),
        "sim_time_s": record.get("sim_time_s"),
        "wall_s": record.get("wall_s"),
        "folder": str(job.out),
    }


def split_done(jobs: list[Job]) -> tuple[list[dict[str, Any]], list[Job]]:
    """The summaries of the jobs already done (a rerun skips them) and the jobs still to run."""
    finished, todo = [], []
    for job in jobs:
        if is_done(job):
            finished.append(summary(job))
        else:
            todo.append(job)
    return finished, todo


def failed_record(job: Job, verdict: str, stop_reason: str, **extra: Any) -> dict[str, Any]:
    """The record of a run that did not end with a result of its own (an error, an interrupted
    or cancelled run, an infrastructure failure)."""
    return {"mission": job.mission.name, "config": job.config.name, "run": job.run,
            "success": False, "verdict": verdict, "error": True, "cost_usd": 0.0,
            "folder": str(job.out), "stop_reason": stop_reason} | extra  # fmt: skip


def execute_jobs(
    jobs: list[Job],
    *,
    workers: int = 1,
    max_cost: float | None = None,
    on_done: Callable[[dict[str, Any]], None] | None = None,
    stop: StopRequest | None = None,
) -> Iterator[dict[str, Any]]:
    """Run the jobs not done yet (``workers`` processes), yielding each summary as it completes;
    finished jobs are yielded first without rerunning. New jobs stop being started once the spent
    cost reaches ``max_cost``, or once ``stop`` is requested (SIGINT/SIGTERM): the signal is then
    passed on to the running jobs, which end as interrupted runs (their summaries are yielded,
    ``stop_reason`` "interrupted"; a rerun runs them again).

    The worker processes run in their own process group, so a terminal's Ctrl-C reaches them only
    through this function, once."""
    finished, todo = split_done(jobs)
    spent = sum(rec["cost_usd"] or 0.0 for rec in finished)
    yield from finished
    if not todo:
        return
    n = max(1, workers)
    with ProcessPoolExecutor(max_workers=n, initializer=os.setpgrp) as pool:
        pending: dict[Future[dict[str, Any]], Job] = {}
        queue = list(todo)
        stopped_at: float | None = None
        while queue or pending:
            stopping = stop is not None and stop.requested
            while queue and len(pending) < n and not stopping and (max_cost is None or spent < max_cost):  # fmt: skip
                job = queue.pop(0)
                pending[pool.submit(run_job, job)] = job
            if not pending:
                break
            if stopping and stopped_at is None:
                stopped_at = time.monotonic()
                _signal_workers(pool, stop.signum or signal.SIGINT)  # type: ignore[union-attr]
            elif stopped_at is not None and time.monotonic() - stopped_at > STOP_GRACE_S:
                _signal_workers(pool, signal.SIGKILL)  # they did not stop: end them
            done, _ = wait(pending, timeout=0.2, return_when=FIRST_COMPLETED)
            for future in done:
                job = pending.pop(future)
                try:
                    rec = future.result()
                except (Lan2cbError, BrokenProcessPool) as exc:
                    rec = failed_record(job, str(exc) or type(exc).__name__,
                                        "interrupted" if stopped_at is not None else "error")  # fmt: skip
                spent += rec.get("cost_usd") or 0.0
                if on_done is not None:
                    on_done(rec)
                yield rec


STOP_GRACE_S = 10.0
"""Seconds the running jobs have to end after a stop signal before they are killed."""


def _signal_workers(pool: ProcessPoolExecutor, signum: int) -> None:
    """Send ``signum`` to the pool's worker processes (each in its own process group)."""
    processes = getattr(pool, "_processes", None) or {}  # the executor keeps no public list
    for proc in list(processes.values()):
        with contextlib.suppress(OSError, AttributeError, TypeError):
            os.kill(proc.pid, signum)


def default_workers() -> int:
    return max(1, min(2, os.cpu_count() or 1))


def config_dicts(configs: list[Config]) -> list[dict[str, Any]]:
    return [asdict(c) | {"name": c.name} for c in configs]
