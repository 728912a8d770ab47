"""Deterministic behavior tree semantics: ready actions, starting, finishing, replans."""

from __future__ import annotations

import itertools
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from bt_fixtures import action, composite, paper_tree, paper_tree_data
from lan2cb.bt import (
    Node,
    finish_action,
    finish_composite,
    is_done,
    merge_statuses,
    ready_actions,
    replace_subtree,
    settle,
    start,
    tree_from_data,
)
from lan2cb.errors import ValidationError


def ready(tree: Node) -> list[int]:
    return [n.idx for n in ready_actions(tree)]


def statuses(tree: Node) -> dict[int, str]:
    return {n.idx: n.status for n in tree.iter_nodes()}


def error(fn: Any, *args: Any) -> str:
    with pytest.raises(ValidationError) as info:
        fn(*args)
    return str(info.value)


def test_sequence_runs_children_in_order() -> None:
    tree = tree_from_data(
        composite("Sequence", 1, "s", action(2, "a", [0]), action(3, "b", [0]), action(4, "c", [0]))
    )
    assert ready(tree) == [2]
    tree = start(tree, [2])
    assert statuses(tree) == {1: "Running", 2: "Running", 3: "Idle", 4: "Idle"}
    assert ready(tree) == [2]
    tree = finish_action(tree, 2)
    assert ready(tree) == [3] and tree.status == "Running"
    tree = finish_action(start(tree, [3]), 3)
    tree = finish_action(tree, 4)
    assert statuses(tree) == {1: "Success", 2: "Success", 3: "Success", 4: "Success"}
    assert is_done(tree) and ready(tree) == []


def test_parallel_succeeds_when_all_children_finish() -> None:
    tree = tree_from_data(
        composite("Parallel", 1, "p", action(2, "a", [0]), action(3, "b", [1]), action(4, "c", [2]))
    )
    assert ready(tree) == [2, 3, 4]
    tree = start(tree, [2, 3, 4])
    tree = finish_action(finish_action(tree, 3), 2)
    assert ready(tree) == [4] and tree.status == "Running" and not is_done(tree)
    tree = finish_action(tree, 4)
    assert tree.status == "Success" and is_done(tree)


def test_paper_example_parallel_inside_sequence() -> None:
    tree = paper_tree()
    assert ready(tree) == [3, 4]
    tree = start(tree, [3, 4])
    assert statuses(tree) == {1: "Running", 2: "Running", 3: "Running", 4: "Running", 5: "Idle"}
    tree = finish_action(tree, 4)
    assert ready(tree) == [3] and tree.find(2).status == "Running"
    tree = finish_action(tree, 3)
    assert tree.find(2).status == "Success" and ready(tree) == [5]
    assert tree.find(5).status == "Idle" and not is_done(tree)
    tree = finish_action(start(tree, [5]), 5)
    assert statuses(tree) == dict.fromkeys(range(1, 6), "Success") and is_done(tree)


def test_failure_counts_as_finished_and_marks_the_composite() -> None:
    tree = start(paper_tree(), [3, 4])
    tree = finish_action(tree, 3, success=False)
    tree = finish_action(tree, 4)
    assert tree.find(2).status == "Failure"
    assert ready(tree) == [5] and tree.status == "Running"
    tree = finish_action(start(tree, [5]), 5)
    assert tree.status == "Failure" and is_done(tree)


def test_composite_finish_fails_unfinished_descendants() -> None:
    tree = start(paper_tree(), [3, 4])
    tree = finish_action(tree, 3)
    tree = finish_composite(tree, 2)
    assert statuses(tree) == {1: "Running", 2: "Success", 3: "Success", 4: "Failure", 5: "Idle"}
    assert ready(tree) == [5]
    done = finish_composite(tree, 1)
    assert statuses(done) == {1: "Success", 2: "Success", 3: "Success", 4: "Failure", 5: "Failure"}
    assert is_done(done)


def test_composite_finished_before_its_turn_is_skipped() -> None:
    tree = tree_from_data(
        composite(
            "Sequence",
            1,
            "s",
            action(2, "a", [0]),
            composite("Parallel", 3, "p", action(4, "b", [1]), action(5, "c", [2])),
        )
    )
    tree = finish_composite(start(tree, [2]), 3)
    assert statuses(tree) == {1: "Running", 2: "Running", 3: "Success", 4: "Failure", 5: "Failure"}
    assert ready(tree) == [2]
    assert finish_action(tree, 2).status == "Success"


