"""The ``lan2cb`` command line.

Exit status: 0 success, 1 ran but failed, 2 bad input (one clear line per problem, no traceback),
130 interrupted (SIGINT or SIGTERM: the run stops within a second or two and its folder is still
written, result.json and report.html included).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

from . import __version__
from .errors import Lan2cbError, ValidationError
from .mission import Mission
from .world import load_world, world_json_schema

if TYPE_CHECKING:
    from .runtime.rerun import Rerun
    from .runtime.stopping import StopRequest

app = typer.Typer(
    name="lan2cb",
    help="Language to Collective Behavior: natural-language missions for robot teams.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130

MAX_WALL_HELP = (
    "Stop a run after this many wall-clock seconds (stop reason max_wall; result.json and the "
    "report are still written; default 600, 0 for no limit)."
)


def _err() -> Console:
    return Console(stderr=True, highlight=False, soft_wrap=True)


def _out() -> Console:
    return Console(highlight=False, soft_wrap=True)


def fail_bad_input(error: Lan2cbError) -> typer.Exit:
    """Print a user error, one line per problem, and return the exit for status 2."""
    console = _err()
    if isinstance(error, ValidationError):
        for problem in error.problems:
            console.print(f"error: {problem}", markup=False)
    else:
        console.print(f"error: {error}", markup=False)
    return typer.Exit(EXIT_BAD_INPUT)


def _version(value: bool) -> None:
    if value:
        _out().print(f"lan2cb {__version__}")
        raise typer.Exit()


@app.callback()
def main(
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="Print the version.")
    ] = False,
) -> None:
    """Language to Collective Behavior."""


@app.command()
def validate(
    path: Annotated[
        Path,
        typer.Argument(
            help="A world file, a mission folder or mission.yaml, a plan folder, a bt.json or a "
            "code unit (.py)."
        ),
    ],
) -> None:
    """Check an input file; print every problem with its file, field and reason."""
    from .validate import validate_path

    try:
        summary = validate_path(path)
    except Lan2cbError as exc:
        raise fail_bad_input(exc) from None
    _out().print(summary, markup=False)


@app.command()
def schema(
    out: Annotated[Path | None, typer.Option(help="Write to this file instead of stdout.")] = None,
) -> None:
    """Print the JSON Schema of world files."""
    text = json.dumps(world_json_schema(), indent=2)
    if out is None:
        typer.echo(text)
    else:
        out.write_text(text + "\n", encoding="utf-8")
        _out().print(f"wrote {out}", markup=False)


@app.command()
def demo(
    out: Annotated[Path, typer.Option(help="Folder for the picture and trajectory.")] = Path(
        "runs/demo"
    ),
    world_path: Annotated[
        Path | None, typer.Option("--world", help="World to use (default: the packaged pen scene).")
    ] = None,
    pen: Annotated[int, typer.Option(help="Id of the region to herd into.")] = 0,
    seed: Annotated[int | None, typer.Option(help="Simulator seed (default: the world's).")] = None,
    max_time: Annotated[float, typer.Option(help="Simulated seconds before giving up.")] = 120.0,
) -> None:
    """Run the scripted demo: robots herd objects into a pen with the behavior library (no LLM)."""
    from .demo import demo_world_path, run_herding
    from .viz import save_run_picture

    try:
        world = load_world(world_path or demo_world_path())
        world.region(pen)
    except Lan2cbError as exc:
        raise fail_bad_input(exc) from None
    except KeyError:
        raise fail_bad_input(Lan2cbError(f"the world has no region with id {pen}")) from None
    console = _out()
    console.print(
        "Scripted demo (no LLM): herding with lib.goals.herd, the controller and the shield"
    )
    with Progress(
        TextColumn("simulating"),
        BarColumn(),
        TextColumn("{task.completed:.1f}/{task.total:.0f} s"),
        TimeElapsedColumn(),
        console=console,
        transient=True,
    ) as progress:
        task = progress.add_task("sim", total=max_time)
        outcome = run_herding(
            world,
            pen,
            max_time=max_time,
            seed=seed,
            on_tick=lambda t: progress.update(task, completed=t),
        )
    out.mkdir(parents=True, exist_ok=True)
    traj = outcome.sim.trajectory
    traj.save(out / "trajectory.npz")
    verdict = "success" if outcome.success else "not finished"
    picture = save_run_picture(
        world,
        traj.robots,
        traj.objects[-1],
        out / "demo.png",
        title=f"herding demo: {outcome.inside}/{outcome.total} in the pen after {outcome.time:.1f} s",
    )
    console.print(
        f"{verdict}: {outcome.inside}/{outcome.total} objects in region {pen} after "
        f"{outcome.time:.1f} s ({outcome.ticks} ticks, {outcome.shield_interventions} shield "
        f"interventions)",
        markup=False,
    )
    console.print(f"picture: {picture}\ntrajectory: {out / 'trajectory.npz'}", markup=False)
    raise typer.Exit(EXIT_OK if outcome.success else EXIT_FAILED)


def _progress(console: Console) -> Progress:
    return Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        TextColumn("{task.completed:.1f}/{task.total:.0f} s simulated"),
        TimeElapsedColumn(),
        console=console,
        transient=True,
    )


def _default_out(name: str) -> Path:
    from datetime import datetime

    base = Path("runs") / f"{name}-{datetime.now().strftime('%Y%m%d-%H%M%S')}"
    path, n = base, 1
    while path.exists():  # two runs of one mission in the same second
        n += 1
        path = base.with_name(f"{base.name}-{n}")
    return path


def _stop_signals(ctx: typer.Context) -> StopRequest:
    """Route SIGINT/SIGTERM to a stop request until the command ends (see
    :mod:`lan2cb.runtime.stopping`; once a signal came they stay routed, so a second Ctrl-C
    cannot raise while the interpreter exits)."""
    from .runtime.stopping import stop_on_signals

    return ctx.with_resource(stop_on_signals(linger=True))


def _given(ctx: typer.Context, name: str) -> bool:
    """True if the option ``name`` was given on the command line (not its default)."""
    source = ctx.get_parameter_source(name)
    return source is not None and source.name not in ("DEFAULT", "DEFAULT_MAP")


@app.command()
def run(
    ctx: typer.Context,
    mission: Annotated[
        Path,
        typer.Argument(
            help="A mission folder, a mission.yaml, a text file with --world, or a run folder "
            "(runs its mission again, with its recorded options unless given here)."
        ),
    ],
    model: Annotated[
        str | None,
        typer.Option(
            help="LLM, e.g. openai/gpt-4.1, ollama/llama3.1, or manual to answer by hand "
            "(default: LAN2CB_MODEL)."
        ),
    ] = None,
    base_url: Annotated[
        str | None, typer.Option(help="OpenAI-compatible server URL (default: the preset's).")
    ] = None,
    llm_timeout: Annotated[
        float,
        typer.Option(
            "--llm-timeout",
            metavar="SECONDS",
            help="Longest time of one LLM call, retries and waits included; a server that "
            "stalls or trickles bytes then fails the call with a one-line reason (not used by "
            "--model manual).",
        ),
    ] = 300.0,
    world: Annotated[
        Path | None, typer.Option(help="World file, for a plain-text mission.")
    ] = None,
    template: Annotated[
        bool, typer.Option("--template/--no-template", help="Standardise with the expert template.")
    ] = True,
    faithful: Annotated[
        bool, typer.Option(help="Let the LLM select ready nodes and update statuses (the paper).")
    ] = False,
    plan_only: Annotated[
        bool,
        typer.Option("--plan", help="Run the folder's hand-written plan/ even if an LLM is set."),
    ] = False,
    max_calls: Annotated[int | None, typer.Option(help="Stop after this many LLM calls.")] = None,
    max_cost: Annotated[
        float | None, typer.Option(help="Stop once this many USD are spent.")
    ] = None,
    max_repairs: Annotated[int, typer.Option(help="Repair rounds per LLM answer.")] = 2,
    out: Annotated[
        Path | None, typer.Option(help="Run folder (default: runs/<id>-<time>).")
    ] = None,
    force: Annotated[
        bool,
        typer.Option(
            "--force",
            help="Replace the earlier run in a non-empty --out (only a run folder: nothing "
            "else is deleted).",
        ),
    ] = False,
    seed: Annotated[int | None, typer.Option(help="Simulator seed (default: the world's).")] = None,
    gif: Annotated[bool, typer.Option("--gif/--no-gif", help="Draw replay.gif.")] = True,
    max_time: Annotated[
        float | None, typer.Option(help="Simulated seconds (default: the mission's limit).")
    ] = None,
    condition_every: Annotated[
        int, typer.Option(min=1, help="Evaluate trigger and finish units every N ticks.")
    ] = 1,
    max_wall: Annotated[
        float | None,
        typer.Option(
            "--max-wall",
            min=0,
            metavar="SECONDS",
            help=MAX_WALL_HELP + " With --model manual there is no limit unless this is given.",
        ),
    ] = None,
) -> None:
    """Run a mission: with an LLM, with its reference responses when no LLM is configured, or its
    hand-written plan; writes a run folder."""
    from .llm import ScriptedProvider, configured_model, make_provider
    from .planner.pipeline import PipelineOptions, run_mission
    from .runtime.folder import check_run_folder
    from .runtime.runfolder import run_plan_folder

    console = _out()
    stop = _stop_signals(ctx)
    try:
        if base_url is not None and (model or configured_model()) is None:
            raise Lan2cbError(_BASE_URL_NEEDS_MODEL)
        if not llm_timeout > 0:
            raise Lan2cbError(f"--llm-timeout must be more than 0 seconds, got {llm_timeout:g}")
        if max_time is not None and not max_time > 0:
            raise Lan2cbError(f"--max-time must be more than 0 seconds, got {max_time:g}")
        rerun = _rerun(mission, world, console)
        if rerun is not None:  # a run folder: its mission again, with its recorded options
            from .mission import load_mission

            meta, root = load_mission(rerun.mission_file), rerun.source
            template = template if _given(ctx, "template") else rerun.template
            faithful = faithful if _given(ctx, "faithful") else rerun.faithful
            max_repairs = max_repairs if _given(ctx, "max_repairs") else rerun.max_repairs
            plan_only = plan_only or (rerun.plan and not model and root is not None)
        else:
            meta, root = _load_mission_arg(mission, world)
        target = out or _default_out(meta.id)
        check_run_folder(target, force=force)
        limit = max_time or meta.limits.max_time
        chosen = (
            rerun.pick_model(model, configured_model()) if rerun else model or configured_model()
        )
        has_plan = root is not None and (root / "plan").is_dir()
        reference = root / "reference.yaml" if root is not None else None
        oracle = root / "oracle.py" if root is not None and (root / "oracle.py").is_file() else None
        if plan_only or (chosen is None and has_plan):
            if not has_plan:
                raise Lan2cbError(f"{mission}: --plan needs a plan/ folder next to mission.yaml")
            console.print(f"running the hand-written plan of {meta.id!r} (no LLM)", markup=False)
            wall = _wall_limit(max_wall, manual=False)
            runner = lambda tick: run_plan_folder(  # noqa: E731
                root, target, seed=seed, gif=gif, max_time=max_time,
                condition_every=condition_every, on_tick=tick, max_wall=wall, force=force,
                stop=stop,
            )  # fmt: skip
        else:
            if chosen is None:
                if reference is None or not reference.is_file():
                    raise Lan2cbError(
                        f"{mission}: no LLM configured (--model, LAN2CB_MODEL or OPENAI_API_KEY) "
                        "and the mission has no reference.yaml to replay"
                    )
                provider = ScriptedProvider(reference)
                console.print(
                    "No LLM configured: replaying the mission's reference responses "
                    f"({reference}); these are fixtures, not a model's output.",
                    markup=False,
                )
            else:
                provider = make_provider(
                    chosen, base_url=base_url, manual_dir=target / "manual",
                    notify=lambda line: console.print(line, markup=False),
                    total_timeout_s=llm_timeout,
                )  # fmt: skip
                console.print(f"planning {meta.id!r} with {provider.model}", markup=False)
                if provider.model == "manual":
                    console.print(
                        f"answer each request in {target / 'manual'}: read NNN.request.md, "
                        "write the reply to NNN.reply.txt (Ctrl-C ends the run)",
                        markup=False,
                    )
            options = PipelineOptions(template=template, faithful=faithful, max_repairs=max_repairs,
                                      max_calls=max_calls, max_cost=max_cost)  # fmt: skip
            wall = _wall_limit(max_wall, manual=provider.model == "manual")
            runner = lambda tick: run_mission(  # noqa: E731
                meta, provider, target, options=options, oracle=oracle, seed=seed, gif=gif,
                max_time=max_time, max_wall=wall, on_tick=tick, force=force, stop=stop,
                source=root,
            )  # fmt: skip
        with _progress(console) as progress:
            task = progress.add_task("running", total=limit)
            _, record = runner(lambda t: progress.update(task, completed=t))
    except Lan2cbError as exc:
        raise fail_bad_input(exc) from None
    _report(console, record, target)
    if record.get("stop_reason") == "interrupted" or stop.requested:
        raise typer.Exit(EXIT_INTERRUPTED)
    ok = record["success"] if record.get("success") is not None else record["mission_finished"]
    raise typer.Exit(EXIT_OK if ok else EXIT_FAILED)


_BASE_URL_NEEDS_MODEL = (
    "--base-url needs a model: give --model NAME (or set LAN2CB_MODEL); without one no server is "
    "called (the reference responses or the hand-written plan are used)"
)


def _wall_limit(value: float | None, *, manual: bool) -> float | None:
    """The executive's wall-clock limit from ``--max-wall`` (None: no limit)."""
    from .runtime.executive import DEFAULT_MAX_WALL_S

    if value is None:
        return None if manual else DEFAULT_MAX_WALL_S
    return None if value == 0 else float(value)


