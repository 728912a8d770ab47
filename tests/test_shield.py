"""Tests of the safety shield: random adversarial scenes checked with shapely, plus unit cases."""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np
import pytest
import shapely
from scipy.spatial.distance import pdist, squareform

from lan2cb.behaviors.shield import REASONS, Shield
from lan2cb.errors import Lan2cbError
from lan2cb.world import World

MARGIN = 0.02
TOL = 1e-9
pytestmark = pytest.mark.filterwarnings("error")  # no overflow/invalid-value warnings either


# ---------------------------------------------------------------------------- random scenes


def _random_polygon(
    rng: np.random.Generator, cx: float, cy: float, size: float
) -> list[list[float]]:
    """A triangle, a rotated rectangle or an L shape (non-convex) around (cx, cy)."""
    kind = rng.integers(3)
    if kind == 0:
        ang = np.sort(rng.uniform(0, 2 * np.pi, 3))
        pts = [(cx + size * math.cos(a), cy + size * math.sin(a)) for a in ang]
    elif kind == 1:
        w, h, t = size * rng.uniform(0.4, 1), size * rng.uniform(0.2, 1), rng.uniform(0, np.pi)
        c, s = math.cos(t), math.sin(t)
        corners = [(-w, -h), (w, -h), (w, h), (-w, h)]
        pts = [(cx + c * x - s * y, cy + s * x + c * y) for x, y in corners]
    else:
        a, b = size, size * 0.4
        pts = [(cx - a, cy - a), (cx + a, cy - a), (cx + a, cy - a + b), (cx - a + b, cy - a + b),
               (cx - a + b, cy + a), (cx - a, cy + a)]  # fmt: skip
    return [[float(x), float(y)] for x, y in pts]


def _shape(rng: np.random.Generator, w: float, h: float) -> dict[str, Any]:
    size = float(rng.uniform(0.3, 1.2))
    cx, cy = float(rng.uniform(size, w - size)), float(rng.uniform(size, h - size))
    if rng.random() < 0.4:
        return {"circle": {"center": [cx, cy], "radius": size}}
    return {"polygon": _random_polygon(rng, cx, cy, size)}


def random_world(seed: int) -> World:
    """2-40 robots at safe random places among circle/polygon obstacles and forbidden regions."""
    rng = np.random.default_rng(seed)
    w, h = float(rng.uniform(4, 12)), float(rng.uniform(4, 12))
    obstacles = [{"id": i, **_shape(rng, w, h)} for i in range(rng.integers(0, 4))]
    regions = [{"id": i, "forbidden": True, **_shape(rng, w, h)} for i in range(rng.integers(0, 3))]
    regions.append({"id": 99, **_shape(rng, w, h)})  # a harmless ordinary region
    blocked = [
        shapely.geometry.shape({"type": "Point", "coordinates": s["circle"]["center"]}).buffer(
            s["circle"]["radius"]
        )
        if "circle" in s
        else shapely.Polygon(s["polygon"])
        for s in obstacles + regions[:-1]
    ]
    union = shapely.union_all(blocked) if blocked else shapely.Polygon()
    separation = float(rng.choice([0.0, 0.45])) or None
    robots: list[dict[str, Any]] = []
    placed: list[tuple[float, float, float]] = []
    n = int(rng.integers(2, 41))
    for _ in range(4000):
        if len(robots) == n:
            break
        r = float(rng.uniform(0.08, 0.2))
        x, y = float(rng.uniform(0, w)), float(rng.uniform(0, h))
        clear = r + MARGIN + 0.01
        if not (clear <= x <= w - clear and clear <= y <= h - clear):
            continue
        if union.distance(shapely.Point(x, y)) < clear:
            continue
        sep = [separation or (r + q + 0.05) for _, _, q in placed]
        if any(
            math.hypot(x - a, y - b) < s + 0.01 for (a, b, _), s in zip(placed, sep, strict=True)
        ):
            continue
        placed.append((x, y, r))
        robots.append({
            "id": 10 + 3 * len(robots), "position": [x, y], "radius": r,
            "max_speed": float(rng.uniform(0.3, 2.0)), "max_accel": float(rng.uniform(1.0, 8.0)),
        })  # fmt: skip
    data = {
        "arena": {"xmin": 0, "xmax": w, "ymin": 0, "ymax": h},
        "dt": float(rng.choice([0.02, 0.05, 0.1])),
        "separation": separation,
        "robots": robots,
        "regions": regions,
        "obstacles": obstacles,
    }
    return World.model_validate(data)


