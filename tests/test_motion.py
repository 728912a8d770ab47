"""Motion generation: collision-free shortest paths, snapping, errors, approach, waypoints."""

from __future__ import annotations

import itertools
import json
import math
from dataclasses import asdict

import numpy as np
import pytest
import shapely
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from lan2cb.behaviors.motion import (
    PathPlanner,
    Waypoint,
    approach,
    path_length,
    plan_path,
    waypoints_with_speed,
)
from lan2cb.errors import Lan2cbError, NoPathError
from lan2cb.world.model import World

SIZE = 10.0
CLEAR = 0.2
INFLATE = 1.0 / math.cos(math.pi / 16)  # documented growth of the polygonal approximation


def _world(obstacles: list[dict], regions: list[dict] | None = None) -> World:
    return World.model_validate(
        {
            "arena": {"xmin": 0, "xmax": SIZE, "ymin": 0, "ymax": SIZE},
            "robots": [{"id": 0, "position": (0.3, 0.3)}],
            "obstacles": obstacles,
            "regions": regions or [],
        }
    )


def _convex_polygon(rng: np.random.Generator, center: np.ndarray, radius: float) -> list:
    angles = np.sort(rng.uniform(0, 2 * math.pi, int(rng.integers(3, 7))))
    pts = shapely.MultiPoint(
        [center + radius * np.array([math.cos(a), math.sin(a)]) for a in angles]
    )
    hull = pts.convex_hull
    if hull.geom_type != "Polygon" or hull.area < 0.05:
        return [tuple(center + d) for d in ((-0.4, -0.3), (0.4, -0.3), (0.0, 0.5))]
    return [tuple(p) for p in np.asarray(hull.exterior.coords)[:-1].tolist()]


def _random_world(seed: int) -> World:
    rng = np.random.default_rng(seed)
    obstacles = []
    for k in range(int(rng.integers(5, 9))):
        c = rng.uniform(1.5, SIZE - 1.5, 2)
        if k % 2:
            obstacles.append(
                {"id": k, "circle": {"center": c.tolist(), "radius": rng.uniform(0.3, 1.0)}}
            )
        else:
            obstacles.append({"id": k, "polygon": _convex_polygon(rng, c, rng.uniform(0.5, 1.4))})
    c = rng.uniform(2, SIZE - 2, 2)
    region = {"id": 0, "name": "lava", "forbidden": True, "polygon": _convex_polygon(rng, c, 1.0)}
    harmless = {"id": 1, "name": "goal zone", "circle": {"center": [5, 5], "radius": 1.0}}
    return _world(obstacles, [region, harmless])


def _blockers(world: World) -> list:
    return list(world.obstacles) + world.forbidden_regions


def _clearance(shape, geoms) -> np.ndarray:
    """Distance from each geometry to the TRUE shape (exact circle, exact polygon)."""
    if shape.circle is not None:
        centre = shapely.Point(shape.circle.center)
        return shapely.distance(centre, geoms) - shape.circle.radius
    return shapely.distance(shape.geometry, geoms)


def _margin_ok(world: World, pts: np.ndarray, extra: float) -> np.ndarray:
    """Points certainly outside the planner's grown shapes, with ``extra`` metres to spare."""
    geoms = shapely.points(pts)
    ok = (pts >= CLEAR + extra).all(axis=1) & (pts <= SIZE - CLEAR - extra).all(axis=1)
    for shape in _blockers(world):
        if shape.circle is not None:
            need = (shape.circle.radius + CLEAR) * INFLATE - shape.circle.radius
        else:
            need = CLEAR * INFLATE
        ok &= _clearance(shape, geoms) > need + 1e-5 + extra
    return ok


def _free_samples(world: World, rng: np.random.Generator, n: int) -> np.ndarray:
    pts = rng.uniform(0, SIZE, (20 * n, 2))
    return pts[_margin_ok(world, pts, 0.01)][:n]


