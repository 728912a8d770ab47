"""Loading large worlds: prints ``case=<name> robots=<n> seconds=<number>`` lines.

Cases, for each team size (``bench/scale.py``'s ring world: robots on a grid 2 m apart in a big
empty arena):

- ``validate``: ``world_from_data`` of the world's data with every check (fields and the whole
  scene: ids, robots in the arena, in obstacles and forbidden regions, overlaps). Target at 10,000
  robots: under 1 s.
- ``validate_cluttered``: the same world with 50 obstacles, 20 forbidden regions and one object per
  ten robots added in the arena's corners (the checks against shapes at work).
- ``load_file``: ``load_world`` of the world saved as YAML (parsing included).
- ``worker_start``: ``Sandbox(world)`` until its worker is ready (process start, imports, the
  static scene, ``lib``, hardening), then closed. Target at 10,000 robots: under 5 s. The line also
  gives the worker's own CPU seconds up to then (the least of the runs) (``worker_cpu_seconds``, from
  ``/proc/<pid>/stat``; -1 where there is none), which other processes barely change.

Each figure is the best of ``--repeats`` runs after one warm-up run (imports, caches).
Run: ``.venv/bin/python bench/world_speed.py [--robots 10000] [--repeats 3]``.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from lan2cb.sandbox import Sandbox
from lan2cb.world import World, load_world, save_world, world_from_data, world_to_data
from scale import ring_world


def cluttered(data: dict[str, Any]) -> dict[str, Any]:
    """``data`` with obstacles, forbidden regions and objects in the arena's corners."""
    side = float(data["arena"]["xmax"])
    n = len(data["robots"])
    out = dict(data)
    out["obstacles"] = [
        {"id": k, "circle": {"center": [20.0 + 15.0 * (k % 10), 20.0 + 15.0 * (k // 10)],
                             "radius": 5.0}}
        for k in range(50)
    ]  # fmt: skip
    out["regions"] = [
        {"id": k, "name": f"no-go {k}", "forbidden": True,
         "polygon": [[x, y], [x + 10.0, y], [x + 10.0, y + 10.0], [x, y + 10.0]]}
        for k in range(20)
        for x, y in [(side - 200.0 + 15.0 * (k % 10), 20.0 + 15.0 * (k // 10))]
    ]  # fmt: skip
    out["objects"] = [
        {"id": k, "kind": "static", "position": [10.0 + 2.0 * (k % 100), side - 10.0 - 2.0 * (k // 100)]}
        for k in range(max(1, n // 10))
    ]  # fmt: skip
    return out


def best_of(repeats: int, fn: Callable[[], Any]) -> tuple[float, list[Any]]:
    """The least wall time of ``repeats`` calls of ``fn`` (after one warm-up call), and their
    results."""
    fn()
    best = float("inf")
    results = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        results.append(fn())
        best = min(best, time.perf_counter() - t0)
    return best, results


def worker_cpu_seconds(pid: int | None) -> float:
    """User plus system CPU seconds of process ``pid`` so far (-1 where /proc has none)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except (OSError, IndexError):
        return -1.0
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def start_worker(world: World) -> float:
    """Start a sandbox on ``world`` and close it; returns the worker's CPU seconds at ready."""
    sandbox = Sandbox(world)
    try:
        return worker_cpu_seconds(sandbox.pid)
    finally:
        sandbox.close()


def run_case(n: int, repeats: int, report: Callable[[str], None]) -> None:
    """Measure one team size; prints its lines."""
    world = ring_world(n)
    data = world_to_data(world)
    seconds, _ = best_of(repeats, lambda: world_from_data(data))
    report(f"case=validate robots={n} seconds={seconds:.3f}")
    messy = cluttered(data)
    seconds, _ = best_of(repeats, lambda: world_from_data(messy))
    report(f"case=validate_cluttered robots={n} seconds={seconds:.3f}")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "world.yaml"
        save_world(world, path)
        seconds, _ = best_of(repeats, lambda: load_world(path))
    report(f"case=load_file robots={n} seconds={seconds:.3f}")
    seconds, cpus = best_of(repeats, lambda: start_worker(world))
    report(f"case=worker_start robots={n} seconds={seconds:.3f} worker_cpu_seconds={min(cpus):.2f}")


def main(argv: list[str] | None = None) -> None:
    """Runs each team size and prints its ``case=... robots=... seconds=...`` lines."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", type=int, action="append", help="team size (repeatable)")
    parser.add_argument("--repeats", type=int, default=3, help="runs per case (best reported)")
    args = parser.parse_args(argv)
    for n in args.robots or (1_000, 3_000, 10_000):
        run_case(n, args.repeats, lambda line: print(line, flush=True))


if __name__ == "__main__":
    main()
