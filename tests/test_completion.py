"""The completion contract: robots' command progress, tree nodes in the state, one memory per node,
and what happens at a finish."""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path

import pytest
from tests.conftest import BASE_WORLD

from lan2cb.bt import tree_from_data
from lan2cb.mission import Mission
from lan2cb.runtime.plan import Plan, Unit
from lan2cb.runtime.runfolder import execute
from lan2cb.runtime.session import read_session
from lan2cb.sandbox import Sandbox
from lan2cb.sim import Trajectory
from lan2cb.world import World, world_from_data

GOALS = [(8.0, 6.5), (7.0, 6.5), (6.0, 6.5)]

# execute lets the allocator choose who goes where and keeps the choice in the node's memory
EXECUTE = f"""
def execute(state, lib, memory):
    ids = [0, 1, 2]
    if "goal" not in memory:
        goals = {GOALS!r}
        order = lib.alloc.min_conflict([state.robot(i).position for i in ids], goals)
        memory["goal"] = {{str(i): list(goals[k]) for i, k in zip(ids, order)}}
    return {{i: lib.commands.go_to(memory["goal"][str(i)], speed=0.8) for i in ids}}
"""
# finished reads execute's assignment and the robots' own progress (no invented tolerance)
FINISHED = """
def finished(state, memory):
    if "goal" not in memory:
        return False
    return all(state.robot(int(i)).command_done for i in memory["goal"])
"""
# the mission is over two seconds after the tree is done
MISSION = """
def mission_finished(state, memory):
    root = state.root
    return root.status == "Success" and state.time - state.node(1).finished_at >= 2.0
"""


def one_node_tree() -> dict:
    return {
        "idx": 0, "node_type": "Sequence", "task_name": "mission",
        "children": [{"idx": 1, "node_type": "Action", "task_name": "line up",
                      "action_type": "visit_points", "robot_ids": [0, 1, 2]}],
    }  # fmt: skip


@pytest.fixture(scope="module")
def sb() -> Iterator[Sandbox]:
    with Sandbox(world_from_data(BASE_WORLD), call_budget_s=0.5, tick_deadline_s=2.0) as box:
        yield box


def state_at(t: float, done: bool = False) -> dict:
    return {
        "time": t,
        "robots": [{"id": i, "position": [1.0 + i, 1.0], "velocity": [0.3, 0.4], "heading": 0.0,
                    "done": done} for i in range(3)],
        "objects": [{"id": 0, "position": [5.0, 5.0], "velocity": [0.0, 0.0]}],
        "coverage": {},
        "nodes": [[0, "mission", "Sequence", "Running", 0.0, None, []],
                  [1, "line up", "Action", "Success", 0.5, 2.5, [0, 1, 2]]],
    }  # fmt: skip


def test_robot_progress_and_nodes_are_in_the_state(sb: Sandbox) -> None:
    sb.load("probe", "trigger", """
def trigger(state, memory):
    r = state.robot(1)
    n = state.node(1)
    return (r.command_done and abs(r.speed - 0.5) < 1e-9 and r.start == (2.0, 1.0)
            and n.status == "Success" and n.started_at == 0.5 and n.finished_at == 2.5
            and n.robot_ids == (0, 1, 2) and state.root.idx == 0 and len(state.nodes) == 2)
""")  # fmt: skip
    assert sb.tick(state_at(3.0, done=True), ["probe"])["probe"].value is True
    assert sb.tick(state_at(3.0, done=False), ["probe"])["probe"].value is False
    sb.load("unknown", "trigger", "def trigger(state, memory):\n    return state.node(9).status\n")
    result = sb.tick(state_at(3.0), ["unknown"])["unknown"]
    assert result.error == "KeyError" and "no node with idx 9" in result.message


