"""Checks that need the whole scene: ids, containment, overlaps.

Each check returns :class:`~lan2cb.errors.Problem` values rather than raising, so a user sees every
problem of a file at once.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

from shapely.geometry import Point as ShapelyPoint

from ..errors import Problem
from .model import Obstacle, World

_TOL = 1e-9


def _duplicate_ids(items: Sequence[object], field: str) -> Iterable[Problem]:
    seen: dict[int, int] = {}
    for i, item in enumerate(items):
        ident = item.id  # type: ignore[attr-defined]
        if ident in seen:
            yield Problem(f"{field}[{i}].id", f"duplicate id {ident} (also {field}[{seen[ident]}])")
        else:
            seen[ident] = i


def _inside_obstacle(
    obstacles: Sequence[Obstacle], x: float, y: float, radius: float
) -> int | None:
    p = ShapelyPoint(x, y)
    for o in obstacles:
        if o.geometry.distance(p) < radius - _TOL or o.geometry.covers(p):
            return o.id
    return None


def check_world(world: World) -> list[Problem]:
    """Every whole-scene problem of ``world`` (empty when it is sound)."""
    problems: list[Problem] = []
    for field in ("robots", "objects", "regions", "obstacles"):
        problems += _duplicate_ids(getattr(world, field), field)

    names: dict[str, int] = {}
    for i, region in enumerate(world.regions):
        if region.name and region.name in names:
            problems.append(
                Problem(
                    f"regions[{i}].name",
                    f"duplicate name {region.name!r} (also regions[{names[region.name]}])",
                )
            )
        names.setdefault(region.name, i)

    arena = world.arena
    for i, region in enumerate(world.regions):
        if not arena.geometry.buffer(_TOL).covers(region.geometry):
            problems.append(
                Problem(f"regions[{i}]", f"region {region.id} lies (partly) outside the arena")
            )
    for i, obstacle in enumerate(world.obstacles):
        if not arena.geometry.intersects(obstacle.geometry):
            problems.append(
                Problem(
                    f"obstacles[{i}]", f"obstacle {obstacle.id} lies entirely outside the arena"
                )
            )

    for i, robot in enumerate(world.robots):
        x, y = robot.position
        where = f"robots[{i}].position"
        if not arena.contains(robot.position, margin=robot.radius - _TOL):
            problems.append(
                Problem(
                    where,
                    f"robot {robot.id} at ({x:g}, {y:g}) is not inside the arena (radius {robot.radius:g} m)",
                )
            )
        hit = _inside_obstacle(world.obstacles, x, y, robot.radius)
        if hit is not None:
            problems.append(
                Problem(where, f"robot {robot.id} at ({x:g}, {y:g}) is inside obstacle {hit}")
            )
        for region in world.forbidden_regions:
            if region.contains(robot.position):
                problems.append(
                    Problem(
                        where,
                        f"robot {robot.id} at ({x:g}, {y:g}) starts inside forbidden region {region.id}",
                    )
                )
    for i, a in enumerate(world.robots):
        for j in range(i + 1, len(world.robots)):
            b = world.robots[j]
            d = math.dist(a.position, b.position)
            if d < a.radius + b.radius - _TOL:
                problems.append(
                    Problem(
                        f"robots[{j}].position",
                        f"robot {b.id} overlaps robot {a.id} (centres {d:.3g} m apart)",
                    )
                )

    for i, obj in enumerate(world.objects):
        x, y = obj.position
        where = f"objects[{i}].position"
        if not arena.contains(obj.position):
            problems.append(
                Problem(where, f"object {obj.id} at ({x:g}, {y:g}) is outside the arena")
            )
        hit = _inside_obstacle(world.obstacles, x, y, obj.radius)
        if hit is not None:
            problems.append(
                Problem(where, f"object {obj.id} at ({x:g}, {y:g}) is inside obstacle {hit}")
            )
        if obj.motion is not None and obj.motion.path is not None:
            for k, p in enumerate(obj.motion.path):
                if not arena.contains(p):
                    problems.append(
                        Problem(
                            f"objects[{i}].motion.path[{k}]",
                            f"path point ({p[0]:g}, {p[1]:g}) is outside the arena",
                        )
                    )
    return problems
