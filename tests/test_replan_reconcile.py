"""Replans that know the tree: a replanned tree is reconciled with the old one by what its nodes
are (bt.reconcile), never by idx alone; the replan requests show the current tree, the situation
now and what fired (the trigger, its time and the node's memory["fired_by"])."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from lan2cb.bt import Node, reconcile, render_text, same_task, start, tree_from_data
from lan2cb.llm import ScriptedProvider
from lan2cb.mission import Limits, Mission
from lan2cb.planner.analysis import compact_json, describe_evidence
from lan2cb.planner.pipeline import run_mission
from lan2cb.runtime.executive import _renumber_units
from lan2cb.runtime.plan import Unit
from lan2cb.runtime.session import read_session
from lan2cb.world import world_from_data


def action(idx: int, name: str, robots: list[int], **kw: Any) -> dict[str, Any]:
    return {"idx": idx, "node_type": "Action", "task_name": name, "action_type": "visit_points",
            "robot_ids": robots, **kw}  # fmt: skip


def seq(idx: int, name: str, *children: dict[str, Any], kind: str = "Sequence",
        status: str = "Idle") -> dict[str, Any]:  # fmt: skip
    return {"idx": idx, "node_type": kind, "task_name": name, "status": status,
            "children": list(children)}  # fmt: skip


def statuses(tree: Node) -> dict[int, tuple[str, str]]:
    return {n.idx: (n.task_name, n.status) for n in tree.iter_nodes()}


def running(data: dict[str, Any]) -> Node:
    tree = tree_from_data(data)
    return start(tree, [n.idx for n in tree.actions() if n.idx == 1])


# -- reconcile ---------------------------------------------------------------------------------


def test_a_new_task_that_reuses_the_stopped_nodes_idx_is_renumbered_and_idle() -> None:
    old = running(seq(0, "mission", action(1, "patrol", [0, 1], trigger_condition="t > 1")))
    new = tree_from_data(seq(0, "mission", action(1, "go to the gate", [0, 1], status="Failure")))
    tree, renumbered = reconcile(old, new, stopped=1)
    assert renumbered == {1: 2}
    assert statuses(tree) == {0: ("mission", "Idle"), 2: ("go to the gate", "Idle")}


def test_a_kept_task_at_another_idx_takes_its_old_idx_and_status() -> None:
    old = tree_from_data(
        seq(0, "mission", action(1, "a", [0], status="Success"), action(2, "b", [1]))
    )
    # the reply moved "a" to idx 7 and wrote it Idle; "b" became idx 1 (taken by "a")
    new = tree_from_data(seq(0, "mission", action(7, "  A ", [0]), action(1, "b", [1])))
    tree, renumbered = reconcile(old, new)
    assert renumbered == {7: 1, 1: 2}
    assert statuses(tree) == {0: ("mission", "Running"), 1: ("  A ", "Success"), 2: ("b", "Idle")}


def test_the_stopped_nodes_match_fails_and_a_running_unchanged_node_keeps_running() -> None:
    data = seq(0, "mission", action(1, "patrol", [0], trigger_condition="fox"),
               action(2, "ring", [1], points=[[1.0, 2.0]]), kind="Parallel")  # fmt: skip
    tree = tree_from_data(data)
    old = start(tree, [1, 2])
    # the reply keeps "patrol" (at idx 3) and "ring" (points as prompts show them), and gives
    # the stopped node's idx to a new task
    reply = seq(5, "mission", action(3, "patrol", [0], trigger_condition="fox", status="Running"),
                action(2, "ring", [1], points=[[1.0000001, 2.0]]), action(1, "chase", [0]),
                kind="Parallel")  # fmt: skip
    new = tree_from_data(reply)
    out, renumbered = reconcile(old, new, stopped=1)
    assert renumbered == {5: 0, 3: 1, 1: 6}  # the root keeps its idx (the roots always match)
    assert statuses(out) == {0: ("mission", "Running"), 1: ("patrol", "Failure"),
                             2: ("ring", "Running"), 6: ("chase", "Idle")}  # fmt: skip
    # a changed field is another task: a node that changed its points starts again
    moved = json.loads(json.dumps(reply))
    moved["children"][1]["points"] = [[1.5, 2.0]]
    out, renumbered = reconcile(old, tree_from_data(moved), stopped=1)
    assert renumbered[2] == 6 and out.find(6).status == "Idle" and out.get(2) is None


def test_composites_match_by_name_and_settle() -> None:
    old = tree_from_data(
        seq(
            0,
            "mission",
            seq(1, "first", action(2, "a", [0], status="Success"), status="Success"),
            seq(3, "then", action(4, "b", [0], status="Success"), status="Success"),
            status="Success",
        )
    )
    # "first" is kept at another idx and done; "then" got a new child: reopened, not done
    new = tree_from_data(
        seq(
            0,
            "mission",
            seq(9, "FIRST", action(2, "a", [0])),
            seq(3, "then", action(4, "b", [0]), action(10, "c", [0])),
        )
    )
    tree, renumbered = reconcile(old, new)
    assert renumbered == {9: 1}
    assert statuses(tree) == {0: ("mission", "Running"), 1: ("FIRST", "Success"),
                              2: ("a", "Success"), 3: ("then", "Running"), 4: ("b", "Success"),
                              10: ("c", "Idle")}  # fmt: skip
    # a renamed composite at an old idx is a new composite: fresh idx (max of both trees + 1)
    other = tree_from_data(seq(0, "mission", seq(1, "another", action(11, "d", [0]))))
    tree, renumbered = reconcile(old, other)
    assert renumbered == {1: 12} and tree.find(12).status == "Idle"
    assert tree.status == "Idle"


def test_a_stopped_status_never_passes_to_another_task_and_fresh_idx_are_deterministic() -> None:
    old = running(seq(0, "m", action(1, "patrol", [0], trigger_condition="x"), action(2, "b", [1])))
    new = tree_from_data(
        seq(0, "m", action(2, "x2", [1]), action(1, "y", [0]), action(3, "z", [0]))
    )
    tree, renumbered = reconcile(old, new, stopped=1)
    assert renumbered == {2: 4, 1: 5}  # pre-order; 3 is free (no old node had it)
    assert all(n.status == "Idle" for n in tree.actions())
    assert [n.idx for n in tree.actions()] == [4, 5, 3]
    assert same_task(old.find(2), tree_from_data(action(9, "B", [1])))


def test_fixed_plan_units_follow_the_renumbering() -> None:
    units = {"node1.execute": Unit("node1.execute", "execute", "src1", 1),
             "node3.finished": Unit("node3.finished", "finished", "src3", 3),
             "mission_finished": Unit("mission_finished", "mission_finished", "m")}  # fmt: skip
    out = _renumber_units(units, {1: 5, 3: 1})
    assert sorted(out) == ["mission_finished", "node1.finished", "node5.execute"]
    assert out["node5.execute"].node == 5 and out["node5.execute"].source == "src1"
    assert out["node1.finished"].memory_group == "node1"


def test_evidence_shows_fired_by_first_and_bounds_the_memory() -> None:
    node = tree_from_data(action(3, "patrol", [0]))
    text = describe_evidence(
        node, {"fired_by": {"objects": [2], "robots": [0, 1]}, "k": "v" * 2000}
    )
    first, second = text.splitlines()
    assert first == 'What made it true (fired_by): {"objects": [2], "robots": [0, 1]}'
    assert second.startswith('Node 3 memory at that step: {"k": "vvv')
    assert second.endswith(" ... (cut)") and len(second) < 700
    assert describe_evidence(node, None) == describe_evidence(node, {}) == ""
    assert compact_json([1, 2]) == "[1, 2]"


# -- end to end: node 1's trigger fires and the new tree reuses idx 1 for a new task ------------

WORLD = {
    "arena": {"xmin": 0, "xmax": 10, "ymin": 0, "ymax": 6},
    "dt": 0.05,
    "robots": [{"id": 0, "position": [1.0, 2.0]}, {"id": 1, "position": [1.0, 4.0]}],
    "objects": [{"id": 2, "kind": "static", "position": [5.0, 5.0]}],
}
TRIGGER = "1 s have passed (the fox is seen)"
STANDARDISED = """MISSION (standardised)

