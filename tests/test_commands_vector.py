"""Team commands (``lib.commands.go_to_each``, ``hold_each``): the wire form, the host's checks, the
controller's array path and whole executive runs with them (issue 13: large teams)."""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from lan2cb.behaviors.commands import GoToEach, HoldEach, go_to, go_to_each, hold, hold_each
from lan2cb.behaviors.controller import Controller
from lan2cb.bt import tree_from_data
from lan2cb.mission import Mission
from lan2cb.runtime.executive import Executive
from lan2cb.runtime.plan import Plan, Unit
from lan2cb.runtime.session import SessionLog
from lan2cb.runtime.snapshot import dynamic_state, expand_state
from lan2cb.sandbox import Sandbox
from lan2cb.sandbox.results import ResultError, check_commands
from lan2cb.sandbox.snapshot import Scene, StateView
from lan2cb.sim import Simulator
from lan2cb.world import World, world_from_data

N = 8
CENTRE = (10.0, 10.0)
RADIUS = 4.0


def team_world(n: int = N) -> World:
    """``n`` robots on a small circle in a 20 m arena, ids in the order of the ring's slots."""
    robots = [{"id": 10 + i, "position": [CENTRE[0] + 1.5 * math.cos(2 * math.pi * i / n),
                                          CENTRE[1] + 1.5 * math.sin(2 * math.pi * i / n)]}
              for i in range(n)]  # fmt: skip
    return world_from_data({"arena": {"xmin": 0, "xmax": 20, "ymin": 0, "ymax": 20},
                            "robots": robots})  # fmt: skip


def slots(n: int = N) -> list[tuple[float, float]]:
    return [(CENTRE[0] + RADIUS * math.cos(2 * math.pi * k / n),
             CENTRE[1] + RADIUS * math.sin(2 * math.pi * k / n)) for k in range(n)]  # fmt: skip


RING = f"""
def execute(state, lib, memory):
    ids = [r.id for r in state.robots]
    c = {CENTRE!r}
    ring = [(c[0] + {RADIUS!r} * math.cos(2 * math.pi * k / len(ids)),
             c[1] + {RADIUS!r} * math.sin(2 * math.pi * k / len(ids))) for k in range(len(ids))]
    return lib.commands.go_to_each(ids, ring, speed=0.8)
"""


def unit(body: str) -> str:
    return f"def execute(state, lib, memory):\n    return {body}\n"


@pytest.fixture(scope="module")
def world() -> World:
    return team_world()


@pytest.fixture(scope="module")
def sb(world: World) -> Iterator[Sandbox]:
    with Sandbox(world, call_budget_s=0.2, tick_deadline_s=1.0) as box:
        yield box


def state_of(world: World, compact: bool = True) -> dict[str, Any]:
    return dynamic_state(Simulator(world, record=False), compact=compact)


def test_go_to_each_crosses_the_sandbox_as_flat_arrays(sb: Sandbox, world: World) -> None:
    sb.load("ring.execute", "execute", RING, [r.id for r in world.robots])
    value = sb.tick(state_of(world), ["ring.execute"])["ring.execute"].value
    assert dict(value) == {} and len(value.teams) == 1
    team = value.teams[0]
    assert isinstance(team, GoToEach)
    assert team.ids == tuple(10 + i for i in range(N)) and team.speed == 0.8
    assert team.coordinates == tuple(c for p in slots() for c in p)
    # the same text again: the same validated object, not parsed again
    again = sb.tick(state_of(world), ["ring.execute"])["ring.execute"].value
    assert again.teams[0] is team
    # the per-robot form of the state gives the same result
    full = sb.tick(state_of(world, compact=False), ["ring.execute"])["ring.execute"].value
    assert full.teams[0] is team


def test_team_commands_mix_with_per_robot_commands_in_a_list(sb: Sandbox) -> None:
    body = "[lib.commands.go_to_each([10, 11], [(1.0, 2.0), (3.0, 4.0)]), {12: lib.commands.hold()}, lib.commands.hold_each([13, 14])]"
    sb.load("mix.execute", "execute", unit(body), [10, 11, 12, 13, 14])
    result = sb.tick(state_of(team_world()), ["mix.execute"])["mix.execute"]
    assert result.ok, result.describe()
    assert dict(result.value) == {12: hold()}
    first, second = result.value.teams
    assert first == go_to_each([10, 11], [(1.0, 2.0), (3.0, 4.0)])
    assert isinstance(second, HoldEach) and second.ids == (13, 14)


