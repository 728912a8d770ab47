"""Arriving together (``lib.commands.go_to_each(..., together=True)``, :mod:`lan2cb.behaviors.together`):
the flag's check and its way through the sandbox and the executive, the controller's synchronised
straight lines (one arrival moment, remaining distances in a constant ratio, a robot leaving the
team, the command re-sent every step, robots already at their points), and a tight ring that
``lib.alloc.capt`` + together fills where ``min_conflict`` without it jams."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from lan2cb.behaviors import alloc
from lan2cb.behaviors.commands import GoToEach, go_to, go_to_each
from lan2cb.behaviors.controller import Controller
from lan2cb.behaviors.shield import Shield
from lan2cb.bt import tree_from_data
from lan2cb.mission import Mission
from lan2cb.runtime.executive import Executive
from lan2cb.runtime.plan import Plan, Unit
from lan2cb.runtime.session import SessionLog
from lan2cb.sandbox.results import check_commands
from lan2cb.sim import Simulator
from lan2cb.world import World, world_from_data

Points = list[tuple[float, float]]
DT = 0.05
DISTANCES = (1.0, 3.0, 6.0)
"""How far each robot of the small team drives (+x), metres: lanes 3 m apart never meet."""
ARRIVED = 0.01
"""A robot this close to its point has arrived, metres. (``command_done`` comes with the
command's tolerance, 0.05 m: in step, the 1 m robot is within it about 7 steps before the 6 m
one, which is still 0.3 m away; they reach their points together.)"""


def lane_world(n: int = len(DISTANCES)) -> World:
    """``n`` holonomic robots at x = 2, lanes 3 m apart (ids 10, 11, ...)."""
    robots = [{"id": 10 + i, "position": [2.0, 2.0 + 3.0 * i]} for i in range(n)]
    arena = {"xmin": 0, "xmax": 12, "ymin": 0, "ymax": 3.0 * n + 1}
    return world_from_data({"arena": arena, "dt": DT, "robots": robots})


def lane_goals(world: World) -> Points:
    return [
        (r.position[0] + d, r.position[1]) for r, d in zip(world.robots, DISTANCES, strict=True)
    ]


class Loop:
    """Controller, shield and simulator stepped as the runtime's actuator does."""

    def __init__(self, world: World) -> None:
        self.world = world
        self.sim = Simulator(world, record=False, coverage=False)
        self.ctrl = Controller(world)
        self.shield = Shield(world)
        self.previous = np.zeros((len(world.robots), 2))

    def step(self) -> np.ndarray:
        """One step; returns the velocities sent."""
        pos = self.sim.robot_positions
        desired = self.ctrl.velocities(pos, self.sim.robot_headings)
        v = self.shield.filter(pos, desired, self.previous).velocities
        self.previous = v
        self.sim.step(v)
        return v

    def done(self) -> list[bool]:
        return self.ctrl.done_flags(self.sim.robot_positions)

    def arrivals(self, goals: Points, limit_s: float = 30.0) -> list[int]:
        """The step at which each robot first comes within ``ARRIVED`` of its goal (world order)."""
        first = [-1] * len(self.world.robots)
        for k in range(round(limit_s / DT)):
            for i, d in enumerate(distances(self, goals)):
                if d <= ARRIVED and first[i] < 0:
                    first[i] = k
            if min(first) >= 0:
                return first
            self.step()
        raise AssertionError(f"not every robot arrived in {limit_s} s: {first}")


def distances(loop: Loop, goals: Points) -> np.ndarray:
    return np.hypot(*(np.asarray(goals) - loop.sim.robot_positions).T)


# -- the command -----------------------------------------------------------------------------


def test_together_is_checked_crosses_the_wire_and_reaches_the_controller() -> None:
    for bad in ("yes", 1, None, 1.0):
        with pytest.raises(ValueError, match=r"go_to_each: together must be True or False"):
            go_to_each([0, 1], [(1.0, 1.0), (2.0, 2.0)], together=bad)  # type: ignore[arg-type]
    command = go_to_each([10, 11, 12], lane_goals(lane_world()), speed=0.8, together=True)
    assert command.together and not go_to_each([0], [(1.0, 1.0)]).together
    wire = command.model_dump_json()
    (parsed,) = check_commands([["*", wire]], frozenset({10, 11, 12})).teams
    assert isinstance(parsed, GoToEach) and parsed.together
    # the parsed command drives the team in step: speeds in proportion to the distances
    ctrl = Controller(lane_world())
    ctrl.set_team(parsed)
    speed = np.hypot(*ctrl.velocities(np.array([r.position for r in lane_world().robots])).T)
    assert speed[2] > 0 and np.allclose(speed / speed[2], np.array(DISTANCES) / DISTANCES[2])