Tasks:
[1] Robots 0-1 patrol the yard until the fox is seen.

Dependencies:
none

Triggers:
- while [1] runs: when the fox is seen, stop [1] and start [2] robots 0-1 go to the gate.

Mission finish condition:
- the robots are at the gate.

Assumptions:
- none
"""
FIRST_TREE = seq(0, "guard the yard",
                 action(1, "patrol the yard", [0, 1], points=[[3.0, 2.0], [3.0, 4.0]],
                        trigger_condition=TRIGGER, finish_condition="never"))  # fmt: skip
# the reply reuses idx 1 (the stopped node's) for a new task, and renames the root
NEW_TREE = seq(0, "go to the gate (the fox was seen)",
               action(1, "go to the gate", [0, 1], points=[[8.0, 2.0], [8.0, 4.0]],
                      finish_condition="both robots at the gate"))  # fmt: skip
FIRST_CODE = """```python
# node 1 execute
def execute(state, lib, memory):
    return {0: lib.commands.go_to((3.0, 2.0), speed=0.3), 1: lib.commands.go_to((3.0, 4.0), speed=0.3)}
```

```python
# node 1 trigger
def trigger(state, memory):
    if state.time > 1.0:
        memory["fired_by"] = {"objects": [2], "robots": [0, 1]}
        return True
    return False
```