@pytest.mark.parametrize(
    ("body", "message"),
    [
        ("lib.commands.go_to_each([10, 99], [(1.0, 1.0), (2.0, 2.0)])",
         "robot 99 is not one of this action's robots [10, 11]"),
        ("lib.commands.go_to_each([10, 12], [(1.0, 1.0), (2.0, 2.0)])",
         "robot 12 is not one of this action's robots [10, 11]"),
        ("lib.commands.go_to_each([10, 11], [(1.0, 1.0)])",
         "go_to_each: 2 ids but 1 points (one point per robot)"),
        ("lib.commands.go_to_each([10, 11], [(1.0, 1.0), (float('nan'), 2.0)])",
         "go_to_each: point 1 (robot 11) is not finite: (nan, 2.0)"),
        ("lib.commands.go_to_each([10, 10], [(1.0, 1.0), (2.0, 2.0)])",
         "go_to_each: robot 10 appears twice in ids"),
        ("lib.commands.go_to_each([10, 11], [(1.0, 1.0), (2.0, 2.0)], speed=-1)",
         "go_to_each: speed must be a positive number, got -1"),
        ("[lib.commands.go_to_each([10], [(1.0, 1.0)]), {10: lib.commands.hold()}]",
         "robot 10 got two commands"),
        ("[lib.commands.hold_each([10, 11]), lib.commands.hold_each([11])]",
         "robot 11 got two commands"),
        ("{10: lib.commands.hold_each([10])}", "is a team command (hold_each)"),
        ("[lib.commands.hold()]", "execute must return a dict {robot_id: command}, a team command"),
    ],
    ids=["unknown_id", "foreign_id", "lengths", "nan", "twice", "speed", "team_and_single",
         "two_teams", "team_as_one_robots", "list_of_commands"],
)  # fmt: skip
def test_bad_team_commands_are_one_line_unit_faults(sb: Sandbox, body: str, message: str) -> None:
    uid = f"bad.{abs(hash(body))}"
    sb.load(uid, "execute", unit(body), [10, 11])
    result = sb.tick(state_of(team_world()), [uid])[uid]
    assert result.status == "error", body
    assert message in result.message, result.message
    assert "\n" not in result.message
    assert sb.is_disabled(uid) and sb.faults[-1].unit_id == uid


def test_the_host_checks_team_commands_itself() -> None:
    allowed = frozenset({0, 1})
    good = go_to_each([0, 1], [(1.0, 1.0), (2.0, 2.0)]).model_dump_json()
    assert check_commands([["*", good]], allowed).teams[0].ids == (0, 1)
    bad = [
        ('{"type":"go_to_each","ids":[0,1],"coordinates":[1.0,2.0,3.0]}', "need 4 coordinates"),
        ('{"type":"go_to_each","ids":[0,true],"coordinates":[1,2,3,4]}', "not valid"),
        ('{"type":"go_to_each","ids":[0,1],"coordinates":[1,2,null,4]}', "not valid"),
        ('{"type":"go_to_each","ids":[0,1],"coordinates":[1,2,3,4],"tolerance":9}', "tolerance"),
        ('{"type":"go_to","x":1,"y":2}', "must come from lib.commands"),
        ('{"type":"hold_each","ids":[0,0]}', "robot 0 got two commands"),
        ('{"type":"hold_each","ids":[0,1,2]}', "names 3 robots"),
    ]
    for text, message in bad:
        with pytest.raises(ResultError, match=message):
            check_commands([["*", text]], allowed)
    many = frozenset(range(1000))
    with pytest.raises(ResultError, match=r"robots \[0-999\]$"):
        check_commands([["*", '{"type":"hold_each","ids":[5000]}']], many)


