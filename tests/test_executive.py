"""The executive: a unit's fault fails its node and holds its robots, robots wait for their own node's
command, triggers without a replanner fail their task, conditions rate."""

from __future__ import annotations

import json
import signal
from pathlib import Path

import numpy as np
import pytest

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


def test_a_faulting_unit_is_disabled_its_node_fails_and_its_robots_hold(
    world: World, tmp_path: Path
) -> None:
    plan = Plan(tree_from_data(two_step_tree()))
    plan.add(Unit("node1.execute", "execute", GO_EAST, 1))
    plan.add(Unit("node1.finished", "finished", NEVER, 1))
    plan.add(Unit("mission_finished", "mission_finished", AFTER_3S))
    outcome, record = execute(mission(world), plan, tmp_path, gif=False)
    assert record["mission_finished"] and record["faults"] == 1
    events = list(read_session(tmp_path / "session.jsonl"))
    faults = [e for e in events if e["event"] == "fault"]
    assert len(faults) == 1
    assert faults[0]["unit"] == "node1.execute" and faults[0]["error"] == "ZeroDivisionError"
    assert faults[0]["line"] == 4 and faults[0]["kind"] == "execute"
    (failed,) = [e for e in events if e["event"] == "node_failed"]
    assert failed["node"] == 1 and failed["t"] == faults[0]["t"]  # in the step of the fault
    assert failed["reason"].startswith("node1.execute faulted: ZeroDivisionError: ")
    traj = Trajectory.load(tmp_path / "trajectory.npz")
    t_fault = faults[0]["t"]
    after = traj.robots[traj.times > t_fault + 1.0]
    # held: after braking, the robots do not move any more
    assert np.abs(np.diff(after, axis=0)).max() < 1e-9
    assert outcome.tree.find(1).status == "Failure"
    assert record["fault_decided"] is True
    (entry,) = record["fault_list"]
    assert entry == {"unit": "node1.execute", "node": 1, "kind": "execute",
                     "error": "ZeroDivisionError", "message": entry["message"], "t": t_fault,
                     "effect": "node 1 failed"}  # fmt: skip
    assert "division by zero" in entry["message"] and "(line 4)" in entry["message"]


COMMAND_DONE = (
    "def finished(state, memory):\n    return all(state.robot(i).command_done for i in (0, 1))\n"
)
ROOT_SUCCESS = 'def mission_finished(state, memory):\n    return state.root.status == "Success"\n'
SPIN_LATER = """
def execute(state, lib, memory):
    if memory.get("called"):
        while True:
            pass
    memory["called"] = True
    return {}
"""


@pytest.mark.parametrize(
    ("kind", "source", "error"),
    [
        ("execute", SPIN_LATER, "Timeout"),
        ("execute", "def execute(state, lib, memory):\n    return {0: 1 / 0}\n", "ZeroDivisionError"),
        ("execute", "def execute(state, lib, memory):\n    return {5: lib.commands.hold()}\n",
         "bad_return"),
        ("finished", "def finished(state, memory):\n    return state.node(99).status\n", "KeyError"),
        ("trigger", "def trigger(state, memory):\n    return 1\n", "bad_return"),
    ],
    ids=["execute-spins", "execute-raises", "execute-bad-return", "finished-raises",
         "trigger-bad-return"],
)  # fmt: skip
def test_a_node_whose_unit_faults_never_succeeds(
    world: World, tmp_path: Path, kind: str, source: str, error: str
) -> None:
    # held robots used to satisfy a command_done check: the faulted node was marked Success
    plan = Plan(tree_from_data(two_step_tree()))
    units = {"execute": "def execute(state, lib, memory):\n    return {}\n",
             "finished": COMMAND_DONE, kind: source}  # fmt: skip
    for k, text in units.items():
        plan.add(Unit(f"node1.{k}", k, text, 1))  # type: ignore[arg-type]
    plan.add(Unit("node2.execute", "execute", HOLD, 2))
    plan.add(Unit("node2.finished", "finished", COMMAND_DONE, 2))
    plan.add(Unit("mission_finished", "mission_finished", ROOT_SUCCESS))
    _, record = execute(mission(world), plan, tmp_path, gif=False, max_time=5.0)
    assert record["final_statuses"] == {"0": "Failure", "1": "Failure", "2": "Success"}
    assert not record["mission_finished"] and record["stop_reason"] == "tree_done"
    assert record["fault_decided"] is True
    assert [(f["unit"], f["error"], f["effect"]) for f in record["fault_list"]] == [
        (f"node1.{kind}", error, "node 1 failed")
    ]
    events = [e["event"] for e in read_session(tmp_path / "session.jsonl")]
    assert events.count("node_failed") == 1 and events.count("finish") == 1  # node 2's


