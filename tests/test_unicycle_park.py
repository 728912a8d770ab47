"""Unicycles park (issue 22 item 1): zero speed after go_to and follow_path, turn_to faces a
heading within its tolerance and stops, command_done covers the heading, the Twists a fleet would
send are zero after arrival, and a ``lan2cb run --plan`` of four unicycles parking facing north."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from lan2cb.behaviors.commands import (
    COMMAND_ADAPTER,
    TurnTo,
    follow_path,
    go_to,
    hold,
    turn_to,
)
from lan2cb.behaviors.controller import Controller
from lan2cb.behaviors.shield import Shield
from lan2cb.cli import app
from lan2cb.ros2.bridge import body_twist
from lan2cb.ros2.messages import Twist
from lan2cb.sim.simulator import Simulator
from lan2cb.sim.trajectory import Trajectory
from lan2cb.world import World

NORTH = math.pi / 2
ONE_DEGREE = math.radians(1.0)


def _world(kind: str = "unicycle", n: int = 2) -> World:
    robots = [
        {"id": i, "position": [2.0 + 2.0 * i, 2.0], "kind": kind, "heading": 0.3, "max_speed": 1.0}
        for i in range(n)
    ]
    return World.model_validate(
        {"arena": {"xmin": 0, "xmax": 12, "ymin": 0, "ymax": 10}, "dt": 0.05, "robots": robots}
    )


class Loop:
    """Controller, shield and simulator stepped as the runtime's actuator does."""

    def __init__(self, world: World) -> None:
        self.world = world
        self.sim = Simulator(world)
        self.ctrl = Controller(world)
        self.shield = Shield(world)
        self.previous = np.zeros((len(world.robots), 2))
        self.sent: list[np.ndarray] = []

    def step(self, count: int = 1) -> None:
        for _ in range(count):
            pos = self.sim.robot_positions
            desired = self.ctrl.velocities(pos, self.sim.robot_headings)
            v = self.shield.filter(pos, desired, self.previous).velocities
            self.previous = v
            self.sent.append(v)
            self.sim.step(v)

    def until_done(self, rid: int, limit_s: float = 60.0) -> None:
        for _ in range(round(limit_s / self.world.dt)):
            if self.done(rid):
                return
            self.step()
        raise AssertionError(f"robot {rid} never finished its command")

    def done(self, rid: int) -> bool:
        return self.ctrl.done_flags(self.sim.robot_positions)[self.ctrl._index[rid]]

    def heading(self, rid: int) -> float:
        return float(self.sim.robot_headings[self.ctrl._index[rid]])

    def twists(self, rid: int) -> list[Twist]:
        """The Twists a fleet plant would have sent robot ``rid`` for the last step."""
        i = self.ctrl._index[rid]
        r = self.world.robots[i]
        v = self.sent[-1][i]
        return [body_twist((v[0], v[1]), self.heading(rid), r.kind, r.max_speed,
                           r.max_turn_rate, self.world.dt)]  # fmt: skip


def _turned(a: float, b: float) -> float:
    return abs((a - b + math.pi) % (2 * math.pi) - math.pi)


def _still_for_10_s(loop: Loop, rid: int) -> None:
    """From arrival over 10 s simulated the heading changes < 1 degree; after the shield's braking
    (at most 1 s) the robot gets zero velocities and zero Twists and does not move."""
    start_h = loop.heading(rid)
    loop.step(round(1.0 / loop.world.dt))
    assert _turned(loop.heading(rid), start_h) < ONE_DEGREE
    start_p = loop.sim.robot_positions[0].copy()
    for _ in range(round(9.0 / loop.world.dt)):
        loop.step()
        assert np.all(loop.sent[-1][0] == 0.0)
        assert loop.twists(rid) == [Twist()]
        assert loop.done(rid)
    assert _turned(loop.heading(rid), start_h) < ONE_DEGREE
    assert np.allclose(loop.sim.robot_positions[0], start_p, atol=1e-9)