def test_units_of_one_node_share_memory_and_other_nodes_do_not(sb: Sandbox) -> None:
    store = "def execute(state, lib, memory):\n    memory['k'] = 7\n    return {}\n"
    read = "def finished(state, memory):\n    return memory.get('k') == 7\n"
    sb.load("node1.execute", "execute", store, [0], memory_group="node1")
    sb.load("node1.finished", "finished", read, memory_group="node1")
    sb.load("node2.finished", "finished", read, memory_group="node2")
    # trials: a finished tried after its execute sees what execute stored; nothing persists
    assert sb.dry_run("node1.finished", state_at(0.0)).value is False
    assert sb.dry_run("node1.execute", state_at(0.0)).ok
    assert sb.dry_run("node1.finished", state_at(0.0)).value is True
    assert sb.dry_run("node2.finished", state_at(0.0)).value is False
    results = sb.tick(state_at(0.0), ["node1.finished"])
    assert results["node1.finished"].value is False  # the trial left the real memory alone
    results = sb.tick(state_at(0.0), ["node1.execute", "node1.finished", "node2.finished"])
    assert results["node1.finished"].value is True
    assert results["node2.finished"].value is False
    assert sb.memory("node1.finished") == {"k": 7}
    # the group lives as long as one of its units: reloading one keeps the other's memory
    sb.load("node1.finished", "finished", read, memory_group="node1")
    assert sb.tick(state_at(0.0), ["node1.finished"])["node1.finished"].value is True
    for uid in ("node1.execute", "node1.finished", "node2.finished"):
        sb.unload(uid)
    sb.load("node1.finished", "finished", read, memory_group="node1")
    assert sb.tick(state_at(0.0), ["node1.finished"])["node1.finished"].value is False
    sb.unload("node1.finished")


def test_finished_reads_the_assignment_and_command_done(world: World, tmp_path: Path) -> None:
    plan = Plan(tree_from_data(one_node_tree()))
    plan.add(Unit("node1.execute", "execute", EXECUTE, 1))
    plan.add(Unit("node1.finished", "finished", FINISHED, 1))
    plan.add(Unit("mission_finished", "mission_finished", MISSION))
    mission = Mission(id="completion", description="test", world=world)
    outcome, record = execute(mission, plan, tmp_path, gif=False)
    assert record["mission_finished"] and record["faults"] == 0
    events = list(read_session(tmp_path / "session.jsonl"))
    finish = next(e for e in events if e["event"] == "finish")
    end = next(e for e in events if e["event"] == "mission_finished")
    # not on the first step (robots were holding: their old command was done), only on arrival
    assert finish["t"] > 3.0
    assert end["t"] == pytest.approx(finish["t"] + 2.0, abs=0.06)
    traj = Trajectory.load(tmp_path / "trajectory.npz")
    at_finish = traj.robots[abs(traj.times - finish["t"]).argmin()]
    final = traj.robots[-1]
    for pos in (at_finish, final):
        # every goal is taken, by the robot the allocator chose, within go_to's tolerance
        for goal in GOALS:
            assert min(math.dist(p, goal) for p in pos) <= 0.05 + 1e-6
    # after the finish the robots hold where they are (braking within the acceleration limit)
    assert max(math.dist(a, b) for a, b in zip(at_finish, final, strict=True)) < 0.05
    assert outcome.tree.find(1).status == "Success"


# -- prompts -------------------------------------------------------------------------------------


def test_allowed_python_in_the_prompt_comes_from_the_gate() -> None:
    from lan2cb.sandbox.dialect import CONSTRUCTS, KEYWORDS, SHOWN_NAMES, allowed_python
    from lan2cb.sandbox.gate import check_unit, gate_problems
    from lan2cb.sandbox.rules import ALLOWED_NODES, FORBIDDEN_NAMES, NODE_WORDS

    for construct in CONSTRUCTS:
        assert all(n in ALLOWED_NODES for n in construct.nodes), construct.words
        body = "\n".join("    " + line for line in construct.example.splitlines())
        check_unit(f"def trigger(state, memory):\n{body}\n    return False\n", "trigger")
    assert set(KEYWORDS) == set(NODE_WORDS)
    assert set(SHOWN_NAMES) <= FORBIDDEN_NAMES
    text = allowed_python()
    for name in SHOWN_NAMES:
        assert name in text
        assert gate_problems(f"def trigger(state, memory):\n    return {name}\n", "trigger")
    for construct in CONSTRUCTS:
        assert construct.words in text
    assert "nested def" in text and "try/except" in text and "generator expressions" in text


