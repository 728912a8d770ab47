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

from shapely.geometry import Point as ShapelyPoint

from ..errors import Problem
from .model import Arena, Obstacle, Region, Robot, World, WorldObject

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


def _inside_obstacle(
    obstacles: Sequence[tuple[int, Obstacle]], x: float, y: float, radius: float
) -> int | None:
    p = ShapelyPoint(x, y)
    for _, o in obstacles:
        if o.geometry.distance(p) < radius - _TOL or o.geometry.covers(p):
            return o.id
    return None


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
    """Robots outside the arena, inside an obstacle or a forbidden region, or overlapping."""
    problems: list[Problem] = []
    arena = parts.arena
    forbidden = [r for _, r in parts.regions if r.forbidden]
    for i, robot in parts.robots:
        x, y = robot.position
        where = f"robots[{i}].position"
        if arena is not None and not arena.contains(robot.position, margin=robot.radius - _TOL):
            problems.append(
                Problem(
                    where,
                    f"robot {robot.id} at ({x:g}, {y:g}) is not inside the arena (radius {robot.radius:g} m)",
                )
            )
        hit = _inside_obstacle(parts.obstacles, x, y, robot.radius)
        if hit is not None:
            problems.append(
                Problem(where, f"robot {robot.id} at ({x:g}, {y:g}) is inside obstacle {hit}")
            )
        for region in forbidden:
            if region.contains(robot.position):
                problems.append(
                    Problem(
                        where,
                        f"robot {robot.id} at ({x:g}, {y:g}) starts inside forbidden region {region.id}",
                    )
                )
    for k, (_, a) in enumerate(parts.robots):
        for j, b in parts.robots[k + 1 :]:
            d = math.dist(a.position, b.position)
            if d < a.radius + b.radius - _TOL:
                problems.append(
                    Problem(
                        f"robots[{j}].position",
                        f"robot {b.id} overlaps robot {a.id} (centres {d:.3g} m apart)",
                    )
                )
    return problems


def _object_problems(parts: SceneParts) -> list[Problem]:
    """Objects (and target paths) outside the arena or inside an obstacle."""
    problems: list[Problem] = []
    arena = parts.arena
    for i, obj in parts.objects:
        x, y = obj.position
        where = f"objects[{i}].position"
        if arena is not None and not arena.contains(obj.position):
            problems.append(
                Problem(where, f"object {obj.id} at ({x:g}, {y:g}) is outside the arena")
            )
        hit = _inside_obstacle(parts.obstacles, x, y, obj.radius)
        if hit is not None:
            problems.append(
                Problem(where, f"object {obj.id} at ({x:g}, {y:g}) is inside obstacle {hit}")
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
