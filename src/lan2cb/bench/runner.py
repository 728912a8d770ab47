"""The benchmark: missions x runs x configurations, in parallel processes, resumable, with a cost
cap; results aggregated into the paper's Table I (``bench.json``, ``bench.md``)."""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from ..errors import Lan2cbError, Problem, ValidationError
from ..mission import load_mission


@dataclass(frozen=True)
class Config:
    """One configuration: model (None = each mission's reference responses), template, faithful."""

    model: str | None
    template: bool
    faithful: bool = False
    base_url: str | None = None

    @property
    def name(self) -> str:
        model = (self.model or "reference").replace("/", "_")
        return f"{model}-{'template' if self.template else 'no-template'}" + (
            "-faithful" if self.faithful else ""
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


def discover(dataset: Path) -> list[Path]:
    """The mission folders of a dataset (folders holding a mission.yaml), sorted by id."""
    if not dataset.is_dir():
        raise ValidationError([Problem("", "not a dataset folder", str(dataset))])
    missions = sorted(p for p in dataset.iterdir() if (p / "mission.yaml").is_file())
    if not missions:
        raise ValidationError(
            [Problem("", "no mission folders (with mission.yaml) here", str(dataset))]
        )
    return missions


def plan_jobs(missions: list[Path], configs: list[Config], runs: int, out: Path,
              max_wall: float | None = None) -> list[Job]:  # fmt: skip
    """Every (mission, configuration, run) with its run folder ``out/<config>/<mission>/run<k>``
    (``max_wall``: each run's wall-clock limit, seconds)."""
    return [
        Job(m, c, k, out / c.name / m.name / f"run{k}", max_wall)
        for c in configs
        for m in missions
        for k in range(1, runs + 1)
    ]


def is_done(job: Job) -> bool:
    """True if the job's run folder already has its result (a rerun skips it)."""
    return (job.out / "result.json").is_file()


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
        provider = make_provider(job.config.model, base_url=job.config.base_url)
    oracle = job.mission / "oracle.py"
    run_mission(
        mission,
        provider,
        job.out,
        options=PipelineOptions(template=job.config.template, faithful=job.config.faithful),
        oracle=oracle if oracle.is_file() else None,
        gif=True,
        max_wall=job.max_wall,
    )
    return summary(job)


def summary(job: Job) -> dict[str, Any]:
    """The per-run record of a finished job, read from its result.json."""
    record = json.loads((job.out / "result.json").read_text(encoding="utf-8"))
    mission = load_mission(job.mission)
    llm = record.get("llm") or {}
    return {
        "mission": mission.id,
        "category": mission.category or "?",
        "config": job.config.name,
        "model": job.config.model or "reference",
        "template": job.config.template,
        "faithful": job.config.faithful,
        "run": job.run,
        "success": bool(record.get("success")),
        "verdict": record.get("verdict") or record.get("message") or record.get("stop_reason", ""),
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


def execute_jobs(
    jobs: list[Job],
    *,
    workers: int = 1,
    max_cost: float | None = None,
    on_done: Callable[[dict[str, Any]], None] | None = None,
) -> Iterator[dict[str, Any]]:
    """Run the jobs not done yet (``workers`` processes), yielding each summary as it completes;
    finished jobs are yielded first without rerunning. New jobs stop being started once the spent
    cost reaches ``max_cost``."""
    spent = 0.0
    todo = []
    for job in jobs:
        if is_done(job):
            rec = summary(job)
            spent += rec["cost_usd"] or 0.0
            yield rec
        else:
            todo.append(job)
    if not todo:
        return
    with ProcessPoolExecutor(max_workers=max(1, workers)) as pool:
        pending: dict[Future[dict[str, Any]], Job] = {}
        queue = list(todo)
        while queue or pending:
            while (
                queue and len(pending) < max(1, workers) and (max_cost is None or spent < max_cost)
            ):
                job = queue.pop(0)
                pending[pool.submit(run_job, job)] = job
            if not pending:
                break
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            for future in done:
                job = pending.pop(future)
                try:
                    rec = future.result()
                except Lan2cbError as exc:
                    rec = {"mission": job.mission.name, "config": job.config.name, "run": job.run,
                           "success": False, "verdict": str(exc), "error": True, "cost_usd": 0.0,
                           "folder": str(job.out)}  # fmt: skip
                spent += rec.get("cost_usd") or 0.0
                if on_done is not None:
                    on_done(rec)
                yield rec


def default_workers() -> int:
    return max(1, min(2, os.cpu_count() or 1))


def config_dicts(configs: list[Config]) -> list[dict[str, Any]]:
    return [asdict(c) | {"name": c.name} for c in configs]
