"""Simulator speed benchmark: prints one line ``scene=<name> ticks_per_s=<number>`` per scene.

Run as ``python bench/sim_speed.py``. Each scene is stepped with precomputed, random-ish velocity
commands (so command generation is not timed) for about ``--seconds`` seconds of wall time, in
short windows; the fastest window is reported.
Targets on one core: 4_robots >= 10,000 ticks/s, 20_robots_50_herd_10_obstacles >= 2,000,
200_robots_500_herd >= 200.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from lan2cb.sim import Simulator
from lan2cb.world.io import world_from_data
from lan2cb.world.model import World


def _grid_positions(n: int, x0: float, y0: float, x1: float, y1: float) -> list[list[float]]:
    cols = int(np.ceil(np.sqrt(n * (x1 - x0) / (y1 - y0))))
    rows = int(np.ceil(n / cols))
    xs = np.linspace(x0, x1, cols)
    ys = np.linspace(y0, y1, rows)
    return [[float(xs[i % cols]), float(ys[i // cols])] for i in range(n)]


def scene_4_robots() -> World:
    """Four holonomic robots in an empty 10 m arena."""
    robots = [{"id": i, "position": p} for i, p in enumerate(_grid_positions(4, 2, 2, 8, 8))]
    return world_from_data(
        {"arena": {"xmin": 0, "xmax": 10, "ymin": 0, "ymax": 10}, "robots": robots}
    )


def scene_20_50_10() -> World:
    """20 robots, 50 sheep, 10 obstacles (5 circles, 5 polygons), 3 coverage regions."""
    robots = [{"id": i, "position": p} for i, p in enumerate(_grid_positions(20, 1, 1, 5, 19))]
    sheep = [
        {"id": 100 + i, "kind": "herdable", "position": p}
        for i, p in enumerate(_grid_positions(50, 12, 6, 16, 14))
    ]
    obstacles: list[dict[str, Any]] = []
    for k in range(5):
        obstacles.append({"id": k, "circle": {"center": [7.0, 2.0 + 4.0 * k], "radius": 0.6}})
    for k in range(5):
        x, y = 18.0, 1.5 + 4.0 * k
        obstacles.append(
            {
                "id": 5 + k,
                "polygon": [
                    [x, y],
                    [x + 1.0, y],
                    [x + 1.2, y + 0.8],
                    [x + 0.5, y + 1.4],
                    [x - 0.2, y + 0.8],
                ],
            }
        )
    regions = [
        {"id": 0, "polygon": [[0.5, 0.5], [5.5, 0.5], [5.5, 6.5], [0.5, 6.5]]},
        {"id": 1, "circle": {"center": [3.0, 14.0], "radius": 3.0}},
        {"id": 2, "polygon": [[9, 16], [15, 16], [12, 19.5]]},
    ]
    return world_from_data(
        {
            "arena": {"xmin": 0, "xmax": 20, "ymin": 0, "ymax": 20},
            "robots": robots,
            "objects": sheep,
            "obstacles": obstacles,
            "regions": regions,
        }
    )


def scene_200_500() -> World:
    """200 robots and 500 sheep in a 60 m arena, no obstacles or regions."""
    robots = [{"id": i, "position": p} for i, p in enumerate(_grid_positions(200, 1, 1, 20, 59))]
    sheep = [
        {"id": 1000 + i, "kind": "herdable", "position": p}
        for i, p in enumerate(_grid_positions(500, 30, 15, 50, 45))
    ]
    return world_from_data(
        {
            "arena": {"xmin": 0, "xmax": 60, "ymin": 0, "ymax": 60},
            "robots": robots,
            "objects": sheep,
        }
    )


def commands(n: int, ticks: int, seed: int = 0) -> np.ndarray:
    """(ticks, n, 2) smooth random velocity commands in m/s (a random walk of headings)."""
    rng = np.random.default_rng(seed)
    ang = np.cumsum(rng.normal(0.0, 0.2, (ticks, n)), axis=0) + rng.uniform(0, 2 * np.pi, n)
    speed = 1.2  # above max_speed: the clamp is exercised
    return np.stack((speed * np.cos(ang), speed * np.sin(ang)), axis=-1)


def measure(make: Callable[[], World], seconds: float, window: float = 0.25) -> float:
    """Ticks per second of a fresh simulator of ``make()``.

    Steps for about ``seconds`` of wall time in windows of about ``window`` seconds and returns
    the rate of the fastest window (as ``timeit`` does: the least disturbed by other processes).
    """
    world = make()
    sim = Simulator(world)
    cmds = commands(len(world.robots), 1000)
    start = time.perf_counter()
    for k in range(20):  # warm-up, and a first estimate of the cost of a tick
        sim.step(cmds[k])
    per_tick = (time.perf_counter() - start) / 20
    ticks = max(10, int(window / per_tick))
    best, spent, k = 0.0, 0.0, 20
    while spent < seconds:
        t0 = time.perf_counter()
        for _ in range(ticks):
            sim.step(cmds[k % len(cmds)])
            k += 1
        elapsed = time.perf_counter() - t0
        spent += elapsed
        best = max(best, ticks / elapsed)
    return best


SCENES: dict[str, Callable[[], World]] = {
    "4_robots": scene_4_robots,
    "20_robots_50_herd_10_obstacles": scene_20_50_10,
    "200_robots_500_herd": scene_200_500,
}


def main(argv: list[str] | None = None) -> None:
    """Runs every scene and prints ``scene=<name> ticks_per_s=<number>`` lines."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seconds", type=float, default=2.0, help="wall time per scene (s)")
    parser.add_argument("--scene", choices=sorted(SCENES), help="run only this scene")
    args = parser.parse_args(argv)
    for name, make in SCENES.items():
        if args.scene and name != args.scene:
            continue
        print(f"scene={name} ticks_per_s={measure(make, args.seconds):.0f}")


if __name__ == "__main__":
    main()
