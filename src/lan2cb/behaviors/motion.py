"""Motion generation: collision-free paths and waypoints made of straight segments.

``PathPlanner(state.world, clearance)`` gives paths that avoid obstacles and forbidden regions with
a clearance and end exactly at the goal (it is cached: call it at every step). Waypoints are (x, y) in metres with
an optional approach speed in m/s; pass them to ``lib.commands.follow_path``. This library only
plans straight-line motion: it makes no spirals, zigzags, letters or other patterns. Build such a
shape yourself as a list of (x, y) points and turn it into waypoints with
``waypoints_with_speed`` (or route it around obstacles with ``PathPlanner.path_through``).
Bad arguments (NaN points, speeds <= 0, unknown direction words) raise ``Lan2cbError``; an
impossible path raises ``NoPathError``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from numbers import Real
from typing import Any

import networkx as nx

from ..errors import Lan2cbError, NoPathError
from ..world.model import World
from .roadmap import VisibilityGraph, as_point

Point = tuple[float, float]

__all__ = [
    "PathPlanner",
    "Waypoint",
    "approach",
    "path_length",
    "plan_path",
    "waypoints_with_speed",
]

_SIDES: dict[str, Point] = {
    "west": (-1.0, 0.0),
    "left": (-1.0, 0.0),
    "east": (1.0, 0.0),
    "right": (1.0, 0.0),
    "south": (0.0, -1.0),
    "bottom": (0.0, -1.0),
    "north": (0.0, 1.0),
    "top": (0.0, 1.0),
}


def _speed(name: str, v: float | None) -> float | None:
    if v is None:
        return None
    if isinstance(v, bool) or not isinstance(v, Real):
        raise Lan2cbError(f"{name} must be a speed in m/s or None, got {v!r:.80}")
    if not (math.isfinite(v) and v > 0):
        raise Lan2cbError(f"{name} must be a finite speed > 0 m/s (or None), got {v}")
    return float(v)


@dataclass(frozen=True)
class Waypoint:
    """A point to drive to and the speed at which to approach it.

    Attributes:
        x: position along x, metres.
        y: position along y, metres.
        max_speed: speed limit while driving towards this point, m/s (None = robot's max speed).
        point: the (x, y) tuple, metres (read-only property).

    Example:
        wps = [Waypoint(2.0, 1.0, 0.5), Waypoint(3.0, 1.0, None)]
    """

    x: float
    y: float
    max_speed: float | None = None

    def __post_init__(self) -> None:
        x, y = as_point("waypoint", (self.x, self.y))
        object.__setattr__(self, "x", x)
        object.__setattr__(self, "y", y)
        object.__setattr__(self, "max_speed", _speed("max_speed", self.max_speed))

    @property
    def point(self) -> Point:
        """(x, y), metres."""
        return (self.x, self.y)


def _xy(name: str, p: Any) -> Point:
    if isinstance(p, Waypoint):
        return p.point
    if isinstance(p, Sequence) and not isinstance(p, str) and len(p) == 3:
        return as_point(name, p[:2])
    return as_point(name, p)


class PathPlanner:
    """Collision-free shortest paths; ``PathPlanner(state.world, clearance)`` is cached in the sandbox for the whole run (same arguments, same planner), so call it at every step instead of keeping it (memory holds JSON only).

    Every obstacle (and every forbidden region if ``avoid_forbidden``) is grown by ``clearance``,
    overlapping grown shapes are merged, and the walls are moved in by ``clearance``; paths keep
    out of all of it. Grown circles and rounded corners are polygons lying up to ~2 % beyond the
    exact clearance, so paths keep at least ``clearance`` from every true shape. Building takes
    ~20 ms for 20 obstacles; each path query about 1 ms. In generated code, call
    ``lib.motion.PathPlanner(state.world, clearance=...)`` freely: the sandbox caches one planner per
    set of arguments, so only the first call builds it. It does not see robots or objects, which the
    shield keeps apart.

    Args:
        world: the scene (its arena, obstacles and regions are used).
        clearance: distance to keep from obstacles, forbidden regions and walls, metres; use the
            robot radius plus a margin, e.g. ``robot.radius + 0.05``.
        avoid_forbidden: also keep out of forbidden regions (False: only obstacles and walls).

    Example:
        planner = PathPlanner(world, clearance=world.robots[0].radius + 0.05)
    """

    def __init__(self, world: World, clearance: float = 0.2, avoid_forbidden: bool = True) -> None:
        # a planner never changes once built (queries only read its roadmap), so the sandbox
        # shares one planner between all units
        self._vg = VisibilityGraph(world, clearance, avoid_forbidden)

    @property
    def clearance(self) -> float:
        """The clearance kept from obstacles, forbidden regions and walls, metres."""
        return self._vg.clearance

    @property
    def graph(self) -> nx.Graph:
        """The visibility graph of the roadmap (nodes: ints; frozen: it cannot be modified)."""
        return self._vg.graph

    def path(
        self, start: Sequence[float], goal: Sequence[float], max_speed: float | None = None
    ) -> list[Waypoint]:
        """Shortest path from ``start`` to ``goal`` that keeps the clearance.

        If the straight segment is free, the path is just ``[goal]``. A start that is not free
        (within the clearance margin, or inside an obstacle or forbidden region) is first moved to
        the nearest free point, which becomes the first waypoint. A goal within the clearance margin but outside every obstacle
        and forbidden region is replaced by the nearest free point, so the path ends there, not
        exactly at the goal; otherwise the last waypoint is exactly ``goal``.

        Args:
            start: current position (x, y), metres.
            goal: destination (x, y), metres.
            max_speed: speed for every waypoint, m/s (None = robot's max speed).

        Returns:
            The waypoints after ``start``, the last one at ``goal``.

        Raises:
            NoPathError: the goal is outside the arena or inside an obstacle or forbidden region,
                or obstacles enclose the goal or the start.

        Example:
            wps = planner.path(robot.position, (8.0, 2.5), max_speed=0.6)
        """
        start_in = as_point("start", start)
        v = _speed("max_speed", max_speed)
        s = self._vg.free_start(start_in)
        g = self._vg.free_goal(s, as_point("goal", goal))
        corners = self._vg.shortest(s, g)
        if s != start_in:
            corners.insert(0, s)
        return [Waypoint(x, y, v) for x, y in corners]

    def path_through(
        self,
        start: Sequence[float],
        points: Sequence[Sequence[float]],
        max_speed: float | None = None,
    ) -> list[Waypoint]:
        """Collision-free path visiting ``points`` in order (each leg planned with ``path``).

        Args:
            start: current position (x, y), metres.
            points: the points to visit, (x, y) metres (e.g. a pattern built by hand).
            max_speed: speed for every waypoint, m/s (None = robot's max speed).

        Returns:
            The waypoints after ``start``, passing every point (snapped as in ``path``).

        Raises:
            NoPathError: some point cannot be reached.

        Example:
            wps = planner.path_through(robot.position, [(2, 2), (8, 2), (8, 8)], max_speed=0.5)
        """
        out: list[Waypoint] = []
        here = as_point("start", start)
        for i, p in enumerate(points):
            leg = self.path(here, _xy(f"points[{i}]", p), max_speed)
            out += leg
            here = leg[-1].point
        return out

    def approach_path(
        self,
        start: Sequence[float],
        goal: Sequence[float],
        direction: float | str,
        distance: float,
        speed: float | None = None,
        final_speed: float | None = None,
    ) -> list[Waypoint]:
        """Collision-free path to the staging point of ``approach``, then straight to ``goal``.

        Args:
            start: current position (x, y), metres.
            goal: final point (x, y), metres.
            direction: as in ``approach``: the side the robot comes FROM ("left" = from -x,
                "north" = from +y, ...) or the heading of the final motion in radians.
            distance: staging distance before the goal, metres (> 0).
            speed: speed until the staging point, m/s (None = robot's max speed).
            final_speed: speed of the final straight leg, m/s (None = robot's max speed).

        Returns:
            The waypoints after ``start``: a path to the staging point, then ``goal``.

        Raises:
            NoPathError: the staging point is unreachable or the final leg is not free.

        Example:
            wps = planner.approach_path(robot.position, box, "left", 0.5, final_speed=0.2)
        """
        staging, last = approach(goal, direction, distance, speed, final_speed)
        wps = self.path(start, staging.point, speed)
        if not self._vg.segment_is_free(wps[-1].point, last.point):
            raise NoPathError(
                f"no collision-free path from ({staging.x:.3f}, {staging.y:.3f}) to "
                f"({last.x:.3f}, {last.y:.3f}): the final approach leg passes an obstacle"
            )
        return [*wps, last]

    def is_free(self, point: Sequence[float]) -> bool:
        """True if a robot centred at ``point`` keeps the clearance from everything.

        Args:
            point: position (x, y), metres.

        Returns:
            Whether ``point`` lies in free space.

        Example:
            ok = planner.is_free((3.0, 4.0))
        """
        return self._vg.is_free(as_point("point", point))

    def segment_is_free(self, a: Sequence[float], b: Sequence[float]) -> bool:
        """True if driving straight from ``a`` to ``b`` keeps the clearance everywhere.

        Args:
            a: segment start (x, y), metres.
            b: segment end (x, y), metres.

        Returns:
            Whether the whole segment lies in free space.

        Example:
            direct = planner.segment_is_free(robot.position, goal)
        """
        return self._vg.segment_is_free(as_point("a", a), as_point("b", b))


def plan_path(
    world: World,
    start: Sequence[float],
    goal: Sequence[float],
    clearance: float = 0.2,
    max_speed: float | None = None,
) -> list[Waypoint]:
    """One-off shortest path (builds a new PathPlanner each call: prefer a cached PathPlanner).

    Args:
        world: the scene.
        start: current position (x, y), metres.
        goal: destination (x, y), metres.
        clearance: distance to keep from obstacles, forbidden regions and walls, metres.
        max_speed: speed for every waypoint, m/s (None = robot's max speed).

    Returns:
        The waypoints after ``start``, the last one at ``goal`` (see ``PathPlanner.path``).

    Raises:
        NoPathError: as for ``PathPlanner.path``.

    Example:
        wps = plan_path(world, (1, 1), (9, 9), clearance=0.25)
    """
    return PathPlanner(world, clearance).path(start, goal, max_speed)


def approach(
    goal: Sequence[float],
    direction: float | str,
    distance: float,
    speed: float | None = None,
    final_speed: float | None = None,
) -> list[Waypoint]:
    """Two waypoints to reach ``goal`` moving in a given direction: a staging point, then the goal.

    ``direction`` is either a side word, the side the robot comes FROM: "left"/"west" puts the
    staging point at goal - (distance, 0), "right"/"east" at goal + (distance, 0),
    "bottom"/"south" at goal - (0, distance), "top"/"north" at goal + (0, distance) (case is
    ignored, a leading "from " is allowed); or a number, the heading theta in radians of the final
    motion (0 = moving towards +x): the staging point is goal - distance * (cos theta, sin theta).
    The path to the staging point is not checked; use ``PathPlanner.approach_path`` for that.

    Args:
        goal: final point (x, y), metres.
        direction: the side the robot comes FROM as a word ("left"/"west" = from -x,
            "right"/"east" = from +x, "bottom"/"south" = from -y, "top"/"north" = from +y;
            "from the left" works too), or the heading of the final motion in radians.
        distance: distance from the staging point to the goal, metres (> 0).
        speed: speed towards the staging point, m/s (None = robot's max speed).
        final_speed: speed from the staging point to the goal, m/s (None = robot's max speed).

    Returns:
        [staging Waypoint, goal Waypoint].

    Example:
        wps = approach(box_position, "left", 0.6, final_speed=0.2)  # push the box towards +x
    """
    gx, gy = as_point("goal", goal)
    if isinstance(distance, bool) or not isinstance(distance, Real):
        raise Lan2cbError(f"distance must be a number of metres, got {distance!r:.80}")
    if not (math.isfinite(distance) and distance > 0):
        raise Lan2cbError(f"distance must be finite and > 0 metres, got {distance}")
    if isinstance(direction, str):
        word = direction.strip().lower().removeprefix("from ").removeprefix("the ").strip()
        if word not in _SIDES:
            raise Lan2cbError(
                f"direction {direction!r} is not one of {sorted(_SIDES)} or an angle in radians"
            )
        ux, uy = _SIDES[word]
        staging = (gx + distance * ux, gy + distance * uy)
    elif isinstance(direction, Real) and not isinstance(direction, bool):
        if not math.isfinite(float(direction)):
            raise Lan2cbError(f"direction must be a finite angle in radians, got {direction}")
        staging = (
            gx - distance * math.cos(float(direction)),
            gy - distance * math.sin(float(direction)),
        )
    else:
        raise Lan2cbError(
            f"direction must be a side word or an angle in radians, got {direction!r}"
        )
    return [
        Waypoint(staging[0], staging[1], _speed("speed", speed)),
        Waypoint(gx, gy, _speed("final_speed", final_speed)),
    ]


def waypoints_with_speed(
    points: Sequence[Sequence[float]], max_speed: float | Sequence[float | None] | None = None
) -> list[Waypoint]:
    """Turn a list of points (a hand-made spiral, zigzag, letter...) into waypoints with speeds.

    Args:
        points: (x, y) positions in metres, in driving order.
        max_speed: one speed for all waypoints, or one per point, m/s (None = robot's max speed).

    Returns:
        One Waypoint per point, in order.

    Example:
        wps = waypoints_with_speed([(1, 1), (2, 1), (2, 2)], max_speed=0.3)
    """
    if isinstance(points, str):
        raise Lan2cbError("points must be a sequence of (x, y) pairs, got a string")
    pts = [_xy(f"points[{i}]", p) for i, p in enumerate(points)]
    if max_speed is None or isinstance(max_speed, Real):
        speeds: list[float | None] = [max_speed] * len(pts)
    else:
        speeds = list(max_speed)
        if len(speeds) != len(pts):
            raise Lan2cbError(f"max_speed has {len(speeds)} values but there are {len(pts)} points")
    return [
        Waypoint(x, y, _speed(f"max_speed[{i}]", v))
        for i, ((x, y), v) in enumerate(zip(pts, speeds, strict=True))
    ]


def path_length(start: Sequence[float], waypoints: Sequence[Any]) -> float:
    """Length of the polyline from ``start`` through ``waypoints``, metres.

    Args:
        start: starting position (x, y), metres.
        waypoints: Waypoints, (x, y) or (x, y, max_speed) entries, in driving order.

    Returns:
        The sum of the straight segment lengths, metres (0.0 for no waypoints).

    Example:
        length = path_length(robot.position, planner.path(robot.position, goal))
    """
    x0, y0 = as_point("start", start)
    total = 0.0
    for i, w in enumerate(waypoints):
        x, y = _xy(f"waypoints[{i}]", w)
        total += math.hypot(x - x0, y - y0)
        x0, y0 = x, y
    return total
