"""Commands: what execution code returns for each of its robots, ``{robot_id: command}``.

The runtime's controller tracks a command until a new one arrives (returning the same command every
step keeps its progress along a path; a different one restarts it); the safety shield may slow or
stop any robot. A robot's ``command_done`` in the state tells when its command is complete. When a
node finishes or its trigger fires, its robots stop: one whose go_to or path is complete settles on
its final point, any other holds where it is, until another node drives it.

Headings are radians, world frame, counter-clockwise from +x (north, +y, is pi/2). A unicycle
whose go-to or path is complete stops: zero linear and angular speed, wherever within its
tolerance it came to rest (it does not creep on towards the exact point). A holonomic robot keeps
settling on the exact point, as it always has. :func:`turn_to`, or ``heading=`` on :func:`go_to`
and :func:`follow_path`, turns a robot in place to face a heading and then stops it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, TypeAdapter, model_validator

__all__ = ["follow_path", "go_to", "go_to_each", "hold", "hold_each", "turn_to", "velocity"]

_Finite = Annotated[float, Field(allow_inf_nan=False)]
_Speed = Annotated[float, Field(gt=0, allow_inf_nan=False)]
_Heading = Annotated[float, Field(ge=-1000.0, le=1000.0, allow_inf_nan=False)]
_AngleTolerance = Annotated[float, Field(gt=0, le=math.pi, allow_inf_nan=False)]

HEADING_TOLERANCE = 0.05
"""Default heading tolerance of turn_to and of a go_to or follow_path ``heading``, radians (about
3 degrees)."""


class _Command(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class PathPoint(_Command):
    """One waypoint of a path: position in metres, optional approach speed in m/s."""

    x: _Finite
    y: _Finite
    max_speed: _Speed | None = None

    @model_validator(mode="before")
    @classmethod
    def _coerce(cls, value: Any) -> Any:
        if isinstance(value, dict):
            return value
        if isinstance(value, Sequence) and not isinstance(value, str) and len(value) in (2, 3):
            keys = ("x", "y", "max_speed")
            return dict(zip(keys, value, strict=False))
        if hasattr(value, "x") and hasattr(value, "y"):
            return {"x": value.x, "y": value.y, "max_speed": getattr(value, "max_speed", None)}
        return value


class GoTo(_Command):
    """Drive straight to (x, y) and stop there."""

    type: Literal["go_to"] = "go_to"
    x: _Finite
    y: _Finite
    speed: _Speed | None = None
    tolerance: Annotated[float, Field(gt=0, allow_inf_nan=False)] = 0.05
    heading: _Heading | None = None


class FollowPath(_Command):
    """Drive through the waypoints in order; stop at the last one unless ``loop``."""

    type: Literal["follow_path"] = "follow_path"
    waypoints: list[PathPoint] = Field(min_length=1, max_length=10_000)
    speed: _Speed | None = None
    loop: bool = False
    tolerance: Annotated[float, Field(gt=0, allow_inf_nan=False)] = 0.05
    heading: _Heading | None = None


class Velocity(_Command):
    """Move with a constant world-frame velocity (vx, vy) in m/s."""

    type: Literal["velocity"] = "velocity"
    vx: _Finite
    vy: _Finite


class Hold(_Command):
    """Stand still."""

    type: Literal["hold"] = "hold"


class TurnTo(_Command):
    """Turn in place to face ``heading`` (radians) within ``tolerance``, then stand still."""

    type: Literal["turn_to"] = "turn_to"
    heading: _Heading
    tolerance: _AngleTolerance = HEADING_TOLERANCE


Command = Annotated[GoTo | FollowPath | Velocity | Hold | TurnTo, Field(discriminator="type")]
"""Any command, tagged by its ``type`` field."""

COMMAND_ADAPTER: TypeAdapter[GoTo | FollowPath | Velocity | Hold | TurnTo] = TypeAdapter(Command)

_Id = Annotated[int, Field(strict=True)]


class GoToEach(_Command):
    """A team command: robot ``ids[i]`` drives straight to point i and stops there.

    ``coordinates`` holds the points flat: x0, y0, x1, y1, ... (two numbers per robot).
    """

    type: Literal["go_to_each"] = "go_to_each"
    ids: tuple[_Id, ...]
    coordinates: tuple[_Finite, ...]
    speed: _Speed | None = None
    tolerance: Annotated[float, Field(gt=0, allow_inf_nan=False)] = 0.05
    together: bool = False

    @model_validator(mode="after")
    def _pairs(self) -> GoToEach:
        if len(self.coordinates) != 2 * len(self.ids):
            raise ValueError(
                f"{len(self.ids)} ids need {2 * len(self.ids)} coordinates, "
                f"got {len(self.coordinates)}"
            )
        return self


class HoldEach(_Command):
    """A team command: every robot of ``ids`` stands still."""

    type: Literal["hold_each"] = "hold_each"
    ids: tuple[_Id, ...]


TeamCommand = Annotated[GoToEach | HoldEach, Field(discriminator="type")]
"""Any team command, tagged by its ``type`` field."""

TEAM_ADAPTER: TypeAdapter[GoToEach | HoldEach] = TypeAdapter(TeamCommand)
TEAM_TYPES = ("go_to_each", "hold_each")
"""The ``type`` of every team command."""
LARGE_TEAM_MEMBERS = frozenset({"go_to_each", "hold_each"})
"""Members the code prompts' knowledge base shows only for large teams
(:func:`lan2cb.behaviors.knowledge.knowledge_base_compact`); the full knowledge base shows all."""
LARGE_TEAM = 24
"""A team of more than this many robots is large (as for the world text's groups)."""


def go_to(
    point: Sequence[float],
    speed: float | None = None,
    tolerance: float = 0.05,
    heading: float | None = None,
) -> GoTo:
    """Command: drive in a straight line to ``point`` and stop there.

    The controller slows down smoothly before the point. A unicycle stops (no speed, no turning)
    once within ``tolerance``. With ``heading``, the robot then turns in place to face it (as
    :func:`turn_to`, within 0.05 rad) and stops; command_done waits for both. For a route around
    obstacles, use ``lib.motion`` to plan waypoints and :func:`follow_path`.

    Args:
        point: destination (x, y), metres.
        speed: cruise speed, m/s (None = the robot's max speed; never above it).
        tolerance: the point counts as reached within this distance, metres.
        heading: face this way on arrival, radians (0 = +x/east, pi/2 = +y/north); None = any.

    Returns:
        A GoTo command.

    Example:
        return {rid: go_to(goal, speed=0.5, heading=math.pi / 2) for rid, goal in zip(ids, goals)}
    """
    x, y = point
    return GoTo(x=float(x), y=float(y), speed=speed, tolerance=tolerance, heading=heading)


def follow_path(
    waypoints: Sequence[Any],
    speed: float | None = None,
    loop: bool = False,
    tolerance: float = 0.05,
    heading: float | None = None,
) -> FollowPath:
    """Command: drive through ``waypoints`` in order (straight segments), stopping at the last one.

    Each waypoint is (x, y), (x, y, max_speed) or a ``lib.motion`` Waypoint; its max_speed (m/s)
    limits the approach to it. Return the same command every step to keep progress; a different
    command restarts from the first waypoint. A unicycle stops (no speed, no turning) once within
    ``tolerance`` of the last waypoint; with ``heading`` (not for a loop) it then turns in place
    to face it, as :func:`go_to`.

    Args:
        waypoints: the points to pass, metres (at most 10,000).
        speed: cruise speed, m/s (None = the robot's max speed).
        loop: go back to the first waypoint after the last, forever.
        tolerance: a waypoint counts as reached within this distance, metres.
        heading: face this way at the end, radians (0 = +x, pi/2 = +y); None = any.

    Returns:
        A FollowPath command.

    Example:
        spiral = [(c[0] + 0.2 * t * math.cos(t), c[1] + 0.2 * t * math.sin(t)) for t in [i * 0.3 for i in range(60)]]
        return {5: follow_path(spiral, speed=0.4)}
    """
    return FollowPath(
        waypoints=[PathPoint.model_validate(w) for w in waypoints],
        speed=speed,
        loop=loop,
        tolerance=tolerance,
        heading=heading,
    )


def _team_ids(name: str, ids: Sequence[Any]) -> tuple[int, ...]:
    """``ids`` as a tuple of ints; a one-line ValueError for anything else or a repeated id."""
    if isinstance(ids, str | bytes) or not isinstance(ids, Sequence):
        raise ValueError(f"{name}: ids must be a list of robot ids, got {type(ids).__name__}")
    out = tuple(ids)
    for rid in out:
        if type(rid) is not int:
            raise ValueError(
                f"{name}: robot ids must be ints, got {type(rid).__name__} {rid!r:.40}"
            )
    if len(set(out)) != len(out):
        seen: set[int] = set()
        for rid in out:
            if rid in seen:
                raise ValueError(f"{name}: robot {rid} appears twice in ids")
            seen.add(rid)
    return out


def go_to_each(
    ids: Sequence[int],
    points: Sequence[Sequence[float]],
    speed: float | None = None,
    tolerance: float = 0.05,
    together: bool = False,
) -> GoToEach:
    """Team command: robot ``ids[i]`` drives in a straight line to ``points[i]`` and stops there.

    As go_to for each robot, far cheaper for large teams. Return a team command instead of the
    {robot_id: command} dict, or a list of team commands and dicts; one command per robot.

    Args:
        ids: the action's robots, each once.
        points: one (x, y) per robot, in the order of ``ids``.
        speed: m/s for all (None = each robot's max).
        tolerance: reached within this distance.
        together: True = all robots arrive at the same moment (each slowed in proportion to its
            remaining distance; the slowest sets the pace). With goals from lib.alloc.capt this
            is CAPT: robots that start and end at least D apart stay about D/sqrt(2) apart on
            the way. Use it for tight rings and blocks (0.5-1 m spacing): with min_conflict
            goals and no together, early robots may park in the way of later ones.

    Returns:
        A GoToEach team command.

    Example:
        return go_to_each(state.node(3).robot_ids, goals, speed=0.5)
        pick = lib.alloc.capt(starts, goals, max_speed=0.5).goal_index
        return go_to_each(ids, [goals[k] for k in pick], speed=0.5, together=True)
    """
    name = "go_to_each"
    team = _team_ids(name, ids)
    if isinstance(points, str | bytes) or not isinstance(points, Sequence):
        raise ValueError(f"{name}: points must be a list of (x, y), got {type(points).__name__}")
    if len(points) != len(team):
        raise ValueError(f"{name}: {len(team)} ids but {len(points)} points (one point per robot)")
    flat: list[float] = []
    add = flat.extend
    for k, point in enumerate(points):
        try:
            x, y = point
            x, y = float(x), float(y)
        except (TypeError, ValueError):
            raise ValueError(
                f"{name}: point {k} (robot {team[k]}) must be (x, y) numbers, got {point!r:.60}"
            ) from None
        add((x, y))
    if not all(map(math.isfinite, flat)):
        k = next(i for i, v in enumerate(flat) if not math.isfinite(v)) // 2
        raise ValueError(f"{name}: point {k} (robot {team[k]}) is not finite: "
                         f"({flat[2 * k]!r}, {flat[2 * k + 1]!r})")  # fmt: skip
    _check_positive(name, "speed", speed, optional=True)
    _check_positive(name, "tolerance", tolerance)
    return GoToEach.model_construct(
        ids=team,
        coordinates=tuple(flat),
        speed=None if speed is None else float(speed),
        tolerance=float(tolerance),
        together=_check_flag(name, "together", together),
    )


def hold_each(ids: Sequence[int]) -> HoldEach:
    """Team command: every robot of ``ids`` stands still.

    Args:
        ids: the robots, each once.

    Returns:
        A HoldEach team command.

    Example:
        return [go_to_each(movers, goals), hold_each(waiting)]
    """
    return HoldEach.model_construct(ids=_team_ids("hold_each", ids))


def _check_flag(name: str, arg: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise ValueError(f"{name}: {arg} must be True or False, got {value!r:.40}")
    return value


def _check_positive(name: str, arg: str, value: Any, optional: bool = False) -> None:
    if optional and value is None:
        return
    if type(value) not in (int, float) or not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name}: {arg} must be a positive number, got {value!r:.40}")


def velocity(vx: float, vy: float) -> Velocity:
    """Command: move with the world-frame velocity (vx, vy).

    Args:
        vx: velocity along +x, m/s.
        vy: velocity along +y, m/s.

    Returns:
        A Velocity command (the shield clamps it to the robot's max speed).

    Example:
        return {0: velocity(0.3 * math.cos(a), 0.3 * math.sin(a))}
    """
    return Velocity(vx=float(vx), vy=float(vy))


def hold() -> Hold:
    """Command: stand still.

    Returns:
        A Hold command.

    Example:
        return {rid: hold() for rid in ids}
    """
    return Hold()


def turn_to(heading: float, tolerance: float = HEADING_TOLERANCE) -> TurnTo:
    """Command: turn in place to face ``heading``, then stand still (zero speed and turn rate).

    A unicycle rotates on the spot at up to its max_turn_rate and stops once within
    ``tolerance``; command_done is False while it turns, True after. A holonomic robot has no
    body to turn: its heading is the direction of its last commanded motion, which turn_to sets at
    once (one step, without moving it); on a fleet a holonomic robot's reported heading is its
    measured yaw, which lan2cb does not turn (command_done is then True after one step).

    Args:
        heading: the direction to face, radians, world frame (0 = +x/east, pi/2 = +y/north).
        tolerance: faced within this angle, radians (default 0.05, about 3 degrees).

    Returns:
        A TurnTo command.

    Example:
        return {rid: turn_to(math.pi / 2) for rid in ids}  # all face north
    """
    return TurnTo(heading=heading, tolerance=tolerance)