def _rerun(path: Path, world: Path | None, console: Console) -> Rerun | None:
    """How to run a run folder's mission again (None: ``path`` is not a run folder)."""
    from .runtime.folder import is_run_folder
    from .runtime.rerun import load_rerun

    if path.name == "mission.yaml" and is_run_folder(path.parent):
        path = path.parent  # a run folder's mission.yaml: the run folder
    if not is_run_folder(path):
        return None
    if world is not None:
        raise Lan2cbError(
            f"{path}: --world is only for a plain-text mission; a run folder has its own"
        )
    rerun = load_rerun(path)
    for note in rerun.notes:
        console.print(note, markup=False)
    return rerun


def _load_mission_arg(path: Path, world: Path | None) -> tuple[Mission, Path | None]:
    """The mission a ``run`` argument names, and its folder (None for a plain-text mission)."""
    from .mission import Mission, load_mission, mission_path

    if world is not None and (path.is_dir() or path.suffix in (".yaml", ".yml")):
        raise Lan2cbError(
            f"{path}: --world is only for a plain-text mission (.txt, .md); a mission folder or "
            "mission.yaml has its own world"
        )
    if path.suffix in (".txt", ".md") or (world is not None and path.is_file()):
        if world is None:
            raise Lan2cbError(f"{path}: a plain-text mission needs --world WORLD.yaml")
        try:
            text = path.read_text(encoding="utf-8")
        except OSError as exc:
            raise Lan2cbError(f"{path}: cannot read: {exc.strerror or exc}") from None
        return Mission(id=path.stem, description=text.strip(), world=load_world(world)), None
    mission = load_mission(mission_path(path))
    return mission, mission_path(path).parent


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
            help="Longest time of one LLM call, retries and waits included; a server that "
            "stalls or trickles bytes then fails the call (and that run) with a one-line reason.",
        ),
    ] = 300.0,
    template: Annotated[
        str, typer.Option(help="Expert template: both (the paper's ablation), on or off.")
    ] = "both",
    faithful: Annotated[str, typer.Option(help="LLM bookkeeping: off, on or both.")] = "off",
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
) -> None:
    """Benchmark missions x runs x configurations; writes bench.json, bench.md and index.html."""
    from .bench.runner import Config, config_dicts, discover, execute_jobs, plan_jobs
    from .bench.table import aggregate, render_markdown
    from .runtime.folder import RunLock

    if not llm_timeout > 0:
        raise fail_bad_input(
            Lan2cbError(f"--llm-timeout must be more than 0 seconds, got {llm_timeout:g}")
        )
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
        missions = discover(dataset, only=[t for o in only or [] for t in o.split(",")])
        chosen = model or None
        configs = [
            Config(chosen, t, f, base_url) for t in choices[template] for f in choices[faithful]
        ]
        job_list = plan_jobs(missions, configs, runs, out, _wall_limit(max_wall, manual=False),
                             llm_timeout=llm_timeout)  # fmt: skip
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
    from .viz.index import write_index

    write_index(out, [Path(r["folder"]) for r in records if r.get("folder")], title, table)


