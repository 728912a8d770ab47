"""Id ranges (issue 13: large teams): every reply field that is a list of ids accepts a range text
(``"0-999"``, ``"0-9, 12, 20-29"``) or a list mixing ids and range texts; malformed ranges are
one-line repair problems; prompts show long id lists as range texts and short ones unchanged."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st

from bt_fixtures import action, composite, paper_tree, paper_tree_data, six_robot_world
from lan2cb.bt import Node, check_tree, parse_tree, render_text, start, tree_from_data
from lan2cb.bt.render import LONG_IDS, compact_ids, ids_text, render_dot, render_mermaid
from lan2cb.errors import ValidationError
from lan2cb.idranges import MAX_RANGE_IDS, IdRangeError, format_ids, parse_ids
from lan2cb.llm import Request, Response, ScriptedProvider
from lan2cb.llm.scripted import load_script
from lan2cb.mission import load_mission
from lan2cb.planner.analysis import MissionAnalyst, parse_dependencies
from lan2cb.planner.codegen import CodeGenerator, has_ranges, node_brief
from lan2cb.planner.dialogue import Dialogue, PlannerStats
from lan2cb.planner.faithful import FaithfulBookkeeper, accept_ready
from lan2cb.prompts import PromptBook
from lan2cb.sandbox.limits import RunLimits
from lan2cb.sandbox.results import CallResult
from lan2cb.world import World, world_from_data

DATASET = Path(__file__).resolve().parent.parent / "data" / "missions"
A01 = DATASET / "A01_visit_gather_enclose"
RANGE_FORM = 'write ids and ranges like "0-9, 12, 20-29"'


def problems(fn: Any, *args: Any) -> list[str]:
    """The problems ``fn(*args)`` raises, as text."""
    with pytest.raises(ValidationError) as info:
        fn(*args)
    return [str(p) for p in info.value.problems]


def big_world(n: int = 1000) -> World:
    """``n`` robots on a grid (ids 0..n-1), two regions, one object."""
    side = int(n**0.5) + 1
    return world_from_data(
        {
            "arena": {"xmin": 0, "xmax": 2 * side + 2, "ymin": 0, "ymax": 2 * side + 2},
            "robots": [
                {"id": i, "position": [1.0 + 2 * (i % side), 1.0 + 2 * (i // side)], "radius": 0.2}
                for i in range(n)
            ],
            "objects": [{"id": 0, "kind": "static", "position": [1.5, 1.5]}],
            "regions": [
                {"id": 0, "name": "r0", "circle": {"center": [3, 3], "radius": 1}},
                {"id": 1, "name": "r1", "circle": {"center": [6, 6], "radius": 1}},
            ],
        }
    )


def big_tree(robots: Any = "0-999") -> Node:
    """One Sequence over one action driving ``robots`` (a range text by default)."""
    return tree_from_data(
        composite("Sequence", 1, "mission", action(2, "visit", robots, region_ids=[0, 1]))
    )


# ---------------------------------------------------------------- parse_ids / format_ids


@pytest.mark.parametrize(
    ("value", "ids"),
    [
        ("0-3", [0, 1, 2, 3]),
        ("0-3, 7", [0, 1, 2, 3, 7]),
        (" 0 - 2 ,5,  8-9 ", [0, 1, 2, 5, 8, 9]),
        ("4..6", [4, 5, 6]),
        ("4–6", [4, 5, 6]),
        ([0, "2-4", 9], [0, 2, 3, 4, 9]),
        (["1", "3-4"], ["1", 3, 4]),  # ids are left for the list validation
        ("5-5", [5]),
    ],
)
def test_parse_ids_expands_range_texts(value: Any, ids: list[Any]) -> None:
    assert parse_ids(value) == ids


@pytest.mark.parametrize("value", [[0, 1, 2], ["0", "1"], "7", [], None, 3, [[0, 1]], [True]])
def test_parse_ids_leaves_values_without_a_range_text(value: Any) -> None:
    assert parse_ids(value) is None


@pytest.mark.parametrize(
    ("value", "message"),
    [
        ("0-x", "'0-x' is not an id range"),
        ("robots 0 to 9", "is not an id range"),
        ("1-", "is not an id range"),
        ("", "an empty id range text"),
        ("9-3", "'9-3' in '9-3' runs backwards (write 3-9)"),
        ("0-99999999", f"stands for more than {MAX_RANGE_IDS} ids"),
    ],
)
def test_parse_ids_refuses_malformed_texts_readably(value: str, message: str) -> None:
    with pytest.raises(IdRangeError) as info:
        parse_ids(value)
    assert message in str(info.value) and "\n" not in str(info.value)
    assert isinstance(info.value, ValueError)


def test_format_ids() -> None:
    assert format_ids([0, 1, 2, 3, 7]) == "0-3, 7"
    assert format_ids([0, 1, 5, 6, 7]) == "0, 1, 5-7"
    assert format_ids(range(1000)) == "0-999"
    assert format_ids([]) == ""


@given(st.lists(st.integers(min_value=0, max_value=5000), unique=True, max_size=300).map(sorted))
def test_format_then_parse_gives_back_the_ids(ids: list[int]) -> None:
    text = format_ids(ids)
    if len(ids) == 1:
        assert text == str(ids[0]) and parse_ids(text) is None  # a lone id is not a range text
    elif ids:
        assert parse_ids(text) == ids
    else:
        assert text == ""


@given(st.lists(st.integers(min_value=0, max_value=2000), unique=True, min_size=1, max_size=200))
def test_compact_ids_read_back_as_the_same_tree(ids: list[int]) -> None:
    shown = compact_ids(ids)
    if len(ids) <= LONG_IDS:
        assert shown == ids
    tree = tree_from_data(composite("Sequence", 1, "m", action(2, "a", shown)))
    assert tree.children[0].robot_ids == ids


# ---------------------------------------------------------------- trees


@pytest.mark.parametrize("robots", ["0-2", "0, 1, 2", [0, "1-2"], ["0-1", 2], ["0", "1-2"]])
def test_trees_with_range_texts_parse_to_the_tree_with_lists(robots: Any) -> None:
    data = paper_tree_data()
    data["children"][0]["children"][0]["robot_ids"] = robots
    data["children"][0]["children"][0]["region_ids"] = "0-2"
    data["children"][1]["robot_ids"] = "0-5"
    tree = tree_from_data(data)
    assert tree == paper_tree()
    assert check_tree(tree, six_robot_world()) == []
    assert tree.to_data() == paper_tree().to_data()  # stored as plain lists


def test_empty_range_texts_are_empty_lists() -> None:
    data = paper_tree_data()
    data["children"][1]["object_ids"] = ""
    assert tree_from_data(data) == paper_tree()


@pytest.mark.parametrize(
    ("robots", "reason"),
    [
        ("0-x", "'0-x' is not an id range"),
        ([0, "1-"], "'1-' is not an id range"),
        ("2-0", "runs backwards (write 0-2)"),
    ],
)
def test_a_malformed_range_in_a_tree_is_one_line_problem(robots: Any, reason: str) -> None:
    data = paper_tree_data()
    data["children"][1]["robot_ids"] = robots
    (problem,) = problems(tree_from_data, data)
    assert problem.startswith("children[1].robot_ids: ") and reason in problem
    assert "\n" not in problem
    if "backwards" not in reason:
        assert RANGE_FORM in problem


def test_ranges_are_checked_against_the_world_like_lists() -> None:
    data = paper_tree_data()
    data["children"][1]["robot_ids"] = "0-7"
    assert problems(check_tree_raising, data) == [
        "node 5 (task 'enclose region 3'): unknown robot ids 6, 7 (robot ids in the world: "
        "0, 1, 2, 3, 4, 5)"
    ]
    data["children"][1]["robot_ids"] = ["0-5", 3]
    assert problems(check_tree_raising, data) == [
        "node 5 (task 'enclose region 3'): robot id 3 is listed twice"
    ]


def check_tree_raising(data: dict[str, Any]) -> None:
    """Raise the problems of ``data`` checked against the six-robot world."""
    found = check_tree(tree_from_data(data), six_robot_world())
    if found:
        raise ValidationError(found)


def test_true_and_nested_lists_are_still_refused() -> None:
    data = paper_tree_data()
    data["children"][1]["robot_ids"] = [True]
    assert problems(tree_from_data, data) == [
        "children[1].robot_ids[0]: must be an integer id, got true"
    ]
    data["children"][1]["robot_ids"] = "3"  # a lone digit string is not a list
    assert problems(tree_from_data, data)[0].startswith("children[1].robot_ids: ")


def test_many_long_ranges_stop_at_the_limit() -> None:
    data = paper_tree_data()
    data["children"][1]["robot_ids"] = ["0-99999"] * 1000
    (problem,) = problems(tree_from_data, data)
    assert problem == f"children[1].robot_ids: the ranges stand for more than {MAX_RANGE_IDS} ids"


def test_the_tree_schema_documents_range_texts() -> None:
    from lan2cb.bt import tree_json_schema

    prop = tree_json_schema()["$defs"]["Node"]["properties"]["robot_ids"]
    assert {"type": "string"} in prop["anyOf"] and "0-999" in prop["examples"]


# ---------------------------------------------------------------- rendering


def test_a_thousand_robot_tree_renders_its_ids_as_a_range() -> None:
    tree = big_tree()
    assert tree.children[0].robot_ids == list(range(1000))
    assert check_tree(tree, big_world()) == []
    text = render_text(tree, details=True)
    assert "[2] Action visit_points 'visit' (Idle): robots [0-999], regions [0, 1]" in text
    assert "999" in text and "998" not in text
    assert "robots [0-999]" in render_mermaid(tree) and "robots [0-999]" in render_dot(tree)
    assert json.loads(node_brief(tree.children[0])) == {
        "idx": 2, "action_type": "visit_points", "robot_ids": "0-999", "region_ids": [0, 1],
    }  # fmt: skip
    assert tree.to_data()["children"][0]["robot_ids"] == list(range(1000))


def test_long_lists_with_gaps_render_as_ranges_and_read_back() -> None:
    ids = [*range(0, 10), 12, *range(20, 30)]
    assert compact_ids(ids) == "0-9, 12, 20-29"
    assert ids_text(ids) == "0-9, 12, 20-29"
    tree = big_tree(compact_ids(ids))
    assert tree.children[0].robot_ids == ids
    assert "robots [0-9, 12, 20-29]" in render_text(tree)


@pytest.mark.parametrize(
    "ids",
    [[0, 1, 2], list(range(LONG_IDS)), [0, 2, 4, 6, 8, 10, 12, 14, 16, 18], [5]],
)
def test_short_or_gappy_lists_render_as_before(ids: list[int]) -> None:
    assert compact_ids(ids) == ids
    tree = big_tree(ids)
    assert f"robots [{', '.join(map(str, ids))}]" in render_text(tree)
    assert json.loads(node_brief(tree.children[0]))["robot_ids"] == ids
    assert not has_ranges(tree.actions())


def test_the_paper_tree_renders_exactly_as_before() -> None:
    assert render_text(start(paper_tree(), [3, 4])) == (
        "[1] Sequence 'mission' (Running)\n"
        "  [2] Parallel 'visit and gather' (Running)\n"
        "    [3] Action visit_points 'visit regions 0-2' (Running): robots [0, 1, 2], regions [0, 1, 2]\n"
        "    [4] Action visit_points 'gather at region 3' (Running): robots [3, 4, 5], regions [3]\n"
        "  [5] Action visit_points 'enclose region 3' (Idle): robots [0, 1, 2, 3, 4, 5], regions [3]"
    )
    assert node_brief(paper_tree().find(5)) == (
        '{"idx": 5, "action_type": "visit_points", "robot_ids": [0, 1, 2, 3, 4, 5], "region_ids": [3]}'
    )


# ---------------------------------------------------------------- replies and repairs


class Recorder:
    """A scripted provider that records the requests."""

    def __init__(self, *responses: tuple[str, str]) -> None:
        self.inner = ScriptedProvider.from_responses(responses)
        self.requests: list[Request] = []

    @property
    def model(self) -> str:
        return self.inner.model

    def complete(self, request: Request) -> Response:
        self.requests.append(request)
        return self.inner.complete(request)

    def last_prompt(self, stage: str) -> str:
        return [r for r in self.requests if r.stage == stage][-1].messages[-1].content


def reference(stage: str) -> str:
    return next(t for s, t in load_script(A01 / "reference.yaml")[1] if s == stage)


def analyst(llm: Recorder, stats: PlannerStats | None = None) -> MissionAnalyst:
    return MissionAnalyst(Dialogue(llm, PromptBook(), stats or PlannerStats()), load_mission(A01))


def ranged_reference_tree() -> str:
    """A01's reference tree with every id list written as a range text."""
    data = json.loads(reference("tree"))
    stack = [data]
    while stack:
        node = stack.pop()
        for key in ("robot_ids", "region_ids"):
            if node.get(key):
                node[key] = format_ids(node[key], min_run=1)
        stack.extend(node.get("children", []))
    return json.dumps(data)