def adversarial(
    rng: np.random.Generator, world: World, p: np.ndarray, modes: np.ndarray
) -> np.ndarray:
    """Commands that try to break the shield: ram robots, obstacles, regions, walls; NaN/inf.

    Modes per robot: 0 ram the nearest robot, 1 dive into an obstacle or forbidden region, 2 leave
    through the nearest wall (each at 1x or 10x max_speed), 3 NaN/inf/huge, 4 random up to 5x."""
    n = len(p)
    vmax = np.array([r.max_speed for r in world.robots])
    d = squareform(pdist(p)) + np.eye(n) * 1e9
    targets = p[np.argmin(d, axis=1)].copy()
    shapes = world.obstacles + world.forbidden_regions
    if shapes:
        cents = np.array([s.centroid for s in shapes])
        dive = modes == 1
        targets[dive] = cents[np.arange(n)[dive] % len(cents)]
    a = world.arena
    gaps = np.stack((p[:, 0] - a.xmin, a.xmax - p[:, 0], p[:, 1] - a.ymin, a.ymax - p[:, 1]), 1)
    out_dirs = np.array([[-1.0, 0.0], [1.0, 0.0], [0.0, -1.0], [0.0, 1.0]])[np.argmin(gaps, axis=1)]
    aim = targets - p
    aim /= np.linalg.norm(aim, axis=1, keepdims=True) + 1e-12
    aim[modes == 2] = out_dirs[modes == 2]
    out = aim * (vmax * rng.choice([1.0, 10.0], size=n))[:, None]
    rand = modes == 4
    out[rand] = rng.normal(size=(int(rand.sum()), 2)) * (vmax[rand] * 5)[:, None]
    junk = modes == 3
    out[junk] = rng.choice([np.nan, np.inf, -np.inf, 1e308], size=(int(junk.sum()), 2))
    return out


class Checker:
    """Independent safety checks of one world (shapely distances, brute-force pair distances)."""

    def __init__(self, world: World) -> None:
        self.world = world
        self.radii = np.array([r.radius for r in world.robots])
        self.vmax = np.array([r.max_speed for r in world.robots])
        self.geoms = [s.geometry for s in world.obstacles + world.forbidden_regions]
        self.sep = np.array(
            [[world.min_separation(x, y) for y in world.robots] for x in world.robots]
        )
        np.fill_diagonal(self.sep, -np.inf)

    def check(self, p: np.ndarray, v: np.ndarray) -> None:
        assert np.isfinite(v).all()
        assert (np.hypot(v[:, 0], v[:, 1]) <= self.vmax + TOL).all(), "too fast"
        a = self.world.arena
        req = self.radii + MARGIN - TOL
        assert (p[:, 0] >= a.xmin + req).all() and (p[:, 0] <= a.xmax - req).all(), "left arena"
        assert (p[:, 1] >= a.ymin + req).all() and (p[:, 1] <= a.ymax - req).all(), "left arena"
        if self.geoms:
            pts = shapely.points(p)
            for g in self.geoms:
                assert (shapely.distance(pts, g) >= req).all(), "disc overlaps an obstacle/region"
        assert (squareform(pdist(p)) >= self.sep - TOL).all(), "robots too close"


