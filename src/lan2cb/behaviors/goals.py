"""Goal generation: where robots should be. Every function returns a list of (x, y) goal points in
metres; pair them with robots using ``lib.alloc`` and drive there with ``lib.motion`` commands.

Shapes the library does not provide (spirals, zigzags, letters, custom curves) are built by the caller
from points and passed to :func:`shape_formation` or to waypoint commands.

Action types and the calls that implement them: visit_points: :func:`visit_points` (or a
formation), ``lib.alloc``, ``lib.commands.go_to``; follow_targets: :func:`follow_targets` every
step, then ``go_to``; herd: :func:`herd` every step, then ``go_to``; hold: ``lib.commands.hold()``
(with the node's points: ``go_to`` them, then ``hold``); trace_path: ``lib.commands.follow_path``
with the node's points in order (``state.node(idx).points``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import shapely
from shapely.geometry import LineString

from ..errors import Lan2cbError
from ..world.model import Shaped
from .alloc import min_conflict

Point = tuple[float, float]

__all__ = [
    "block_side",
    "circle_formation",
    "follow_targets",
    "gather",
    "herd",
    "line_formation",
    "polygon_formation",
    "shape_formation",
    "surround_region",
    "visit_points",
]

_SIDES = {
    "left": (-1.0, 0.0),
    "west": (-1.0, 0.0),
    "right": (1.0, 0.0),
    "east": (1.0, 0.0),
    "top": (0.0, 1.0),
    "north": (0.0, 1.0),
    "up": (0.0, 1.0),
    "bottom": (0.0, -1.0),
    "south": (0.0, -1.0),
    "down": (0.0, -1.0),
}


def _points(values: Sequence[Sequence[float]], what: str) -> np.ndarray:
    arr = np.asarray(values, dtype=float)
    if arr.size == 0:
        return np.zeros((0, 2))
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise Lan2cbError(f"{what} must be a list of (x, y) points, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise Lan2cbError(f"{what} contains NaN or infinite coordinates")
    return arr


def _point(value: Sequence[float], what: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (2,) or not np.all(np.isfinite(arr)):
        raise Lan2cbError(f"{what} must be one finite (x, y) point, got {value!r}")
    return arr


def _count(n: int, what: str = "n") -> int:
    if isinstance(n, bool) or int(n) != n or n < 0:
        raise Lan2cbError(f"{what} must be a non-negative whole number, got {n!r}")
    return int(n)


def _as_list(arr: np.ndarray) -> list[Point]:
    return [(float(x), float(y)) for x, y in arr]


def visit_points(points: Sequence[Sequence[float]]) -> list[Point]:
    """Goals for visiting given points: the points themselves, checked and as (x, y) tuples.

    Args:
        points: the points to visit, (x, y) in metres.

    Returns:
        The same points as a list of (x, y) tuples, metres.

    Example:
        goals = visit_points([r.centroid for r in state.regions if r.id in (0, 1, 2)])
    """
    return _as_list(_points(points, "points"))


def line_formation(
    center: Sequence[float], n: int, spacing: float, angle: float = 0.0
) -> list[Point]:
    """``n`` points evenly spaced on a straight line through ``center``.

    Args:
        center: midpoint of the line, (x, y) in metres.
        n: number of points.
        spacing: distance between neighbouring points, metres.
        angle: direction of the line, radians (0 = along +x, pi/2 = along +y).

    Returns:
        ``n`` (x, y) points in metres, ordered along the line direction.

    Example:
        goals = line_formation((5.0, 5.0), n=4, spacing=1.0, angle=math.pi / 2)
    """
    n = _count(n)
    c = _point(center, "center")
    offsets = (np.arange(n) - (n - 1) / 2.0) * float(spacing)
    d = np.array([math.cos(angle), math.sin(angle)])
    return _as_list(c + offsets[:, None] * d)


def circle_formation(
    center: Sequence[float], radius: float, n: int, phase: float = 0.0
) -> list[Point]:
    """``n`` points evenly spaced on a circle.

    Args:
        center: centre of the circle, (x, y) in metres.
        radius: circle radius, metres.
        n: number of points.
        phase: angle of the first point, radians (0 = on the +x side), counter-clockwise after it.

    Returns:
        ``n`` (x, y) points in metres, counter-clockwise.

    Example:
        goals = circle_formation(state.region(3).centroid, radius=1.5, n=6)
    """
    n = _count(n)
    c = _point(center, "center")
    a = phase + np.arange(n) * (2 * math.pi / max(n, 1))
    return _as_list(c + float(radius) * np.column_stack([np.cos(a), np.sin(a)]))


def polygon_formation(
    center: Sequence[float], radius: float, sides: int, n: int, rotation: float = 0.0
) -> list[Point]:
    """``n`` points evenly spaced along the perimeter of a regular polygon (corners included first).

    Args:
        center: centre of the polygon, (x, y) in metres.
        radius: distance from the centre to each corner, metres.
        sides: number of sides (3 = triangle, 4 = square, ...).
        n: number of points; with ``n == sides`` the points are the corners.
        rotation: angle of the first corner, radians (0 = on the +x side).

    Returns:
        ``n`` (x, y) points in metres, counter-clockwise along the perimeter.

    Example:
        goals = polygon_formation((0.0, 0.0), radius=2.0, sides=4, n=8, rotation=math.pi / 4)
    """
    n = _count(n)
    sides = _count(sides, "sides")
    if sides < 3:
        raise Lan2cbError(f"a polygon needs at least 3 sides, got {sides}")
    c = _point(center, "center")
    a = rotation + np.arange(sides + 1) * (2 * math.pi / sides)
    ring = LineString(c + float(radius) * np.column_stack([np.cos(a), np.sin(a)]))
    step = ring.length / max(n, 1)
    return [(float(p.x), float(p.y)) for p in (ring.interpolate(i * step) for i in range(n))]


def shape_formation(
    points: Sequence[Sequence[float]],
    center: Sequence[float],
    scale: float = 1.0,
    rotation: float = 0.0,
) -> list[Point]:
    """Place an arbitrary point set (a letter, a custom shape) onto ``center``.

    The points are shifted so their mean sits at the origin, scaled, rotated counter-clockwise, then
    moved to ``center``.

    Args:
        points: the shape's points in any frame, (x, y); e.g. the strokes of a letter H on a unit grid.
        center: where the shape's mean point goes, (x, y) in metres.
        scale: multiplier applied to the shape's size (1 = as given, in metres).
        rotation: counter-clockwise rotation, radians.

    Returns:
        The transformed points, (x, y) in metres, in the given order.

    Example:
        goals = shape_formation([(0, 0), (0, 1), (0, 2), (1, 1), (2, 0), (2, 1), (2, 2)], (5, 5), scale=1.5)
    """
    p = _points(points, "points")
    c = _point(center, "center")
    if len(p) == 0:
        return []
    cos, sin = math.cos(rotation), math.sin(rotation)
    rot = np.array([[cos, -sin], [sin, cos]])
    return _as_list(c + ((p - p.mean(axis=0)) * float(scale)) @ rot.T)


def gather(center: Sequence[float], n: int, spacing: float) -> list[Point]:
    """``n`` points packed closely around ``center`` (hexagonal rings), for gathering at a place.

    Args:
        center: gathering place, (x, y) in metres (e.g. a region's centroid).
        n: number of points.
        spacing: distance between neighbouring points, metres (at least twice the robot radius
            plus the shield's margin, e.g. 0.5).

    Returns:
        ``n`` (x, y) points in metres, the first at ``center``, then ring by ring outward.

    Example:
        goals = gather(state.region(3).centroid, n=3, spacing=0.6)
    """
    n = _count(n)
    c = _point(center, "center")
    pts = [np.zeros(2)]
    ring = 1
    while len(pts) < n:
        for k in range(6 * ring):
            a = 2 * math.pi * k / (6 * ring)
            pts.append(ring * float(spacing) * np.array([math.cos(a), math.sin(a)]))
        ring += 1
    return _as_list(c + np.array(pts[:n]))


def surround_region(region: Shaped, n: int, standoff: float = 0.5) -> list[Point]:
    """``n`` points evenly spaced around a region, ``standoff`` metres outside its boundary; on a
    polygon at equal distances along the perimeter (not at corners or side midpoints),
    counter-clockwise from its first corner (with a standoff: along the outline offset outward,
    corners rounded).

    Use it to enclose or surround a region (or a circle of given radius around a point, by passing a
    region-like object). The points fall on corners only where the spacing does; on a circle they
    are evenly spaced on the circle of radius + standoff.

    Args:
        region: the region to surround (``state.region(id)``).
        n: number of points.
        standoff: distance outside the boundary, metres (0 = on the boundary).

    Returns:
        ``n`` (x, y) points in metres, counter-clockwise around the region.

    Example:
        goals = surround_region(state.region(3), n=6, standoff=0.4)
    """
    n = _count(n)
    if n == 0:
        return []
    if region.circle is not None:
        cx, cy = region.circle.center
        return circle_formation((cx, cy), region.circle.radius + float(standoff), n)
    geom = (
        region.geometry.buffer(float(standoff), join_style="round") if standoff else region.geometry
    )
    ring = shapely.orient_polygons(geom).exterior  # buffer() returns clockwise rings
    step = ring.length / n
    return [(float(p.x), float(p.y)) for p in (ring.interpolate(i * step) for i in range(n))]


def block_side(region: Shaped, side: str, n: int, standoff: float = 0.5) -> list[Point]:
    """``n`` points in a line along one side of a region, ``standoff`` metres beyond it, blocking it.

    Args:
        region: the region whose side is blocked (``state.region(id)``).
        side: "left"/"west", "right"/"east", "top"/"north"/"up" or "bottom"/"south"/"down".
        n: number of points, spread evenly over the full extent of that side.
        standoff: distance from the region's bounding box on that side, metres.

    Returns:
        ``n`` (x, y) points in metres, ordered by increasing x or y along the side.

    Example:
        goals = block_side(state.region(1), "left", n=3, standoff=0.5)
    """
    n = _count(n)
    key = str(side).strip().lower()
    if key not in _SIDES:
        raise Lan2cbError(f"unknown side {side!r}; use one of {sorted(_SIDES)}")
    dx, dy = _SIDES[key]
    xmin, ymin, xmax, ymax = region.bounds
    if n == 0:
        return []
    fractions = (np.arange(n) + 0.5) / n
    if dx:
        x = (xmax + standoff) if dx > 0 else (xmin - standoff)
        ys = ymin + fractions * (ymax - ymin)
        return [(float(x), float(y)) for y in ys]
    y = (ymax + standoff) if dy > 0 else (ymin - standoff)
    xs = xmin + fractions * (xmax - xmin)
    return [(float(x), float(y)) for x in xs]


def follow_targets(
    target_positions: Sequence[Sequence[float]],
    robots_per_target: int = 1,
    standoff: float = 0.5,
    target_velocities: Sequence[Sequence[float]] | None = None,
    offsets: Sequence[Sequence[float]] | None = None,
) -> list[Point]:
    """Goals that keep robots near moving targets: per target ``robots_per_target`` goals evenly
    spaced on a circle of radius ``standoff``, the first directly behind it (opposite its velocity
    with ``target_velocities``, else on its -x side), the others counter-clockwise after it (two
    per target: one behind, one in front).

    A target standing still (speed under 1e-6 m/s) counts as having no velocity. With ``offsets``
    (one (dx, dy) per target) each target gets exactly one goal at target + offset instead.

    Args:
        target_positions: current target positions, (x, y) in metres (``state.object(id).position``).
        robots_per_target: goals per target (ignored with ``offsets``).
        standoff: distance from each target, metres.
        target_velocities: optional (vx, vy) per target in m/s, to place followers behind.
        offsets: optional (dx, dy) per target in metres.

    Returns:
        Goals, target by target: ``len(targets) * robots_per_target`` (x, y) points in metres.

    Example:
        goals = follow_targets([state.object(7).position], robots_per_target=2, standoff=0.6)
    """
    t = _points(target_positions, "target_positions")
    if offsets is not None:
        o = _points(offsets, "offsets")
        if o.shape != t.shape:
            raise Lan2cbError(f"need one offset per target: {len(o)} offsets for {len(t)} targets")
        return _as_list(t + o)
    k = _count(robots_per_target, "robots_per_target")
    vel = _points(target_velocities, "target_velocities") if target_velocities is not None else None
    goals: list[Point] = []
    for i, p in enumerate(t):
        behind = math.pi
        if vel is not None and i < len(vel) and np.hypot(*vel[i]) > 1e-6:
            behind = math.atan2(vel[i][1], vel[i][0]) + math.pi
        goals += circle_formation(p, standoff, k, phase=behind)
    return goals


def herd(
    robot_positions: Sequence[Sequence[float]],
    object_positions: Sequence[Sequence[float]],
    goal: Sequence[float],
    interaction_radius: float = 0.2,
    standoff: float = 0.6,
) -> list[Point]:
    """Strombom et al. (2014) shepherding goals for one or several robots driving objects to ``goal``.

    If the objects are gathered (all within ``f_N = interaction_radius * N^(2/3)`` of their centre of
    mass) the robots take *drive* positions on an arc behind the flock, opposite the goal, at
    ``interaction_radius * sqrt(N) + standoff`` from its centre; otherwise each robot takes the *collect*
    position behind one of the strays farthest from the flock (the farthest first; extra robots drive).
    Call it every control step with fresh positions and steer each robot to its goal (index i is the goal
    of ``robot_positions[i]``). Pass only the objects still outside the target region. Herdable
    objects keep out of forbidden regions on their own (world ``herding.avoid_forbidden``, default
    on): within 0.5 m of one they turn away and slide around it; a flock driven dead-centre at one
    stops in front of it, so herd via a point beside it first.

    Args:
        robot_positions: current positions of the herding robots, (x, y) in metres.
        object_positions: current positions of the objects to herd, (x, y) in metres.
        goal: where the objects must go, (x, y) in metres (e.g. the pen region's centroid).
        interaction_radius: the objects' mutual interaction distance r_a, metres (world default 0.2).
        standoff: extra distance kept from the objects, metres.

    Returns:
        One (x, y) goal per robot, in metres, in the order of ``robot_positions``. With no objects, the
        robots' own positions (hold).

    Example:
        outside = [o.position for o in state.objects if o.kind == "herdable" and not pen.contains(o.position)]
        goals = herd([state.robot(i).position for i in ids], outside, pen.centroid)
    """
    robots = _points(robot_positions, "robot_positions")
    objs = _points(object_positions, "object_positions")
    g = _point(goal, "goal")
    n_r, n_o = len(robots), len(objs)
    if n_r == 0 or n_o == 0:
        return _as_list(robots)
    gcm = objs.mean(axis=0)
    to_goal = g - gcm
    dist_goal = float(np.hypot(*to_goal))
    heading = to_goal / dist_goal if dist_goal > 1e-9 else np.array([1.0, 0.0])
    base = math.atan2(-heading[1], -heading[0])  # direction from the flock's centre to "behind"
    r_a = float(interaction_radius)
    f_n = r_a * n_o ** (2.0 / 3.0)
    spread = np.hypot(*(objs - gcm).T)
    drive_radius = r_a * math.sqrt(n_o) + float(standoff)

    goals = np.zeros((n_r, 2))
    strays = np.flatnonzero(spread > f_n)
    strays = strays[np.argsort(-spread[strays])]
    collectors = min(len(strays), max(n_r - 1, 1) if n_r > 1 else 1)
    drivers = n_r - collectors
    slots: list[np.ndarray] = []
    for k in range(collectors):
        s = objs[strays[k]]
        away = s - gcm
        norm = float(np.hypot(*away)) or 1.0
        slots.append(s + away / norm * (r_a + float(standoff)))
    if drivers:
        arc = min(math.pi * 0.6, (drivers - 1) * 0.35) if drivers > 1 else 0.0
        for a in np.linspace(base - arc / 2, base + arc / 2, drivers):
            slots.append(gcm + drive_radius * np.array([math.cos(a), math.sin(a)]))
    # Pair robots with slots by minimal total distance (no crossing paths).
    slot_arr = np.array(slots)
    for i, j in enumerate(min_conflict(_as_list(robots), _as_list(slot_arr))):
        goals[i] = slot_arr[j]
    return _as_list(goals)