def test_a_tree_reply_with_ranges_is_the_reference_tree() -> None:
    text = ranged_reference_tree()
    assert '"robot_ids": "' in text
    llm = Recorder(("tree", text))
    assert analyst(llm).tree("mission", {"tasks": []}) == parse_tree(reference("tree"))


def _first_action(data: dict[str, Any], path: str = "") -> tuple[dict[str, Any], str]:
    """The first action of plain tree data (pre-order) and its field path prefix."""
    if data["node_type"] == "Action":
        return data, path
    return _first_action(data["children"][0], f"{path}children[0].")


def test_a_malformed_range_in_a_tree_reply_is_repaired() -> None:
    data = json.loads(reference("tree"))
    node, path = _first_action(data)
    node["robot_ids"] = "0-two"
    llm = Recorder(("tree", json.dumps(data)), ("repair_tree", ranged_reference_tree()))
    stats = PlannerStats()
    tree = analyst(llm, stats).tree("mission", {"tasks": []})
    assert tree == parse_tree(reference("tree")) and (stats.errors, stats.repairs) == (1, 1)
    prompt = llm.last_prompt("repair_tree")
    assert f"{path}robot_ids: '0-two' is not an id range: {RANGE_FORM}" in prompt.splitlines()[1]


def test_dependency_replies_accept_ranges() -> None:
    text = json.dumps(
        {
            "tasks": [
                {"id": 1, "robots": "0-499", "description": "a"},
                {"id": 2, "robots": [500, "501-999"]},
                {"id": 3, "robots": [0, 1]},
                {"id": 4, "robots": "all of them"},  # a free field: kept as written
            ],
            "dependencies": [{"task": 3, "after": "1-2"}, {"task": 4, "after": [1, "2-3"]}],
        }
    )
    data = parse_dependencies(text)
    assert data["tasks"] == [
        {"id": 1, "robots": "0-499", "description": "a"},
        {"id": 2, "robots": "500-999"},
        {"id": 3, "robots": [0, 1]},
        {"id": 4, "robots": "all of them"},
    ]
    assert data["dependencies"] == [{"task": 3, "after": [1, 2]}, {"task": 4, "after": [1, 2, 3]}]
    long = json.dumps({"tasks": [{"id": 1, "robots": list(range(1000))}]})
    assert parse_dependencies(long)["tasks"][0]["robots"] == "0-999"
    huge = json.dumps({"tasks": [{"id": 1, "robots": ["0-99999"] * 50}]})
    assert parse_dependencies(huge)["tasks"][0]["robots"] == ["0-99999"] * 50  # not expanded