class _Grid:
    """8-connected grid of points safely inside free space: its paths bound the optimum."""

    def __init__(self, world: World, h: float = 0.1) -> None:
        xs = np.arange(h / 2, SIZE, h)
        self.h, self.k = h, len(xs)
        gx, gy = np.meshgrid(xs, xs, indexing="ij")
        self.pts = np.stack([gx.ravel(), gy.ravel()], axis=1)
        # Distance is 1-Lipschitz: a segment of length <= h*sqrt(2) between two points with this
        # extra margin stays outside the grown shapes.
        self.free = _margin_ok(world, self.pts, h * math.sqrt(2) / 2 + 1e-3)
        rows, cols, w = [], [], []
        idx = np.arange(self.k * self.k).reshape(self.k, self.k)
        for di, dj in ((1, 0), (0, 1), (1, 1), (1, -1)):
            j0, j1 = max(0, -dj), self.k - max(0, dj)
            a = idx[: self.k - di, j0:j1]
            b = idx[di:, j0 + dj : j1 + dj]
            a, b = a.ravel(), b.ravel()
            keep = self.free[a] & self.free[b]
            rows += a[keep].tolist()
            cols += b[keep].tolist()
            w += [h * math.hypot(di, dj)] * int(keep.sum())
        n = self.k * self.k
        self.adj = coo_matrix((w, (rows, cols)), shape=(n, n)).tocsr()

    def nearest(self, p: np.ndarray) -> int:
        i, j = np.clip(np.floor(p / self.h).astype(int), 0, self.k - 1)
        return int(i * self.k + j)

    def lengths(self, starts: np.ndarray, goals: np.ndarray) -> np.ndarray:
        """Upper bound on the shortest free path start_i -> goal_i (inf when unknown)."""
        ns = [self.nearest(p) for p in starts]
        ng = [self.nearest(p) for p in goals]
        dist = dijkstra(self.adj, directed=False, indices=ns)
        out = np.full(len(starts), np.inf)
        for k, (a, b) in enumerate(zip(ns, ng, strict=True)):
            if self.free[a] and self.free[b]:
                out[k] = (
                    math.dist(starts[k], self.pts[a])
                    + dist[k, b]
                    + math.dist(goals[k], self.pts[b])
                )
        return out


def _check_path(world: World, start, goal, wps: list[Waypoint]) -> float:
    assert wps, "a path has at least the goal"
    assert (wps[-1].x, wps[-1].y) == (float(goal[0]), float(goal[1]))  # exactly at the goal
    line = shapely.LineString([tuple(start)] + [(w.x, w.y) for w in wps])
    segments = [shapely.LineString([a, b]) for a, b in itertools.pairwise(line.coords)]
    for shape in _blockers(world):
        d = _clearance(shape, segments)
        assert (d >= 0.9 * CLEAR).all(), f"path passes {d.min():.3f} m from {shape}"
    xy = np.asarray(line.coords)
    assert (xy >= 0.9 * CLEAR).all() and (xy <= SIZE - 0.9 * CLEAR).all()
    return path_length(start, wps)


@pytest.mark.parametrize("seed", range(6))
def test_random_worlds_paths_are_safe_short_and_exact(seed: int) -> None:
    world = _random_world(seed)
    planner = PathPlanner(world, clearance=CLEAR)
    rng = np.random.default_rng(100 + seed)
    pts = _free_samples(world, rng, 40)
    starts, goals = pts[:20], pts[20:40]
    bound = _Grid(world).lengths(starts, goals)
    compared = detours = 0
    for s, g, ub in zip(starts.tolist(), goals.tolist(), bound, strict=True):
        try:
            wps = planner.path(s, g, max_speed=0.7)
        except NoPathError:
            assert not np.isfinite(ub), "the grid found a path the planner missed"
            continue
        length = _check_path(world, s, g, wps)
        assert all(w.max_speed == 0.7 for w in wps)
        assert length >= math.dist(s, g) - 1e-9
        if np.isfinite(ub):
            compared += 1
            assert length <= ub + 1e-6, f"path {length:.3f} m longer than a grid path {ub:.3f} m"
        detours += len(wps) > 1
    assert compared >= 10
    assert detours >= 1


def test_straight_path_when_nothing_is_in_the_way() -> None:
    world = _world([{"id": 0, "circle": {"center": [5, 8], "radius": 1.0}}])
    planner = PathPlanner(world, clearance=CLEAR)
    assert planner.path((1, 1), [3, 1.5]) == [Waypoint(3.0, 1.5, None)]
    assert planner.path((1, 1), (1, 1)) == [Waypoint(1.0, 1.0, None)]


def test_detour_around_a_wall_is_the_expected_shortest_one() -> None:
    wall = [(4.9, 1.0), (5.1, 1.0), (5.1, 9.0), (4.9, 9.0)]
    world = _world([{"id": 3, "polygon": wall}])
    planner = PathPlanner(world, clearance=CLEAR)
    start, goal = (2.0, 5.0), (8.0, 5.0)
    wps = planner.path(start, goal)
    length = _check_path(world, start, goal, wps)
    # Exact optimum around either end: tangent to the clearance circle about the wall's corner,
    # along its arc, across the 0.2 m end, and back symmetrically. Grown polygons lie outside the
    # exact clearance disc, so the planner's path is at least that long and only slightly longer.
    d, r = math.hypot(2.9, 4.0), CLEAR
    theta = (math.atan2(-4.0, -2.9) - math.acos(r / d)) % (2 * math.pi) - math.pi / 2
    exact = 2 * (math.sqrt(d * d - r * r) + r * theta) + 0.2
    assert exact - 1e-6 <= length <= exact * 1.005


