"""Goal generation: formations, surrounding, blocking, following and herding goals."""

from __future__ import annotations

import math

import numpy as np
import pytest

from lan2cb.behaviors import goals
from lan2cb.errors import Lan2cbError
from lan2cb.world import World, world_from_data
from lan2cb.world.model import Region


def test_visit_points_checks_and_converts() -> None:
    assert goals.visit_points([[1, 2], (3.5, 4)]) == [(1.0, 2.0), (3.5, 4.0)]
    with pytest.raises(Lan2cbError, match="NaN"):
        goals.visit_points([(1, float("nan"))])
    with pytest.raises(Lan2cbError, match="list of"):
        goals.visit_points([(1, 2, 3)])


def test_line_formation_spacing_and_direction() -> None:
    pts = np.array(goals.line_formation((5, 5), n=4, spacing=1.0, angle=math.pi / 2))
    assert pts.mean(axis=0) == pytest.approx((5, 5))
    assert np.allclose(pts[:, 0], 5)
    assert np.allclose(np.diff(pts[:, 1]), 1.0)


def test_circle_and_polygon_formations() -> None:
    pts = np.array(goals.circle_formation((1, 2), radius=2, n=6, phase=0.3))
    assert np.allclose(np.hypot(*(pts - (1, 2)).T), 2)
    assert math.atan2(pts[0, 1] - 2, pts[0, 0] - 1) == pytest.approx(0.3)
    square = np.array(
        goals.polygon_formation((0, 0), radius=math.sqrt(2), sides=4, n=8, rotation=math.pi / 4)
    )
    # corners at (+-1, +-1), edge midpoints in between: every point on the square's boundary
    assert np.allclose(np.max(np.abs(square), axis=1), 1.0)
    assert square[0] == pytest.approx((1, 1))
    with pytest.raises(Lan2cbError, match="at least 3 sides"):
        goals.polygon_formation((0, 0), 1, sides=2, n=4)


def test_shape_formation_centres_scales_rotates() -> None:
    letter_h = [(0, 0), (0, 1), (0, 2), (1, 1), (2, 0), (2, 1), (2, 2)]
    pts = np.array(goals.shape_formation(letter_h, (5, 5), scale=2.0, rotation=math.pi / 2))
    assert pts.mean(axis=0) == pytest.approx((5, 5))
    src = np.array(letter_h, dtype=float)
    d_src = np.linalg.norm(src[0] - src[6])
    assert np.linalg.norm(pts[0] - pts[6]) == pytest.approx(2 * d_src)
    # a quarter turn maps the first stroke (vertical) onto a horizontal one
    assert pts[0, 1] == pytest.approx(pts[2, 1])


def test_gather_points_are_spaced() -> None:
    pts = np.array(goals.gather((3, 3), n=10, spacing=0.6))
    assert pts[0] == pytest.approx((3, 3))
    d = np.hypot(*(pts[:, None] - pts[None]).transpose(2, 0, 1))
    assert d[~np.eye(10, dtype=bool)].min() >= 0.6 - 1e-9


def test_surround_circle_and_polygon(world: World) -> None:
    pen = world.region(0)
    pts = goals.surround_region(pen, n=5, standoff=0.5)
    assert all(pen.distance(p) == pytest.approx(0.5) for p in pts)
    lake = world.region(1)
    pts = goals.surround_region(lake, n=8, standoff=0.3)
    assert len(pts) == 8
    assert all(lake.distance(p) == pytest.approx(0.3, abs=1e-3) for p in pts)


def _signed_area(points: list[tuple[float, float]]) -> float:
    """Shoelace area of the closed ring through ``points``: > 0 when counter-clockwise."""
    x, y = np.array(points, dtype=float).T
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


_TRIANGLE = [(4, 4), (6, 4), (5, 6)]
_SQUARE = [(1, 1), (3, 1), (3, 3), (1, 3)]
_L_SHAPE = [(0, 0), (4, 0), (4, 1), (1, 1), (1, 4), (0, 4)]
_U_SHAPE = [(0, 0), (5, 0), (5, 4), (4, 4), (4, 1), (1, 1), (1, 4), (0, 4)]
_STAR = [
    (5 + r * math.cos(a), 5 + r * math.sin(a))
    for k in range(10)
    for a, r in [(math.pi / 2 + k * math.pi / 5, 2.0 if k % 2 == 0 else 0.8)]
]
_SHAPES = {
    "circle": {"circle": {"center": (2, 3), "radius": 1.5}},
    **{
        f"{name}-{turn}": {"polygon": pts if turn == "ccw" else pts[::-1]}
        for name, pts in [
            ("triangle", _TRIANGLE),
            ("square", _SQUARE),
            ("L", _L_SHAPE),
            ("U", _U_SHAPE),
            ("star", _STAR),
        ]
        for turn in ("ccw", "cw")
    },
}


