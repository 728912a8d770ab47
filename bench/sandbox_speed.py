"""Sandbox overhead per tick: prints ``case=<name> microseconds=<number>`` lines.

Cases:
- ``tick_batch_10_units``: one tick of 10 trivial units (3 action nodes with execute, trigger and
  finished, plus mission_finished) on a 6-robot state, host -> worker -> host, results checked,
  the reply confirmed (one more round trip: about 50 microseconds). Target: < 250 microseconds.
- ``tick_batch_10_units_20_robots``: the same on a 20-robot state (execute units drive more robots).
- ``tick_batch_10_conditions``: 10 trivial condition units (pure sandbox overhead).
- ``tick_follow_path_500_points``: one execute unit that rebuilds the same 500-point
  ``lib.commands.follow_path`` for one robot every tick (the usual way generated code keeps a
  path), through the real Sandbox, plus handing the command to the controller
  (``Controller.set_command``). Target: under 1 ms.
- ``executive_<plan>``: wall time of a whole run of each example plan in ``examples/plans`` (no
  GIF), microseconds.
- ``executive_60s_6_robots``: wall time of a 60 s simulated, 6-robot mission at dt 0.05 (the
  visit/gather/enclose plan with a mission unit that ends at t = 60 s). Target: under 2 s.
- ``in_process_baseline``: the same 10 units compiled from the gated AST and called directly in
  this process on a prebuilt state (no process boundary, no JSON, no checks): the unit code's own
  cost, for comparison.

Each figure is the best of 8 runs (the least disturbed by other processes). Also prints the
hardening report (``hardening ...``) and whether orjson is used.
Run: ``.venv/bin/python bench/sandbox_speed.py``.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path
from typing import Any

from lan2cb.behaviors.controller import Controller
from lan2cb.mission import load_mission
from lan2cb.runtime.plan import Unit, load_plan
from lan2cb.runtime.runfolder import execute, run_plan_folder
from lan2cb.sandbox import Sandbox
from lan2cb.sandbox.allowed import make_builtins
from lan2cb.sandbox.gate import check_unit
from lan2cb.sandbox.library import build_lib, math_namespace
from lan2cb.sandbox.protocol import FAST_JSON
from lan2cb.sandbox.snapshot import Scene, StateView
from lan2cb.world import World, world_from_data

EXECUTE = """
def execute(state, lib, memory):
    goal = (5.0 + 0.1 * {node}, 4.0)
    return {{rid: lib.commands.go_to(goal, speed=0.5) for rid in {robots}}}
"""
TRIGGER = """
def trigger(state, memory):
    return state.time > 1e9
"""
FINISHED = """
def finished(state, memory):
    return state.time > 1e9
"""
MISSION = """
def mission_finished(state, memory):
    return False
"""


def make_world(n_robots: int) -> World:
    return world_from_data(
        {
            "arena": {"xmin": 0, "xmax": 20, "ymin": 0, "ymax": 20},
            "robots": [
                {"id": i, "position": [1.0 + i % 10, 1.0 + i // 10]} for i in range(n_robots)
            ],
            "objects": [{"id": 0, "kind": "herdable", "position": [10, 10]}],
            "regions": [{"id": 0, "name": "pen", "circle": {"center": [15, 15], "radius": 2}}],
        }
    )


def dynamic(world: World, t: float) -> dict[str, Any]:
    return {
        "time": t,
        "robots": [
            {"id": r.id, "position": list(r.position), "velocity": [0.0, 0.0], "heading": 0.0}
            for r in world.robots
        ],
        "objects": [
            {"id": o.id, "position": list(o.position), "velocity": [0.0, 0.0]}
            for o in world.objects
        ],
        "coverage": {0: 0.25},
    }


def units(n_robots: int) -> list[tuple[str, str, str, list[int] | None]]:
    """10 units: 3 nodes x (execute, trigger, finished) + mission_finished."""
    groups = [list(range(n_robots))[i::3] for i in range(3)]
    out: list[tuple[str, str, str, list[int] | None]] = []
    for node, robots in enumerate(groups):
        out.append(
            (f"n{node}.execute", "execute", EXECUTE.format(node=node, robots=robots), robots)
        )
        out.append((f"n{node}.trigger", "trigger", TRIGGER, None))
        out.append((f"n{node}.finished", "finished", FINISHED, None))
    out.append(("mission", "mission_finished", MISSION, None))
    return out


def time_ticks(
    n_robots: int, repeats: int = 4000, conditions_only: bool = False
) -> tuple[float, dict[str, Any]]:
    """Best (least disturbed) mean time of one tick over 8 runs, microseconds."""
    world = make_world(n_robots)
    with Sandbox(world) as sb:
        specs = units(n_robots)
        if conditions_only:
            specs = [(f"c{i}", "trigger", TRIGGER, None) for i in range(10)]
        for uid, kind, src, robots in specs:
            sb.load(uid, kind, src, robot_ids=robots)
        calls = [s[0] for s in specs]
        state = dynamic(world, 1.0)
        for _ in range(200):
            results = sb.tick(state, calls)
        assert all(r.ok for r in results.values()), results
        samples = []
        for _ in range(8):
            start = time.perf_counter()
            for i in range(repeats // 8):
                state["time"] = 1.0 + i * 0.05
                sb.tick(state, calls)
            samples.append((time.perf_counter() - start) / (repeats // 8))
        return min(samples) * 1e6, sb.hardening


FOLLOW_PATH = """
def execute(state, lib, memory):
    c = (10.0, 10.0)
    points = [(c[0] + 4.0 * math.cos(i * 0.0125), c[1] + 4.0 * math.sin(i * 0.0125))
              for i in range(500)]
    return {0: lib.commands.follow_path(points, speed=0.4)}