def test_functions_never_change_their_input() -> None:
    tree = paper_tree()
    snapshot = tree.model_copy(deep=True)
    started = start(tree, [3, 4])
    finish_action(started, 3)
    finish_composite(started, 2)
    merge_statuses(started, tree)
    replace_subtree(started, 5, Node.model_validate(action(6, "x", [0])))
    settle(started)
    assert tree == snapshot
    assert statuses(started)[1] == "Running"


def test_bad_requests_name_the_node() -> None:
    tree = start(paper_tree(), [3])
    assert start(tree, [3]) == tree
    assert error(start, tree, [5]) == (
        "node 5 (task 'enclose region 3'): cannot start: not ready (an earlier step of a Sequence "
        "is not)"
    )
    assert error(start, tree, [2]) == (
        "node 2 (task 'visit and gather'): only actions are started; this is a Parallel node"
    )
    assert error(start, tree, [42]) == "node 42: no node with this idx in the tree"
    done = finish_action(tree, 3)
    assert error(finish_action, done, 3) == (
        "node 3 (task 'visit regions 0-2'): is already finished (Success)"
    )
    assert error(start, done, [3]) == (
        "node 3 (task 'visit regions 0-2'): cannot start: not ready (it is finished)"
    )
    assert error(finish_action, tree, 5) == (
        "node 5 (task 'enclose region 3'): cannot finish: not ready (an earlier step of a "
        "Sequence is not)"
    )
    assert error(finish_action, tree, 2) == (
        "node 2 (task 'visit and gather'): is a Parallel node: finish it with finish_composite"
    )
    assert error(finish_composite, tree, 4) == (
        "node 4 (task 'gather at region 3'): is an Action node: finish it with finish_action"
    )
    assert error(finish_composite, finish_composite(tree, 2), 2) == (
        "node 2 (task 'visit and gather'): is already finished (Success)"
    )


def test_replace_subtree_after_a_replan() -> None:
    tree = finish_action(start(paper_tree(), [3, 4]), 3)
    new = tree_from_data(
        composite(
            "Sequence", 6, "gather then hold", action(7, "gather", [3]), action(8, "hold", [4])
        )
    )
    out = replace_subtree(tree, 4, new)
    assert [n.idx for n in out.iter_nodes()] == [1, 2, 3, 6, 7, 8, 5]
    assert ready(out) == [7] and out.find(2).status == "Running"
    finished = tree_from_data(
        {**action(9, "already there", [3, 4, 5]), "status": "Success"},
    )
    out = replace_subtree(tree, 4, finished)
    assert out.find(2).status == "Success" and ready(out) == [5]
    assert replace_subtree(tree, 1, new) == new
    assert "duplicate idx 3" in error(
        replace_subtree, tree, 4, Node.model_validate(action(3, "dup", [3]))
    )
    assert error(replace_subtree, tree, 77, new) == "node 77: no node with this idx in the tree"


def test_merge_statuses_keeps_finished_work() -> None:
    old = finish_action(start(paper_tree(), [3, 4]), 3)
    data = paper_tree_data()
    data["children"][0]["children"].append(action(6, "visit region 3 too", [5], region_ids=[3]))
    data["children"][0]["children"][1]["robot_ids"] = [3, 4]
    data["children"][1]["task_name"] = "enclose region 3 tightly"
    new = tree_from_data(data)
    merged = merge_statuses(old, new)
    assert statuses(merged) == {
        1: "Running",
        2: "Running",
        3: "Success",
        4: "Idle",
        6: "Idle",
        5: "Idle",
    }
    assert ready(merged) == [4, 6]
    kept = merge_statuses(old, new, keep_running=True)
    assert kept.find(4).status == "Running"
    assert merged.find(4).robot_ids == [3, 4]


def test_merge_reopens_a_finished_composite_that_got_new_work() -> None:
    old = finish_action(finish_action(start(paper_tree(), [3, 4]), 3), 4)
    assert old.find(2).status == "Success"
    data = paper_tree_data()
    data["children"][0]["children"].append(action(6, "one more visit", [5]))
    merged = merge_statuses(old, tree_from_data(data))
    assert merged.find(2).status == "Running" and ready(merged) == [6]
    renamed = paper_tree_data()
    renamed["children"][0]["children"][0]["task_name"] = "visit regions again"
    merged = merge_statuses(old, tree_from_data(renamed))
    assert merged.find(3).status == "Idle" and merged.find(4).status == "Success"
    assert ready(merged) == [3]