def test_a_malformed_range_in_a_dependency_reply_is_repaired() -> None:
    bad = json.dumps(
        {"tasks": [{"id": 1}, {"id": 2}], "dependencies": [{"task": 2, "after": "1-"}]}
    )
    llm = Recorder(("dependencies", bad), ("repair_dependencies", reference("dependencies")))
    stats = PlannerStats()
    analyst(llm, stats).dependencies("mission")
    assert (stats.errors, stats.repairs) == (1, 1)
    prompt = llm.last_prompt("repair_dependencies")
    assert f"dependencies[0].after: '1-' is not an id range: {RANGE_FORM}" in prompt


def test_ready_replies_accept_ranges_and_repair_malformed_ones() -> None:
    tree = paper_tree()
    assert [n.idx for n in accept_ready(tree, '{"ready": "3-4"}')] == [3, 4]
    assert [n.idx for n in accept_ready(tree, '{"ready": [3, "4-4"]}')] == [3, 4]
    llm = Recorder(("ready", '{"ready": "3 to 4"}'), ("repair_ready", '{"ready": [3, 4]}'))
    keeper = FaithfulBookkeeper(Dialogue(llm, PromptBook(), PlannerStats()))
    assert [n.idx for n in keeper.select_ready(tree)] == [3, 4]
    assert f"ready: '3 to 4' is not an id range: {RANGE_FORM}" in llm.last_prompt("repair_ready")


