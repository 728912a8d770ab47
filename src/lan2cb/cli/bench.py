"""``lan2cb bench``: missions x runs x configurations, Table I and the index page."""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable, Collection, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

from ..errors import Lan2cbError
from ..llm.factory import check_base_url
from ..llm.retry import DEFAULT_TOTAL_TIMEOUT_S
from ..wording import plural
from .common import (
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_OK,
    LLM_TIMEOUT_HELP,
    MAX_WALL_HELP,
    PACK_HELP,
    RAY_ADDRESS,
    _out,
    _stop_signals,
    _wall_limit,
    app,
    check_llm_timeout,
    check_packs,
    fail_bad_input,
    on_off_command,
)

TOGGLES: dict[str, tuple[bool, ...]] = {"on": (True,), "off": (False,), "both": (True, False)}
"""``--template`` and ``--faithful``: the settings each value benchmarks."""
CODE_CHOICES = ("tree", "ready", "both")
RAY_BARE = {"--ray": "local"}
"""A bare ``--ray`` starts a local Ray instance."""
"""``--code``: a code mode of :data:`lan2cb.planner.codegen.CODE_MODES`, or both."""


@app.command(cls=on_off_command(bare=RAY_BARE, bare_match={"--ray": RAY_ADDRESS}))
def bench(
    ctx: typer.Context,
    dataset: Annotated[Path, typer.Argument(help="Folder of mission folders.")] = Path(
        "data/missions"
    ),
    runs: Annotated[
        int, typer.Option(min=1, metavar="N", help="Runs per mission and configuration.")
    ] = 1,
    model: Annotated[
        str | None,
        typer.Option(
            metavar="NAME", help="LLM to benchmark (default: the missions' reference responses)."
        ),
    ] = None,
    base_url: Annotated[
        str | None, typer.Option(metavar="URL", help="OpenAI-compatible server URL.")
    ] = None,
    models_file: Annotated[
        Path | None,
        typer.Option(
            "--models",
            metavar="FILE",
            help="YAML file of the models to compare in one table (model, base_url, api_key_env "
            "each; see examples/models.yaml). Not with --model or --base-url.",
        ),
    ] = None,
    llm_timeout: Annotated[
        float,
        typer.Option(
            "--llm-timeout",
            metavar="SECONDS",
            help=LLM_TIMEOUT_HELP + " (and that run fails).",
        ),
    ] = DEFAULT_TOTAL_TIMEOUT_S,
    template: Annotated[
        str,
        typer.Option(
            metavar="|".join(TOGGLES),
            help="Expert template: on, off or both (the paper's ablation).",
        ),
    ] = "both",
    faithful: Annotated[
        str, typer.Option(metavar="|".join(TOGGLES), help="LLM bookkeeping: on, off or both.")
    ] = "off",
    code: Annotated[
        str,
        typer.Option(
            "--code",
            metavar="|".join(CODE_CHOICES),
            help="When code is written: tree (every action in one call), ready (one call per "
            "batch of ready actions, the paper) or both (to compare them).",
        ),
    ] = "tree",
    jobs: Annotated[
        int,
        typer.Option(
            min=1, metavar="N", help="Runs in parallel processes (with --ray: in flight)."
        ),
    ] = 1,
    ray: Annotated[
        str | None,
        typer.Option(
            "--ray",
            metavar="ADDRESS",
            help="Run each run as a Ray task: alone, on a new local Ray instance; auto, "
            "ray://HOST:PORT or HOST:PORT joins a running cluster. Run folders are fetched into "
            "--out. Needs the ray extra.",
        ),
    ] = None,
    out: Annotated[
        Path, typer.Option(help="Output folder (rerunning skips finished runs).")
    ] = Path("runs/bench"),
    max_cost: Annotated[
        float | None,
        typer.Option(metavar="USD", help="Stop starting runs once this many USD are spent."),
    ] = None,
    only: Annotated[
        list[str] | None,
        typer.Option(
            metavar="TEXT",
            help="Only missions whose id contains this text; repeat it or separate texts with "
            "commas (--only A02,B05) for several. A text that matches no mission is an error.",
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
    from ..bench.models import bench_configs, check_keys, describe_models, load_models
    from ..bench.runner import Config, config_dicts, discover, is_done, plan_jobs
    from ..bench.table import aggregate, render_markdown
    from ..runtime.folder import RunLock

    if ray is not None:
        from ..bench.cluster import RAY_MISSING, ray_available

        if not ray_available():
            raise fail_bad_input(Lan2cbError(RAY_MISSING))
    try:
        _check_choice("--template", template, TOGGLES)
        _check_choice("--faithful", faithful, TOGGLES)
        _check_choice("--code", code, CODE_CHOICES)
        check_llm_timeout(llm_timeout)
    except Lan2cbError as exc:
        raise fail_bad_input(exc) from None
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
    if models_file is not None and (model is not None or base_url is not None):
        raise fail_bad_input(
            Lan2cbError(
                "--models FILE names each model and its server: drop --model and --base-url"
            )
        )
    console = _out()
    try:
        if base_url is not None:
            check_base_url(base_url)  # before any run (each would fail alone)
        missions = discover(dataset, only=[t for o in only or [] for t in o.split(",")])
        chosen = model or None
        modes = ("tree", "ready") if code == "both" else (code,)
        if models_file is not None:
            entries = load_models(models_file)
            check_keys(entries, file=str(models_file))  # before any run (each would fail alone)
            configs = bench_configs(entries, TOGGLES[template], TOGGLES[faithful], modes)
            label = describe_models(entries)
        else:
            configs = [Config(chosen, t, f, base_url, c) for t in TOGGLES[template]
                       for f in TOGGLES[faithful] for c in modes]  # fmt: skip
            label = chosen or "the reference responses (fixtures, not a model's score)"
        job_list = plan_jobs(missions, configs, runs, out, _wall_limit(max_wall, manual=False),
                             llm_timeout=llm_timeout, packs=tuple(check_packs(pack)))  # fmt: skip
        ctx.with_resource(RunLock(out, "benchmark"))  # one benchmark per output folder at a time
        stop = _stop_signals(ctx)
        console.print(
            f"benchmark: {plural(len(missions), 'mission')} x "
            f"{plural(len(configs), 'configuration')} x {plural(runs, 'run')} = "
            f"{plural(len(job_list), 'run')} with {label}, "
            + ("1 at a time" if jobs == 1 else f"{jobs} in parallel")
            + ("" if ray is None else f" on {_ray_where(ray)}"),
            markup=False,
        )
        skipped = sum(1 for job in job_list if is_done(job))
        if skipped:
            console.print(
                f"skipped {plural(skipped, 'finished run')} (already in {out})", markup=False
            )
        records: list[dict[str, Any]] = []
        ran: list[dict[str, Any]] = []  # on_done sees the runs made now, not the skipped ones
        with _progress(console, len(job_list)) as show:
            for rec in _executor(ray)(
                job_list, workers=jobs, max_cost=max_cost, on_done=ran.append, stop=stop
            ):
                records.append(rec)
                show(rec, bool(ran) and ran[-1] is rec)
    except Lan2cbError as exc:
        raise fail_bad_input(exc) from None
    interrupted = [r for r in records if r.get("stop_reason") == "interrupted"]
    records = [r for r in records if r.get("stop_reason") != "interrupted"]  # not done: rerun
    table = aggregate([r for r in records if "category" in r], models=[c.model for c in configs])
    table["configs"] = config_dicts(configs)
    table["dataset"] = str(dataset)
    table["reference"] = all(c.model is None for c in configs)
    out.mkdir(parents=True, exist_ok=True)
    written = [out / "bench.json", out / "bench.md"]
    written[0].write_text(json.dumps(table, indent=2) + "\n", encoding="utf-8")
    title = f"lan2cb benchmark: {label}"
    markdown = render_markdown(table, title)
    written[1].write_text(markdown, encoding="utf-8")
    written.append(_bench_index(out, records, title, markdown.split("## Runs")[0]))
    done = len(records)
    ok = sum(1 for r in records if r.get("success"))
    not_started = len(job_list) - done - len(interrupted)
    if stop.requested:
        console.print(
            f"{stop.message()}: {plural(done, 'run')} done, {len(interrupted)} interrupted, "
            f"{not_started} not started; the same command runs the rest",
            markup=False,
        )
    elif done < len(job_list):
        console.print(
            f"stopped early: {plural(len(job_list) - done, 'run')} not started (cost cap)",
            markup=False,
        )
    # the last line names every file the bench wrote (each run also has its own folder)
    console.print(
        f"{ok}/{plural(done, 'run')} succeeded; wrote {', '.join(map(str, written))}",
        markup=False,
    )
    if stop.requested:
        raise typer.Exit(EXIT_INTERRUPTED)
    raise typer.Exit(EXIT_OK if ok == done == len(job_list) else EXIT_FAILED)


def _executor(ray: str | None) -> Callable[..., Iterator[dict[str, Any]]]:
    """What runs the jobs: local processes, or Ray tasks at the ``--ray`` address."""
    if ray is None:
        from ..bench.runner import execute_jobs

        return execute_jobs
    from functools import partial

    from ..bench.cluster import execute_jobs_ray

    return partial(execute_jobs_ray, address=ray)


def _ray_where(ray: str) -> str:
    from ..bench.cluster import describe

    return describe(ray)


def _either(values: Sequence[str]) -> str:
    """``on, off or both``."""
    return values[0] if len(values) == 1 else f"{', '.join(values[:-1])} or {values[-1]}"


def _check_choice(option: str, value: str, allowed: Collection[str]) -> None:
    """Refuse a value that is not one of the option's choices, in one line naming them."""
    if value not in allowed:
        raise Lan2cbError(f"{option} takes {_either(list(allowed))}, got {value!r}")


def _outcome(rec: dict[str, Any]) -> str:
    """How one run ended, for its progress line: ``success``, ``interrupted``, or ``failure`` /
    ``error`` with the reason (on one line, at most 200 characters)."""
    if rec.get("stop_reason") == "interrupted":
        return "interrupted"
    if rec.get("success"):
        return "success"
    reason = " ".join(str(rec.get("verdict") or "").split())
    if len(reason) > 200:
        reason = reason[:197].rstrip() + "..."
    kind = "error" if rec.get("error") else "failure"
    return f"{kind}: {reason}" if reason else kind


class _Totals:
    """The running totals of a bench, for its plain progress lines."""

    def __init__(self, total: int) -> None:
        self.total = total
        self.succeeded = self.failed = self.interrupted = 0
        self.start = time.monotonic()

    def add(self, rec: dict[str, Any]) -> None:
        if rec.get("stop_reason") == "interrupted":
            self.interrupted += 1
        elif rec.get("success"):
            self.succeeded += 1
        else:
            self.failed += 1

    def line(self, rec: dict[str, Any]) -> str:
        """``bench: 3/34 runs done (3 succeeded, 0 failed), 12.4 s: A01_x reference-template run1
        success`` (done: finished runs, the skipped ones included)."""
        counts = f"{self.succeeded} succeeded, {self.failed} failed"
        if self.interrupted:
            counts += f", {self.interrupted} interrupted"
        done = self.succeeded + self.failed
        return (
            f"bench: {done}/{plural(self.total, 'run')} done ({counts}), "
            f"{time.monotonic() - self.start:.1f} s: {rec.get('mission', '?')} "
            f"{rec.get('config', '?')} run{rec.get('run', '?')} {_outcome(rec)}"
        )


def _interactive(console: Console) -> bool:
    """Whether to show a progress bar: the console is interactive (rich: a terminal, not
    TERM=dumb) and its output really is a terminal, so a FORCE_COLOR set for a CI log still gets
    plain lines; rich's TTY_INTERACTIVE=1 or 0 decides on its own."""
    forced = os.environ.get("TTY_INTERACTIVE")
    if forced in ("0", "1"):
        return forced == "1"
    isatty = getattr(console.file, "isatty", None)
    try:
        return console.is_interactive and isatty is not None and bool(isatty())
    except ValueError:  # a closed stream
        return False


@contextmanager
def _progress(console: Console, total: int) -> Iterator[Callable[[dict[str, Any], bool], None]]:
    """Show the bench's progress; yields ``show(record, ran)``, called once per run (``ran``:
    made now, not a finished one skipped). On a terminal: a rich progress bar. Otherwise (a log
    file, a pipe, CI): one plain line per run made, with the running totals."""
    if not _interactive(console):
        totals = _Totals(total)

        def line(rec: dict[str, Any], ran: bool) -> None:
            totals.add(rec)
            if ran:
                console.print(totals.line(rec), markup=False)

        yield line
        return
    columns = (TextColumn("{task.description}"), BarColumn(),
               TextColumn(f"{{task.completed}}/{plural(total, 'run')}"), TimeElapsedColumn())  # fmt: skip
    with Progress(*columns, console=console, transient=True) as progress:
        task = progress.add_task("benchmark", total=total)

        def advance(rec: dict[str, Any], ran: bool) -> None:
            word = "ok" if rec.get("success") else "FAIL"
            progress.update(task, advance=1, description=f"{rec.get('mission', '?')} {word}")

        yield advance


def _bench_index(out: Path, records: list[dict], title: str, table: str) -> Path:
    """The index page: Table I, then every run linked to its report; returns its path."""
    from ..viz.index import write_index

    return write_index(out, [Path(r["folder"]) for r in records if r.get("folder")], title, table)