def test_settle_repairs_statuses_written_by_hand() -> None:
    data = paper_tree_data()
    data["status"] = "Success"
    data["children"][0]["status"] = "Idle"
    for child in data["children"][0]["children"]:
        child["status"] = "Success"
    tree = settle(tree_from_data(data))
    assert statuses(tree) == {1: "Running", 2: "Success", 3: "Success", 4: "Success", 5: "Idle"}
    assert ready(tree) == [5]


# ---------------------------------------------------------------- property tests

SHAPES = st.recursive(
    st.just("A"),
    lambda kids: st.tuples(
        st.sampled_from(["Sequence", "Parallel"]), st.lists(kids, min_size=1, max_size=4)
    ),
    max_leaves=18,
)


def build(shape: Any) -> Node:
    """A tree of ``shape`` with idx numbered in pre-order from 0."""
    counter = iter(range(10_000))

    def to_data(s: Any) -> dict[str, Any]:
        idx = next(counter)
        if s == "A":
            return action(idx, f"a{idx}", [idx % 3])
        kind, kids = s
        return {
            "idx": idx,
            "node_type": kind,
            "task_name": f"c{idx}",
            "children": [to_data(k) for k in kids],
        }

    return tree_from_data(to_data(shape))


def check_invariants(tree: Node) -> None:
    for node in tree.iter_nodes():
        chain = tree.ancestors(node.idx)
        if node.status == "Running":
            assert all(a.status == "Running" for a in chain)
        if not node.is_action and node.is_finished:
            assert all(c.is_finished for c in node.children)
    for node in ready_actions(tree):
        chain = [*tree.ancestors(node.idx), node]
        for parent, child in itertools.pairwise(chain):
            assert not parent.is_finished
            if parent.node_type == "Sequence":
                before = parent.children[: parent.children.index(child)]
                assert all(c.is_finished for c in before)


@settings(
    max_examples=120, derandomize=True, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
@given(shape=SHAPES, data=st.data())
def test_finishing_ready_actions_always_terminates(shape: Any, data: st.DataObject) -> None:
    tree = build(shape)
    n_actions = len(tree.actions())
    finished: list[int] = []
    for _ in range(n_actions):
        if is_done(tree):
            break
        check_invariants(tree)
        candidates = ready(tree)
        assert candidates, "a tree that is not done must have a ready action"
        idle = [n.idx for n in ready_actions(tree) if n.status == "Idle"]
        tree = start(tree, data.draw(st.lists(st.sampled_from(idle), unique=True)) if idle else [])
        pick = data.draw(st.sampled_from(candidates))
        tree = finish_action(tree, pick, success=data.draw(st.booleans()))
        finished.append(pick)
    assert is_done(tree)
    check_invariants(tree)
    assert sorted(finished) == sorted(a.idx for a in tree.actions())
    for node in tree.iter_nodes():
        if not node.is_action:
            ok = all(c.status == "Success" for c in node.children)
            assert node.status == ("Success" if ok else "Failure")


@settings(
    max_examples=120, derandomize=True, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
@given(shape=SHAPES, data=st.data())
def test_mixing_composite_finishes_finishes_each_action_once(
    shape: Any, data: st.DataObject
) -> None:
    tree = build(shape)
    steps = 0
    ended: dict[int, str] = {}
    while not is_done(tree):
        steps += 1
        assert steps <= len(list(tree.iter_nodes()))
        check_invariants(tree)
        idle = [n.idx for n in ready_actions(tree) if n.status == "Idle"]
        if idle:
            tree = start(tree, data.draw(st.lists(st.sampled_from(idle), unique=True)))
        active = {a.idx for n in ready_actions(tree) for a in tree.ancestors(n.idx)}
        if active and data.draw(st.booleans()):
            tree = finish_composite(tree, data.draw(st.sampled_from(sorted(active))))
        else:
            tree = finish_action(tree, data.draw(st.sampled_from(ready(tree))))
        for node in tree.iter_nodes():
            if node.is_finished:
                assert ended.setdefault(node.idx, node.status) == node.status
    check_invariants(tree)
    assert all(node.is_finished for node in tree.iter_nodes())
    assert set(ended) == {n.idx for n in tree.iter_nodes()}
