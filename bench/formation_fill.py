"""Tight formations filled through the executive: prints one line per case,
``shape=<ring|block> robots=<n> spacing=<m> method=<method> fill_s=<seconds|jammed> ...``.

Each case is a plan of one Action node run by the whole executive (sandbox included): ``n``
robots on a square grid 1 m apart to the left of an empty formation, a ring (``n`` slots evenly
spaced on a circle, ``spacing`` metres between neighbours, ``lib.goals.circle_formation``) or a
block (a square grid ``spacing`` metres apart, filled row by row). The node's execute unit
computes the goals and their assignment once (kept in ``memory``) and returns one
``lib.commands.go_to_each(ids, points, speed=0.8, ...)`` every step; its finished unit fires when
every robot's ``command_done`` is True, the mission unit when node 1 is a "Success".

Methods: ``capt+together`` assigns with ``lib.alloc.capt`` and sends ``together=True`` (every
robot arrives at the same moment, CAPT-style); ``min_conflict`` (with ``--compare``) is the old
way, ``lib.alloc.min_conflict`` and no ``together``, which jams tight rings; ``capt`` (with
``--capt-alone``) is ``lib.alloc.capt``'s assignment without ``together``, to tell what the
assignment does from what arriving together does.

Fields: ``fill_s`` the simulated second at which node 1 finished, or ``jammed short=<k>`` with
the robots not at their points when ``--max-time`` simulated seconds ran out (or the run stopped
otherwise: then ``stop=<reason>``); ``stuck_reports`` the number of ``stuck`` events in the
session log (0 when the runtime writes none) and ``stuck_robots`` the distinct robots they name;
``wall_s`` the case's wall-clock seconds. The last line gives the total wall time.

Run: ``.venv/bin/python bench/formation_fill.py [--shape ring] [--robots 100] [--spacing 0.7]
[--compare] [--capt-alone] [--max-time 600]``.
"""

from __future__ import annotations

import argparse
import functools
import math
import tempfile
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from lan2cb.bt import tree_from_data
from lan2cb.mission import Mission
from lan2cb.runtime.executive import Executive
from lan2cb.runtime.plan import Plan, Unit
from lan2cb.runtime.session import SessionLog, read_session
from lan2cb.sandbox import Sandbox
from lan2cb.sandbox.limits import RunLimits
from lan2cb.world import World, world_from_data

DT = 0.05
START_SPACING = 1.0
"""Grid spacing of the start positions, metres."""
SPEED = 0.8
"""The go_to_each speed, m/s."""
SHAPES = ("ring", "block")
TEAMS = (100, 300, 500)
SPACINGS = (0.7, 1.0)
CAPT = "capt+together"
MIN_CONFLICT = "min_conflict"
CAPT_ALONE = "capt"

RING_GOALS = """
        goals = lib.goals.circle_formation(CENTRE, RADIUS, len(ids))
"""
BLOCK_GOALS = """
        cols, s = COLS, SPACING
        x0, y0 = CENTRE[0] - RADIUS + s / 2, CENTRE[1] - RADIUS + s / 2
        goals = [(x0 + (k % cols) * s, y0 + (k // cols) * s) for k in range(len(ids))]
"""
_HEAD = """
def execute(state, lib, memory):
    if "ids" not in memory:
        ids = list(state.robot_ids)
        starts = [state.robot(i).position for i in ids]
"""
CAPT_TAIL = """
        plan = lib.alloc.capt(starts, goals, SPEED)
        memory["ids"] = ids
        memory["points"] = [goals[k] for k in plan.goal_index]
    return lib.commands.go_to_each(memory["ids"], memory["points"], speed=SPEED, together=True)
"""
CAPT_ALONE_TAIL = """
        plan = lib.alloc.capt(starts, goals, SPEED)
        memory["ids"] = ids
        memory["points"] = [goals[k] for k in plan.goal_index]
    return lib.commands.go_to_each(memory["ids"], memory["points"], speed=SPEED)
"""
MIN_CONFLICT_TAIL = """
        index = lib.alloc.min_conflict(starts, goals)
        memory["ids"] = ids
        memory["points"] = [goals[k] for k in index]
    return lib.commands.go_to_each(memory["ids"], memory["points"], speed=SPEED)
"""
FINISHED = """
def finished(state, memory):
    return all(state.robot(i).command_done for i in state.robot_ids)
"""
MISSION_FINISHED = """
def mission_finished(state, memory):
    return state.node(1).status == "Success"
"""