EXECUTE = """
def execute(state, lib, memory):
    ids = list(state.robot_ids)
    goals = [(state.robot(i).start[0] + d, state.robot(i).start[1]) for i, d in zip(ids, DISTANCES)]
    return lib.commands.go_to_each(ids, goals, speed=0.8, together=True)
"""
FINISHED = """
def finished(state, memory):
    return all(state.robot(i).command_done for i in state.robot_ids)
"""
MISSION = """
def mission_finished(state, memory):
    return state.node(1).status == "Success"
"""


def test_a_together_command_from_a_unit_runs_through_the_executive(tmp_path: Path) -> None:
    world = lane_world()
    ids = [r.id for r in world.robots]
    tree = {"idx": 0, "node_type": "Sequence", "task_name": "mission",
            "children": [{"idx": 1, "node_type": "Action", "task_name": "line up",
                          "action_type": "visit_points", "robot_ids": ids}]}  # fmt: skip
    plan = Plan(tree_from_data(tree))
    plan.add(Unit("node1.execute", "execute", EXECUTE.replace("DISTANCES", repr(DISTANCES)), 1))
    plan.add(Unit("node1.finished", "finished", FINISHED, 1))
    plan.add(Unit("mission_finished", "mission_finished", MISSION))
    mission = Mission(id="together", description="line up together", world=world)
    goals = np.array(lane_goals(world))
    arrived: dict[int, float] = {}
    with SessionLog(tmp_path / "session.jsonl", secrets=[]) as log:
        ex = Executive(mission, plan, log)

        def watch(t: float) -> None:
            d = np.hypot(*(goals - ex.sim.robot_positions).T)
            for rid, di in zip(ids, d, strict=True):
                if di <= 0.05:  # the command's tolerance: what command_done and the node see
                    arrived.setdefault(rid, t)

        ex.on_tick = watch
        outcome = ex.run(max_time=30.0)
    assert outcome.mission_finished and outcome.faults == 0, outcome.stop_message
    assert sorted(arrived) == ids, arrived
    # 6 m at 0.8 m/s: about 8 s for all; the 1 m robot is not there 6 s early (within the
    # tolerance it is a few steps early: see ARRIVED)
    assert max(arrived.values()) - min(arrived.values()) < 0.5, arrived
    assert min(arrived.values()) > 6.0, arrived


# -- the controller --------------------------------------------------------------------------


def test_robots_of_a_together_command_arrive_at_the_same_step() -> None:
    world = lane_world()
    ids = [r.id for r in world.robots]
    steps: dict[bool, list[int]] = {}
    for together in (False, True):
        loop = Loop(world)
        loop.ctrl.set_team(go_to_each(ids, lane_goals(world), speed=0.8, together=together))
        steps[together] = loop.arrivals(lane_goals(world))
    assert max(steps[True]) - min(steps[True]) <= 2, steps
    # alone, the 1 m robot is there some 6 s before the 6 m one; together nobody is late
    assert steps[False][2] - steps[False][0] > round(5.0 / DT), steps
    assert max(steps[True]) <= steps[False][2] + 2, steps


def test_remaining_distances_keep_their_ratio_on_the_way() -> None:
    world = lane_world()
    ids = [r.id for r in world.robots]
    goals = lane_goals(world)
    loop = Loop(world)
    loop.ctrl.set_team(go_to_each(ids, goals, speed=0.8, together=True))
    start = distances(loop, goals)
    fractions = []
    while not all(loop.done()):
        loop.step()
        d = distances(loop, goals)
        if d.max() > 0.1:  # on the way (the last steps divide small numbers)
            fractions.append(d / start)
    assert len(fractions) > round(5.0 / DT)
    spread = np.ptp(np.array(fractions), axis=1)  # per step: the fraction left, robot by robot
    assert spread.max() < 0.02, spread.max()


def test_a_robot_given_its_own_go_to_leaves_the_team() -> None:
    world = lane_world()
    ids = [r.id for r in world.robots]
    goals = lane_goals(world)
    loop = Loop(world)
    loop.ctrl.set_team(go_to_each(ids, goals, speed=0.8, together=True))
    for _ in range(round(2.0 / DT)):
        v = loop.step()
    speed = np.hypot(*v.T)
    assert speed[0] < 0.25 < 0.7 < speed[2], speed  # the 1 m robot goes slowly to wait
    loop.ctrl.set_command(ids[0], go_to(goals[0], speed=0.8))  # the same point, on its own
    for _ in range(round(0.5 / DT)):
        v = loop.step()
    speed = np.hypot(*v.T)
    assert speed[0] > 0.7, speed  # no longer slowed
    assert speed[2] > 0.7, speed  # and the others keep their pace
    assert loop.arrivals(goals, limit_s=10.0)[0] < round(1.5 / DT)