@pytest.mark.parametrize("goal", [(6.0, 6.0), (2.0, 2.3), (1.0, 2.0)])
def test_go_to_arrival_parks(goal: tuple[float, float]) -> None:
    loop = Loop(_world())
    loop.ctrl.set_command(0, go_to(goal, speed=0.8))
    loop.until_done(0)
    assert math.dist(loop.sim.robot_positions[0], goal) <= 0.05
    _still_for_10_s(loop, 0)


def test_follow_path_arrival_parks() -> None:
    loop = Loop(_world())
    path = follow_path([(4.0, 4.0), (6.0, 3.0), (5.0, 6.0)], speed=0.6)
    loop.ctrl.set_command(0, path)
    for _ in range(round(60 / loop.world.dt)):
        if loop.done(0):
            break
        loop.ctrl.set_command(0, path)
        loop.step()
    assert loop.done(0)
    _still_for_10_s(loop, 0)


def test_a_finished_node_parks_its_unicycle() -> None:
    loop = Loop(_world())
    loop.ctrl.set_command(0, follow_path([(5.0, 5.0), (3.0, 6.0)], speed=0.6))
    loop.until_done(0)
    loop.ctrl.stop_all([0], loop.sim.robot_positions)  # as the executive does when a node ends
    _still_for_10_s(loop, 0)


@pytest.mark.parametrize("target", [NORTH, -NORTH, math.pi, 0.31, 2.9])
def test_turn_to_faces_the_heading_and_stops(target: float) -> None:
    loop = Loop(_world())
    loop.ctrl.set_command(0, turn_to(target, tolerance=0.02))
    assert not loop.done(0) or _turned(loop.heading(0), target) <= 0.02
    start = loop.sim.robot_positions[0].copy()
    turning = 0
    while not loop.done(0):
        loop.step()
        turning += 1
        assert turning < 200
        if not loop.done(0):  # while it turns: a bounded turn rate, no travel
            (t,) = loop.twists(0)
            assert abs(t.angular.z) <= loop.world.robots[0].max_turn_rate + 1e-9
            assert t.linear.x <= 1e-6
    assert _turned(loop.heading(0), target) <= 0.02
    assert math.dist(loop.sim.robot_positions[0], start) < 1e-4
    _still_for_10_s(loop, 0)


def test_command_done_waits_for_the_heading() -> None:
    loop = Loop(_world())
    loop.ctrl.set_command(0, go_to((6.0, 2.5), heading=NORTH))
    flags = []
    for _ in range(round(30 / loop.world.dt)):
        loop.step()
        flags.append((math.dist(loop.sim.robot_positions[0], (6.0, 2.5)) <= 0.05, loop.done(0)))
        if loop.done(0):
            break
    assert loop.done(0)
    assert any(there and not done for there, done in flags)  # arrived, still turning: not done
    assert _turned(loop.heading(0), NORTH) <= 0.05
    _still_for_10_s(loop, 0)


def test_turn_to_on_a_holonomic_robot_sets_its_heading() -> None:
    loop = Loop(_world("holonomic"))
    start = loop.sim.robot_positions[0].copy()
    loop.ctrl.set_command(0, turn_to(NORTH))
    assert not loop.done(0)
    loop.step()
    assert loop.done(0)
    assert loop.heading(0) == pytest.approx(NORTH)
    assert math.dist(loop.sim.robot_positions[0], start) < 1e-6
    loop.step(20)
    assert loop.heading(0) == pytest.approx(NORTH)


def test_holonomic_go_to_is_unchanged() -> None:
    """A holonomic robot still settles on the exact point (no parking within the tolerance)."""
    loop = Loop(_world("holonomic"))
    loop.ctrl.set_command(0, go_to((6.0, 6.0)))
    loop.step(400)
    assert tuple(loop.sim.robot_positions[0]) == pytest.approx((6.0, 6.0), abs=1e-9)


def test_turn_to_is_validated_like_the_other_commands() -> None:
    assert COMMAND_ADAPTER.validate_python({"type": "turn_to", "heading": 1.0}) == TurnTo(heading=1)
    for bad in ({"heading": math.nan}, {"heading": 1.0, "tolerance": 0}, {"heading": 1, "x": 2}):
        with pytest.raises(ValueError):
            COMMAND_ADAPTER.validate_python({"type": "turn_to", **bad})
    with pytest.raises(ValueError):
        go_to((1, 1), heading=math.inf)
    assert go_to((1, 1)) == go_to((1, 1), heading=None)
    assert hold() != turn_to(0.0)