def run_scene(seed: int, ticks: int) -> dict[str, int]:
    world = random_world(seed)
    rng = np.random.default_rng(seed + 1000)
    # A large gain makes the barrier overshoot in discrete time: then the step check must hold.
    shield = Shield(world, margin=MARGIN, gamma=float(rng.choice([4.0, 40.0, 1e4])))
    checker = Checker(world)
    p = np.array([r.position for r in world.robots], dtype=float)
    prev = np.zeros_like(p)
    reasons: dict[str, int] = dict.fromkeys(REASONS, 0)
    modes = rng.integers(0, 5, size=len(p))
    for t in range(ticks):
        if t % 16 == 0:
            modes = rng.integers(0, 5, size=len(p))
        desired = adversarial(rng, world, p, modes)
        res = shield.filter(p, desired, prev if t % 7 else None)
        v = res.velocities
        for rec in res.interventions:
            reasons[rec.reason] += 1
        p = p + v * world.dt
        prev = v
        checker.check(p, v)
    return reasons


@pytest.mark.parametrize("chunk", range(10))
def test_random_adversarial_scenes_stay_safe(chunk: int) -> None:
    total: dict[str, int] = dict.fromkeys(REASONS, 0)
    for seed in range(chunk * 20, chunk * 20 + 20):  # 200 scenes in all
        for k, c in run_scene(seed, ticks=32).items():
            total[k] += c
    # The commands were adversarial: the shield had to act for these reasons in every chunk.
    assert total["speed"] > 0 and total["separation"] > 0 and total["arena"] > 0


@pytest.mark.parametrize("seed", [1000, 1001, 1002, 1003])
def test_long_adversarial_runs_stay_safe(seed: int) -> None:
    reasons = run_scene(seed, ticks=250)
    assert sum(reasons.values()) > 0


def test_straight_moves_between_ticks_are_clear() -> None:
    """Stronger than the per-tick check: the whole straight step stays clear (sampled)."""
    for seed in (3, 8, 21):
        world = random_world(seed)
        rng = np.random.default_rng(seed)
        shield = Shield(world, margin=MARGIN, gamma=1e4)
        geoms = [s.geometry for s in world.obstacles + world.forbidden_regions]
        p = np.array([r.position for r in world.robots], dtype=float)
        radii = np.array([r.radius for r in world.robots])
        prev = None
        for _ in range(80):
            v = shield.filter(p, adversarial(rng, world, p, np.ones(len(p), int)), prev).velocities
            for f in (0.25, 0.5, 0.75):
                pts = shapely.points(p + f * v * world.dt)
                for g in geoms:
                    assert (shapely.distance(pts, g) >= radii + MARGIN - TOL).all()
            p, prev = p + v * world.dt, v


# ---------------------------------------------------------------------------- unit cases


def make_world(robots: list[dict[str, Any]], **extra: Any) -> World:
    data: dict[str, Any] = {
        "arena": {"xmin": 0, "xmax": 10, "ymin": 0, "ymax": 10},
        "robots": robots,
    }
    data.update(extra)
    return World.model_validate(data)


def test_lone_safe_command_passes_unchanged() -> None:
    world = make_world([{"id": 4, "position": [5, 5]}])
    shield = Shield(world)
    desired = np.array([[0.3, -0.4]])
    res = shield.filter(np.array([[5.0, 5.0]]), desired, np.array([[0.3, -0.35]]))
    assert np.array_equal(res.velocities, desired)
    assert not res.modified.any()
    assert res.interventions == []


def test_inputs_are_not_mutated_and_output_is_new() -> None:
    world = make_world([{"id": 0, "position": [5, 5]}, {"id": 1, "position": [5.3, 5]}])
    p = np.array([[5.0, 5.0], [5.3, 5.0]])
    desired = np.array([[1.0, 0.0], [np.nan, 0.0]])
    keep_p, keep_d = p.copy(), desired.copy()
    res = Shield(world).filter(p, desired)
    assert np.array_equal(p, keep_p) and np.array_equal(desired, keep_d, equal_nan=True)
    assert res.velocities.shape == (2, 2) and res.velocities is not desired


