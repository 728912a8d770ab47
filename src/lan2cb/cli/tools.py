"""The commands around runs: validate, schema, demo, doctor, render and replay."""

from __future__ import annotations

import functools
import json
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

from ..errors import Lan2cbError
from ..wording import plural

if TYPE_CHECKING:
    from ..viz.live import LiveView
from .common import (
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_OK,
    FORCE_HELP,
    LIVE_BARE,
    LIVE_HELP,
    SPEED_HELP,
    _default_out,
    _err,
    _out,
    _report,
    _stop_signals,
    app,
    command_started,
    fail_bad_input,
    on_off_command,
    open_live,
)


@app.command()
def validate(
    path: Annotated[
        Path,
        typer.Argument(
            help="A world file, a mission folder or mission.yaml, a plan folder, a bt.json, a "
            "code unit (.py) or a fleet file."
        ),
    ],
    against: Annotated[
        Path | None,
        typer.Option(
            "--against",
            metavar="WORLD_OR_MISSION",
            help="Also check a fleet file against this world file or mission (every robot "
            "mapped, kinds, pose topics of moving objects).",
        ),
    ] = None,
) -> None:
    """Check an input file; print every problem with its file, field and reason."""
    from ..validate import validate_path

    try:
        summary = validate_path(path, against)
    except Lan2cbError as exc:
        raise fail_bad_input(exc) from None
    _out().print(summary, markup=False)


@app.command()
def schema(
    out: Annotated[Path | None, typer.Option(help="Write to this file instead of stdout.")] = None,
    fleet: Annotated[
        bool, typer.Option("--fleet", help="The schema of fleet files instead of world files.")
    ] = False,
) -> None:
    """Print the JSON Schema of world files (or of fleet files, with --fleet)."""
    from ..ros2.fleet import fleet_json_schema
    from ..world import world_json_schema

    text = json.dumps(fleet_json_schema() if fleet else world_json_schema(), indent=2)
    if out is None:
        typer.echo(text)
    else:
        out.write_text(text + "\n", encoding="utf-8")
        _out().print(f"wrote {out}", markup=False)


@app.command()
def demo(
    out: Annotated[
        Path | None,
        typer.Option(help="Folder for the picture and trajectory (default: runs/demo-<time>)."),
    ] = None,
    force: Annotated[bool, typer.Option("--force", help=FORCE_HELP)] = False,
    world_path: Annotated[
        Path | None, typer.Option("--world", help="World to use (default: the packaged pen scene).")
    ] = None,
    pen: Annotated[int, typer.Option(help="Id of the region to herd into.")] = 0,
    seed: Annotated[int | None, typer.Option(help="Simulator seed (default: the world's).")] = None,
    max_time: Annotated[float, typer.Option(help="Simulated seconds before giving up.")] = 120.0,
) -> None:
    """Run the scripted demo: robots herd objects into a pen with the behavior library (no LLM);
    --out and --force as for 'lan2cb run'."""
    from ..demo import demo_world_path, run_herding
    from ..runtime.folder import check_run_folder, claim_run_folder
    from ..viz import save_run_picture
    from ..world import load_world

    target = out or _default_out("demo")
    try:
        check_run_folder(target, force=force)  # refused before the simulation, nothing made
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
    try:
        lock = claim_run_folder(target, force=force, purpose="demo")  # as a run does
    except Lan2cbError as exc:
        raise fail_bad_input(exc) from None
    verdict = "success" if outcome.success else "not finished"
    with lock:
        traj = outcome.sim.trajectory
        traj.save(target / "trajectory.npz")
        picture = save_run_picture(
            world,
            traj.robots,
            traj.objects[-1],
            target / "demo.png",
            title=f"herding demo: {outcome.inside}/{outcome.total} in the pen after "
            f"{outcome.time:.1f} s",
        )
        record = {"demo": "herding", "success": outcome.success, "pen": pen,
                  "inside": outcome.inside, "total": outcome.total,
                  "sim_time_s": round(outcome.time, 3), "ticks": outcome.ticks,
                  "shield_interventions": outcome.shield_interventions,
                  "seed": outcome.sim.seed}  # fmt: skip
        (target / "result.json").write_text(json.dumps(record, indent=2) + "\n", encoding="utf-8")
    console.print(
        f"{verdict}: {outcome.inside}/{plural(outcome.total, 'object')} in region {pen} after "
        f"{outcome.time:.1f} s ({plural(outcome.ticks, 'tick')}, "
        f"{plural(outcome.shield_interventions, 'shield intervention')})",
        markup=False,
    )
    console.print(f"picture: {picture}\ntrajectory: {target / 'trajectory.npz'}", markup=False)
    raise typer.Exit(EXIT_OK if outcome.success else EXIT_FAILED)


