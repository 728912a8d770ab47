"""``lan2cb bench``: missions x runs x configurations, Table I and the index page."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

from ..errors import Lan2cbError

if TYPE_CHECKING:
    pass

from ..llm.factory import check_base_url
from ..llm.retry import DEFAULT_TOTAL_TIMEOUT_S
from .common import (
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_OK,
    LLM_TIMEOUT_HELP,
    MAX_WALL_HELP,
    PACK_HELP,
    _out,
    _stop_signals,
    _wall_limit,
    app,
    check_code_mode,
    check_llm_timeout,
    check_packs,
    fail_bad_input,
)


@app.command()
def bench(
    ctx: typer.Context,
    dataset: Annotated[Path, typer.Argument(help="Folder of mission folders.")] = Path(
        "data/missions"
    ),
    runs: Annotated[int, typer.Option(min=1, help="Runs per mission and configuration.")] = 1,
    model: Annotated[
        str | None,
        typer.Option(help="LLM to benchmark (default: the missions' reference responses)."),
    ] = None,
    base_url: Annotated[str | None, typer.Option(help="OpenAI-compatible server URL.")] = None,
    llm_timeout: Annotated[
        float,
        typer.Option(
            "--llm-timeout",
            metavar="SECONDS",
            help=LLM_TIMEOUT_HELP + " (and that run fails).",
        ),
    ] = DEFAULT_TOTAL_TIMEOUT_S,
    template: Annotated[
        str, typer.Option(help="Expert template: both (the paper's ablation), on or off.")
    ] = "both",
    faithful: Annotated[str, typer.Option(help="LLM bookkeeping: off, on or both.")] = "off",
    code: Annotated[
        str,
        typer.Option(
            "--code",
            metavar="tree|ready|both",
            help="When code is written: tree (every action in one call), ready (one call per "
            "batch of ready actions, the paper) or both (to compare them).",
        ),
    ] = "tree",
    jobs: Annotated[int, typer.Option(min=1, help="Runs in parallel processes.")] = 1,
    out: Annotated[
        Path, typer.Option(help="Output folder (rerunning skips finished runs).")
    ] = Path("runs/bench"),
    max_cost: Annotated[
        float | None, typer.Option(help="Stop starting runs once this many USD are spent.")
    ] = None,
    only: Annotated[
        list[str] | None,
        typer.Option(
            help="Only missions whose id contains this text; repeat it or separate texts with "
            "commas (--only A02,B05) for several. A text that matches no mission is an error."
        ),
    ] = None,
    max_wall: Annotated[
        float | None,
        typer.Option("--max-wall", min=0, metavar="SECONDS", help=MAX_WALL_HELP + " Per run."),
    ] = None,
    pack: Annotated[
        list[str] | None,
        typer.Option("--pack", metavar="MODULE_OR_PATH", help=PACK_HELP),
    ] = None,
) -> None:
    """Benchmark missions x runs x configurations; writes bench.json, bench.md and index.html."""
    from ..bench.runner import Config, config_dicts, discover, execute_jobs, plan_jobs
    from ..bench.table import aggregate, render_markdown
    from ..runtime.folder import RunLock

    try:
        check_llm_timeout(llm_timeout)
        check_code_mode(code, both=True)
    except Lan2cbError as exc:
        raise fail_bad_input(exc) from None
    choices = {"both": (True, False), "on": (True,), "off": (False,)}
    if template not in choices or faithful not in choices:
        raise fail_bad_input(Lan2cbError("--template and --faithful take both, on or off"))
    if model is not None and model.strip().lower() == "manual":
        raise fail_bad_input(
            Lan2cbError(
                "bench does not take --model manual; answer by hand with 'lan2cb run MISSION --model manual'"
            )
        )
    if base_url is not None and model is None:
        raise fail_bad_input(
            Lan2cbError(
                "--base-url needs --model NAME: without one bench replays the missions' reference "
                "responses and calls no server"
            )
        )
    console = _out()
    try:
        if base_url is not None:
            check_base_url(base_url)  # before any run (each would fail alone)
        missions = discover(dataset, only=[t for o in only or [] for t in o.split(",")])
        chosen = model or None
        modes = ("tree", "ready") if code == "both" else (code,)
        configs = [Config(chosen, t, f, base_url, c) for t in choices[template]
                   for f in choices[faithful] for c in modes]  # fmt: skip
        job_list = plan_jobs(missions, configs, runs, out, _wall_limit(max_wall, manual=False),
                             llm_timeout=llm_timeout, packs=tuple(check_packs(pack)))  # fmt: skip
        ctx.with_resource(RunLock(out, "benchmark"))  # one benchmark per output folder at a time
        stop = _stop_signals(ctx)
        label = chosen or "the reference responses (fixtures, not a model's score)"
        console.print(
            f"benchmark: {len(missions)} missions x {len(configs)} configurations x {runs} runs "
            f"= {len(job_list)} runs with {label}, {jobs} parallel",
            markup=False,
        )
        records = []
        with Progress(TextColumn("{task.description}"), BarColumn(), TextColumn("{task.completed}/{task.total} runs"),
                      TimeElapsedColumn(), console=console, transient=True) as progress:  # fmt: skip
            task = progress.add_task("benchmark", total=len(job_list))
            for rec in execute_jobs(job_list, workers=jobs, max_cost=max_cost, stop=stop):
                records.append(rec)
                progress.update(
                    task,
                    advance=1,
                    description=f"{rec['mission']} {'ok' if rec.get('success') else 'FAIL'}",
                )
    except Lan2cbError as exc:
        raise fail_bad_input(exc) from None
    interrupted = [r for r in records if r.get("stop_reason") == "interrupted"]
    records = [r for r in records if r.get("stop_reason") != "interrupted"]  # not done: rerun
    table = aggregate([r for r in records if "category" in r])
    table["configs"] = config_dicts(configs)
    table["dataset"] = str(dataset)
    table["reference"] = chosen is None
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench.json").write_text(json.dumps(table, indent=2) + "\n", encoding="utf-8")
    title = f"lan2cb benchmark: {label}"
    markdown = render_markdown(table, title)
    (out / "bench.md").write_text(markdown, encoding="utf-8")
    _bench_index(out, records, title, markdown.split("## Runs")[0])
    done = len(records)
    ok = sum(1 for r in records if r.get("success"))
    console.print(
        f"{ok}/{done} runs succeeded; wrote {out / 'bench.json'}, {out / 'bench.md'}", markup=False
    )
    if stop.requested:
        console.print(
            f"{stop.message()}: {done} runs done, {len(interrupted)} interrupted, "
            f"{len(job_list) - done - len(interrupted)} not started; the same command runs the "
            "rest",
            markup=False,
        )
        raise typer.Exit(EXIT_INTERRUPTED)
    if done < len(job_list):
        console.print(
            f"stopped early: {len(job_list) - done} runs not started (cost cap)", markup=False
        )
    raise typer.Exit(EXIT_OK if ok == done == len(job_list) else EXIT_FAILED)


def _bench_index(out: Path, records: list[dict], title: str, table: str) -> None:
    """The index page: Table I, then every run linked to its report."""
    from ..viz.index import write_index

    write_index(out, [Path(r["folder"]) for r in records if r.get("folder")], title, table)
