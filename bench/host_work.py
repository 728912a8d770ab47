"""Host work that units cause: long paths changed by a hair every tick, against the same paths
returned unchanged (the honest control run).

Eight nodes of five robots each give every robot a looping ``follow_path`` of ``--points``
points; the *honest* units give it once (robots keep their command), the *nudged* units return it
every tick with one coordinate moved by 1e-9 m, so neither the host's check of the result nor the
controller can reuse last tick's command. The host's checking counts against the
unit's own time budget (``Sandbox`` adds it to the call's CPU time), so nudging units are disabled
once their bank is spent, and the run goes on at the honest pace.

Prints one line per case: ``case=<honest|nudged> points=<n> ticks=<n> ms_per_tick=<x>
disabled=<n>`` (milliseconds of wall time per tick between the run's start and end events), then
``ratio=<nudged / honest> target<=2``.
Run: ``.venv/bin/python bench/host_work.py [--points 500] [--seconds 5]``.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from lan2cb.bt import tree_from_data
from lan2cb.mission import Mission
from lan2cb.runtime.plan import Plan, Unit
from lan2cb.runtime.runfolder import execute
from lan2cb.runtime.session import read_session
from lan2cb.world import world_from_data

NODES, PER_NODE = 8, 5

UNIT = """
def execute(state, lib, memory):
    if {honest} and memory.get("sent"):
        return {{}}  # the robots keep the path they were given
    memory["sent"] = True
    nudge = 1e-9 * state.time
    out = {{}}
    for k, rid in enumerate(state.node({idx}).robot_ids):
        cx, cy = 2.0 + 2.5 * (rid % 8), 2.0 + 2.5 * (rid // 8)
        pts = [(cx - 0.8 + 1.6 * i / {n} + nudge, cy + 0.4 * (i % 2)) for i in range({n})]
        out[rid] = lib.commands.follow_path(pts, loop=True, tolerance=5)
    return out
"""


def world_data() -> dict:
    robots = [{"id": i, "position": [2.0 + 2.5 * (i % 8), 2.0 + 2.5 * (i // 8)]}
              for i in range(NODES * PER_NODE)]  # fmt: skip
    return {"arena": {"xmin": 0, "xmax": 21, "ymin": 0, "ymax": 14}, "robots": robots}


def run(points: int, nudge: bool, seconds: float, out: Path) -> dict:
    world = world_from_data(world_data())
    tree = {"idx": 0, "node_type": "Parallel", "task_name": "paths", "children": [
        {"idx": k + 1, "node_type": "Action", "task_name": f"loop {k}", "action_type": "trace_path",
         "robot_ids": list(range(k * PER_NODE, (k + 1) * PER_NODE)), "points": [[1, 1], [2, 2]]}
        for k in range(NODES)]}  # fmt: skip
    plan = Plan(tree_from_data(tree))
    for k in range(NODES):
        source = UNIT.format(honest=not nudge, idx=k + 1, n=points)
        plan.add(Unit(f"node{k + 1}.execute", "execute", source, k + 1))
    plan.add(Unit("mission_finished", "mission_finished",
                  "def mission_finished(state, memory):\n    return False\n"))  # fmt: skip
    mission = Mission(id="host-work", description="bench", world=world)
    mission.limits.max_time = seconds
    start = time.perf_counter()
    _, record = execute(mission, plan, out, gif=False)
    wall = time.perf_counter() - start
    events = list(read_session(out / "session.jsonl"))
    first = next(e["wall"] for e in events if e["event"] == "run_start")
    last = next(e["wall"] for e in events if e["event"] == "run_end")
    ticks = max(1, record["ticks"])
    return {
        "ticks": ticks,
        "ms_per_tick": 1000 * (last - first) / ticks,
        "wall_s": wall,
        "disabled": record["faults"],
    }


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--points", type=int, default=500)
    parser.add_argument("--seconds", type=float, default=5.0)
    args = parser.parse_args()
    figures = {}
    with tempfile.TemporaryDirectory() as tmp:
        for case in ("honest", "nudged"):
            f = run(args.points, case == "nudged", args.seconds, Path(tmp) / case)
            figures[case] = f
            print(f"case={case} points={args.points} ticks={f['ticks']} "
                  f"ms_per_tick={f['ms_per_tick']:.1f} disabled={f['disabled']}")  # fmt: skip
    ratio = figures["nudged"]["ms_per_tick"] / figures["honest"]["ms_per_tick"]
    print(f"ratio={ratio:.2f} target<=2")


if __name__ == "__main__":
    main()