def test_turn_to_from_a_unit_through_the_sandbox_results() -> None:
    from lan2cb.sandbox.results import check_commands

    out = check_commands([[0, '{"type":"turn_to","heading":1.5,"tolerance":0.1}']], frozenset({0}))
    assert out == {0: TurnTo(heading=1.5, tolerance=0.1)} or list(out.values()) == [
        TurnTo(heading=1.5, tolerance=0.1)
    ]


_EXECUTE = '''def execute(state, lib, memory):
    """Each unicycle drives to its bay slot and parks facing north (the dock doors)."""
    slots = {0: (3.0, 7.0), 1: (4.0, 7.0), 2: (5.0, 7.0), 3: (6.0, 7.0)}
    return {rid: lib.commands.go_to(p, speed=0.6, heading=math.pi / 2) for rid, p in slots.items()}
'''
_FINISHED = '''def finished(state, memory):
    """All four have been parked (commands done: in the slot, facing north) for 10 s."""
    if not all(state.robot(i).command_done for i in range(4)):
        memory.pop("since", None)
        return False
    since = memory.setdefault("since", state.time)
    return state.time - since >= 10.0
'''
_MISSION_FINISHED = _FINISHED.replace("def finished", "def mission_finished")
_BT = {
    "idx": 0,
    "node_type": "Sequence",
    "task_name": "park in the bay",
    "children": [
        {
            "idx": 1,
            "node_type": "Action",
            "task_name": "the four unicycles park side by side facing north",
            "action_type": "visit_points",
            "robot_ids": [0, 1, 2, 3],
            "points": [[3.0, 7.0], [4.0, 7.0], [5.0, 7.0], [6.0, 7.0]],
            "finish_condition": "all four in their slots facing north",
        }
    ],
}


def test_four_unicycles_park_facing_north_through_run_plan(tmp_path: Path) -> None:
    import json

    folder = tmp_path / "mission"
    plan = folder / "plan"
    plan.mkdir(parents=True)
    robots = [
        {"id": i, "position": [1.5 + 2.0 * i, 1.5], "kind": "unicycle", "heading": h}
        for i, h in enumerate((0.0, math.pi, -1.0, 2.5))
    ]
    mission = {
        "id": "park_bay",
        "category": "B",
        "description": "Four unicycles park side by side in the bay, all facing north.",
        "limits": {"max_time": 60},
        "world": {"arena": {"xmin": 0, "xmax": 10, "ymin": 0, "ymax": 9}, "dt": 0.05,
                  "robots": robots},
    }  # fmt: skip
    (folder / "mission.yaml").write_text(yaml.safe_dump(mission))
    (plan / "bt.json").write_text(json.dumps(_BT))
    (plan / "node1_execute.py").write_text(_EXECUTE)
    (plan / "node1_finished.py").write_text(_FINISHED)
    (plan / "mission_finished.py").write_text(_MISSION_FINISHED)
    out = tmp_path / "run"
    result = CliRunner().invoke(app, ["run", str(folder), "--plan", "--no-gif", "--out", str(out)])
    assert result.exit_code == 0, result.output
    traj = Trajectory.load(out / "trajectory.npz")
    pos, heads = traj.robots[-1], traj.headings[-1]
    parked = traj.times >= traj.times[-1] - 10.0  # the last 10 s: parked all along
    turn = np.abs((traj.headings[parked] - heads + math.pi) % (2 * math.pi) - math.pi)
    assert turn.max() < ONE_DEGREE
    assert np.abs(traj.robots[parked] - pos).max() < 1e-6
    for i, x in enumerate((3.0, 4.0, 5.0, 6.0)):
        assert math.dist(pos[i], (x, 7.0)) <= 0.05
        assert _turned(float(heads[i]), NORTH) <= 0.05