def test_parse_assumptions() -> None:
    from lan2cb.planner.analysis import parse_assumptions

    text = (
        "Mission finish condition:\n- [2] is finished\n\nAssumptions (open values):\n"
        "- spacing: 1 m (line up)\n- tolerance: 0.05 m (reach), also for\n  the return leg\n\n"
        "- ring standoff: 0.5 m (surround)\nSomething else:\n- not an assumption\n"
    )
    assert parse_assumptions(text) == [
        "spacing: 1 m (line up)",
        "tolerance: 0.05 m (reach), also for the return leg",
        "ring standoff: 0.5 m (surround)",
    ]
    assert parse_assumptions("Assumptions:\n- none\n") == []
    wrapped = "Assumptions (every value the text left open, one per line, from the\nconventions):\n- a: 1\n"
    assert parse_assumptions(wrapped) == ["a: 1"]
    assert parse_assumptions("no such section") == []


def _requests(run: Path, stage: str) -> list[str]:
    return [
        e["request"]["messages"][-1]["content"]
        for e in read_session(run / "session.jsonl")
        if e["event"] == "llm" and e.get("stage") == stage
    ]


def test_prompts_show_the_tree_the_time_and_what_fired(reference_run) -> None:  # type: ignore[no-untyped-def]
    run = reference_run("C01_herd_switch_pen")
    first, *later = _requests(run, "code")
    # the mission unit is written with the first actions, from the tree
    assert "# mission_finished" in first and 'state.root.status == "Success"' in first
    assert "BEHAVIOR TREE" in first and "NOW (" not in first
    # nodes that start mid-mission see the time and where the robots are
    assert later and all("NOW (" in text and "robot positions now:" in text for text in later)
    from lan2cb.sandbox.dialect import allowed_python

    systems = [e["request"]["messages"][0]["content"] for e in read_session(run / "session.jsonl")
               if e["event"] == "llm" and e.get("stage") == "code"]  # fmt: skip
    assert len(set(systems)) == 1 and allowed_python() in systems[0]  # a byte-identical prefix
    (replan,) = _requests(run, "replan")
    start = next(e for e in read_session(run / "session.jsonl") if e["event"] == "trigger")
    assert f"the trigger of tree node {start['node']} (" in replan
    assert f"at time {start['t']:.2f} s" in replan
    assert "robot positions now:" in replan and "not tree idx values" in replan


def test_two_triggers_in_one_step_replan_once_when_the_first_replan_stops_both(
    world: World, tmp_path: Path
) -> None:
    from lan2cb.runtime.runfolder import Setup

    tree = {
        "idx": 0, "node_type": "Sequence", "task_name": "mission",
        "children": [
            {"idx": 1, "node_type": "Parallel", "task_name": "patrols", "children": [
                {"idx": 2, "node_type": "Action", "task_name": "patrol a", "action_type": "visit_points",
                 "robot_ids": [0], "trigger_condition": "t > 1"},
                {"idx": 3, "node_type": "Action", "task_name": "patrol b", "action_type": "visit_points",
                 "robot_ids": [1], "trigger_condition": "t > 1"}]},
        ],
    }  # fmt: skip
    after = {
        "idx": 0, "node_type": "Sequence", "task_name": "mission",
        "children": [{"idx": 4, "node_type": "Action", "task_name": "chase",
                      "action_type": "visit_points", "robot_ids": [0, 1]}],
    }  # fmt: skip
    fire = "def trigger(state, memory):\n    return state.time > 1.0\n"

    class Replanner:
        def __init__(self) -> None:
            self.calls: list[int] = []

        def replan(self, tree, node, state, memory=None):  # type: ignore[no-untyped-def]
            self.calls.append(node.idx)
            return Plan(tree_from_data(after))

    plan = Plan(tree_from_data(tree))
    for idx in (2, 3):
        plan.add(Unit(f"node{idx}.trigger", "trigger", fire, idx))
        plan.add(
            Unit(
                f"node{idx}.finished",
                "finished",
                "def finished(state, memory):\n    return False\n",
                idx,
            )
        )
    plan.add(
        Unit("node4.finished", "finished", "def finished(state, memory):\n    return True\n", 4)
    )
    plan.add(
        Unit(
            "mission_finished",
            "mission_finished",
            MISSION.replace("state.node(1)", "state.node(4)"),
        )
    )
    replanner = Replanner()
    mission = Mission(id="two-triggers", description="test", world=world)
    _, record = execute(mission, Setup(plan, replanner=replanner), tmp_path, gif=False)
    assert replanner.calls == [2] and record["replans"] == 1
    events = [e for e in read_session(tmp_path / "session.jsonl") if e["event"] == "trigger"]
    assert [e.get("outcome") for e in events] == [None, "already replanned"]
    assert record["mission_finished"]


