"""The commands around runs: validate, schema, demo, doctor, render and replay."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

from ..errors import Lan2cbError
from ..world import load_world, world_json_schema

if TYPE_CHECKING:
    pass

from .common import (
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_OK,
    _err,
    _out,
    _report,
    _stop_signals,
    app,
    fail_bad_input,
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

    text = json.dumps(fleet_json_schema() if fleet else world_json_schema(), indent=2)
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
    from ..demo import demo_world_path, run_herding
    from ..runtime.folder import check_out_path, make_folder
    from ..viz import save_run_picture

    try:
        check_out_path(out)  # refused before the simulation, nothing made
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
        make_folder(out)
    except Lan2cbError as exc:
        raise fail_bad_input(exc) from None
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


@app.command()
def doctor() -> None:
    """Show which sandbox protections this machine offers and which the worker has, one line
    each (from a real worker's hardening report)."""
    from ..sandbox import SandboxError
    from ..sandbox.doctor import doctor_lines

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


def _llm_replayer(run_dir: Path, out: Path, gif: bool) -> tuple:
    from ..planner.pipeline import replay_llm_run

    return replay_llm_run(run_dir, out, gif=gif)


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
    from ..runtime.replay import replay as replay_run

    console = _out()
    stop = _stop_signals(ctx)
    try:
        report = replay_run(run_dir, out, gif=gif, llm_replay=_llm_replayer, force=force, stop=stop)
    except Lan2cbError as exc:
        raise fail_bad_input(exc) from None
    if report.record.get("stop_reason") == "interrupted" or stop.requested:
        _report(console, report.record, out or run_dir / "replay")
        raise typer.Exit(EXIT_INTERRUPTED)
    if report.plant is not None:  # a fleet run, replayed on the simulator: a comparison only
        same = "identical" if report.identical else f"differs from frame {report.first_difference}"
        console.print(
            f"the recording drove a {report.plant}; the replay ran on the simulator: {same}, "
            f"largest robot deviation {report.deviation_m:.3f} m ({report.ticks} frames)",
            markup=False,
        )
        _report(console, report.record, out or run_dir / "replay")
        raise typer.Exit(EXIT_OK)
    if report.identical:
        console.print(f"replay identical to the recording ({report.ticks} frames)", markup=False)
    else:
        console.print(
            f"replay differs from the recording from frame {report.first_difference}", markup=False
        )
    _report(console, report.record, out or run_dir / "replay")
    raise typer.Exit(EXIT_OK if report.identical else EXIT_FAILED)
