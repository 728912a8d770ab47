"""The executive with large teams: prints ``robots=<n> ticks_per_s=<number> realtime_x=<number>``.

Each case is a ring plan through the whole executive (sandbox included): ``n`` robots on a grid
with a 2 m spacing in a big empty arena, one Action node whose execute unit sends every robot to
its slot on a ring around the grid (slots in the order of the robots' angles, so the robots move
outwards without crossing) with one ``lib.commands.go_to_each`` call, a finished unit and a
mission unit that never fire. The run lasts ``--ticks`` ticks at dt 0.05 after a warm-up run of
the same executive; ``realtime_x`` is ``ticks_per_s * dt``. The best of ``--repeats`` runs is
reported (the least disturbed by other processes).

Targets on one core: 1,000 robots >= 5x real time (<= 10 ms per tick), 10,000 robots >= 1x
(<= 50 ms per tick).

``--profile`` also prints one line per case with the mean milliseconds per tick of each stage:
snapshot (``Executive.state``), sandbox (``Sandbox.tick``), controller (commands handed to the
controller and its velocities), shield (``Shield.filter``), sim (``Simulator.step`` without the
trajectory), logging (``SessionLog.write``), trajectory (``Trajectory.append``) and other (the
rest of the tick). ``--per-robot`` makes the execute unit return ``{robot_id: go_to(...)}`` for
comparison, with budgets raised so that its calls are not stopped (beyond about 9,000 robots
that result is larger than a unit may return).

Run: ``.venv/bin/python bench/scale.py [--robots 1000] [--profile]``.
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time
from collections import defaultdict
from collections.abc import Callable
from pathlib import Path
from typing import Any

from lan2cb.bt import tree_from_data
from lan2cb.mission import Mission
from lan2cb.runtime.executive import Executive
from lan2cb.runtime.plan import Plan, Unit
from lan2cb.runtime.session import SessionLog
from lan2cb.sandbox import Sandbox
from lan2cb.sandbox.limits import RunLimits
from lan2cb.world import World, world_from_data

SPACING = 2.0
"""Grid spacing of the start positions, metres."""
SLOT = 1.5
"""Distance between neighbouring ring slots, metres."""
DT = 0.05

_SLOTS = """
def execute(state, lib, memory):
    if "ids" not in memory:
        c = (memory_cx, memory_cy)
        order = sorted(state.robots, key=lambda r: math.atan2(r.position[1] - c[1], r.position[0] - c[0]))
        step = 2 * math.pi / len(order)
        memory["ids"] = [r.id for r in order]
        memory["points"] = [(c[0] + RADIUS * math.cos(-math.pi + (k + 0.5) * step),
                             c[1] + RADIUS * math.sin(-math.pi + (k + 0.5) * step))
                            for k in range(len(order))]
"""
"""The ring slots, once: robots sorted by angle round the centre, one evenly spaced slot each."""

EXECUTE_EACH = (
    _SLOTS
    + """    return lib.commands.go_to_each(memory["ids"], memory["points"], speed=0.8)
"""
)

EXECUTE_PER_ROBOT = (
    _SLOTS
    + """    go_to = lib.commands.go_to
    return {rid: go_to(p, speed=0.8) for rid, p in zip(memory["ids"], memory["points"])}
"""
)

NEVER = "def finished(state, memory):\n    return False\n"
NEVER_MISSION = "def mission_finished(state, memory):\n    return False\n"


def ring_radius(n: int) -> float:
    """The ring's radius: outside the grid, with slots ``SLOT`` apart."""
    cols = math.ceil(math.sqrt(n))
    half_diagonal = (cols - 1) * SPACING / math.sqrt(2.0)
    return max(half_diagonal + 4.0, n * SLOT / (2.0 * math.pi))