def tree_state(t: float, node1: str = "Success", node2: str = "Running") -> dict:
    """Node 1 allocated goals and finished; node 2 (a hold) runs; rows carry the points."""
    return {**state_at(t), "nodes": [
        [0, "mission", "Sequence", "Running", 0.0, None, [], []],
        [1, "allocate", "Action", node1, 0.5, 2.5, [0, 1], [[2.0, 3.0], [4.0, 3.5]]],
        [2, "hold", "Action", node2, 2.5, None, [0, 1], [[6, 1]]],
        [3, "later", "Action", "Idle", None, None, [2], []],
    ]}  # fmt: skip


ALLOCATE = """
def execute(state, lib, memory):
    memory["goal"] = {"0": list(state.node(1).points[1]), "1": [2, 3]}
    memory["n"] = memory.get("n", 0) + 1
    return {}
"""
# node 2's finished reads node 1's allocation (JSON values: lists read as tuples) and copies it
READ_OTHER = """
def finished(state, memory):
    goal = state.node(1).memory["goal"]
    memory["copy"] = goal
    memory["n1"] = dict(state.node(1).memory)["n"]
    return (goal["0"] == (4.0, 3.5) and goal == {"0": [4.0, 3.5], "1": [2, 3]}
            and state.node(2).points == ((6.0, 1.0),) and state.node(3).memory == {}
            and len(state.node(3).memory) == 0 and state.node(0).points == ())
"""


def test_a_node_reads_its_points_and_another_nodes_memory(sb: Sandbox) -> None:
    sb.load("node1.execute", "execute", ALLOCATE, [0, 1], memory_group="node1")
    sb.load("node2.finished", "finished", READ_OTHER, memory_group="node2")
    assert sb.tick(tree_state(1.0, "Running"), ["node1.execute"])["node1.execute"].ok
    # node 1 finishes: its units go, its memory stays readable
    sb.unload("node1.execute")
    state = tree_state(3.0)
    assert sb.dry_run("node2.finished", state).value is True
    assert sb.tick(state, ["node2.finished"])["node2.finished"].value is True
    assert sb.memory("node2.finished") == {"copy": {"0": [4.0, 3.5], "1": [2, 3]}, "n1": 1}
    # node 1 runs again (after a replan): fresh memory, and Idle reads as {}
    sb.load("node1.execute", "execute", ALLOCATE, [0, 1], memory_group="node1")
    probe = "def trigger(state, memory):\n    return state.node(1).memory == {}\n"
    sb.load("probe", "trigger", probe)
    assert sb.tick(tree_state(4.0, "Idle"), ["probe"])["probe"].value is True
    assert sb.tick(tree_state(4.0, "Running"), ["probe"])["probe"].value is True
    sb.tick(tree_state(4.0, "Running"), ["node1.execute"])
    assert sb.tick(tree_state(4.0, "Running"), ["probe"])["probe"].value is False
    for uid in ("node1.execute", "node2.finished", "probe"):
        sb.unload(uid)