def test_merged_obstacles_and_graph_is_not_mutated() -> None:
    world = _world(
        [
            {"id": 0, "circle": {"center": [5, 4], "radius": 1.0}},
            {"id": 1, "circle": {"center": [5, 5.5], "radius": 1.0}},
            {"id": 2, "polygon": [(4.5, 6), (5.5, 6), (5.5, 8), (4.5, 8)]},
        ]
    )
    planner = PathPlanner(world, clearance=CLEAR)
    nodes, edges = planner.graph.number_of_nodes(), planner.graph.number_of_edges()
    wps = planner.path((2, 5.5), (8, 5.5))
    _check_path(world, (2, 5.5), (8, 5.5), wps)
    with pytest.raises(NoPathError):
        planner.path((2, 5.5), (5, 4))
    assert (planner.graph.number_of_nodes(), planner.graph.number_of_edges()) == (nodes, edges)
    assert planner.path((2, 5.5), (8, 5.5)) == wps


def _ring_of_boxes() -> list[dict]:
    return [
        {"id": 10, "polygon": [(3, 3), (7, 3), (7, 3.4), (3, 3.4)]},
        {"id": 11, "polygon": [(3, 6.6), (7, 6.6), (7, 7), (3, 7)]},
        {"id": 12, "polygon": [(3, 3), (3.4, 3), (3.4, 7), (3, 7)]},
        {"id": 13, "polygon": [(6.6, 3), (7, 3), (7, 7), (6.6, 7)]},
    ]


def test_no_path_into_an_enclosure() -> None:
    planner = PathPlanner(_world(_ring_of_boxes()), clearance=CLEAR)
    with pytest.raises(
        NoPathError, match=r"no collision-free path from \(1.000, 1.000\) to \(5.000, 5.000\)"
    ):
        planner.path((1, 1), (5, 5))
    with pytest.raises(NoPathError):
        planner.path((5, 5), (9, 9))
    assert planner.path((4.5, 4.5), (5.5, 5.5)) == [Waypoint(5.5, 5.5)]
    ring = [
        {"id": k, "circle": {"center": [5 + 2 * math.cos(a), 5 + 2 * math.sin(a)], "radius": 0.5}}
        for k, a in enumerate(np.linspace(0, 2 * math.pi, 12, endpoint=False))
    ]
    with pytest.raises(NoPathError, match="separate them"):
        PathPlanner(_world(ring), clearance=CLEAR).path((0.5, 0.5), (5, 5))


def test_goal_inside_obstacle_or_forbidden_region() -> None:
    world = _world(
        [{"id": 3, "circle": {"center": [5, 5], "radius": 1.0}}],
        [{"id": 7, "name": "lava", "forbidden": True, "polygon": [(1, 7), (3, 7), (3, 9), (1, 9)]}],
    )
    planner = PathPlanner(world, clearance=CLEAR)
    with pytest.raises(NoPathError, match=r"to \(5.200, 5.000\): the goal is inside obstacle 3"):
        planner.path((1, 1), (5.2, 5))
    with pytest.raises(NoPathError, match="forbidden region 7 \\('lava'\\)"):
        planner.path((1, 1), (2, 8))
    with pytest.raises(NoPathError, match="outside the arena"):
        planner.path((1, 1), (11, 5))
    lax = PathPlanner(world, clearance=CLEAR, avoid_forbidden=False)
    assert lax.path((0.5, 8), (3.5, 8)) == [Waypoint(3.5, 8.0)]
    assert len(planner.path((0.5, 8), (3.5, 8))) > 1


def test_points_in_the_clearance_margin_are_snapped() -> None:
    world = _world([{"id": 3, "circle": {"center": [5, 5], "radius": 1.0}}])
    planner = PathPlanner(world, clearance=CLEAR)
    goal = (6.1, 5.0)  # 0.1 m from the obstacle: inside the margin
    wps = planner.path((9, 5), goal)
    end = wps[-1].point
    assert planner.is_free(end) and not planner.is_free(goal)
    assert math.dist(end, goal) < CLEAR * INFLATE
    start = (5.0, 3.9)
    wps = planner.path(start, (5, 1))
    assert planner.is_free(wps[0].point) and math.dist(wps[0].point, start) < CLEAR * INFLATE
    assert wps[-1].point == (5.0, 1.0)
    wall = planner.path((0.05, 5), (2, 5))
    assert wall[0].point == pytest.approx((CLEAR, 5.0), abs=1e-5)