def ring_world(n: int) -> World:
    """``n`` robots on a square grid ``SPACING`` apart, centred in an arena around the ring."""
    cols = math.ceil(math.sqrt(n))
    side = 2.0 * (ring_radius(n) + 5.0)
    x0 = side / 2.0 - (cols - 1) * SPACING / 2.0
    robots = [
        {"id": i, "position": [x0 + (i % cols) * SPACING, x0 + (i // cols) * SPACING]}
        for i in range(n)
    ]
    return world_from_data(
        {"arena": {"xmin": 0, "xmax": side, "ymin": 0, "ymax": side}, "dt": DT, "robots": robots}
    )


def ring_plan(world: World, per_robot: bool = False) -> Plan:
    """One action driving every robot to its ring slot, with never-firing conditions."""
    ids = [r.id for r in world.robots]
    tree = {
        "idx": 0, "node_type": "Sequence", "task_name": "mission",
        "children": [{"idx": 1, "node_type": "Action", "task_name": "form a ring",
                      "action_type": "visit_points", "robot_ids": ids}],
    }  # fmt: skip
    centre = world.arena.xmax / 2.0
    source = (
        (EXECUTE_PER_ROBOT if per_robot else EXECUTE_EACH)
        .replace("memory_cx, memory_cy", f"{centre!r}, {centre!r}")
        .replace("RADIUS", repr(ring_radius(len(ids))))
    )
    plan = Plan(tree_from_data(tree))
    plan.add(Unit("node1.execute", "execute", source, 1))
    plan.add(Unit("node1.finished", "finished", NEVER, 1))
    plan.add(Unit("mission_finished", "mission_finished", NEVER_MISSION))
    return plan


class Stages:
    """Wall time per stage, by wrapping the executive's parts (``--profile``)."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = defaultdict(float)
        self.active: str | None = None

    def wrap(self, obj: Any, name: str, stage: str) -> None:
        fn = getattr(obj, name)
        seconds = self.seconds
        clock = time.perf_counter

        def timed(*args: Any, **kwargs: Any) -> Any:
            if self.active is not None:  # nested (the trajectory inside the sim): outer pays
                return fn(*args, **kwargs)
            self.active = stage
            t0 = clock()
            try:
                return fn(*args, **kwargs)
            finally:
                seconds[stage] += clock() - t0
                self.active = None

        setattr(obj, name, timed)

    def wrap_inner(self, obj: Any, name: str, stage: str, outer: str) -> None:
        """Time ``obj.name`` as ``stage``, subtracted from the enclosing ``outer`` stage."""
        fn = getattr(obj, name)
        seconds = self.seconds
        clock = time.perf_counter

        def timed(*args: Any, **kwargs: Any) -> Any:
            t0 = clock()
            try:
                return fn(*args, **kwargs)
            finally:
                dt = clock() - t0
                seconds[stage] += dt
                if self.active == outer:
                    seconds[outer] -= dt

        setattr(obj, name, timed)


def build(n: int, log: SessionLog, per_robot: bool) -> Executive:
    world = ring_world(n)
    mission = Mission(id=f"ring-{n}", description="form a ring", world=world)
    if per_robot:  # thousands of command objects per call take more than the default budgets
        sandbox = Sandbox(world, call_budget_s=2.0, tick_budget_s=4.0, tick_deadline_s=10.0)
    else:  # the budget of one call in real runs (the first call computes 10,000 ring slots)
        sandbox = Sandbox(world, **RunLimits.for_team(len(world.robots)).sandbox_options())
    return Executive(mission, ring_plan(world, per_robot), log, sandbox=sandbox)


def instrument(ex: Executive) -> Stages:
    stages = Stages()
    stages.wrap(ex, "state", "snapshot")
    stages.wrap(ex.sandbox, "tick", "sandbox")
    for name in ("set_command", "set_team", "velocities"):
        if hasattr(ex.controller, name):
            stages.wrap(ex.controller, name, "controller")
    stages.wrap(ex.actuator.shield, "filter", "shield")
    stages.wrap(ex.sim, "step", "sim")
    stages.wrap_inner(ex.sim.trajectory, "append", "trajectory", "sim")
    stages.wrap(ex.log, "write", "logging")
    return stages


def run_case(n: int, ticks: int, repeats: int, profile: bool, per_robot: bool,
             report: Callable[[str], None]) -> None:  # fmt: skip
    """Measure one team size; prints its bench line (and its profile line)."""
    best = math.inf
    best_stages: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(repeats + 1):  # the first run warms up (imports, caches)
            with SessionLog(Path(tmp) / f"session{k}.jsonl", secrets=[]) as log:
                ex = build(n, log, per_robot)
                stages = instrument(ex) if profile else None
                marks: list[float] = []

                def mark(
                    _t: float, marks: list[float] = marks, stages: Stages | None = stages
                ) -> None:
                    marks.append(time.perf_counter())
                    if len(marks) == 1 and stages is not None:
                        stages.seconds.clear()  # the first tick deploys the units

                ex.on_tick = mark
                outcome = ex.run(max_time=(ticks + 1) * DT)
                ex.sandbox.close()  # a sandbox given to the executive stays open
                wall = marks[-1] - marks[0]  # ticks 2 .. ticks + 1: steady state
            if outcome.faults or outcome.ticks != ticks + 1:
                faults = "; ".join(f.reason for f in ex.sandbox.faults)
                raise SystemExit(f"robots={n}: {outcome.stop_reason} faults: {faults}")
            if k and wall < best:
                best = wall
                best_stages = dict(stages.seconds) if stages else {}
    ticks_per_s = ticks / best
    report(f"robots={n} ticks_per_s={ticks_per_s:.1f} realtime_x={ticks_per_s * DT:.2f}")
    if profile:
        order = ("snapshot", "sandbox", "controller", "shield", "sim", "logging", "trajectory")
        per_tick = {s: best_stages.get(s, 0.0) * 1e3 / ticks for s in order}
        other = best * 1e3 / ticks - sum(per_tick.values())
        fields = " ".join(f"{s}_ms={v:.2f}" for s, v in per_tick.items())
        report(f"profile robots={n} tick_ms={best * 1e3 / ticks:.2f} {fields} other_ms={other:.2f}")


def main(argv: list[str] | None = None) -> None:
    """Runs each team size and prints ``robots=<n> ticks_per_s=<number> realtime_x=<number>``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", type=int, action="append", help="team size (repeatable)")
    parser.add_argument("--ticks", type=int, default=100, help="ticks per run (default 100)")
    parser.add_argument("--repeats", type=int, default=3, help="runs per case (best reported)")
    parser.add_argument("--profile", action="store_true", help="per-stage times per tick")
    parser.add_argument("--per-robot", action="store_true", help="{robot_id: go_to} results")
    args = parser.parse_args(argv)
    for n in args.robots or (100, 1_000, 10_000):
        run_case(n, args.ticks, args.repeats, args.profile, args.per_robot,
                 lambda line: print(line, flush=True))  # fmt: skip


if __name__ == "__main__":
    main()