def test_acceleration_limited_when_nothing_is_near() -> None:
    world = make_world([{"id": 0, "position": [5, 5], "max_speed": 2.0, "max_accel": 3.0}], dt=0.05)
    shield = Shield(world)
    p = np.array([[5.0, 5.0]])
    v = np.zeros((1, 2))
    for _ in range(30):
        res = shield.filter(p, np.array([[-2.0, 0.0]]), v)
        assert np.linalg.norm(res.velocities - v) <= 3.0 * 0.05 + 1e-12
        assert [(i.reason, i.detail) for i in res.interventions] == [
            ("accel", "velocity change limited to max_accel * dt")
        ] or np.allclose(res.velocities, [[-2.0, 0.0]])
        v = res.velocities
    assert np.allclose(v, [[-2.0, 0.0]])  # 2 m/s reached after 2 / (3 * 0.05) ~ 14 ticks
    # A reversal at full speed: inside both the speed and the acceleration discs.
    res = shield.filter(p, np.array([[2.0, 0.1]]), v)
    assert np.linalg.norm(res.velocities - v) <= 0.15 + 1e-12
    assert np.linalg.norm(res.velocities) <= 2.0 + 1e-12
    # No previous: no acceleration limit.
    assert np.allclose(shield.filter(p, np.array([[2.0, 0.0]])).velocities, [[2.0, 0.0]])


def test_speed_and_nonfinite_commands() -> None:
    world = make_world([{"id": 0, "position": [2, 2]}, {"id": 1, "position": [8, 8]}])
    res = Shield(world).filter(
        np.array([[2.0, 2.0], [8.0, 8.0]]), np.array([[10.0, 0.0], [np.inf, 1.0]])
    )
    assert np.linalg.norm(res.velocities[0]) <= 1.0 and res.velocities[0, 0] > 0.99
    assert np.array_equal(res.velocities[1], [0.0, 0.0])
    assert res.modified.tolist() == [True, True]
    got = {(i.robot_id, i.reason, i.detail) for i in res.interventions}
    assert got == {
        (0, "speed", "command above max_speed scaled down"),
        (1, "speed", "non-finite command replaced by 0"),
    }


@pytest.mark.parametrize(
    ("extra", "position", "velocity", "reason", "other"),
    [
        ({}, [0.2, 5.0], [-1.0, 0.0], "arena", None),
        ({"obstacles": [{"id": 7, "circle": {"center": [5, 5], "radius": 1}}]}, [5.0, 3.83], [0.0, 1.0], "obstacle", 7),
        ({"regions": [{"id": 3, "forbidden": True, "polygon": [[4, 4], [6, 4], [6, 6], [4, 6]]}]},
         [3.8, 5.0], [1.0, 0.0], "forbidden", 3),
        ({"regions": [{"id": 3, "polygon": [[4, 4], [6, 4], [6, 6], [4, 6]]}]}, [3.8, 5.0], [1.0, 0.0], None, None),
    ],
)  # fmt: skip
def test_intervention_reasons(
    extra: dict[str, Any],
    position: list[float],
    velocity: list[float],
    reason: str | None,
    other: int | None,
) -> None:
    world = make_world([{"id": 5, "position": position}], **extra)
    res = Shield(world).filter(np.array([position]), np.array([velocity]))
    if reason is None:  # an ordinary region is not an obstacle
        assert res.interventions == [] and not res.modified.any()
        return
    assert res.modified.all()
    assert {(i.robot_id, i.reason, i.other_id) for i in res.interventions} == {(5, reason, other)}
    json.dumps([i.as_dict() for i in res.interventions])


def test_head_on_robots_report_each_other_and_never_touch() -> None:
    world = make_world([{"id": 1, "position": [4, 5]}, {"id": 2, "position": [6, 5]}])
    shield = Shield(world)
    p = np.array([[4.0, 5.0], [6.0, 5.0]])
    sep = world.min_separation(*world.robots)
    seen = set()
    prev = np.zeros((2, 2))
    for _ in range(100):
        res = shield.filter(p, np.array([[1.0, 0.0], [-1.0, 0.0]]), prev)
        seen |= {(i.robot_id, i.other_id) for i in res.interventions if i.reason == "separation"}
        p = p + res.velocities * world.dt
        prev = res.velocities
        assert np.linalg.norm(p[0] - p[1]) >= sep - TOL
    assert seen == {(1, 2), (2, 1)}
    assert np.linalg.norm(p[0] - p[1]) < sep + 0.05  # they did close in


