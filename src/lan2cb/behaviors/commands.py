"""Commands: what execution code returns for each of its robots, ``{robot_id: command}``.

The runtime's controller tracks a command until a new one arrives (returning the same command every
step keeps its progress along a path; a different one restarts it); the safety shield may slow or
stop any robot. A robot's ``command_done`` in the state tells when its command is complete. When a
node finishes or its trigger fires, its robots stop: one whose go_to or path is complete settles on
its final point, any other holds where it is, until another node drives it.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, TypeAdapter, model_validator

__all__ = ["follow_path", "go_to", "hold", "velocity"]

_Finite = Annotated[float, Field(allow_inf_nan=False)]
_Speed = Annotated[float, Field(gt=0, allow_inf_nan=False)]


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


class FollowPath(_Command):
    """Drive through the waypoints in order; stop at the last one unless ``loop``."""

    type: Literal["follow_path"] = "follow_path"
    waypoints: list[PathPoint] = Field(min_length=1, max_length=10_000)
    speed: _Speed | None = None
    loop: bool = False
    tolerance: Annotated[float, Field(gt=0, allow_inf_nan=False)] = 0.05


class Velocity(_Command):
    """Move with a constant world-frame velocity (vx, vy) in m/s."""

    type: Literal["velocity"] = "velocity"
    vx: _Finite
    vy: _Finite


class Hold(_Command):
    """Stand still."""

    type: Literal["hold"] = "hold"


Command = Annotated[GoTo | FollowPath | Velocity | Hold, Field(discriminator="type")]
"""Any command, tagged by its ``type`` field."""

COMMAND_ADAPTER: TypeAdapter[GoTo | FollowPath | Velocity | Hold] = TypeAdapter(Command)


def go_to(point: Sequence[float], speed: float | None = None, tolerance: float = 0.05) -> GoTo:
    """Command: drive in a straight line to ``point`` and stop there.

    The controller slows down smoothly before the point. For a route around obstacles, use
    ``lib.motion`` to plan waypoints and :func:`follow_path`.

    Args:
        point: destination (x, y), metres.
        speed: cruise speed, m/s (None = the robot's max speed; never above it).
        tolerance: the point counts as reached within this distance, metres.

    Returns:
        A GoTo command.

    Example:
        return {rid: go_to(goal, speed=0.5) for rid, goal in zip(ids, goals)}
    """
    x, y = point
    return GoTo(x=float(x), y=float(y), speed=speed, tolerance=tolerance)


def follow_path(
    waypoints: Sequence[Any],
    speed: float | None = None,
    loop: bool = False,
    tolerance: float = 0.05,
) -> FollowPath:
    """Command: drive through ``waypoints`` in order (straight segments), stopping at the last one.

    Each waypoint is (x, y), (x, y, max_speed) or a ``lib.motion`` Waypoint; its max_speed (m/s)
    limits the approach to it. Return the same command every step to keep progress; a different
    command restarts from the first waypoint.

    Args:
        waypoints: the points to pass, metres (at most 10,000).
        speed: cruise speed, m/s (None = the robot's max speed).
        loop: go back to the first waypoint after the last, forever.
        tolerance: a waypoint counts as reached within this distance, metres.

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
    )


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
