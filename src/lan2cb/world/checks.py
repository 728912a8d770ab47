"""Checks that need the whole scene: ids, containment, overlaps.

Each check returns :class:`~lan2cb.errors.Problem` values rather than raising, so a user sees every
problem of a file at once. The checks run on :class:`SceneParts`: the parts of a world that are
sound on their own (each with its index in the file), so a world with a bad field still gets its
whole-scene problems among the parts that did validate (a duplicate robot id is reported even while
a region has a typo).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np
import shapely

from ..errors import Problem
from .model import Arena, Obstacle, Region, Robot, Shaped, World, WorldObject

_TOL = 1e-9

LIST_FIELDS = ("robots", "objects", "regions", "obstacles")
"""The world's fields that are lists of items with an ``id``."""


@dataclass
class SceneParts:
    """The parts of a world that validated, each list item with its index in the file.

    Attributes:
        arena: the arena, or None when it did not validate.
        robots, objects, regions, obstacles: ``(index, item)`` for every item that validated.
        ids: per list field, ``(index, id)`` of every item whose ``id`` could be read (an item with
            another bad field still has its id checked for duplicates).

    Example:
        problems = check_parts(SceneParts.of_world(world))
    """

    arena: Arena | None = None
    robots: list[tuple[int, Robot]] = field(default_factory=list)
    objects: list[tuple[int, WorldObject]] = field(default_factory=list)
    regions: list[tuple[int, Region]] = field(default_factory=list)
    obstacles: list[tuple[int, Obstacle]] = field(default_factory=list)
    ids: dict[str, list[tuple[int, int]]] = field(default_factory=dict)

    @classmethod
    def of_world(cls, world: World) -> SceneParts:
        """Every part of a validated world.

        Args:
            world: the world.

        Returns:
            The parts, all present.
        """
        parts = cls(arena=world.arena)
        for name in LIST_FIELDS:
            items = list(enumerate(getattr(world, name)))
            setattr(parts, name, items)
            parts.ids[name] = [(i, item.id) for i, item in items]
        return parts


def _duplicate_ids(ids: Sequence[tuple[int, int]], name: str) -> Iterable[Problem]:
    seen: dict[int, int] = {}
    for i, ident in ids:
        if ident in seen:
            yield Problem(f"{name}[{i}].id", f"duplicate id {ident} (also {name}[{seen[ident]}])")
        else:
            seen[ident] = i


