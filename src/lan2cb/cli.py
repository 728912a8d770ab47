"""The ``lan2cb`` command line.

Exit status: 0 success, 1 ran but failed, 2 bad input (one clear line per problem, no traceback).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

from . import __version__
from .errors import Lan2cbError, ValidationError
from .world import load_world, world_json_schema

app = typer.Typer(
    name="lan2cb",
    help="Language to Collective Behavior: natural-language missions for robot teams.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2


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

    return Path("runs") / f"{name}-{datetime.now().strftime('%Y%m%d-%H%M%S')}"


@app.command()
def run(
    mission: Annotated[Path, typer.Argument(help="A plan folder (mission.yaml + plan/).")],
    out: Annotated[
        Path | None, typer.Option(help="Run folder (default: runs/<id>-<time>).")
    ] = None,
    seed: Annotated[int | None, typer.Option(help="Simulator seed (default: the world's).")] = None,
    gif: Annotated[bool, typer.Option("--gif/--no-gif", help="Draw replay.gif.")] = True,
    max_time: Annotated[
        float | None, typer.Option(help="Simulated seconds (default: the mission's limit).")
    ] = None,
    condition_every: Annotated[
        int, typer.Option(help="Evaluate trigger and finish units every N ticks.")
    ] = 1,
) -> None:
    """Run a mission's plan on the simulator and write a run folder."""
    from .mission import load_mission, mission_path
    from .runtime.runfolder import run_plan_folder

    console = _out()
    try:
        meta = load_mission(mission_path(mission if mission.is_dir() else mission.parent))
        target = out or _default_out(meta.id)
        limit = max_time or meta.limits.max_time
        console.print(f"running the hand-written plan of {meta.id!r} (no LLM)", markup=False)
        with _progress(console) as progress:
            task = progress.add_task("running", total=limit)
            outcome, record = run_plan_folder(
                mission,
                target,
                seed=seed,
                gif=gif,
                max_time=max_time,
                condition_every=condition_every,
                on_tick=lambda t: progress.update(task, completed=t),
            )
    except Lan2cbError as exc:
        raise fail_bad_input(exc) from None
    _report(console, record, target)
    raise typer.Exit(EXIT_OK if outcome.mission_finished else EXIT_FAILED)


def _report(console: Console, record: dict, target: Path) -> None:
    verdict = (
        "mission finished" if record["mission_finished"] else f"stopped: {record['stop_reason']}"
    )
    console.print(
        f"{verdict} after {record['sim_time_s']:.1f} s simulated ({record['ticks']} ticks, "
        f"{record['wall_s']:.1f} s wall); faults {record['faults']}, replans {record['replans']}",
        markup=False,
    )
    console.print(f"run folder: {target}", markup=False)


@app.command()
def replay(
    run_dir: Annotated[Path, typer.Argument(help="A run folder written by 'lan2cb run'.")],
    out: Annotated[Path | None, typer.Option(help="Where to write the replay run.")] = None,
    gif: Annotated[bool, typer.Option("--gif/--no-gif", help="Draw replay.gif.")] = False,
) -> None:
    """Re-run a recorded run without any LLM and check it reproduces the same trajectory."""
    from .runtime.runfolder import replay as replay_run

    console = _out()
    try:
        report = replay_run(run_dir, out, gif=gif)
    except Lan2cbError as exc:
        raise fail_bad_input(exc) from None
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
