"""Stuck robots (issue 22 item 2): a robot that has not come closer to its point for 5 simulated
seconds is reported once (a ``stuck`` event and a console line saying where it is, where it wants
to go and what is in its way), and ``state.robot(i).blocked`` lets a plan react."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from typer.testing import CliRunner

from lan2cb.behaviors.shield import Intervention
from lan2cb.cli import app
from lan2cb.runtime.stuck import STUCK_AFTER_S, StuckWatch, stuck_message
from lan2cb.world import World

DT = 0.05


def _world(n: int = 3) -> World:
    robots = [{"id": 10 + i, "position": [1.0 + i, 1.0]} for i in range(n)]
    return World.model_validate(
        {"arena": {"xmin": 0, "xmax": 10, "ymin": 0, "ymax": 10}, "dt": DT, "robots": robots}
    )


class _Clock:
    """Feeds a watch the same positions and targets step after step."""

    def __init__(self, watch: StuckWatch) -> None:
        self.watch = watch
        self.t = 0.0

    def run(self, seconds: float, pos: np.ndarray, target: np.ndarray, **kw: Any) -> list[Any]:
        found = []
        tol = np.full(len(pos), 0.05)
        for _ in range(round(seconds / DT)):
            self.t += DT
            found += self.watch.update(self.t, pos, target, tol, **kw)
        return found


def test_a_robot_without_progress_is_reported_once_after_five_seconds() -> None:
    watch = StuckWatch(_world())
    clock = _Clock(watch)
    pos = np.array([[1.0, 1.0], [2.0, 1.0], [3.0, 1.0]])
    target = np.array([[5.0, 1.0], [np.nan, np.nan], [3.02, 1.0]])  # 2: within its tolerance
    assert clock.run(STUCK_AFTER_S - 0.2, pos, target) == []
    assert not watch.blocked.any()
    found = clock.run(0.4, pos, target)
    assert [r.id for r in found] == [10]
    assert found[0].short_m == 4.0 and found[0].for_s >= STUCK_AFTER_S
    assert watch.blocked_ids() == [10]
    assert clock.run(20.0, pos, target) == []  # once per episode
    assert watch.blocked_ids() == [10]


def test_progress_or_a_new_point_clears_blocked_and_re_arms() -> None:
    watch = StuckWatch(_world(1))
    clock = _Clock(watch)
    pos, target = np.array([[1.0, 1.0]]), np.array([[5.0, 1.0]])
    assert len(clock.run(6.0, pos, target)) == 1
    moved = np.array([[1.2, 1.0]])  # 0.2 m closer: progress
    clock.run(DT, moved, target)
    assert watch.blocked_ids() == []
    assert len(clock.run(6.0, moved, target)) == 1  # stuck again: reported again
    clock.run(DT, moved, np.array([[1.2, 6.0]]))  # another point: a fresh start
    assert watch.blocked_ids() == []
    assert clock.run(4.0, moved, np.array([[1.2, 6.0]])) == []


def test_slow_steady_progress_is_not_stuck() -> None:
    watch = StuckWatch(_world(1))
    target = np.array([[9.0, 1.0]])
    found = []
    for k in range(1, 601):  # 0.04 m/s for 30 s: 0.2 m every 5 s
        pos = np.array([[1.0 + 0.04 * k * DT, 1.0]])
        found += watch.update(k * DT, pos, target, np.array([0.05]))
    assert found == []


def test_who_is_in_the_way_and_the_message() -> None:
    watch = StuckWatch(_world(3))
    clock = _Clock(watch)
    pos = np.array([[1.0, 1.0], [1.4, 1.0], [0.7, 1.0]])  # 11 ahead of 10, 12 behind it
    target = np.array([[5.0, 1.0], [np.nan, np.nan], [np.nan, np.nan]])
    shield = [Intervention(10, "obstacle", 3, "x"), Intervention(10, "arena", None, "x")]
    (found,) = clock.run(6.0, pos, target, interventions=shield)
    assert found.robots == (11,)
    assert found.blockers == ("obstacle 3", "the arena edge")
    line = stuck_message([found])
    assert line.startswith("robot stuck (no progress for 5 s): robot 10 at (1.00, 1.00), ")
    assert line.endswith("4.00 m short of (5.00, 1.00) for 5.0 s, blocked by robot 11, "
                         "obstacle 3, the arena edge")  # fmt: skip
    many = stuck_message([found] * 7)
    assert many.startswith("7 robots stuck") and many.endswith("; and 2 more")


_EXECUTE = '''def execute(state, lib, memory):
    """Robot 0 drives to where robot 1 stands (robot 1 holds): it cannot get there."""
    return {0: lib.commands.go_to((6.0, 3.0), speed=0.8), 1: lib.commands.hold()}
'''
_FINISHED = '''def finished(state, memory):
    """Done once robot 0 is reported blocked (a plan reacting to the jam)."""
    return state.robot(0).blocked
'''
_MISSION = """def mission_finished(state, memory):
    return state.node(1).status == "Success"