@app.command()
def doctor() -> None:
    """Show which sandbox protections this machine offers and which the worker has, one line
    each (from a real worker's hardening report)."""
    from .sandbox import SandboxError
    from .sandbox.doctor import doctor_lines

    try:
        lines = doctor_lines()
    except SandboxError as exc:
        _err().print(f"error: the sandbox worker did not start: {exc}", markup=False)
        raise typer.Exit(EXIT_FAILED) from None
    console = _out()
    for line in lines:
        console.print(line, markup=False)


@app.command()
def render(
    ctx: typer.Context,
    run_dir: Annotated[Path, typer.Argument(help="A run folder.")],
    gif: Annotated[bool, typer.Option("--gif/--no-gif", help="Redraw replay.gif too.")] = True,
) -> None:
    """(Re)draw a run folder's replay.gif and report.html (the folder is locked meanwhile;
    Ctrl-C skips the GIF and still writes the report)."""
    from .errors import Interrupted
    from .runtime.runfolder import render as render_run

    stop = _stop_signals(ctx)
    try:
        written = render_run(run_dir, gif=gif, stop=stop)
    except Interrupted as exc:
        _out().print(str(exc), markup=False)
        raise typer.Exit(EXIT_INTERRUPTED) from None
    except Lan2cbError as exc:
        raise fail_bad_input(exc) from None
    for path in written:
        _out().print(f"wrote {path}", markup=False)