```python
# node 1 finished
def finished(state, memory):
    return False
```

```python
# mission_finished
def mission_finished(state, memory):
    return state.root.status == "Success"
```
"""
SECOND_CODE = """```python
# node 2 execute
def execute(state, lib, memory):
    return {0: lib.commands.go_to((8.0, 2.0)), 1: lib.commands.go_to((8.0, 4.0))}
```

```python
# node 2 finished
def finished(state, memory):
    return all(state.robot(i).command_done for i in (0, 1))
```
"""
DEPS = '{"tasks": [{"id": 1, "robots": [0, 1], "description": "patrol"}], "dependencies": []}'
NEW_DEPS = (
    '{"tasks": [{"id": 2, "robots": [0, 1], "description": "go to the gate"}], "dependencies": []}'
)


def test_a_new_task_reusing_the_triggered_idx_runs_and_the_mission_finishes(tmp_path: Path) -> None:
    llm = ScriptedProvider.from_responses([
        ("standardise", STANDARDISED), ("dependencies", DEPS), ("tree", json.dumps(FIRST_TREE)),
        ("code", FIRST_CODE), ("replan", NEW_DEPS), ("tree", json.dumps(NEW_TREE)),
        ("code", SECOND_CODE),
    ])  # fmt: skip
    mission = Mission(id="fox-gate", description="patrol, then the gate",
                      world=world_from_data(WORLD), limits=Limits(max_time=30.0))  # fmt: skip
    outcome, record = run_mission(mission, llm, tmp_path / "run", gif=False)
    assert outcome is not None, record
    assert record["mission_finished"] is True and outcome.stop_reason == "mission_finished"
    events = list(read_session(tmp_path / "run" / "session.jsonl"))
    replan = next(e for e in events if e["event"] == "replan")
    assert replan["renumbered"] == {"1": 2} and replan["fired_by"] == {
        "objects": [2],
        "robots": [0, 1],
    }
    deployed = [e["unit"] for e in events if e["event"] == "deploy"]
    assert "node2.execute" in deployed and "node2.finished" in deployed
    finals = outcome.tree
    assert finals.find(2).task_name == "go to the gate" and finals.find(2).status == "Success"
    assert finals.get(1) is None and finals.status == "Success"
    starts = [e["node"] for e in events if e["event"] == "start"]
    assert starts == [1, 2]

    # the replan requests (dependencies and tree stages) know the tree, now and what fired
    requests = {}
    for e in events:
        if e["event"] == "llm":
            requests.setdefault(e["stage"], []).append(e["request"]["messages"][-1]["content"])
    old_tree = tree_from_data(FIRST_TREE)
    old_tree = start(old_tree, [1])
    shown = render_text(old_tree, details=True)
    fired = '{"objects": [2], "robots": [0, 1]}'
    for text in (requests["replan"][0], requests["tree"][1]):
        assert shown in text
        assert "NOW:\ntime now: " in text and "robot positions now: 0@(" in text
        assert TRIGGER in text and f"What made it true (fired_by): {fired}" in text
    tree_request = requests["tree"][1]
    assert tree_request.startswith("Build the behavior tree of the mission.")
    rule = ("keep every finished or running node you keep exactly as shown (same idx, task_name "
            "and fields); give every new node an idx that no node of the current tree has (the "
            "program renumbers a new node that reuses one)")  # fmt: skip
    assert rule in tree_request and "Free idx values: 2 and up." in tree_request
    first = requests["tree"][0]
    assert "CURRENT TREE" not in first and "fired_by" not in first