def test_lists_of_lists_and_one_off_plan_path() -> None:
    world = _world([{"id": 0, "polygon": [[4, 2], [6, 2], [6, 8], [4, 8]]}])
    wps = plan_path(world, [1, 5], [9, 5], clearance=CLEAR, max_speed=0.5)
    _check_path(world, (1, 5), (9, 5), wps)
    json.dumps([asdict(w) for w in wps])
    planner = PathPlanner(world, CLEAR)
    tour = planner.path_through([1, 5], [[9, 5], (9, 9), (1, 9)], max_speed=0.3)
    assert tour[-1].point == (1.0, 9.0)
    assert any(w.point == (9.0, 5.0) for w in tour)
    assert not planner.segment_is_free((1, 5), (9, 5))
    assert planner.segment_is_free((1, 9), (9, 9))


@pytest.mark.parametrize(
    "word, offset",
    [
        ("left", (-1, 0)),
        ("west", (-1, 0)),
        ("right", (1, 0)),
        ("east", (1, 0)),
        ("bottom", (0, -1)),
        ("south", (0, -1)),
        ("top", (0, 1)),
        ("north", (0, 1)),
        ("From the Left", (-1, 0)),
    ],
)
def test_approach_staging_side(word: str, offset: tuple[int, int]) -> None:
    staging, last = approach((3, 4), word, 0.5, speed=0.8, final_speed=0.2)
    assert staging.point == pytest.approx((3 + 0.5 * offset[0], 4 + 0.5 * offset[1]))
    assert last == Waypoint(3.0, 4.0, 0.2)
    assert staging.max_speed == 0.8


def test_approach_with_heading_and_errors() -> None:
    staging, _ = approach([1, 1], 0.0, 2.0)
    assert staging.point == pytest.approx((-1.0, 1.0))  # moving towards +x: comes from the left
    staging, _ = approach((1, 1), math.pi / 2, 2.0)
    assert staging.point == pytest.approx((1.0, -1.0))  # moving towards +y: comes from below
    with pytest.raises(Lan2cbError, match="not one of"):
        approach((1, 1), "up", 1.0)
    with pytest.raises(Lan2cbError, match="distance"):
        approach((1, 1), "left", -1.0)
    with pytest.raises(Lan2cbError, match="final_speed"):
        approach((1, 1), "left", 1.0, final_speed=0.0)


def test_approach_path_avoids_obstacles_then_goes_straight() -> None:
    world = _world([{"id": 0, "polygon": [(4, 2), (5, 2), (5, 8), (4, 8)]}])
    planner = PathPlanner(world, CLEAR)
    wps = planner.approach_path((8, 5), (6, 5), "left", 0.6, speed=0.9, final_speed=0.2)
    assert wps[-2].point == pytest.approx((5.4, 5.0)) and wps[-1] == Waypoint(6.0, 5.0, 0.2)
    _check_path(world, (8, 5), (6, 5), wps)
    with pytest.raises(NoPathError, match="final approach"):
        planner.approach_path((8, 5), (5.5, 5), "left", 2.0)


def test_waypoints_with_speed_and_path_length() -> None:
    pts = [(1, 1), [2, 1], (2, 3)]
    wps = waypoints_with_speed(pts, 0.3)
    assert [w.point for w in wps] == [(1.0, 1.0), (2.0, 1.0), (2.0, 3.0)]
    assert all(w.max_speed == 0.3 for w in wps)
    assert [w.max_speed for w in waypoints_with_speed(pts, [0.1, None, 0.5])] == [0.1, None, 0.5]
    assert waypoints_with_speed(pts)[0].max_speed is None
    assert path_length((0, 1), wps) == pytest.approx(4.0)
    assert path_length((0, 1), [(1, 1, 0.2), Waypoint(1, 2)]) == pytest.approx(2.0)
    assert path_length((0, 0), []) == 0.0
    with pytest.raises(Lan2cbError, match="2 values but there are 3"):
        waypoints_with_speed(pts, [0.1, 0.2])
    with pytest.raises(Lan2cbError, match=r"points\[1\]"):
        waypoints_with_speed([(0, 0), (math.nan, 1)])
    with pytest.raises(Lan2cbError, match="max_speed"):
        Waypoint(0, 0, -1.0)
    with pytest.raises(Lan2cbError, match="clearance"):
        PathPlanner(_world([]), clearance=-0.1)