def _llm_replayer(run_dir: Path, out: Path, gif: bool) -> tuple:
    from .planner.pipeline import replay_llm_run

    return replay_llm_run(run_dir, out, gif=gif)


def _report(console: Console, record: dict, target: Path) -> None:
    """The end of a run on the console: how it ended and why (every failure names its reason),
    the LLM usage, the oracle's verdict and the run folder."""
    if record.get("assumptions"):
        console.print("assumptions (values the mission text left open):", markup=False)
        for item in record["assumptions"]:
            console.print(f"  - {item}", markup=False)
    reason = record.get("stop_message") or record.get("message")
    why = f" ({reason})" if reason else ""
    started = record.get("started", True)
    if record["mission_finished"]:
        verdict = "mission finished"
    elif record.get("stop_reason") == "interrupted":  # "stopped: interrupted by SIGINT ..."
        verdict = (
            f"stopped: {reason}"
            if (reason or "").startswith("interrupted")
            else f"stopped: interrupted{why}"
        )
    elif not started:
        verdict = f"the run never started: {record['stop_reason']}{why}"
    else:
        verdict = f"stopped: {record['stop_reason']}{why}"
    if started:
        console.print(
            f"{verdict} after {record['sim_time_s']:.1f} s simulated ({record['ticks']} ticks, "
            f"{record['wall_s']:.1f} s wall); faults {record['faults']}, replans "
            f"{record['replans']}",
            markup=False,
        )
    else:
        console.print(verdict, markup=False)
    llm = record.get("llm") or {}
    if llm.get("calls"):
        cost = llm.get("cost_usd")
        cost_text = "unknown cost" if cost is None else f"${cost:.4f}"
        basis = f" ({llm['cost_basis']})" if llm.get("cost_basis") else ""
        console.print(
            f"LLM: {llm['calls']} calls, {llm['input_tokens']} input + {llm['output_tokens']} output "
            f"tokens{' (estimated)' if llm.get('tokens_estimated') else ''}, {cost_text}{basis}; "
            f"errors {llm['errors']}, repairs {llm['repairs']}",
            markup=False,
        )
    if record.get("success") is not None:
        console.print(
            f"oracle: {'success' if record['success'] else 'failure'}: {record.get('verdict', '')}",
            markup=False,
        )
    if record.get("gif_skipped"):
        console.print(f"replay.gif {record['gif_skipped']}", markup=False)
    console.print(f"run folder: {target}", markup=False)


