"""The executive: faults hold robots, triggers without a replanner fail their task, conditions rate."""

from __future__ import annotations

import json
import signal
from pathlib import Path

import numpy as np

from lan2cb.bt import tree_from_data
from lan2cb.mission import Mission
from lan2cb.runtime.plan import Plan, Unit
from lan2cb.runtime.runfolder import execute
from lan2cb.runtime.session import read_session
from lan2cb.sim import Trajectory
from lan2cb.world import World

GO_EAST = """
def execute(state, lib, memory):
    if state.time > 1.0:
        return {0: lib.commands.go_to((1.0 / (state.time - state.time), 0.0))}
    return {0: lib.commands.go_to((8.0, 1.0), speed=0.5), 1: lib.commands.go_to((8.0, 2.0), speed=0.5)}
"""
NEVER = "def finished(state, memory):\n    return False\n"
AFTER_3S = "def mission_finished(state, memory):\n    return state.time >= 3.0\n"
NEVER_MISSION = "def mission_finished(state, memory):\n    return False\n"


def two_step_tree() -> dict:
    return {
        "idx": 0,
        "node_type": "Sequence",
        "task_name": "mission",
        "children": [
            {"idx": 1, "node_type": "Action", "task_name": "drive east", "action_type": "visit_points",
             "robot_ids": [0, 1], "trigger_condition": "time over 1 s"},
            {"idx": 2, "node_type": "Action", "task_name": "come back", "action_type": "visit_points",
             "robot_ids": [0, 1]},
        ],
    }  # fmt: skip


def mission(world: World) -> Mission:
    return Mission(id="exec-test", description="test", world=world)


def test_a_faulting_unit_is_disabled_and_its_robots_hold(world: World, tmp_path: Path) -> None:
    plan = Plan(tree_from_data(two_step_tree()))
    plan.add(Unit("node1.execute", "execute", GO_EAST, 1))
    plan.add(Unit("node1.finished", "finished", NEVER, 1))
    plan.add(Unit("mission_finished", "mission_finished", AFTER_3S))
    outcome, record = execute(mission(world), plan, tmp_path, gif=False)
    assert record["mission_finished"] and record["faults"] == 1
    faults = [e for e in read_session(tmp_path / "session.jsonl") if e["event"] == "fault"]
    assert len(faults) == 1
    assert faults[0]["unit"] == "node1.execute" and faults[0]["error"] == "ZeroDivisionError"
    assert faults[0]["line"] == 4
    traj = Trajectory.load(tmp_path / "trajectory.npz")
    t_fault = faults[0]["t"]
    after = traj.robots[traj.times > t_fault + 1.0]
    # held: after braking, the robots do not move any more
    assert np.abs(np.diff(after, axis=0)).max() < 1e-9
    assert outcome.tree.find(1).status == "Running"


def test_trigger_without_replanner_fails_the_task_and_the_sequence_goes_on(
    world: World, tmp_path: Path
) -> None:
    plan = Plan(tree_from_data(two_step_tree()))
    plan.add(
        Unit("node1.execute", "execute", "def execute(state, lib, memory):\n    return {}\n", 1)
    )
    plan.add(
        Unit(
            "node1.trigger",
            "trigger",
            "def trigger(state, memory):\n    return state.time > 1.0\n",
            1,
        )
    )
    plan.add(Unit("node1.finished", "finished", NEVER, 1))
    plan.add(
        Unit(
            "node2.execute",
            "execute",
            "def execute(state, lib, memory):\n    return {1: lib.commands.hold()}\n",
            2,
        )
    )
    plan.add(
        Unit(
            "node2.finished",
            "finished",
            "def finished(state, memory):\n    return state.time > 2.0\n",
            2,
        )
    )
    plan.add(
        Unit(
            "mission_finished",
            "mission_finished",
            "def mission_finished(state, memory):\n    return False\n",
        )
    )
    _, record = execute(mission(world), plan, tmp_path, gif=False, max_time=10.0)
    statuses = record["final_statuses"]
    assert statuses == {"0": "Failure", "1": "Failure", "2": "Success"}
    assert record["stop_reason"] == "tree_done"
    events = [e["event"] for e in read_session(tmp_path / "session.jsonl")]
    assert events.index("trigger") < events.index("finish")