def test_robots_spawned_too_close_move_apart_and_never_closer() -> None:
    world = make_world([{"id": 0, "position": [5, 5]}, {"id": 1, "position": [5.32, 5]}])
    sep = world.min_separation(*world.robots)  # 0.35 > 0.32
    shield = Shield(world)
    p = np.array([[5.0, 5.0], [5.32, 5.0]])
    d0 = 0.32
    for _ in range(10):  # rammed together: the distance may not shrink
        v = shield.filter(p, np.array([[1.0, 0.0], [-1.0, 0.0]])).velocities
        p = p + v * world.dt
        d = np.linalg.norm(p[0] - p[1])
        assert d >= d0 - 1e-12
        d0 = d
    for _ in range(40):  # left alone: the barrier pushes them apart
        p = p + shield.filter(p, np.zeros((2, 2))).velocities * world.dt
    assert np.linalg.norm(p[0] - p[1]) >= sep - 1e-4  # the gap closes exponentially
    # And a requested move apart is allowed at once.
    q = np.array([[5.0, 5.0], [5.32, 5.0]])
    v = shield.filter(q, np.array([[-0.5, 0.0], [0.5, 0.0]])).velocities
    assert v[0, 0] < -0.4 and v[1, 0] > 0.4


def test_robot_pushed_inside_a_forbidden_polygon_gets_out() -> None:
    square = [[4, 4], [6, 4], [6, 6], [4, 6]]
    world = make_world(
        [{"id": 0, "position": [4.3, 5.0]}],
        regions=[{"id": 2, "forbidden": True, "polygon": square}],
    )
    shield = Shield(world)
    geom = world.regions[0].geometry
    p = np.array([[4.3, 5.0]])
    depth = -geom.exterior.distance(shapely.Point(p[0]))
    for _ in range(3):  # ordered deeper: refused
        v = shield.filter(p, np.array([[1.0, 0.0]])).velocities
        p = p + v * world.dt
        now = -geom.exterior.distance(shapely.Point(p[0]))
        assert now >= depth - 1e-12
        depth = now
    for _ in range(60):  # no command: pushed out to the nearest side
        p = p + shield.filter(p, np.zeros((1, 2))).velocities * world.dt
    assert geom.distance(shapely.Point(p[0])) >= 0.15 + MARGIN - 1e-4  # exponential approach
    assert p[0, 0] < 4.0


def test_robot_within_margin_of_a_wall_can_still_slide_along_it() -> None:
    world = make_world([{"id": 0, "position": [0.16, 5.0]}])  # radius 0.15, margin 0.02
    res = Shield(world).filter(np.array([[0.16, 5.0]]), np.array([[-0.5, 0.8]]))
    assert res.velocities[0, 0] >= 0.0 and res.velocities[0, 1] > 0.7


def test_progress_around_an_obstacle() -> None:
    world = make_world(
        [{"id": 0, "position": [1.0, 5.0]}],
        obstacles=[{"id": 0, "circle": {"center": [5, 5.3], "radius": 1.0}}],
    )
    shield = Shield(world)
    goal = np.array([9.0, 5.0])
    p = np.array([[1.0, 5.0]])
    prev = np.zeros((1, 2))
    for _ in range(400):
        desired = (goal - p) * 2.0
        res = shield.filter(p, desired, prev)
        p, prev = p + res.velocities * world.dt, res.velocities
    assert np.linalg.norm(goal - p[0]) < 0.5  # went round the obstacle, not stuck in front of it