def test_the_array_path_gives_the_velocities_of_per_robot_go_to(world: World) -> None:
    team, single = Controller(world), Controller(world)
    ids = [r.id for r in world.robots]
    rng = np.random.default_rng(5)
    goals = [tuple(p) for p in rng.uniform(1, 19, (N, 2)).tolist()]
    pos = np.array([r.position for r in world.robots], dtype=float)
    for step in range(400):
        team.set_team(go_to_each(ids, goals, speed=0.7, tolerance=0.1))
        for rid, goal in zip(ids, goals, strict=True):
            single.set_command(rid, go_to(goal, speed=0.7, tolerance=0.1))
        v = team.velocities(pos)
        assert np.array_equal(v, single.velocities(pos)), step  # bit for bit
        assert team.done_flags(pos) == single.done_flags(pos)
        pos = pos + v * world.dt
    assert all(team.reached(rid) for rid in ids)
    assert team.command(ids[0]) == single.command(ids[0])
    # an equal go-to (from either form) keeps the progress; hold_each stops
    single.set_team(go_to_each(ids, goals, speed=0.7, tolerance=0.1))
    assert all(single.reached(rid) for rid in ids)
    team.set_team(hold_each(ids[:3]))
    assert not team.velocities(pos)[:3].any() and team.done_flags(pos)[:3] == [True] * 3
    with pytest.raises(KeyError, match="no robot with id 5"):
        team.set_team(hold_each([5]))


def test_compact_and_per_robot_states_show_the_same_views(world: World) -> None:
    sim = Simulator(world, record=False)
    sim.step(np.full((N, 2), 0.3))
    ctrl = Controller(world)
    ctrl.set_command(11, hold())
    ctrl.set_command(12, go_to((1.0, 1.0)))
    compact = dynamic_state(sim, ctrl, [], compact=True)
    full = dynamic_state(sim, ctrl, [])
    assert expand_state(compact) == full
    scene = Scene(world)
    a, b = StateView(scene, compact), StateView(scene, full)
    assert a.robot(12) == b.robot(12) and a.robot_ids == b.robot_ids
    assert a.robots == b.robots and a.objects == b.objects
    assert StateView(scene, compact).robot(12) == a.robots[2]
    with pytest.raises(KeyError, match="no robot with id 3"):
        a.robot(3)


NEVER = "def finished(state, memory):\n    return False\n"
AT = "def mission_finished(state, memory):\n    return state.time >= {t}\n"


def ring_run(folder: Path, t_end: float = 12.0) -> Executive:
    world = team_world()
    tree = {"idx": 0, "node_type": "Sequence", "task_name": "mission",
            "children": [{"idx": 1, "node_type": "Action", "task_name": "ring",
                          "action_type": "visit_points", "robot_ids": [r.id for r in world.robots]}]}  # fmt: skip
    plan = Plan(tree_from_data(tree))
    plan.add(Unit("node1.execute", "execute", RING, 1))
    plan.add(Unit("node1.finished", "finished", NEVER, 1))
    plan.add(Unit("mission_finished", "mission_finished", AT.format(t=t_end)))
    mission = Mission(id="ring", description="form a ring", world=world)
    with SessionLog(folder / "session.jsonl", secrets=[]) as log:
        ex = Executive(mission, plan, log)
        outcome = ex.run(max_time=t_end + 1.0)
    assert outcome.mission_finished and outcome.faults == 0, outcome.stop_message
    return ex


def test_an_executive_run_with_go_to_each_reaches_the_ring_and_repeats_exactly(
    tmp_path: Path,
) -> None:
    first = ring_run(tmp_path / "a")
    final = first.sim.robot_positions
    for k, slot in enumerate(slots()):
        assert math.dist(final[k], slot) < 0.06
    assert all(first.controller.reached(r.id) for r in first.world.robots)
    again = ring_run(tmp_path / "b")
    assert first.sim.trajectory == again.sim.trajectory  # bit for bit


def test_team_commands_are_shown_to_large_teams_only() -> None:
    """The code prompts' knowledge base: team commands for teams over LARGE_TEAM robots; small
    missions' prompts stay as they were (the full knowledge base always lists them)."""
    from lan2cb.behaviors.commands import LARGE_TEAM
    from lan2cb.behaviors.knowledge import knowledge_base, knowledge_base_compact

    small = knowledge_base_compact(large_team=False)
    large = knowledge_base_compact(large_team=True)
    assert "go_to_each" not in small and "hold_each" not in small
    assert "lib.commands.go_to_each(ids, points" in large and "lib.commands.hold_each(ids)" in large
    assert "go_to_each" in knowledge_base()
    assert LARGE_TEAM == 24
