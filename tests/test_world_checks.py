"""The fast whole-world checks give exactly the problems of the brute-force checks they replace.

The references below are the former O(n^2) loops, message for message; the worlds are small and
random, on a coarse grid so that coincident and touching robots, differing radii and points on an
obstacle's or a region's boundary all come up.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from shapely.geometry import Point as ShapelyPoint

from lan2cb.errors import Problem
from lan2cb.world import World
from lan2cb.world.checks import check_world, overlapping_pairs

pytestmark = pytest.mark.quick

_TOL = 1e-9
RADII = (0.05, 0.1, 0.15, 0.25, 0.4)


def reference_pairs(xy: list[tuple[float, float]], radii: list[float]) -> list[tuple[int, int]]:
    """Every overlapping pair, by comparing every robot with every later one."""
    return [
        (k, j)
        for k in range(len(xy))
        for j in range(k + 1, len(xy))
        if math.dist(xy[k], xy[j]) < radii[k] + radii[j] - _TOL
    ]


def reference_problems(world: World) -> list[Problem]:
    """The robots' and objects' problems as the former pure-Python checks reported them."""

    def inside(x: float, y: float, radius: float) -> int | None:
        p = ShapelyPoint(x, y)
        for o in world.obstacles:
            if o.geometry.distance(p) < radius - _TOL or o.geometry.covers(p):
                return o.id
        return None

    problems: list[Problem] = []
    arena = world.arena
    for i, robot in enumerate(world.robots):
        x, y = robot.position
        where = f"robots[{i}].position"
        if not arena.contains(robot.position, margin=robot.radius - _TOL):
            reason = f"is not inside the arena (radius {robot.radius:g} m)"
            problems.append(Problem(where, f"robot {robot.id} at ({x:g}, {y:g}) {reason}"))
        hit = inside(x, y, robot.radius)
        if hit is not None:
            problems.append(
                Problem(where, f"robot {robot.id} at ({x:g}, {y:g}) is inside obstacle {hit}")
            )
        for region in world.forbidden_regions:
            if region.contains(robot.position):
                reason = f"starts inside forbidden region {region.id}"
                problems.append(Problem(where, f"robot {robot.id} at ({x:g}, {y:g}) {reason}"))
    for k, a in enumerate(world.robots):
        for j in range(k + 1, len(world.robots)):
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
        hit = inside(x, y, obj.radius)
        if hit is not None:
            problems.append(
                Problem(where, f"object {obj.id} at ({x:g}, {y:g}) is inside obstacle {hit}")
            )
    return problems


coordinate = st.integers(-2, 32).map(lambda k: k * 0.05)
"""Coordinates on a 5 cm grid a little beyond a 1.5 m arena: many exact coincidences."""
discs = st.lists(st.tuples(coordinate, coordinate, st.sampled_from(RADII)), max_size=14)


def _shape(draw: st.DrawFn) -> dict[str, Any]:
    x, y = draw(coordinate), draw(coordinate)
    if draw(st.booleans()):
        return {"circle": {"center": [x, y], "radius": draw(st.sampled_from(RADII))}}
    w, h = draw(st.integers(1, 8)) * 0.05, draw(st.integers(1, 8)) * 0.05
    return {"polygon": [[x, y], [x + w, y], [x + w, y + h], [x, y + h]]}


@st.composite
def worlds(draw: st.DrawFn) -> World:
    robots = [
        {"id": i, "position": [x, y], "radius": r}
        for i, (x, y, r) in enumerate(draw(discs.filter(bool)))
    ]
    objects = [
        {"id": i, "kind": "static", "position": [x, y], "radius": r}
        for i, (x, y, r) in enumerate(draw(st.lists(st.tuples(coordinate, coordinate,
                                                              st.sampled_from(RADII)),
                                                    max_size=6)))
    ]  # fmt: skip
    obstacles = [{"id": i, **_shape(draw)} for i in range(draw(st.integers(0, 3)))]
    regions = [
        {"id": i, "forbidden": draw(st.booleans()), **_shape(draw)}
        for i in range(draw(st.integers(0, 3)))
    ]
    arena = {"xmin": 0, "xmax": 1.5, "ymin": 0, "ymax": 1.5}
    data = {"arena": arena, "robots": robots, "objects": objects, "obstacles": obstacles,
            "regions": regions}  # fmt: skip
    return World.model_validate(data)  # fields only: the checks are what is under test


@settings(max_examples=400, derandomize=True, deadline=None)
@given(discs)
@example([(0.0, 0.0, 0.15), (0.3, 0.0, 0.15)])  # touching: not an overlap
@example([(0.0, 0.0, 0.1), (0.25, 0.0, 0.15), (0.25, 0.0, 0.15)])  # touching, then coincident
@example([(0.5, 0.5, 0.4), (0.5, 0.5, 0.05), (0.85, 0.5, 0.05), (0.1, 0.5, 0.05)])  # sizes differ
@example([(0.2, 0.2, 0.05)] * 5)  # five in one place
def test_overlapping_pairs_match_brute_force(discs: list[tuple[float, float, float]]) -> None:
    xy = [(x, y) for x, y, _ in discs]
    radii = [r for _, _, r in discs]
    arrays = (np.array(xy, dtype=float).reshape(-1, 2), np.array(radii, dtype=float))
    assert overlapping_pairs(*arrays) == reference_pairs(xy, radii)


@settings(max_examples=300, derandomize=True, deadline=None)
@given(worlds())
def test_robot_and_object_problems_match_brute_force(world: World) -> None:
    robots_and_objects = [
        p for p in check_world(world) if p.path.startswith(("robots[", "objects["))
    ]
    assert robots_and_objects == reference_problems(world)


def test_big_and_small_robots_overlap_once_each() -> None:
    data = {
        "arena": {"xmin": 0, "xmax": 10, "ymin": 0, "ymax": 10},
        "robots": [
            {"id": 0, "position": [5, 5], "radius": 2.0},
            {"id": 1, "position": [5, 6.5], "radius": 0.1},
            {"id": 2, "position": [5, 7.1], "radius": 0.1},  # touches robot 0: no overlap
            {"id": 3, "position": [5, 6.5], "radius": 0.1},
        ],
    }
    assert [str(p) for p in check_world(World.model_validate(data))] == [
        "robots[1].position: robot 1 overlaps robot 0 (centres 1.5 m apart)",
        "robots[3].position: robot 3 overlaps robot 0 (centres 1.5 m apart)",
        "robots[3].position: robot 3 overlaps robot 1 (centres 0 m apart)",
    ]
