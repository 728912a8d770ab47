"""The simulator's small-team shortcuts (plain Python step, box broad phase, per-robot coverage
windows) give the results of its general vectorised path, on random scenes."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from lan2cb.sim import Simulator, collisions, coverage
from lan2cb.world.io import world_from_data
from lan2cb.world.model import World


def random_world(seed: int) -> World:
    """1-16 holonomic robots, circle and polygon obstacles, regions (some tiny), no objects."""
    rng = np.random.default_rng(seed)
    w, h = rng.uniform(5.0, 15.0, 2).tolist()
    obstacles: list[dict[str, Any]] = []
    boxes = []
    for k in range(int(rng.integers(0, 4))):
        cx, cy = float(rng.uniform(1.5, w - 1.5)), float(rng.uniform(1.5, h - 1.5))
        s = float(rng.uniform(0.3, 1.2))
        boxes.append((cx - s, cy - s, cx + s, cy + s))
        if k % 2:
            obstacles.append({"id": k, "circle": {"center": [cx, cy], "radius": s}})
        else:
            polygon = [[cx - s, cy - s], [cx + s, cy - s], [cx + s, cy + 0.2 * s], [cx, cy + s]]
            obstacles.append({"id": k, "polygon": polygon})
    regions = []
    for k in range(int(rng.integers(1, 4))):
        r = float(rng.choice([0.02, rng.uniform(0.5, 2.0)]))
        centre = [float(rng.uniform(r, w - r)), float(rng.uniform(r, h - r))]
        regions.append({"id": 10 + k, "circle": {"center": centre, "radius": r}})
    robots: list[dict[str, Any]] = []
    n = int(rng.integers(1, 17))
    while len(robots) < n:
        r = float(rng.uniform(0.1, 0.3))
        x, y = float(rng.uniform(r, w - r)), float(rng.uniform(r, h - r))
        if any(x0 - r < x < x1 + r and y0 - r < y < y1 + r for x0, y0, x1, y1 in boxes):
            continue
        if any(np.hypot(x - q["position"][0], y - q["position"][1]) < r + q["radius"] + 0.01 for q in robots):  # fmt: skip
            continue
        robots.append({
            "id": len(robots), "position": [x, y], "radius": r,
            "max_speed": float(rng.uniform(0.3, 2.0)), "sensing_radius": float(rng.uniform(0.2, 1.5)),
        })  # fmt: skip
    return world_from_data({
        "arena": {"xmin": 0, "xmax": w, "ymin": 0, "ymax": h}, "robots": robots,
        "obstacles": obstacles, "regions": regions, "dt": float(rng.choice([0.02, 0.05, 0.1])),
        "coverage_cell": float(rng.choice([0.1, 0.25])),
    })  # fmt: skip


def commands(rng: np.random.Generator, sim: Simulator, goal: np.ndarray, t: int) -> np.ndarray:
    n = len(sim.robot_ids)
    mode = (t // 20) % 4
    if mode == 0:  # fast, random: speed clamps and obstacle hits
        return rng.normal(0.0, 1.5, (n, 2))
    if mode == 1:  # one robot moves, the others stand still
        v = np.zeros((n, 2))
        v[t % n] = rng.normal(0.0, 0.5, 2)
        return v
    if mode == 2:
        return (goal - sim.robot_positions) * 2.0
    v = rng.normal(0.0, 0.5, (n, 2))
    v[t % n, t % 2] = [np.nan, np.inf][t % 2]
    return v


@pytest.mark.parametrize("chunk", range(3))
def test_fast_and_general_paths_agree(chunk: int, monkeypatch: pytest.MonkeyPatch) -> None:
    shortcuts = 0
    for seed in range(chunk * 12, chunk * 12 + 12):
        world = random_world(seed)
        rng = np.random.default_rng(seed)
        fast = Simulator(world, seed=3)
        slow = Simulator(world, seed=3)
        shortcuts += fast._few is not None
        slow._few = None  # the vectorised step, grid broad phase and coverage stencils
        slow._collider._few = False
        goal = rng.uniform(0.0, 15.0, (len(world.robots), 2))
        for t in range(100):
            v = commands(rng, fast, goal, t)
            fast.step(v)
            with monkeypatch.context() as m:
                m.setattr(coverage, "_FEW", 0)
                m.setattr(collisions, "_FEW_TESTS", -1)
                slow.step(v)
            for a, b in [
                (fast.robot_positions, slow.robot_positions),
                (fast.robot_velocities, slow.robot_velocities),
                (fast.robot_headings, slow.robot_headings),
            ]:
                np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)
                assert not a.flags.writeable
            assert fast.coverages() == slow.coverages()
        tf, ts = fast.coverage_tracker, slow.coverage_tracker
        assert tf is not None and ts is not None
        for rid in tf.region_ids:
            assert np.array_equal(tf.seen(rid), ts.seen(rid))
        np.testing.assert_allclose(fast.trajectory.robots, slow.trajectory.robots, atol=1e-12)
    assert shortcuts == 12


def test_coverage_skips_still_robots_but_marks_new_cells() -> None:
    world = world_from_data({
        "arena": {"xmin": 0, "xmax": 10, "ymin": 0, "ymax": 10},
        "robots": [{"id": 0, "position": [2.0, 5.0], "sensing_radius": 0.5}],
        "regions": [{"id": 1, "polygon": [[1, 4], [9, 4], [9, 6], [1, 6]]}],
    })  # fmt: skip
    sim = Simulator(world, record=False)
    start = sim.coverage(1)
    for _ in range(10):
        sim.step(np.zeros((1, 2)))
    assert sim.coverage(1) == start > 0.0
    for _ in range(40):
        sim.step(np.array([[1.0, 0.0]]))
    assert sim.coverage(1) > 2.0 * start