@pytest.mark.parametrize(
    "write",
    [
        'state.node(1).memory["goal"] = 1',
        'state.node(1).memory["goal"]["0"] = 1',
        'del state.node(1).memory["goal"]',
        'dict.update(state.node(1).memory, {"goal": 1})',
        "state.node(1).memory.clear()",
        'state.node(1).memory["goal"]["0"].append(1)',
    ],
)
def test_another_nodes_memory_cannot_be_changed(sb: Sandbox, write: str) -> None:
    sb.load("node1.execute", "execute", ALLOCATE, [0, 1], memory_group="node1")
    sb.tick(tree_state(1.0, "Running"), ["node1.execute"])
    source = f"def finished(state, memory):\n    {write}\n    return True\n"
    sb.load("node2.finished", "finished", source, memory_group="node2")
    result = sb.tick(tree_state(1.0, "Running"), ["node2.finished"])["node2.finished"]
    assert result.status == "error" and result.error in ("TypeError", "AttributeError")
    assert sb.memory("node1.execute") == {"goal": {"0": [4.0, 3.5], "1": [2, 3]}, "n": 1}
    for uid in ("node1.execute", "node2.finished"):
        sb.unload(uid)


def test_points_and_finished_memories_survive_a_worker_restart(world: World) -> None:
    with Sandbox(world, call_budget_s=0.05, tick_deadline_s=0.3) as box:
        box.load("node1.execute", "execute", ALLOCATE, [0, 1], memory_group="node1")
        box.tick(tree_state(1.0, "Running"), ["node1.execute"])
        box.unload("node1.execute")  # the host fetches the memory of a group's last unit
        box.load("node2.finished", "finished", READ_OTHER, memory_group="node2")
        hog = "def trigger(state, memory):\n    n = 10 ** 10\n    return sum(range(n)) > 0\n"
        box.load("hog", "trigger", hog)
        state = tree_state(3.0)
        first = box.pid
        out = box.tick(state, ["hog", "node2.finished"])
        # two restarts: the board named the hog, which was then tried alone and hung again
        assert box.restarts == 2 and box.pid != first and out["hog"].error == "Timeout"
        assert out["node2.finished"].value is True  # run again in the new worker
        assert box.tick(state, ["node2.finished"])["node2.finished"].value is True


# execute goes to A, and once command_done says A is reached, to B; it notes what command_done
# said on its first step, its second step and the step after it returned B
SWITCH = """
def execute(state, lib, memory):
    done = state.robot(0).command_done
    step = memory.get("step", 0)
    memory["step"] = step + 1
    phase = memory.get("phase", 0)
    if step == 0:
        memory["first"] = done
    elif step == 1:
        memory["second"] = done
    if phase == 0 and step > 0 and done:
        memory["phase"] = phase = 1
        memory["switch_saw"] = done
    elif phase == 1 and "after" not in memory:
        memory["after"] = done
    return {0: lib.commands.go_to((1.3, 1.0) if phase == 0 else (1.3, 1.3), speed=0.5)}
"""
SWITCH_FINISHED = """
def finished(state, memory):
    return memory.get("phase") == 1 and "after" in memory and state.robot(0).command_done
"""
# the mission unit reads node 1's memory after the node finished
SWITCH_MISSION = """
def mission_finished(state, memory):
    n = state.node(1)
    m = n.memory
    return (n.status == "Success" and m["first"] is False and m["second"] is False
            and m["switch_saw"] is True and m["after"] is False)
"""


def test_command_done_describes_the_command_in_force_at_the_step(
    world: World, tmp_path: Path
) -> None:
    """command_done is False on a node's first step (it has not commanded the robot yet) and on
    the step after execute returns a new command; on the step execute returns it, the state still
    describes the previous command (here: True, A reached)."""
    tree = {**one_node_tree()}
    tree["children"] = [{**tree["children"][0], "robot_ids": [0]}]
    plan = Plan(tree_from_data(tree))
    plan.add(Unit("node1.execute", "execute", SWITCH, 1))
    plan.add(Unit("node1.finished", "finished", SWITCH_FINISHED, 1))
    plan.add(Unit("mission_finished", "mission_finished", SWITCH_MISSION))
    mission = Mission(id="switch", description="test", world=world, limits={"max_time": 20.0})
    _, record = execute(mission, plan, tmp_path, gif=False)
    assert record["mission_finished"] and record["faults"] == 0