"""


def _plan(tmp_path: Path, obstacle: bool = False) -> Path:
    folder = tmp_path / "mission"
    plan = folder / "plan"
    plan.mkdir(parents=True)
    robots = [{"id": 0, "position": [2.0, 3.0]}, {"id": 1, "position": [6.0, 3.0]}]
    world: dict[str, Any] = {
        "arena": {"xmin": 0, "xmax": 10, "ymin": 0, "ymax": 6}, "dt": DT, "robots": robots,
    }  # fmt: skip
    if obstacle:  # a wall between robot 0 and its goal; robot 1 stands out of the way
        robots[1]["position"] = [8.0, 5.0]
        world["obstacles"] = [
            {"id": 4, "polygon": [[3.5, 1.0], [4.0, 1.0], [4.0, 5.0], [3.5, 5.0]]}
        ]
    mission = {"id": "jam", "category": "B", "description": "Robot 0 drives to (6, 3).",
               "limits": {"max_time": 30}, "world": world}  # fmt: skip
    (folder / "mission.yaml").write_text(yaml.safe_dump(mission))
    tree = {"idx": 0, "node_type": "Sequence", "task_name": "mission", "children": [
        {"idx": 1, "node_type": "Action", "task_name": "robot 0 to (6, 3)",
         "action_type": "visit_points", "robot_ids": [0, 1]}]}  # fmt: skip
    (plan / "bt.json").write_text(json.dumps(tree))
    (plan / "node1_execute.py").write_text(_EXECUTE)
    (plan / "node1_finished.py").write_text(_FINISHED)
    (plan / "mission_finished.py").write_text(_MISSION)
    return folder


def _stuck_events(out: Path) -> list[dict[str, Any]]:
    lines = (out / "session.jsonl").read_text().splitlines()
    return [e for e in map(json.loads, lines) if e.get("event") == "stuck"]


def test_a_robot_jammed_behind_another_is_reported_and_the_plan_reacts(tmp_path: Path) -> None:
    out = tmp_path / "run"
    result = CliRunner().invoke(
        app, ["run", str(_plan(tmp_path)), "--plan", "--no-gif", "--out", str(out)]
    )
    assert result.exit_code == 0, result.output
    text = " ".join(result.output.split())
    assert "robot stuck (no progress for 5 s): robot 0 at (" in text, text
    assert "m short of (6.00, 3.00)" in text and "blocked by robot 1" in text, text
    (event,) = _stuck_events(out)
    (robot,) = event["robots"]
    assert robot["id"] == 0 and robot["robots"] == [1] and robot["target"] == [6.0, 3.0]
    assert robot["short_m"] > 0.3
    record = json.loads((out / "result.json").read_text())
    assert record["mission_finished"] is True
    # the node finished the step after the report (its finished unit saw blocked)
    assert record["sim_time_s"] < event["t"] + 0.5


def test_a_robot_pressed_against_an_obstacle_names_it(tmp_path: Path) -> None:
    out = tmp_path / "run"
    result = CliRunner().invoke(
        app, ["run", str(_plan(tmp_path, obstacle=True)), "--plan", "--no-gif", "--out", str(out)]
    )
    assert result.exit_code == 0, result.output
    (event,) = _stuck_events(out)
    (robot,) = event["robots"]
    assert robot["id"] == 0 and robot["robots"] == [] and "obstacle 4" in robot["blockers"]
    assert "blocked by obstacle 4" in " ".join(result.output.split())