def test_crossing_swarm_makes_progress() -> None:
    robots = [{"id": i, "position": [2 + 0.8 * i, 2 + 0.1 * i]} for i in range(6)]
    world = make_world(robots, obstacles=[{"id": 0, "polygon": [[4, 4.5], [6, 4.5], [5, 5.5]]}])
    shield = Shield(world)
    p = np.array([r["position"] for r in robots], dtype=float)
    goals = p[::-1] + np.array([0.0, 6.0])
    start = np.linalg.norm(goals - p, axis=1)
    prev = np.zeros_like(p)
    for _ in range(300):
        d = goals - p
        desired = d / np.maximum(np.linalg.norm(d, axis=1), 0.2)[:, None]
        res = shield.filter(p, desired, prev)
        p, prev = p + res.velocities * world.dt, res.velocities
    assert (np.linalg.norm(goals - p, axis=1) < 0.5 * start).all()


def test_bad_inputs_raise_clear_errors() -> None:
    world = make_world([{"id": 0, "position": [5, 5]}])
    shield = Shield(world)
    with pytest.raises(Lan2cbError, match="shape"):
        shield.filter(np.zeros((2, 2)), np.zeros((2, 2)))
    with pytest.raises(Lan2cbError, match="shape"):
        shield.filter(np.zeros((1, 2)), np.zeros(2))
    with pytest.raises(Lan2cbError, match="finite"):
        shield.filter(np.array([[np.nan, 1.0]]), np.zeros((1, 2)))
    for kwargs in ({"dt": 0.0}, {"gamma": -1.0}, {"margin": float("nan")}):
        with pytest.raises(Lan2cbError):
            Shield(world, **kwargs)


def test_previous_with_nonfinite_rows_means_no_accel_limit_for_them() -> None:
    world = make_world([{"id": 0, "position": [2, 2]}, {"id": 1, "position": [8, 8]}])
    prev = np.array([[np.nan, 0.0], [0.0, 0.0]])
    v = (
        Shield(world)
        .filter(np.array([[2.0, 2.0], [8.0, 8.0]]), np.array([[1.0, 0.0], [1.0, 0.0]]), prev)
        .velocities
    )
    assert np.allclose(v[0], [1.0, 0.0]) and np.linalg.norm(v[1]) <= 4.0 * 0.05 + 1e-12


def test_huge_or_infinite_previous_velocities_are_tamed() -> None:
    world = make_world([{"id": 0, "position": [5, 5]}, {"id": 1, "position": [2, 2]}])
    shield = Shield(world)
    p = np.array([[5.0, 5.0], [2.0, 2.0]])
    for prev in ([[1e308, -1e308], [np.inf, 0.0]], [[-np.inf, np.nan], [1e300, 1e300]]):
        v = shield.filter(p, np.array([[1.0, 0.0], [0.0, 1.0]]), np.array(prev)).velocities
        assert np.isfinite(v).all() and (np.hypot(v[:, 0], v[:, 1]) <= 1.0).all()


def test_command_exactly_at_max_speed_is_not_an_intervention() -> None:
    world = make_world([{"id": 0, "position": [5, 5], "max_speed": 0.7}])
    desired = np.array([[0.7 * math.cos(1.0), 0.7 * math.sin(1.0)]])
    res = Shield(world).filter(np.array([[5.0, 5.0]]), desired)
    assert res.interventions == [] and not res.modified.any()
    assert np.hypot(*res.velocities[0]) <= 0.7


def test_safety_beats_the_acceleration_limit() -> None:
    world = make_world([{"id": 3, "position": [0.18, 5.0]}])  # 0.01 m outside the wall margin
    res = Shield(world).filter(
        np.array([[0.18, 5.0]]), np.array([[-1.0, 0.0]]), np.array([[-1.0, 0.0]])
    )
    assert 0.18 + res.velocities[0, 0] * world.dt >= 0.17 - TOL
    assert res.velocities[0, 0] > -0.2  # braked by more than max_accel * dt = 0.2 m/s
    got = {(i.reason, i.detail) for i in res.interventions}
    assert ("accel", "max_accel exceeded to stay safe") in got and (
        "arena",
        "slowed or deflected by the barrier certificate",
    ) in got