def test_the_prompts_say_id_lists_may_be_ranges() -> None:
    book = PromptBook()
    deps_prompt = book.render("dependencies", world="W", mission="M")
    assert 'Long id lists may be range texts ("robots": "0-499").' in deps_prompt
    tree_prompt = book.render("tree", world="W", mission="M", dependencies="{}", replan=False)
    assert 'long id lists may be range texts ("robot_ids": "0-499")' in tree_prompt


# ---------------------------------------------------------------- the code prompt


class FakeSandbox:
    """Every unit loads and dry-runs fine."""

    packs = ()
    limits = RunLimits()

    def load(self, unit_id: str, kind: str, source: str, robot_ids: Any, **_kw: Any) -> None:
        self.robots = robot_ids

    def dry_run(self, unit_id: str, state: dict[str, Any]) -> CallResult:
        return CallResult(unit_id, "ok", value=False)

    def unload(self, unit_id: str) -> None:
        pass


UNITS = (
    "\n".join(
        f"```python\n# node 2 {kind}\ndef {kind}(state, {'lib, ' if kind == 'execute' else ''}memory):\n"
        f"    return {{}}\n```"
        for kind in ("execute", "finished")
    )
    + "\n```python\n# mission_finished\ndef mission_finished(state, memory):\n    return False\n```"
)


