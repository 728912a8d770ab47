"""Behavior tree model, parsing of LLM-style text, checks against a world, and rendering."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bt_fixtures import action, composite, paper_tree, paper_tree_data, six_robot_world
from lan2cb.bt import (
    Node,
    can_run_together,
    check_structure,
    check_tree,
    load_tree,
    parse_tree,
    render_dot,
    render_mermaid,
    render_text,
    save_tree,
    start,
    tree_from_data,
    tree_json_schema,
    validate_tree,
)
from lan2cb.errors import ValidationError


def parse_problems(text: str) -> list[str]:
    with pytest.raises(ValidationError) as info:
        parse_tree(text)
    return [str(p) for p in info.value.problems]


def data_problems(data: Any) -> list[str]:
    with pytest.raises(ValidationError) as info:
        tree_from_data(data)
    return [str(p) for p in info.value.problems]


def tree_problems(data: dict[str, Any]) -> list[str]:
    return [str(p) for p in check_tree(tree_from_data(data), six_robot_world())]


# ---------------------------------------------------------------- parsing text


def test_parse_bare_fenced_prose_and_wrapped() -> None:
    body = json.dumps(paper_tree_data())
    expected = paper_tree()
    assert parse_tree(body) == expected
    assert parse_tree(f"Here is the tree:\n```json\n{body}\n```\nThat is all.") == expected
    assert (
        parse_tree(f"Sure! The plan {{draft}} is below.\n{body}\nHope it helps {{:}}") == expected
    )
    assert parse_tree(json.dumps({"behavior_tree": paper_tree_data()})) == expected
    assert parse_tree("```\n" + json.dumps({"root": paper_tree_data()}) + "\n```") == expected


def test_parse_prefers_the_json_fence_and_skips_other_blocks() -> None:
    text = (
        "Dependencies:\n```text\n[1], [2] -> [3]\n```\n"
        "Tree:\n```json\n" + json.dumps(paper_tree_data(), indent=2) + "\n```"
    )
    assert parse_tree(text) == paper_tree()


def test_a_tree_like_object_wins_over_an_earlier_other_object() -> None:
    text = 'Analysis: {"dependencies": "[1], [2] -> [3]"}\nTree: ' + json.dumps(paper_tree_data())
    assert parse_tree(text) == paper_tree()
    assert parse_problems('{"dependencies": "[1] -> [2]"}') == [
        "expected the root node (an object with 'idx', 'node_type', 'task_name', ...) or "
        "{\"behavior_tree\": {...}}; got an object with keys 'dependencies'"
    ]


def test_braces_and_quotes_inside_strings() -> None:
    data = paper_tree_data()
    data["task_name"] = 'mission {"a": }} [['
    data["children"][1]["hints"] = 'use "lib.goals" {fast} \\ }'
    tree = parse_tree("prose first\n" + json.dumps(data) + "\n{not json}")
    assert tree.task_name == 'mission {"a": }} [['
    assert tree.find(5).hints == 'use "lib.goals" {fast} \\ }'


def test_invalid_json_names_line_column_and_excerpt() -> None:
    text = 'The tree:\n{"idx": 1,\n "node_type": "Action",, "task_name": "x"}'
    assert parse_problems(text) == [
        "line 3, column 24: invalid JSON: Expecting property name enclosed in double quotes, "
        'near \'"node_type": "Action",, "task_name": "x"}\''
    ]


def test_truncated_response_and_missing_object() -> None:
    text = '```json\n{"idx": 1, "node_type": "Sequence", "children": [{"idx": 2'
    assert parse_problems(text) == [
        "line 2, column 1: the JSON object opened here is never closed (is the response truncated?)"
    ]
    assert parse_problems("I cannot help with that.") == ["no JSON object found in the response"]
    assert parse_problems(json.dumps([paper_tree_data()])) == [
        "expected one JSON object (the root node), got a JSON array"
    ]


def test_nested_field_errors_name_the_path() -> None:
    data = paper_tree_data()
    del data["children"][0]["children"][1]["action_type"]
    data["children"][1]["node_type"] = "Selector"
    assert parse_problems(json.dumps(data)) == [
        "children[0].children[1].action_type: required for Action nodes",
        "children[1].node_type: must be 'Parallel', 'Sequence' or 'Action' (got 'Selector')",
    ]


def test_structural_rules_messages() -> None:
    leaf = action(2, "a", [0])
    assert data_problems(composite("Sequence", 1, "s")) == [
        "children: a Sequence node needs at least one child"
    ]
    assert data_problems({**action(1, "a", [0]), "children": [leaf]}) == [
        "children: an Action node has no children (group actions under a Sequence or Parallel)"
    ]
    assert data_problems({**composite("Parallel", 1, "p", leaf), "robot_ids": [0]}) == [
        "robot_ids: only Action nodes have robot_ids; this is a Parallel node "
        "(put them on its Action children)"
    ]
    assert data_problems({**composite("Parallel", 1, "p", leaf), "action_type": "herd"}) == [
        "action_type: only Action nodes have an action_type; this is a Parallel node (got 'herd')"
    ]
    assert data_problems(composite("Sequence", 1, "s", {**leaf, "robot": [1]})) == [
        "children[0].robot: unknown field (did you mean 'robot_ids'?)"
    ]
    assert data_problems(composite("Sequence", 1, "s", leaf, action(2, "b", [1]))) == [
        "node 2 (task 'b'): duplicate idx 2 (also task 'a'); every node needs its own idx"
    ]


def test_rejects_non_objects_and_foreign_objects() -> None:
    assert data_problems([1, 2]) == ["expected a JSON object (the root node), got an array"]
    assert data_problems({"plan": "x", "steps": []}) == [
        "expected the root node (an object with 'idx', 'node_type', 'task_name', ...) or "
        "{\"behavior_tree\": {...}}; got an object with keys 'plan', 'steps'"
    ]
    deep: dict[str, Any] = action(100, "leaf", [0])
    for i in range(60):
        deep = composite("Sequence", i, "s", deep)
    assert data_problems(deep) == ["the tree is nested more than 40 levels deep"]
    with pytest.raises(ValidationError):
        parse_tree(None)  # type: ignore[arg-type]


def test_llm_leniency_nulls_lists_and_case() -> None:
    data = composite(
        "sequence",
        1,
        "m",
        {
            **action(2, "a", [0]),
            "action_type": "Visit Points",
            "status": None,
            "constraints": ["max speed 0.5 m/s", "avoid region 1"],
            "hints": None,
            "object_ids": None,
            "points": None,
        },
    )
    data["status"] = "running"
    data["robot_ids"] = None
    tree = tree_from_data(data)
    a = tree.find(2)
    assert (tree.node_type, tree.status, a.action_type, a.status) == (
        "Sequence",
        "Running",
        "visit_points",
        "Idle",
    )
    assert a.constraints == "max speed 0.5 m/s; avoid region 1"
    assert (a.hints, a.object_ids, a.points, tree.robot_ids) == ("", [], [], [])


def test_round_trip_json_file_and_schema(tmp_path: Path) -> None:
    tree = start(paper_tree(), [3])
    path = tmp_path / "plan" / "bt.json"
    save_tree(tree, path)
    assert load_tree(path) == tree
    data = json.loads(path.read_text())
    assert "robot_ids" not in data and data["children"][1]["robot_ids"] == [0, 1, 2, 3, 4, 5]
    assert tree_from_data(json.loads(tree.to_json(indent=None))) == tree
    schema = tree_json_schema()
    node = schema["$defs"]["Node"]
    assert node["additionalProperties"] is False
    assert set(node["properties"]) == set(Node.model_fields)
    assert node["properties"]["status"]["enum"] == ["Idle", "Running", "Success", "Failure"]


def test_load_tree_errors_name_the_file(tmp_path: Path) -> None:
    path = tmp_path / "bt.json"
    path.write_text('{"idx": 1,\n  "node_type": }')
    with pytest.raises(ValidationError) as info:
        load_tree(path)
    assert str(info.value) == (
        f'{path}: line 2, column 16: invalid JSON: Expecting value, near \'idx": 1, "node_type": }}\''
    )
    with pytest.raises(ValidationError, match="file not found"):
        load_tree(tmp_path / "missing.json")


def test_tree_helpers() -> None:
    tree = paper_tree()
    assert [n.idx for n in tree.iter_nodes()] == [1, 2, 3, 4, 5]
    assert [n.idx for n in tree.actions()] == [3, 4, 5]
    assert tree.find(4).task_name == "gather at region 3"
    assert tree.get(99) is None
    assert tree.parent_of(4) is tree.find(2)
    assert tree.parent_of(1) is None
    assert [n.idx for n in tree.ancestors(4)] == [1, 2]
    assert tree.find(3).label == "node 3 (task 'visit regions 0-2')"
    with pytest.raises(KeyError):
        tree.find(99)
    with pytest.raises(KeyError):
        tree.parent_of(99)


# ---------------------------------------------------------------- checks against a world


def test_paper_tree_is_sound() -> None:
    assert check_tree(paper_tree(), six_robot_world()) == []
    assert validate_tree(paper_tree(), six_robot_world()) == paper_tree()


def test_unknown_ids_and_points_outside_the_arena() -> None:
    data = composite(
        "Sequence",
        1,
        "m",
        action(2, "visit regions", [0, 7], region_ids=[1, 9], object_ids=[0, 5]),
        action(3, "visit points", [1, 1], points=[[1, 1], [13, 2.5]]),
        action(4, "idle", []),
    )
    assert tree_problems(data) == [
        "node 2 (task 'visit regions'): unknown robot id 7 (robot ids in the world: 0, 1, 2, 3, 4, 5)",
        "node 2 (task 'visit regions'): unknown object id 5 (object ids in the world: 0, 1)",
        "node 2 (task 'visit regions'): unknown region id 9 (region ids in the world: 0, 1, 2, 3)",
        "node 3 (task 'visit points'): robot id 1 is listed twice",
        "node 3 (task 'visit points'): point 1 (13, 2.5) is outside the arena (x 0..12, y 0..8)",
        "node 4 (task 'idle'): an action needs robot_ids: the robots it controls",
    ]


def test_hold_and_trace_path_actions() -> None:
    data = composite(
        "Sequence",
        1,
        "m",
        action(2, "stay", [0, 1], action_type="Hold"),
        action(3, "stay there", [2], action_type="hold", points=[[1, 1]]),
        action(4, "draw", [3], action_type="trace-path", points=[[1, 1], [2, 2], [3, 1]]),
        action(5, "short", [4], action_type="trace path", points=[[1, 1]]),
        action(6, "nobody", [], action_type="hold"),
    )
    tree = tree_from_data(data)
    kinds = ["hold", "hold", "trace_path", "trace_path", "hold"]
    assert [n.action_type for n in tree.actions()] == kinds
    assert tree_problems(data) == [
        "node 5 (task 'short'): a trace_path action needs at least 2 points: the path, in order "
        "(it has 1)",
        "node 6 (task 'nobody'): an action needs robot_ids: the robots it controls",
    ]
    schema = json.dumps(tree_json_schema())
    assert '"hold"' in schema and '"trace_path"' in schema


def test_many_bad_ids_or_points_of_one_action_are_one_problem_each_kind() -> None:
    many = action(
        2,
        "v",
        [0, 0, 1, 1, *range(6, 1006)],
        region_ids=[7, 8],
        points=[[20, i] for i in range(50)],
    )
    assert tree_problems(composite("Sequence", 1, "m", many)) == [
        "node 2 (task 'v'): unknown robot ids 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17 and 988 "
        "more ids (robot ids in the world: 0, 1, 2, 3, 4, 5)",
        "node 2 (task 'v'): robot ids 0, 1 are listed twice",
        "node 2 (task 'v'): unknown region ids 7, 8 (region ids in the world: 0, 1, 2, 3)",
        "node 2 (task 'v'): points 0 (20, 0), 1 (20, 1), 2 (20, 2), 3 (20, 3), 4 (20, 4), 5 (20, 5), "
        "6 (20, 6), 7 (20, 7), 8 (20, 8), 9 (20, 9), 10 (20, 10), 11 (20, 11) and 38 more points "
        "are outside the arena (x 0..12, y 0..8)",
    ]


def test_structure_checks_catch_trees_edited_in_code() -> None:
    tree = paper_tree()
    leaf = tree.find(3).model_copy()
    tree.find(2).children = []
    tree.find(5).children = [leaf]
    tree.find(5).action_type = None
    assert [str(p) for p in check_structure(tree)] == [
        "node 2 (task 'visit and gather'): a Parallel node needs at least one child",
        "node 5 (task 'enclose region 3'): an Action node cannot have children",
        "node 5 (task 'enclose region 3'): an Action node needs an action_type",
    ]
    tree = paper_tree()
    tree.find(4).idx = 3
    assert [str(p) for p in check_structure(tree)] == [
        "node 3 (task 'gather at region 3'): duplicate idx 3 (also task 'visit regions 0-2'); "
        "every node needs its own idx"
    ]
    with pytest.raises(ValidationError, match="duplicate idx 3"):
        validate_tree(tree)


def test_robot_in_two_branches_of_a_parallel_is_rejected() -> None:
    data = paper_tree_data()
    data["children"][0]["children"][1]["robot_ids"] = [2, 3]
    assert tree_problems(data) == [
        "node 4 (task 'gather at region 3'): robot 2 is also driven by node 3 (task 'visit "
        "regions 0-2'), which can run at the same time (both under Parallel node 2 (task 'visit "
        "and gather')); a robot can follow one action at a time: order them with a Sequence or "
        "give them different robots"
    ]


def test_same_robot_in_sequence_steps_is_fine_but_not_across_a_nested_parallel() -> None:
    ok = composite("Sequence", 1, "m", action(2, "a", [0]), action(3, "b", [0]))
    assert tree_problems(ok) == []
    nested = composite(
        "Parallel",
        1,
        "p",
        composite("Sequence", 2, "s", action(3, "a", [0]), action(4, "b", [1])),
        composite("Sequence", 5, "t", action(6, "c", [2]), action(7, "d", [1])),
    )
    problems = tree_problems(nested)
    assert len(problems) == 1 and problems[0].startswith(
        "node 7 (task 'd'): robot 1 is also driven by node 4 (task 'b')"
    )
    tree = tree_from_data(nested)
    assert can_run_together(tree, 4, 7) and can_run_together(tree, 3, 6)
    assert not can_run_together(tree, 3, 4) and not can_run_together(tree, 2, 3)


def test_finished_actions_do_not_clash() -> None:
    data = paper_tree_data()
    data["children"][0]["children"][1]["robot_ids"] = [2, 3]
    data["children"][0]["children"][0]["status"] = "Success"
    assert tree_problems(data) == []


# ---------------------------------------------------------------- rendering


def test_render_text_shows_every_node_with_status() -> None:
    tree = start(paper_tree(), [3, 4])
    tree.find(1).hints = "keep   clear\nof the lake"
    assert render_text(tree, details=True) == (
        "[1] Sequence 'mission' (Running)\n"
        "  | hints: keep clear of the lake\n"
        "  [2] Parallel 'visit and gather' (Running)\n"
        "    [3] Action visit_points 'visit regions 0-2' (Running): robots [0, 1, 2], "
        "regions [0, 1, 2]\n"
        "    [4] Action visit_points 'gather at region 3' (Running): robots [3, 4, 5], "
        "regions [3]\n"
        "  [5] Action visit_points 'enclose region 3' (Idle): robots [0, 1, 2, 3, 4, 5], "
        "regions [3]"
    )


def test_mermaid_and_dot_contain_every_node_and_status() -> None:
    tree = start(paper_tree(), [3])
    tree.find(5).task_name = 'enclose "r3" <fast>'
    mermaid = render_mermaid(tree)
    assert mermaid.startswith("graph TD\n")
    for status, fill in (("Idle", "#e0e0e0"), ("Running", "#90caf9"), ("Success", "#a5d6a7")):
        assert f"classDef {status} fill:{fill}" in mermaid
    assert "classDef Failure fill:#ef9a9a" in mermaid
    assert 'n4("[5] visit_points<br/>enclose #quot;r3#quot; #lt;fast#gt;<br/>Idle' in mermaid
    assert mermaid.count(":::Running") == 3 and mermaid.count(":::Idle") == 2
    assert mermaid.count("-->") == 4
    dot = render_dot(tree)
    assert dot.startswith("digraph behavior_tree {") and dot.endswith("}")
    assert 'label="[5] visit_points\\nenclose \\"r3\\" <fast>\\n(Idle)' in dot
    assert dot.count("->") == 4 and dot.count('fillcolor="#90caf9"') == 3
    for node in tree.iter_nodes():
        assert f"[{node.idx}]" in mermaid and f"[{node.idx}]" in dot


@settings(max_examples=200, derandomize=True, deadline=None)
@given(cut=st.integers(0, 2000), length=st.integers(1, 40), junk=st.text(max_size=8))
def test_damaged_json_gives_problems_not_tracebacks(cut: int, length: int, junk: str) -> None:
    body = json.dumps(paper_tree_data())
    cut %= len(body)
    text = body[:cut] + junk + body[cut + length :]
    try:
        tree = parse_tree(text)
    except ValidationError as err:
        assert err.problems and all(str(p) for p in err.problems)
    else:
        assert isinstance(tree, Node)