@app.command()
def replay(
    ctx: typer.Context,
    run_dir: Annotated[Path, typer.Argument(help="A run folder written by 'lan2cb run'.")],
    out: Annotated[
        Path | None,
        typer.Option(help="Where to write the replay run (default: RUN_DIR/replay, replaced)."),
    ] = None,
    force: Annotated[
        bool, typer.Option("--force", help="Replace the earlier run in a non-empty --out.")
    ] = False,
    gif: Annotated[bool, typer.Option("--gif/--no-gif", help="Draw replay.gif.")] = False,
) -> None:
    """Re-run a recorded run without any LLM and check it reproduces the same trajectory."""
    from .runtime.replay import replay as replay_run

    console = _out()
    stop = _stop_signals(ctx)
    try:
        report = replay_run(run_dir, out, gif=gif, llm_replay=_llm_replayer, force=force, stop=stop)
    except Lan2cbError as exc:
        raise fail_bad_input(exc) from None
    if report.record.get("stop_reason") == "interrupted" or stop.requested:
        _report(console, report.record, out or run_dir / "replay")
        raise typer.Exit(EXIT_INTERRUPTED)
    if report.identical:
        console.print(f"replay identical to the recording ({report.ticks} frames)", markup=False)
    else:
        console.print(
            f"replay differs from the recording from frame {report.first_difference}", markup=False
        )
    _report(console, report.record, out or run_dir / "replay")
    raise typer.Exit(EXIT_OK if report.identical else EXIT_FAILED)


if __name__ == "__main__":
    app()