@dataclass(frozen=True)
class Case:
    """One formation to fill, by one method."""

    shape: str
    robots: int
    spacing: float
    method: str


@dataclass(frozen=True)
class Formation:
    """Where a case's goals are: ``centre``, ``radius`` (ring radius, or half the block's side),
    ``cols`` (columns of the start grid and of the block), ``side`` (the square arena's side)."""

    centre: tuple[float, float]
    radius: float
    cols: int
    side: float


@dataclass(frozen=True)
class Result:
    """What one run gave: ``fill_s`` (None: not filled), ``short`` (robots not done at the end),
    ``stop`` (the executive's stop reason), stuck reports and robots, ``wall_s``."""

    fill_s: float | None
    short: int
    stop: str
    stuck_reports: int
    stuck_robots: int
    wall_s: float


def formation(shape: str, n: int, spacing: float) -> Formation:
    """The formation of a case, right of a start grid of ``n`` robots (as /tmp/ff/fill.py)."""
    cols = math.ceil(math.sqrt(n))
    radius = n * spacing / (2 * math.pi) if shape == "ring" else cols * spacing / 2
    c = radius + 2.0 + cols * START_SPACING + 4.0
    return Formation(centre=(c, c), radius=radius, cols=cols, side=2.0 * c)


def case_world(n: int, form: Formation) -> World:
    """``n`` robots on a grid ``START_SPACING`` apart, at the left edge, level with the centre."""
    y0 = form.centre[1] - form.cols / 2
    robots = [
        {"id": i, "position": [1.0 + (i % form.cols) * START_SPACING,
                               y0 + (i // form.cols) * START_SPACING]}
        for i in range(n)
    ]  # fmt: skip
    arena = {"xmin": 0, "xmax": form.side, "ymin": 0, "ymax": form.side}
    return world_from_data({"arena": arena, "dt": DT, "robots": robots})


def execute_source(case: Case, form: Formation) -> str:
    """The execute unit of a case: goals and assignment once, then the same go_to_each."""
    goals = RING_GOALS if case.shape == "ring" else BLOCK_GOALS
    tail = {CAPT: CAPT_TAIL, CAPT_ALONE: CAPT_ALONE_TAIL, MIN_CONFLICT: MIN_CONFLICT_TAIL}[
        case.method
    ]
    return (
        (_HEAD + goals.lstrip("\n") + tail.lstrip("\n"))
        .replace("CENTRE", repr(form.centre))
        .replace("RADIUS", repr(form.radius))
        .replace("COLS", repr(form.cols))
        .replace("SPACING", repr(case.spacing))
        .replace("SPEED", repr(SPEED))
    )


def case_plan(world: World, execute: str) -> Plan:
    """One Action node over every robot with ``execute``, the finished and the mission unit."""
    ids = [r.id for r in world.robots]
    tree = {
        "idx": 0, "node_type": "Sequence", "task_name": "mission",
        "children": [{"idx": 1, "node_type": "Action", "task_name": "fill the formation",
                      "action_type": "visit_points", "robot_ids": ids}],
    }  # fmt: skip
    plan = Plan(tree_from_data(tree))
    plan.add(Unit("node1.execute", "execute", execute, 1))
    plan.add(Unit("node1.finished", "finished", FINISHED.lstrip("\n"), 1))
    plan.add(Unit("mission_finished", "mission_finished", MISSION_FINISHED.lstrip("\n")))
    return plan


def stuck_counts(events: Iterable[dict[str, Any]]) -> tuple[int, int]:
    """(``stuck`` events, distinct robot ids they name) of a session log's events."""
    reports = 0
    robots: set[Any] = set()
    for event in events:
        if event.get("event") != "stuck":
            continue
        reports += 1
        for robot in event.get("robots") or ():
            if isinstance(robot, dict) and "id" in robot:
                robots.add(robot["id"])
    return reports, len(robots)


def finish_time(events: Iterable[dict[str, Any]]) -> float | None:
    """The simulated second of node 1's ``finish`` event (None: it never finished)."""
    for event in events:
        if event.get("event") == "finish" and event.get("node") == 1:
            return float(event["t"])
    return None


def run_case(case: Case, max_time: float, folder: Path) -> Result:
    """Run one case through the executive, its session log in ``folder``."""
    form = formation(case.shape, case.robots, case.spacing)
    world = case_world(case.robots, form)
    mission = Mission(id=f"{case.shape}-{case.robots}", description="fill a formation", world=world)
    plan = case_plan(world, execute_source(case, form))
    path = folder / f"{case.shape}-{case.robots}-{case.spacing}-{case.method}.jsonl"
    t0 = time.perf_counter()
    options = RunLimits.for_team(case.robots).sandbox_options()
    with Sandbox(world, **options) as sandbox, SessionLog(path, secrets=[]) as log:
        ex = Executive(mission, plan, log, sandbox=sandbox)
        outcome = ex.run(max_time=max_time)
        done = ex.controller.done_flags(ex.sim.robot_positions)
    wall = time.perf_counter() - t0
    if outcome.faults:
        faults = "; ".join(f.reason for f in sandbox.faults) or outcome.stop_message
        raise SystemExit(f"{case}: {outcome.stop_reason} faults: {faults}")
    events = list(read_session(path))
    reports, robots = stuck_counts(events)
    fill = finish_time(events) if outcome.mission_finished else None
    return Result(fill, done.count(False), outcome.stop_reason, reports, robots, wall)


def line(case: Case, result: Result) -> str:
    """The bench line of one case."""
    if result.fill_s is not None:
        fill = f"{result.fill_s:.1f}"
    else:
        fill = f"jammed short={result.short}"
        if result.stop != "max_time":
            fill += f" stop={result.stop}"
    return (
        f"shape={case.shape} robots={case.robots} spacing={case.spacing:g} method={case.method} "
        f"fill_s={fill} stuck_reports={result.stuck_reports} "
        f"stuck_robots={result.stuck_robots} wall_s={result.wall_s:.1f}"
    )


def cases(shapes: Iterable[str], teams: Iterable[int], spacings: Iterable[float],
          methods: Iterable[str]) -> list[Case]:  # fmt: skip
    """Every case to run, in order: shape, team size, spacing, then method."""
    return [
        Case(shape, n, spacing, method)
        for shape in shapes
        for n in teams
        for spacing in spacings
        for method in methods
    ]


def main(argv: list[str] | None = None) -> None:
    """Runs each case and prints its line, then ``total_wall_s=<seconds>``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shape", choices=SHAPES, action="append", help="shape (repeatable)")
    parser.add_argument("--robots", type=int, action="append", help="team size (repeatable)")
    parser.add_argument("--spacing", type=float, action="append", help="metres (repeatable)")
    parser.add_argument("--max-time", type=float, default=600.0,
                        help="simulated seconds per case (default 600)")  # fmt: skip
    parser.add_argument("--compare", action="store_true", help="also min_conflict, no together")
    parser.add_argument("--capt-alone", action="store_true", help="also capt, no together")
    args = parser.parse_args(argv)
    report: Callable[[str], None] = functools.partial(print, flush=True)
    methods = [CAPT] + [CAPT_ALONE] * args.capt_alone + [MIN_CONFLICT] * args.compare
    todo = cases(args.shape or SHAPES, args.robots or TEAMS, args.spacing or SPACINGS, methods)
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        for case in todo:
            report(line(case, run_case(case, args.max_time, Path(tmp))))
    report(f"cases={len(todo)} total_wall_s={time.perf_counter() - t0:.1f}")


if __name__ == "__main__":
    main()