@pytest.mark.parametrize("standoff", [0.0, 0.3, 1.0])
@pytest.mark.parametrize("shape", list(_SHAPES), ids=list(_SHAPES))
def test_surround_region_is_counter_clockwise(shape: str, standoff: float) -> None:
    region = Region(id=0, **_SHAPES[shape])
    pts = goals.surround_region(region, n=24, standoff=standoff)
    assert len(pts) == 24
    assert _signed_area(pts) > 0
    tol = 1e-6 if standoff == 0 or region.circle is not None else 0.02  # buffer arcs are polygons
    assert all(region.distance(p) == pytest.approx(standoff, abs=tol) for p in pts)


@pytest.mark.parametrize("shape", list(_SHAPES), ids=list(_SHAPES))
def test_boundary_points_are_counter_clockwise(shape: str) -> None:
    assert _signed_area(Region(id=0, **_SHAPES[shape]).boundary_points(24)) > 0


def test_formations_documented_counter_clockwise_are() -> None:
    assert _signed_area(goals.circle_formation((1, 1), radius=2, n=5, phase=2.0)) > 0
    for sides, n in [(3, 3), (4, 8), (6, 13)]:
        pts = goals.polygon_formation((0, 0), radius=1.5, sides=sides, n=n, rotation=0.4)
        assert _signed_area(pts) > 0


@pytest.mark.parametrize(
    ("side", "axis", "value"),
    [("left", 0, 3.5), ("east", 0, 6.5), ("top", 1, 3.5), ("south", 1, 1.5)],
)
def test_block_side(world: World, side: str, axis: int, value: float) -> None:
    pts = np.array(goals.block_side(world.region(1), side, n=3, standoff=0.5))
    assert np.allclose(pts[:, axis], value)
    other = pts[:, 1 - axis]
    assert np.all(np.diff(other) > 0)


def test_block_side_rejects_unknown_side(world: World) -> None:
    with pytest.raises(Lan2cbError, match="unknown side 'behind'"):
        goals.block_side(world.region(1), "behind", n=2)


def test_follow_targets_behind_and_offsets() -> None:
    pts = goals.follow_targets(
        [(5, 5)], robots_per_target=1, standoff=1.0, target_velocities=[(1, 0)]
    )
    assert pts[0] == pytest.approx((4, 5))
    pts = goals.follow_targets([(5, 5), (1, 1)], offsets=[(0, 1), (1, 0)])
    assert pts == [(5, 6), (2, 1)]
    assert len(goals.follow_targets([(0, 0), (3, 3)], robots_per_target=3)) == 6
    with pytest.raises(Lan2cbError, match="one offset per target"):
        goals.follow_targets([(0, 0)], offsets=[(1, 1), (2, 2)])


def test_herd_drive_positions_are_behind_a_gathered_flock() -> None:
    flock = [(5 + 0.1 * i, 5 + 0.05 * (i % 3)) for i in range(6)]
    gcm = np.mean(flock, axis=0)
    pts = np.array(goals.herd([(0, 4), (0, 6)], flock, goal=(10, 5)))
    to_goal = np.array([10, 5]) - gcm
    for p in pts:  # every robot is on the far side of the flock from the goal
        assert np.dot(p - gcm, to_goal) < 0


def test_herd_collects_the_farthest_stray() -> None:
    flock = [(5, 5), (5.1, 5), (5, 5.1), (5.1, 5.1), (8, 8)]
    robots = [(1, 1), (2, 1)]
    pts = np.array(goals.herd(robots, flock, goal=(5, 0)))
    stray = np.array([8, 8])
    # one robot goes just beyond the stray, away from the flock's centre
    d = np.hypot(*(pts - stray).T)
    assert d.min() < 1.0
    gcm = np.mean(flock, axis=0)
    closest = pts[np.argmin(d)]
    assert np.linalg.norm(closest - gcm) > np.linalg.norm(stray - gcm)


def test_herd_without_objects_holds() -> None:
    assert goals.herd([(1, 1)], [], goal=(3, 3)) == [(1.0, 1.0)]


def test_goal_functions_accept_state_like_regions() -> None:
    w = world_from_data(
        {
            "arena": {"xmin": 0, "xmax": 10, "ymin": 0, "ymax": 10},
            "robots": [{"id": 0, "position": [1, 1]}],
            "regions": [{"id": 3, "polygon": [[4, 4], [6, 4], [5, 6]]}],
        }
    )
    assert len(goals.surround_region(w.region(3), 4, standoff=0)) == 4