def code_prompt(tree: Node) -> str:
    """The code prompt of ``tree``'s first action (the mission unit included)."""
    llm = Recorder(("code", UNITS))
    gen = CodeGenerator(Dialogue(llm, PromptBook(), PlannerStats()), "mission", "world",
                        FakeSandbox())  # type: ignore[arg-type]  # fmt: skip
    units = gen.units_for(tree, tree.actions()[:1], {"time": 0.0})
    assert sorted(u.unit_id for u in units) == sorted(
        ["mission_finished", "node2.execute", "node2.finished"]
    )
    return llm.last_prompt("code")


def test_the_code_prompt_of_a_thousand_robots_shows_the_range_once_each() -> None:
    prompt = code_prompt(big_tree())
    assert "robots [0-999]" in prompt and '"robot_ids": "0-999"' in prompt
    assert "998" not in prompt and "1, 2, 3" not in prompt
    assert 'Ids written "a-b" are ranges' in prompt and "state.node(idx).robot_ids" in prompt


def test_the_code_prompt_of_a_small_team_is_unchanged() -> None:
    prompt = code_prompt(big_tree([0, 1, 2]))
    assert "robots [0, 1, 2]" in prompt and '"robot_ids": [0, 1, 2]' in prompt
    assert "ranges" not in prompt