@app.command()
def doctor(
    ray: Annotated[
        str | None,
        typer.Option(
            "--ray",
            metavar="ADDRESS",
            help="Check every node of the Ray cluster at ADDRESS (auto, ray://HOST:PORT or "
            "HOST:PORT; local: a new local instance) instead: one line per node (needs the ray "
            "extra).",
        ),
    ] = None,
) -> None:
    """Show which sandbox protections this machine offers and which the worker has, one line
    each (from a real worker's hardening report); with --ray, one line per cluster node."""
    from ..sandbox import SandboxError
    from ..sandbox.doctor import doctor_lines

    if ray is not None:
        from ..bench.cluster import doctor_nodes

        try:
            for line in doctor_nodes(ray):
                _out().print(line, markup=False)
        except Lan2cbError as exc:
            raise fail_bad_input(exc) from None
        return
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
    from ..errors import Interrupted
    from ..runtime.runfolder import render as render_run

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


def _llm_replayer(run_dir: Path, out: Path, gif: bool, live: LiveView | None = None) -> tuple:
    from ..planner.pipeline import replay_llm_run

    return replay_llm_run(run_dir, out, gif=gif, live=live)


@app.command(cls=on_off_command(bare=LIVE_BARE))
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
    live: Annotated[
        str | None, typer.Option("--live", metavar="[HOST:PORT]", help=LIVE_HELP)
    ] = None,
    speed: Annotated[float, typer.Option("--speed", metavar="FACTOR", help=SPEED_HELP)] = 1.0,
) -> None:
    """Re-run a recorded run without any LLM and check it reproduces the same trajectory."""
    from ..runtime.replay import replay as replay_run

    console = _out()
    stop = _stop_signals(ctx)
    try:
        view = None
        if live is not None:
            from ..mission import load_mission
            from ..runtime.folder import RunFiles
            from ..runtime.replay import check_run_files

            files = RunFiles(run_dir)
            check_run_files(files)
            view = open_live(live, load_mission(files.mission).world, speed, console)
            ctx.call_on_close(view.close)  # type: ignore[union-attr]
        replayer = functools.partial(_llm_replayer, live=view)
        report = replay_run(run_dir, out, gif=gif, llm_replay=replayer, force=force, stop=stop,
                            live=view)  # fmt: skip
    except Lan2cbError as exc:
        raise fail_bad_input(exc) from None
    target = out or run_dir / "replay"
    recorded = _recorded_llm(run_dir, report.record)
    started = command_started(ctx)
    frames = plural(report.ticks, "frame")
    if report.record.get("stop_reason") == "interrupted" or stop.requested:
        _report(console, report.record, target, started=started, replayed=recorded)
        raise typer.Exit(EXIT_INTERRUPTED)
    if report.plant is not None:  # a fleet run, replayed on the simulator: a comparison only
        same = "identical" if report.identical else f"differs from frame {report.first_difference}"
        console.print(
            f"the recording drove a {report.plant}; the replay ran on the simulator: {same}, "
            f"largest robot deviation {report.deviation_m:.3f} m ({frames})",
            markup=False,
        )
        _report(console, report.record, target, started=started, replayed=recorded)
        raise typer.Exit(EXIT_OK)
    if report.identical:
        console.print(f"replay identical to the recording ({frames})", markup=False)
    else:
        console.print(
            f"replay differs from the recording from frame {report.first_difference}", markup=False
        )
    _report(console, report.record, target, started=started, replayed=recorded)
    raise typer.Exit(EXIT_OK if report.identical else EXIT_FAILED)


def _recorded_llm(run_dir: Path, replayed: dict) -> dict | None:
    """The ``llm`` block of the recorded run (its ``result.json``; the replay's own, the recorded
    answers served again, when that is unreadable); None for a run that used no LLM."""
    try:
        recorded = json.loads((run_dir / "result.json").read_text(encoding="utf-8"))
    except (OSError, ValueError, RecursionError):
        recorded = {}
    llm = recorded.get("llm") if isinstance(recorded, dict) else None
    if not isinstance(llm, dict):
        llm = replayed.get("llm")
    return llm if isinstance(llm, dict) else None
