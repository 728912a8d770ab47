"""``lan2cb run``: a mission with an LLM, its reference responses or its hand-written plan."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.console import Console

from ..errors import FleetError, Lan2cbError
from ..wording import counts, plural

if TYPE_CHECKING:  # (the mission and world models load in run, after its first status line)
    from ..mission import Mission
    from ..ros2.bridge import FleetPlant
    from ..runtime.rerun import Rerun
    from ..runtime.stopping import StopRequest

from ..llm.retry import DEFAULT_TOTAL_TIMEOUT_S
from .common import (
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_OK,
    FORCE_HELP,
    LIVE_BARE,
    LIVE_HELP,
    LLM_TIMEOUT_HELP,
    MAX_WALL_HELP,
    ON_OFF,
    PACK_HELP,
    SPEED_HELP,
    AnnouncedProvider,
    Steps,
    _default_out,
    _err,
    _given,
    _out,
    _progress,
    _report,
    _stop_signals,
    _wall_limit,
    app,
    check_code_mode,
    check_llm_timeout,
    check_packs,
    command_started,
    fail_bad_input,
    live_lines,
    observers,
    on_off,
    on_off_command,
    open_live,
    run_ok,
    run_steps,
)


@app.command(cls=on_off_command("--template", "--faithful", bare=LIVE_BARE))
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
            help=LLM_TIMEOUT_HELP + " (not used by --model manual).",
        ),
    ] = DEFAULT_TOTAL_TIMEOUT_S,
    world: Annotated[
        Path | None, typer.Option(help="World file, for a plain-text mission.")
    ] = None,
    template: Annotated[
        str,
        typer.Option(
            metavar="|".join(ON_OFF),
            help="Standardise the mission text with the expert template: on or off (the old "
            "--no-template is --template off).",
        ),
    ] = "on",
    faithful: Annotated[
        str,
        typer.Option(
            metavar="|".join(ON_OFF),
            help="Let the LLM select ready nodes and update statuses (the paper): on or off (the "
            "old bare --faithful is --faithful on).",
        ),
    ] = "off",
    code: Annotated[
        str,
        typer.Option(
            "--code",
            metavar="tree|ready",
            help="When code is written: tree = every action in one call after the tree is built; "
            "ready = the actions that become ready, one call per batch (the paper).",
        ),
    ] = "tree",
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
    force: Annotated[bool, typer.Option("--force", help=FORCE_HELP)] = False,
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
    fleet: Annotated[
        Path | None,
        typer.Option(
            "--fleet",
            metavar="FLEET.yaml",
            help="Drive a ROS 2 fleet over DDS instead of the simulator: poses in, Twists out, "
            "in real time (needs the ros2 extra).",
        ),
    ] = None,
    loopback: Annotated[
        bool,
        typer.Option(
            "--loopback",
            help="With --fleet: DDS over 127.0.0.1 only (the fleet is on this machine).",
        ),
    ] = False,
    pack: Annotated[
        list[str] | None,
        typer.Option("--pack", metavar="MODULE_OR_PATH", help=PACK_HELP),
    ] = None,
    live: Annotated[
        str | None, typer.Option("--live", metavar="[HOST:PORT]", help=LIVE_HELP)
    ] = None,
    speed: Annotated[float, typer.Option("--speed", metavar="FACTOR", help=SPEED_HELP)] = 1.0,
) -> None:
    """Run a mission: with an LLM, with its reference responses when no LLM is configured, or its
    hand-written plan; writes a run folder."""
    console = _out()
    steps = Steps(console)
    try:
        _run(ctx, console, steps, **ctx.params)
    finally:
        steps.stop()


def _run(ctx: typer.Context, console: Console, steps: Steps, *, mission: Path,
         model: str | None, base_url: str | None, llm_timeout: float, world: Path | None,
         template: str, faithful: str, code: str, plan_only: bool, max_calls: int | None,
         max_cost: float | None, max_repairs: int, out: Path | None, force: bool,
         seed: int | None, gif: bool, max_time: float | None, condition_every: int,
         max_wall: float | None, fleet: Path | None, loopback: bool,
         pack: list[str] | None, live: str | None, speed: float) -> None:  # fmt: skip
    """:func:`run`, its steps shown by ``steps``."""
    from ..llm import ScriptedProvider, configured_model, make_provider

    stop = _stop_signals(ctx)
    try:
        if base_url is not None and (model or configured_model()) is None:
            raise Lan2cbError(_BASE_URL_NEEDS_MODEL)
        check_llm_timeout(llm_timeout)
        check_code_mode(code)
        use_template, use_faithful = on_off("--template", template), on_off("--faithful", faithful)
        if max_time is not None and not max_time > 0:
            raise Lan2cbError(f"--max-time must be more than 0 seconds, got {max_time:g}")
        steps("loading the mission...")  # (the planner's imports are most of it)
        from ..planner.pipeline import PipelineOptions, run_mission
        from ..runtime.folder import check_run_folder
        from ..runtime.runfolder import run_plan_folder

        rerun = _rerun(mission, world, console)
        if rerun is not None:  # a run folder: its mission again, with its recorded options
            from ..mission import load_mission

            meta, root = load_mission(rerun.mission_file), rerun.source
            use_template = use_template if _given(ctx, "template") else rerun.template
            use_faithful = use_faithful if _given(ctx, "faithful") else rerun.faithful
            code = code if _given(ctx, "code") else rerun.code
            max_repairs = max_repairs if _given(ctx, "max_repairs") else rerun.max_repairs
            plan_only = plan_only or (rerun.plan and not model and root is not None)
        else:
            meta, root = _load_mission_arg(mission, world)
        target = out or _default_out(meta.id)
        check_run_folder(target, force=force)
        packs = check_packs(pack)
        if loopback and fleet is None:
            raise Lan2cbError("--loopback is only for --fleet (DDS on this machine)")
        plant = _connect(fleet, meta, loopback, console, stop) if fleet is not None else None
        limit = max_time or meta.limits.max_time
        shown = observers(live_lines(console), run_steps(steps, gif=gif, stop=stop))
        chosen = (
            rerun.pick_model(model, configured_model()) if rerun else model or configured_model()
        )
        view = open_live(live, plant.world if plant is not None else meta.world, speed, console)
        if view is not None:
            ctx.call_on_close(view.close)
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
                stop=stop, plant=plant, packs=packs, on_event=shown, live=view,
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
            provider = AnnouncedProvider(provider, steps)
            options = PipelineOptions(template=use_template, faithful=use_faithful, code=code,  # type: ignore[arg-type]
                                      max_repairs=max_repairs, max_calls=max_calls,
                                      max_cost=max_cost)  # fmt: skip
            wall = _wall_limit(max_wall, manual=provider.model == "manual")
            runner = lambda tick: run_mission(  # noqa: E731
                meta, provider, target, options=options, oracle=oracle, seed=seed, gif=gif,
                max_time=max_time, max_wall=wall, on_tick=tick, force=force, stop=stop,
                source=root, plant=plant, packs=packs, on_event=shown, live=view,
            )  # fmt: skip
        try:
            steps.stop()  # the spinner ends before the progress display starts (one at a time)
            with _progress(console) as progress:
                task = progress.add_task("starting...", total=limit)
                steps.show_in(progress, task)
                _, record = runner(lambda t: progress.update(task, completed=t))
        finally:
            steps.stop()
            if plant is not None:
                plant.close()  # zero Twists to every robot, whatever happened
    except FleetError as exc:
        steps.stop()
        _err().print(f"error: {exc}", markup=False)
        raise typer.Exit(EXIT_INTERRUPTED if stop.requested else EXIT_FAILED) from None
    except Lan2cbError as exc:
        steps.stop()
        raise fail_bad_input(exc) from None
    _report(console, record, target, started=command_started(ctx))
    if record.get("stop_reason") == "interrupted" or stop.requested:
        raise typer.Exit(EXIT_INTERRUPTED)
    raise typer.Exit(EXIT_OK if run_ok(record) else EXIT_FAILED)


_BASE_URL_NEEDS_MODEL = (
    "--base-url needs a model: give --model NAME (or set LAN2CB_MODEL); without one no server is "
    "called (the reference responses or the hand-written plan are used)"
)


def _connect(
    path: Path, mission: Mission, loopback: bool, console: Console, stop: StopRequest
) -> FleetPlant:
    """The fleet of ``path`` for ``mission``'s world, once every robot and object sent a pose."""
    from ..ros2 import require_cyclonedds
    from ..ros2.fleet import load_fleet

    require_cyclonedds()
    from ..ros2.bridge import FleetPlant

    fleet = load_fleet(path, mission.world)
    plant = FleetPlant(mission.world, fleet, loopback=loopback)
    try:
        count = counts([(len(fleet.robots), "robot"), (len(fleet.objects), "object")])
        console.print(
            f"waiting for the first pose of {count} on DDS domain "
            f"{fleet.domain}{' (loopback)' if loopback else ''}, up to {fleet.start_timeout_s:g} s",
            markup=False,
        )
        plant.wait_for_poses(
            stop=lambda: stop.requested,
            on_wait=lambda missing: console.print(
                f"  still waiting for {len(missing)}: {', '.join(missing[:4])}"
                + (" ..." if len(missing) > 4 else ""),
                markup=False,
            ),
        )
        plant.stop_all()  # lan2cb has the robots now: held until the run starts
    except BaseException:
        plant.close()
        raise
    console.print(
        f"fleet connected: {plural(len(fleet.robots), 'robot')}, "
        f"{plural(len(fleet.objects), 'object')}; "
        "the mission is planned for the measured positions",
        markup=False,
    )
    return plant


def _rerun(path: Path, world: Path | None, console: Console) -> Rerun | None:
    """How to run a run folder's mission again (None: ``path`` is not a run folder)."""
    from ..runtime.folder import is_run_folder
    from ..runtime.rerun import load_rerun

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
    from ..files import read_text
    from ..mission import Mission, load_mission, mission_path
    from ..world import load_world

    if world is not None and (path.is_dir() or path.suffix in (".yaml", ".yml")):
        raise Lan2cbError(
            f"{path}: --world is only for a plain-text mission (.txt, .md); a mission folder or "
            "mission.yaml has its own world"
        )
    if path.suffix in (".txt", ".md") or (world is not None and path.is_file()):
        if world is None:
            raise Lan2cbError(f"{path}: a plain-text mission needs --world WORLD.yaml")
        text = read_text(path)  # (a ValidationError of one line: missing, folder, not UTF-8, huge)
        return Mission(id=path.stem, description=text.strip(), world=load_world(world)), None
    mission = load_mission(mission_path(path))
    return mission, mission_path(path).parent