def test_conditions_evaluated_every_n_ticks(world: World, tmp_path: Path) -> None:
    plan = Plan(tree_from_data(two_step_tree()))
    plan.add(
        Unit("node1.execute", "execute", "def execute(state, lib, memory):\n    return {}\n", 1)
    )
    plan.add(Unit("node1.finished", "finished", NEVER, 1))
    plan.add(
        Unit(
            "mission_finished",
            "mission_finished",
            "def mission_finished(state, memory):\n    return state.time >= 0.12\n",
        )
    )
    _, every = execute(mission(world), plan, tmp_path / "a", gif=False, condition_every=1)
    _, fifth = execute(mission(world), plan, tmp_path / "b", gif=False, condition_every=5)
    assert every["ticks"] == 3  # t = 0.15 is the first tick with time >= 0.12
    assert fifth["ticks"] == 5


HOLD = "def execute(state, lib, memory):\n    return {0: lib.commands.hold(), 1: lib.commands.hold()}\n"


def holding_plan(mission_finished: str = AFTER_3S) -> Plan:
    """Node 1 holds its robots and never finishes; node 2 never starts."""
    plan = Plan(tree_from_data(two_step_tree()))
    plan.add(Unit("node1.execute", "execute", HOLD, 1))
    plan.add(Unit("node1.finished", "finished", NEVER, 1))
    plan.add(Unit("mission_finished", "mission_finished", mission_finished))
    return plan


def test_nodes_running_when_the_mission_finishes_are_recorded_as_stopped(
    world: World, tmp_path: Path
) -> None:
    outcome, record = execute(mission(world), holding_plan(), tmp_path, gif=False)
    assert record["stop_reason"] == "mission_finished"
    assert record["final_statuses"] == {"0": "Stopped", "1": "Stopped", "2": "Idle"}
    last = outcome.timeline[-1]
    assert last.t == outcome.sim_time
    assert [status for _, status in last.nodes] == ["Stopped", "Stopped", "Idle"]
    assert [status for _, status in outcome.timeline[-2].nodes] == ["Running", "Running", "Idle"]
    end = list(read_session(tmp_path / "session.jsonl"))[-1]
    assert end["event"] == "run_end" and end["stopped"] == [0, 1]
    # the tree keeps its real statuses: bt.json stays a valid tree
    assert '"Running"' in (tmp_path / "plan" / "bt.json").read_text()
    from lan2cb.runtime.runfolder import timeline_from_session

    frames = timeline_from_session(list(read_session(tmp_path / "session.jsonl")))
    assert frames[-1] == last  # lan2cb render draws the same last frame


def test_a_stop_request_ends_the_run_at_the_next_tick(world: World, tmp_path: Path) -> None:
    from lan2cb.runtime.stopping import StopRequest

    stop = StopRequest()

    def tick(t: float) -> None:
        if t >= 1.0:
            stop.request(signal.SIGTERM)

    outcome, record = execute(mission(world), holding_plan(NEVER_MISSION), tmp_path,
                              on_tick=tick, stop=stop, max_time=60.0)  # fmt: skip
    assert outcome is not None and record["stop_reason"] == "interrupted"
    assert record["stop_message"] == "interrupted by SIGTERM during the simulation"
    assert record["message"] == record["stop_message"]
    assert 1.0 <= record["sim_time_s"] < 1.1
    assert record["final_statuses"]["1"] == "Stopped"
    # the result and the report are written; the GIF of an interrupted run is left out
    assert record["gif_skipped"] == "skipped: interrupted by SIGTERM; 'lan2cb render' draws it"
    assert json.loads((tmp_path / "result.json").read_text())["gif_skipped"]
    assert (tmp_path / "report.html").is_file() and not (tmp_path / "replay.gif").exists()


def test_a_stop_before_the_run_starts_is_a_run_that_never_started(
    world: World, tmp_path: Path
) -> None:
    from lan2cb.runtime.stopping import StopRequest

    stop = StopRequest()
    stop.request(signal.SIGINT)
    outcome, record = execute(mission(world), holding_plan(), tmp_path, stop=stop)
    assert outcome is None and record["started"] is False
    assert record["stop_reason"] == "interrupted"
    assert record["message"] == "interrupted by SIGINT (Ctrl-C) before planning"
    assert record["success"] is None  # no oracle: no verdict
    assert (tmp_path / "report.html").is_file() and (tmp_path / "result.json").is_file()
