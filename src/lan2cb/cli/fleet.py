"""``lan2cb fleet``: the built-in simulator as a ROS 2 fleet over DDS (issue 11).

``lan2cb fleet serve WORLD`` runs the world's simulator in real time and speaks ROS 2 topics
(Twist commands in, Odometry and PoseStamped poses out) on a DDS domain, so ``lan2cb run --fleet``
or any ROS 2 node can drive it like real robots. It needs the ``ros2`` extra, imported only when
the command runs.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from ..errors import Lan2cbError
from ..wording import plural
from .common import (
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_OK,
    HELP_SETTINGS,
    LIVE_BARE,
    LIVE_HELP,
    _err,
    _out,
    _stop_signals,
    app,
    fail_bad_input,
    on_off_command,
    open_live,
)

if TYPE_CHECKING:
    from ..ros2.fleet import Fleet
    from ..world.model import World

fleet_app = typer.Typer(
    help="Serve the simulator as a ROS 2 fleet over DDS.", no_args_is_help=True, **HELP_SETTINGS
)
app.add_typer(fleet_app, name="fleet")

MAX_LINES = 10
"""At most this many topic lines are printed before serving (then "... and K more")."""


def _load(path: Path) -> tuple[World, str]:
    """The world of a world file, a mission folder or mission.yaml, and its name (the mission's
    id, else the file's stem)."""
    from ..mission import mission_path
    from ..world import load_world
    from ..world.io import read_yaml

    p = mission_path(path)
    data: Any = read_yaml(p)
    world = load_world(p)
    if isinstance(data, dict) and "world" in data and "arena" not in data:
        name = data.get("id")
        return world, str(name) if isinstance(name, str | int) else p.parent.name
    return world, p.stem


def _check_options(domain: int, rate: float | None, timeout: float, max_time: float | None) -> None:
    if not 0 <= domain <= 232:
        raise Lan2cbError(f"--domain must be a DDS domain id from 0 to 232, got {domain}")
    if rate is not None and not (math.isfinite(rate) and rate > 0):
        raise Lan2cbError(f"--rate must be more than 0 Hz, got {rate:g}")
    if rate is not None and rate < 1:
        raise Lan2cbError(f"--rate must be at least 1 Hz (a tick of at most 1 s), got {rate:g}")
    if not (math.isfinite(timeout) and timeout > 0):
        raise Lan2cbError(f"--command-timeout must be more than 0 seconds, got {timeout:g}")
    if max_time is not None and not (math.isfinite(max_time) and max_time > 0):
        raise Lan2cbError(f"--max-time must be more than 0 seconds, got {max_time:g}")


def topic_lines(fleet: Fleet, world: World, limit: int = MAX_LINES) -> list[str]:
    """One line per robot and mapped object naming its DDS topics, at most ``limit`` lines.

    Args:
        fleet: the fleet.
        world: its world (for the object kinds).
        limit: the most lines; the last then says how many were left out.

    Returns:
        Lines like ``robot 0 (holonomic): rt/robot0/cmd_vel -> rt/robot0/odom``.
    """
    kinds = {o.id: o.kind for o in world.objects}
    lines = [
        f"robot {rid} ({r.kind}): {fleet.command_topic(rid)} -> {fleet.pose_topic(rid)}"
        for rid, r in fleet.robots.items()
    ]
    lines += [f"object {oid} ({kinds[oid]}): -> {fleet.object_topic(oid)}" for oid in fleet.objects]
    if len(lines) > limit:
        lines = [*lines[: limit - 1], f"... and {len(lines) - limit + 1} more"]
    return lines


@fleet_app.command(cls=on_off_command(bare=LIVE_BARE))
def serve(
    ctx: typer.Context,
    world_or_mission: Annotated[
        Path,
        typer.Argument(
            metavar="WORLD_OR_MISSION", help="A world file, a mission folder or mission.yaml."
        ),
    ],
    domain: Annotated[int, typer.Option(help="DDS domain id (ROS_DOMAIN_ID), 0-232.")] = 0,
    rate: Annotated[
        float | None,
        typer.Option(
            metavar="HZ", help="Ticks per second, real time (default 1 / the world's dt)."
        ),
    ] = None,
    seed: Annotated[int | None, typer.Option(help="Simulator seed (default: the world's).")] = None,
    command_timeout: Annotated[
        float,
        typer.Option(
            "--command-timeout",
            metavar="SECONDS",
            help="A robot whose last command is older than this stops.",
        ),
    ] = 0.5,
    loopback: Annotated[
        bool,
        typer.Option("--loopback", help="DDS over 127.0.0.1 only (both ends on this machine)."),
    ] = False,
    write_fleet: Annotated[
        Path | None,
        typer.Option(
            "--write-fleet", metavar="FILE", help="Write the fleet file here (else print it)."
        ),
    ] = None,
    max_time: Annotated[
        float | None,
        typer.Option("--max-time", metavar="SECONDS", help="Stop after this much simulated time."),
    ] = None,
    live: Annotated[
        str | None, typer.Option("--live", metavar="[HOST:PORT]", help=LIVE_HELP)
    ] = None,
) -> None:
    """Run the simulator in real time as ROS 2 robots: Twist commands in, poses out."""
    try:
        _check_options(domain, rate, command_timeout, max_time)
        world, name = _load(world_or_mission)
        from ..ros2 import require_cyclonedds

        require_cyclonedds()
        from ..ros2.serve import FleetServer, fleet_for_world, fleet_yaml

        fleet = fleet_for_world(world, domain)
        server = FleetServer(
            world,
            fleet,
            seed=seed,
            rate_hz=rate,
            command_timeout_s=command_timeout,
            loopback=loopback,
        )
    except Lan2cbError as exc:  # MissingExtraError and FleetError included
        raise fail_bad_input(exc) from None
    ctx.call_on_close(server.close)
    console = _out()
    try:  # the fleet keeps real time itself: the view sends, it does not pace
        view = open_live(live, world, 0.0, console, pace="real time, the fleet's own pace")
    except Lan2cbError as exc:
        raise fail_bad_input(exc) from None
    on_tick = None
    if view is not None:
        ctx.call_on_close(view.close)
        sim = server.sim

        def on_tick(_: object) -> None:
            view.tick(sim.time, sim.robot_positions, sim.robot_headings, sim.object_positions)

    for line in topic_lines(fleet, world):
        console.print(line, markup=False)
    text = fleet_yaml(fleet)
    if write_fleet is not None:
        try:
            write_fleet.parent.mkdir(parents=True, exist_ok=True)
            write_fleet.write_text(text, encoding="utf-8")
        except OSError as exc:
            raise fail_bad_input(
                Lan2cbError(f"cannot write {write_fleet}: {exc.strerror or exc}")
            ) from None
        console.print(f"fleet file written to {write_fleet}", markup=False)
    else:
        console.print(text.rstrip("\n"), markup=False)
    stop = _stop_signals(ctx)
    limit = math.inf if max_time is None else max_time - 0.5 * server.dt

    def done() -> bool:
        return stop.requested or server.time >= limit

    console.print(
        f"serving {name}: {plural(len(world.robots), 'robot')}, "
        f"{plural(len(fleet.objects), 'object')} on DDS domain "
        f"{domain} at {server.rate_hz:g} Hz (Ctrl-C stops)",
        markup=False,
    )
    try:
        server.serve(done, on_tick)
    except Lan2cbError as exc:
        _err().print(f"error: {exc}; stopped after {server.summary()}", markup=False)
        raise typer.Exit(EXIT_FAILED) from None
    if stop.requested:
        console.print(f"{stop.message()}: stopped after {server.summary()}", markup=False)
        raise typer.Exit(EXIT_INTERRUPTED)
    console.print(f"max time reached: stopped after {server.summary()}", markup=False)
    raise typer.Exit(EXIT_OK)