def test_robots_wait_for_a_command_of_the_node_that_drives_them(
    world: World, tmp_path: Path
) -> None:
    # node 2 commands its robots only after 1 s: until then the holds left by node 1 are not
    # node 2's commands, so its command_done check cannot pass
    plan = Plan(tree_from_data(two_step_tree()))
    plan.add(Unit("node1.execute", "execute", HOLD, 1))
    plan.add(Unit("node1.finished", "finished", COMMAND_DONE, 1))
    late = ("def execute(state, lib, memory):\n    if state.node(2).started_at + 1.0 > state.time:\n"
            "        return {}\n    return {0: lib.commands.hold(), 1: lib.commands.hold()}\n")  # fmt: skip
    plan.add(Unit("node2.execute", "execute", late, 2))
    plan.add(Unit("node2.finished", "finished", COMMAND_DONE, 2))
    plan.add(Unit("mission_finished", "mission_finished", ROOT_SUCCESS))
    _, record = execute(mission(world), plan, tmp_path, gif=False, max_time=5.0)
    assert record["mission_finished"] and record["fault_list"] == []
    assert record["fault_decided"] is False
    finishes = {e["node"]: e["t"] for e in read_session(tmp_path / "session.jsonl")
                if e["event"] == "finish"}  # fmt: skip
    assert finishes[1] == pytest.approx(0.05)  # its own holds, given at its first step
    assert finishes[2] >= finishes[1] + 1.0


def test_a_unit_the_gate_rejects_fails_its_node_when_it_starts(
    world: World, tmp_path: Path
) -> None:
    plan = holding_plan(ROOT_SUCCESS)
    plan.add(Unit("node1.finished", "finished", "def finished(state, memory):\n    import os\n", 1))
    plan.add(Unit("node2.execute", "execute", HOLD, 2))
    plan.add(Unit("node2.finished", "finished", COMMAND_DONE, 2))
    _, record = execute(mission(world), plan, tmp_path, gif=False, max_time=5.0)
    assert record["gate_failures"] == 1 and record["faults"] == 0
    assert record["final_statuses"] == {"0": "Failure", "1": "Failure", "2": "Success"}
    (entry,) = record["fault_list"]
    assert (entry["unit"], entry["error"], entry["t"]) == ("node1.finished", "gate", 0.0)
    assert entry["effect"] == "node 1 failed" and record["fault_decided"] is True


def test_a_faulting_mission_unit_can_no_longer_end_the_run(world: World, tmp_path: Path) -> None:
    bad = "def mission_finished(state, memory):\n    return state.robot(7).position\n"
    _, record = execute(mission(world), holding_plan(bad), tmp_path, gif=False, max_time=1.0)
    assert record["stop_reason"] == "max_time" and record["faults"] == 1
    (entry,) = record["fault_list"]
    assert entry["unit"] == "mission_finished" and entry["node"] is None
    assert entry["effect"] == "mission_finished can no longer end the run"
    assert record["fault_decided"] is True
    assert record["final_statuses"]["1"] == "Stopped"  # its node is not to blame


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


C_HANG_AT_1S = """
def execute(state, lib, memory):
    if state.time >= 1.0:
        any(iter(int, 1))
    return {}
"""


def test_max_wall_holds_when_every_unit_hangs_in_c_on_the_same_tick(
    world_data: dict, tmp_path: Path
) -> None:
    """16 nodes in parallel whose execute hangs in C at 1 s: each hang costs a hard kill and a
    restart, but the run ends soon after its wall-clock limit (before: 99 s with --max-wall 10)."""
    import time

    from lan2cb.world import world_from_data

    n = 16
    world_data["robots"] = [{"id": i, "position": [0.5 + 0.6 * (i % 8), 5.0 + 0.6 * (i // 8)]}
                            for i in range(n)]  # fmt: skip
    world = world_from_data(world_data)
    tree = {"idx": 0, "node_type": "Parallel", "task_name": "all", "children": [
        {"idx": i + 1, "node_type": "Action", "task_name": f"hang {i}", "action_type": "hold",
         "robot_ids": [i]} for i in range(n)]}  # fmt: skip
    plan = Plan(tree_from_data(tree))
    for i in range(n):
        plan.add(Unit(f"node{i + 1}.execute", "execute", C_HANG_AT_1S, i + 1))
    plan.add(Unit("mission_finished", "mission_finished", NEVER_MISSION))
    start = time.monotonic()
    _, record = execute(mission(world), plan, tmp_path, gif=False, max_wall=3.0)
    wall = time.monotonic() - start
    assert record["stop_reason"] == "max_wall", record["stop_reason"]
    assert wall < 3.0 + 30.0, wall  # generous: a kill and a restart take 1-3 s on a busy machine
    events = [e["event"] for e in read_session(tmp_path / "session.jsonl")]
    assert "skipped" in events  # the tick was cut short: not every hang was paid for
    assert record["faults"] < n