def _near_shapes(
    shapes: Sequence[Shaped], xy: np.ndarray, reach: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Candidate (point, shape) pairs: the shape's bounding box comes within ``reach`` of the point.

    An R-tree (shapely's STRtree) of the shapes' bounding boxes answers all points at once, so
    many shapes cost O(n log m), not O(n m). Boxes are widened a little beyond ``reach`` so that
    rounding never loses a candidate; the caller decides each candidate exactly.

    Returns:
        ``(points, shapes)``: index arrays of equal length, sorted by point then shape.
    """
    if not shapes or len(xy) == 0:
        empty = np.zeros(0, dtype=np.intp)
        return empty, empty
    bounds = np.array([s.bounds for s in shapes], dtype=float)
    scale = 1.0 + max(float(np.abs(xy).max()), float(np.abs(bounds).max()))
    pad = reach * (1.0 + 1e-9) + 1e-9 * scale
    tree = shapely.STRtree(shapely.box(bounds[:, 0], bounds[:, 1], bounds[:, 2], bounds[:, 3]))
    boxes = shapely.box(xy[:, 0] - pad, xy[:, 1] - pad, xy[:, 0] + pad, xy[:, 1] + pad)
    points, found = tree.query(boxes)
    order = np.lexsort((found, points))
    return points[order], found[order]


def _obstacle_hits(
    obstacles: Sequence[tuple[int, Obstacle]], xy: np.ndarray, radii: np.ndarray
) -> dict[int, int]:
    """``{point index: id of the first obstacle it is inside}`` for discs at ``xy``.

    A disc is inside an obstacle when it is covered by it or its centre is closer to it than its
    radius (the test of the whole-world checks, decided by the same shapely calls).
    """
    shapes = [o for _, o in obstacles]
    points, found = _near_shapes(shapes, xy, radii)
    if len(points) == 0:
        return {}
    geoms = np.array([o.geometry for o in shapes], dtype=object)[found]
    centres = shapely.points(xy[points])
    inside = (shapely.distance(geoms, centres) < radii[points] - _TOL) | shapely.covers(
        geoms, centres
    )
    hits: dict[int, int] = {}
    for k, s in zip(points[inside].tolist(), found[inside].tolist(), strict=True):
        hits.setdefault(k, shapes[s].id)  # candidates are sorted: the first obstacle wins
    return hits


def _region_hits(regions: Sequence[Region], xy: np.ndarray) -> dict[int, list[int]]:
    """``{point index: ids of the regions that contain it, in region order}`` (``Region.contains``)."""
    points, found = _near_shapes(regions, xy, np.zeros(len(xy)))
    hits: dict[int, list[int]] = {}
    if len(points) == 0:
        return hits
    inside = np.zeros(len(points), dtype=bool)
    for s, region in enumerate(regions):
        mine = np.flatnonzero(found == s)
        if region.circle is not None:  # Region.contains itself: math.hypot, not numpy's
            inside[mine] = [region.contains(p) for p in xy[points[mine]].tolist()]
        else:
            inside[mine] = shapely.covers(region.geometry, shapely.points(xy[points[mine]]))
    for k, s in zip(points[inside].tolist(), found[inside].tolist(), strict=True):
        hits.setdefault(k, []).append(regions[s].id)
    return hits


def check_world(world: World) -> list[Problem]:
    """Every whole-scene problem of ``world`` (empty when it is sound)."""
    return check_parts(SceneParts.of_world(world))


def check_parts(parts: SceneParts) -> list[Problem]:
    """Every whole-scene problem among the parts of a world that validated.

    A check that needs a missing part (the arena, say) is skipped; the others run on what is there.

    Args:
        parts: the sound parts of a world.

    Returns:
        The problems, in the order of :func:`check_world` (empty when the parts are sound).
    """
    problems: list[Problem] = []
    for name in LIST_FIELDS:
        problems += _duplicate_ids(parts.ids.get(name, []), name)

    names: dict[str, int] = {}
    for i, region in parts.regions:
        if region.name and region.name in names:
            problems.append(
                Problem(
                    f"regions[{i}].name",
                    f"duplicate name {region.name!r} (also regions[{names[region.name]}])",
                )
            )
        names.setdefault(region.name, i)

    arena = parts.arena
    if arena is not None:
        for i, region in parts.regions:
            if not arena.geometry.buffer(_TOL).covers(region.geometry):
                problems.append(
                    Problem(f"regions[{i}]", f"region {region.id} lies (partly) outside the arena")
                )
        for i, obstacle in parts.obstacles:
            if not arena.geometry.intersects(obstacle.geometry):
                problems.append(
                    Problem(
                        f"obstacles[{i}]", f"obstacle {obstacle.id} lies entirely outside the arena"
                    )
                )
    problems += _robot_problems(parts)
    problems += _object_problems(parts)
    return problems


def _robot_problems(parts: SceneParts) -> list[Problem]:
    """Robots outside the arena, inside an obstacle or a forbidden region, or overlapping.

    Each robot's own problems come in robot order (arena, obstacle, forbidden regions in region
    order), then every overlap, by the earlier robot and then the later one.
    """
    robots = [robot for _, robot in parts.robots]
    if not robots:
        return []
    xy = np.array([robot.position for robot in robots], dtype=float).reshape(-1, 2)
    radii = np.array([robot.radius for robot in robots], dtype=float)
    arena = parts.arena
    outside = np.zeros(len(robots), dtype=bool)
    if arena is not None:  # the arithmetic of Arena.contains(position, margin), elementwise
        margin = radii - _TOL
        x, y = xy[:, 0], xy[:, 1]
        outside = ~(
            (arena.xmin + margin <= x)
            & (x <= arena.xmax - margin)
            & (arena.ymin + margin <= y)
            & (y <= arena.ymax - margin)
        )
    hits = _obstacle_hits(parts.obstacles, xy, radii)
    forbidden = _region_hits([r for _, r in parts.regions if r.forbidden], xy)
    flagged = sorted({int(k) for k in np.flatnonzero(outside)} | set(hits) | set(forbidden))
    problems: list[Problem] = []
    for k in flagged:
        i, robot = parts.robots[k]
        x, y = robot.position
        where = f"robots[{i}].position"
        if outside[k]:
            problems.append(
                Problem(
                    where,
                    f"robot {robot.id} at ({x:g}, {y:g}) is not inside the arena (radius {robot.radius:g} m)",
                )
            )
        if k in hits:
            problems.append(
                Problem(where, f"robot {robot.id} at ({x:g}, {y:g}) is inside obstacle {hits[k]}")
            )
        for region_id in forbidden.get(k, ()):
            problems.append(
                Problem(
                    where,
                    f"robot {robot.id} at ({x:g}, {y:g}) starts inside forbidden region {region_id}",
                )
            )
    for k, j in overlapping_pairs(xy, radii):
        a, (i, b) = robots[k], parts.robots[j]
        d = math.dist(a.position, b.position)
        problems.append(
            Problem(
                f"robots[{i}].position",
                f"robot {b.id} overlaps robot {a.id} (centres {d:.3g} m apart)",
            )
        )
    return problems


def overlapping_pairs(xy: np.ndarray, radii: np.ndarray) -> list[tuple[int, int]]:
    """Every pair of discs that overlap by more than the tolerance, in O(n log n).

    Discs ``k`` and ``j`` overlap when ``math.dist(xy[k], xy[j]) < radii[k] + radii[j] - 1e-9``
    (touching discs do not). A k-d tree finds, for each disc, the discs no larger than it whose
    centres lie within twice its radius (every overlapping pair is among them, found from its
    larger disc); the exact test then decides each candidate.

    Args:
        xy: disc centres, shape (n, 2), metres.
        radii: disc radii, shape (n,), metres (positive).

    Returns:
        ``(k, j)`` with ``k < j`` for every overlapping pair, sorted.

    Example:
        overlapping_pairs(np.array([[0.0, 0.0], [0.1, 0.0]]), np.array([0.15, 0.15]))  # [(0, 1)]
    """
    n = len(radii)
    if n < 2:
        return []
    from scipy.spatial import cKDTree  # here, not at import: most uses of worlds never need it

    # a little beyond twice the radius, so rounding in the tree never loses a candidate
    reach = 2.0 * radii * (1.0 + 1e-9) + 1e-9
    near = cKDTree(xy).query_ball_point(xy, reach)
    pairs: list[tuple[int, int]] = []
    for k in range(n):
        rk = radii[k]
        for j in near[k]:
            if j != k and (radii[j] < rk or (radii[j] == rk and j > k)):
                pairs.append((k, j) if k < j else (j, k))
    pairs.sort()
    pos = xy.tolist()
    rad = radii.tolist()
    return [(k, j) for k, j in pairs if math.dist(pos[k], pos[j]) < rad[k] + rad[j] - _TOL]


def _object_problems(parts: SceneParts) -> list[Problem]:
    """Objects (and target paths) outside the arena or inside an obstacle."""
    problems: list[Problem] = []
    arena = parts.arena
    objects = [obj for _, obj in parts.objects]
    xy = np.array([obj.position for obj in objects], dtype=float).reshape(-1, 2)
    hits = _obstacle_hits(parts.obstacles, xy, np.array([obj.radius for obj in objects]))
    region_ids = {rid for _, rid in parts.ids.get("regions", [])} | {r.id for _, r in parts.regions}
    for k, (i, obj) in enumerate(parts.objects):
        x, y = obj.position
        where = f"objects[{i}].position"
        if arena is not None and not arena.contains(obj.position):
            problems.append(
                Problem(where, f"object {obj.id} at ({x:g}, {y:g}) is outside the arena")
            )
        hit = hits.get(k)
        if hit is not None:
            problems.append(
                Problem(where, f"object {obj.id} at ({x:g}, {y:g}) is inside obstacle {hit}")
            )
        goal = obj.motion.goal_region if obj.motion is not None else None
        if goal is not None and goal not in region_ids:
            problems.append(
                Problem(
                    f"objects[{i}].motion.goal_region",
                    f"target {obj.id} heads for region {goal}, but there is no region {goal}",
                )
            )
        if arena is not None and obj.motion is not None and obj.motion.path is not None:
            for k, p in enumerate(obj.motion.path):
                if not arena.contains(p):
                    problems.append(
                        Problem(
                            f"objects[{i}].motion.path[{k}]",
                            f"path point ({p[0]:g}, {p[1]:g}) is outside the arena",
                        )
                    )
    return problems