def test_the_same_together_command_every_step_keeps_progress() -> None:
    world = lane_world()
    ids = [r.id for r in world.robots]
    goals = lane_goals(world)
    once, every = Loop(world), Loop(world)
    once.ctrl.set_team(go_to_each(ids, goals, speed=0.8, together=True))
    first = [-1] * len(ids)
    for k in range(round(15.0 / DT)):
        once.step()
        every.ctrl.set_team(go_to_each(ids, goals, speed=0.8, together=True))  # equal, not same
        every.step()
        assert np.array_equal(once.sim.robot_positions, every.sim.robot_positions), k
        for i, d in enumerate(distances(every, goals)):
            if d <= ARRIVED and first[i] < 0:
                first[i] = k
    assert min(first) >= 0 and max(first) - min(first) <= 2, first
    assert all(every.ctrl.reached(rid) for rid in ids)  # re-sent after arrival: still reached
    assert all(every.done())


def test_a_together_command_at_its_points_gives_zero_velocities() -> None:
    world = lane_world()
    ids = [r.id for r in world.robots]
    here = [tuple(r.position) for r in world.robots]
    ctrl = Controller(world)
    pos = np.array(here, dtype=float)
    ctrl.set_team(go_to_each(ids, here, speed=0.8, together=True))
    v = ctrl.velocities(pos)
    assert np.isfinite(v).all() and not v.any()
    assert ctrl.done_flags(pos) == [True] * len(ids)
    # one robot at its point, the others not: no NaN, the others move in proportion
    goals = [here[0], *lane_goals(world)[1:]]
    ctrl.set_team(go_to_each(ids, goals, speed=0.8, together=True))
    v = ctrl.velocities(pos)
    speed = np.hypot(*v.T)
    assert np.isfinite(v).all() and speed[0] == 0.0
    assert speed[1] / speed[2] == pytest.approx(DISTANCES[1] / DISTANCES[2])


# -- a tight ring ----------------------------------------------------------------------------

RING_N = 36
RING_SPACING = 0.6


def ring_case(n: int, spacing: float) -> tuple[World, Points, Points]:
    """A start grid 1 m apart left of an empty ring of ``n`` slots ``spacing`` apart: (world,
    starts, slots) as ``bench/formation_fill.py`` builds them."""
    cols = math.ceil(math.sqrt(n))
    radius = n * spacing / (2 * math.pi)
    c = radius + 2.0 + cols + 4.0
    starts = [(1.0 + (i % cols), c - cols / 2 + (i // cols)) for i in range(n)]
    slots = [(c + radius * math.cos(2 * math.pi * k / n), c + radius * math.sin(2 * math.pi * k / n))
             for k in range(n)]  # fmt: skip
    world = world_from_data({
        "arena": {"xmin": 0, "xmax": 2 * c, "ymin": 0, "ymax": 2 * c}, "dt": DT,
        "robots": [{"id": i, "position": list(p)} for i, p in enumerate(starts)],
    })  # fmt: skip
    return world, starts, slots


def fill(world: World, points: Points, together: bool, limit_s: float) -> list[float]:
    """Each robot's first simulated second with its command done (NaN: not by ``limit_s``), the
    run stopping once all are done."""
    loop = Loop(world)
    ids = [r.id for r in world.robots]
    loop.ctrl.set_team(go_to_each(ids, points, speed=0.8, together=together))
    first = np.full(len(ids), np.nan)
    for k in range(round(limit_s / DT) + 1):
        done = np.array(loop.done())
        first[done & np.isnan(first)] = k * DT
        if done.all():
            break
        loop.step()
    return first.tolist()


def test_a_tight_ring_fills_with_capt_and_together_where_min_conflict_jams() -> None:
    """Here ``capt``'s assignment alone fills the ring too (its robots bound for the far side
    start ahead); ``together`` makes them all arrive at one moment instead of over ~7 s."""
    world, starts, slots = ring_case(RING_N, RING_SPACING)
    plan = alloc.capt(starts, slots, 0.8)
    capt_points = [slots[k] for k in plan.goal_index]
    arrived = fill(world, capt_points, together=True, limit_s=1.5 * plan.arrival_time + 5.0)
    assert not np.isnan(arrived).any(), arrived  # filled
    assert max(arrived) - min(arrived) < 1.0, arrived  # together: within the tolerance's steps
    assert min(arrived) > 0.9 * plan.arrival_time, (min(arrived), plan.arrival_time)
    old = [slots[k] for k in alloc.min_conflict(starts, slots)]
    short = np.isnan(fill(world, old, together=False, limit_s=60.0)).sum()
    assert short > 0  # min_conflict without together: still jammed at 60 s (2 robots short)
