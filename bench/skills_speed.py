"""Speed of the behavior library's skills: allocation, path planning and the safety shield.

Run ``python bench/skills_speed.py``; prints one line per case, ``case=<name> seconds=<number>``
(medians over repeated runs). Targets: min_conflict_1000 < 0.3 s, path_query_20_obstacles <
0.005 s, shield_100_robots < 0.001 s per call.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable

import numpy as np

from lan2cb.behaviors.alloc import min_conflict
from lan2cb.behaviors.motion import PathPlanner
from lan2cb.world.model import World

ARENA = 30.0


def _median_seconds(fn: Callable[[], object], repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def _report(name: str, seconds: float) -> None:
    print(f"case={name} seconds={seconds:.6f}")


def obstacle_world(seed: int = 0, n_obstacles: int = 20) -> World:
    """A 30 x 30 m arena with ``n_obstacles`` circles and rectangles and one forbidden region."""
    rng = np.random.default_rng(seed)
    obstacles = []
    for k in range(n_obstacles):
        cx, cy = rng.uniform(2.0, ARENA - 2.0, 2).tolist()
        if k % 2:
            obstacles.append(
                {"id": k, "circle": {"center": (cx, cy), "radius": float(rng.uniform(0.3, 1.5))}}
            )
        else:
            w, h = rng.uniform(0.3, 2.5, 2).tolist()
            obstacles.append(
                {
                    "id": k,
                    "polygon": [
                        (cx - w, cy - h),
                        (cx + w, cy - h),
                        (cx + w, cy + h),
                        (cx - w, cy + h),
                    ],
                }
            )
    forbidden = {
        "id": 0,
        "name": "no-go",
        "forbidden": True,
        "polygon": [(12.0, 12.0), (16.0, 12.5), (15.0, 17.0), (11.5, 15.0)],
    }
    return World.model_validate(
        {
            "arena": {"xmin": 0, "xmax": ARENA, "ymin": 0, "ymax": ARENA},
            "robots": [{"id": 0, "position": (0.5, 0.5)}],
            "obstacles": obstacles,
            "regions": [forbidden],
        }
    )


def bench_min_conflict() -> None:
    rng = np.random.default_rng(1)
    starts = rng.uniform(0, ARENA, (1000, 2)).tolist()
    goals = rng.uniform(0, ARENA, (1000, 2)).tolist()
    _report("min_conflict_1000", _median_seconds(lambda: min_conflict(starts, goals), 5))


def bench_paths() -> None:
    world = obstacle_world()
    _report(
        "path_graph_build_20_obstacles",
        _median_seconds(lambda: PathPlanner(world, clearance=0.2), 10),
    )
    planner = PathPlanner(world, clearance=0.2)
    rng = np.random.default_rng(2)
    pts = [p for p in rng.uniform(0, ARENA, (2000, 2)).tolist() if planner.is_free(p)]
    pairs = list(zip(pts[0::2], pts[1::2], strict=False))[:500]
    times = []
    for s, g in pairs:
        t0 = time.perf_counter()
        planner.path(s, g)
        times.append(time.perf_counter() - t0)
    _report("path_query_20_obstacles", statistics.median(times))


def shield_world() -> World:
    """100 robots on a 10 x 10 grid in a 30 x 30 m arena, four obstacles, one forbidden region."""
    spacing, offset = 2.6, 3.0
    robots = [
        {"id": 10 * i + j, "position": (offset + spacing * i, offset + spacing * j)}
        for i in range(10)
        for j in range(10)
    ]
    mid = offset + spacing / 2  # obstacles sit between grid points, well clear of every robot
    obstacles = [
        {"id": k, "circle": {"center": (mid + spacing * a, mid + spacing * b), "radius": 0.5}}
        for k, (a, b) in enumerate([(1, 1), (7, 2), (3, 6), (6, 7)])
    ]
    c = (mid + spacing * 4, mid + spacing * 4)
    forbidden = {
        "id": 0,
        "name": "no-go",
        "forbidden": True,
        "polygon": [
            (c[0] - 0.6, c[1] - 0.6),
            (c[0] + 0.6, c[1] - 0.6),
            (c[0] + 0.6, c[1] + 0.6),
            (c[0] - 0.6, c[1] + 0.6),
        ],
    }
    return World.model_validate(
        {
            "arena": {"xmin": 0, "xmax": ARENA, "ymin": 0, "ymax": ARENA},
            "robots": robots,
            "obstacles": obstacles,
            "regions": [forbidden],
        }
    )


def bench_shield() -> None:
    try:
        from lan2cb.behaviors.shield import Shield
    except ImportError:
        print("case=shield_100_robots seconds=nan")
        return
    world = shield_world()
    shield = Shield(world)
    positions = np.array([r.position for r in world.robots], dtype=float)
    rng = np.random.default_rng(3)
    previous = np.zeros_like(positions)
    times = []
    for _ in range(300):
        angle = rng.uniform(0, 2 * np.pi, len(positions))
        speed = rng.uniform(0, 1.0, len(positions))
        desired = np.stack([speed * np.cos(angle), speed * np.sin(angle)], axis=1)
        t0 = time.perf_counter()
        result = shield.filter(positions, desired, previous)
        times.append(time.perf_counter() - t0)
        previous = np.asarray(result.velocities, dtype=float)
    _report("shield_100_robots", statistics.median(times))


def main() -> None:
    bench_min_conflict()
    bench_paths()
    bench_shield()


if __name__ == "__main__":
    main()