"""


def time_follow_path(repeats: int = 800) -> float:
    """Best mean time of one tick of a unit returning an unchanged 500-point path, microseconds
    (the sandbox round trip, the host's checks and ``Controller.set_command``)."""
    world = make_world(6)
    ctrl = Controller(world)
    with Sandbox(world) as sb:
        sb.load("path.execute", "execute", FOLLOW_PATH, robot_ids=[0])
        state = dynamic(world, 1.0)
        for _ in range(50):
            result = sb.tick(state, ["path.execute"])["path.execute"]
            assert result.ok, result.describe()
            ctrl.set_command(0, result.value[0])
        assert len(ctrl.command(0).waypoints) == 500  # type: ignore[union-attr]
        samples = []
        for _ in range(8):
            start = time.perf_counter()
            for i in range(repeats // 8):
                state["time"] = 1.0 + i * 0.05
                result = sb.tick(state, ["path.execute"])["path.execute"]
                assert result.ok, result.describe()
                for rid, cmd in result.value.items():
                    ctrl.set_command(rid, cmd)
            samples.append((time.perf_counter() - start) / (repeats // 8))
        return min(samples) * 1e6


def in_process(n_robots: int, repeats: int = 2000) -> float:
    world = make_world(n_robots)
    scene = Scene(world)
    lib, _errors = build_lib()
    fns = []
    for uid, kind, src, _robots in units(n_robots):
        ns: dict[str, Any] = {"__builtins__": make_builtins(), "math": math_namespace()}
        exec(compile(check_unit(src, kind).tree, f"<unit {uid}>", "exec"), ns)
        fns.append((kind, ns[kind], {}))
    data = dynamic(world, 1.0)
    samples = []
    for _ in range(8):
        start = time.perf_counter()
        for _ in range(repeats // 8):
            state = StateView(scene, data)
            for kind, fn, memory in fns:
                fn(state, lib, memory) if kind == "execute" else fn(state, memory)
        samples.append((time.perf_counter() - start) / (repeats // 8))
    return min(samples) * 1e6


EXAMPLES = Path(__file__).resolve().parent.parent / "examples" / "plans"
HOLD_ON = """
def finished(state, memory):
    return False
"""
SIXTY_SECONDS = """
def mission_finished(state, memory):
    return state.time >= 60.0
"""


def executive_runs() -> list[tuple[str, float]]:
    """Wall time of every example plan, and of a 60 s six-robot mission, in microseconds."""
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        for folder in sorted(EXAMPLES.iterdir()):
            outcome, _ = run_plan_folder(folder, Path(tmp) / folder.name, gif=False)
            out.append((f"executive_{folder.name}", outcome.wall_s * 1e6))
        root = EXAMPLES / "visit_gather_enclose"
        plan = load_plan(root / "plan")
        plan.add(Unit("mission_finished", "mission_finished", SIXTY_SECONDS))
        # the enclosure is held until the end instead of finishing the tree
        plan.add(Unit("node4.finished", "finished", HOLD_ON, 4))
        mission = load_mission(root)
        outcome, _ = execute(mission, plan, Path(tmp) / "sixty", gif=False, max_time=61.0)
        assert outcome.sim_time >= 59.9, outcome.stop_reason
        out.append(("executive_60s_6_robots", outcome.wall_s * 1e6))
    return out


def main() -> None:
    us6, hardening = time_ticks(6)
    print(f"case=tick_batch_10_units microseconds={us6:.1f}")
    us20, _ = time_ticks(20)
    print(f"case=tick_batch_10_units_20_robots microseconds={us20:.1f}")
    usc, _ = time_ticks(6, conditions_only=True)
    print(f"case=tick_batch_10_conditions microseconds={usc:.1f}")
    print(f"case=tick_follow_path_500_points microseconds={time_follow_path():.1f}")
    print(f"case=in_process_baseline microseconds={in_process(6):.1f}")
    for name, us in executive_runs():
        print(f"case={name} microseconds={us:.0f}")
    keys = ("seccomp", "landlock", "no_new_privs", "uid")
    print("hardening " + " ".join(f"{k}={hardening.get(k)}" for k in keys) + f" orjson={FAST_JSON}")


if __name__ == "__main__":
    main()
