"""Reply validation (issue 10): every JSON reply field the planner reads is checked against a schema;
any shape is accepted or becomes a repair prompt saying what is wrong, never a traceback. Repair
prompts are bounded, truncated replies are repaired, gave-up messages keep the cause."""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import pytest

from bt_fixtures import action, composite, paper_tree, paper_tree_data, six_robot_world
from lan2cb.bt import Node, check_tree, parse_tree, start, tree_from_data
from lan2cb.bt.checks import check_runnable
from lan2cb.bt.parse import MAX_NODES
from lan2cb.errors import ValidationError
from lan2cb.llm import Request, Response, ScriptedProvider
from lan2cb.llm.scripted import load_script
from lan2cb.mission import load_mission
from lan2cb.planner.analysis import (
    MissionAnalyst,
    accept_standardised,
    missing_sections,
    parse_dependencies,
)
from lan2cb.planner.codegen import CodeGenerator
from lan2cb.planner.dialogue import (
    MAX_PROBLEMS,
    MAX_REPAIR_CHARS,
    Dialogue,
    PlannerStats,
    RepairFailed,
    bounded_list,
    problem_text,
)
from lan2cb.planner.faithful import FaithfulBookkeeper, accept_ready, accept_statuses
from lan2cb.planner.replies import DependencyReply, reply_json_schemas
from lan2cb.prompts import PromptBook
from lan2cb.sandbox.limits import RunLimits
from lan2cb.sandbox.results import CallResult

DATASET = Path(__file__).resolve().parent.parent / "data" / "missions"
SLACK = 10
"""The margin on wall-clock bounds (a busy machine); the speed targets themselves are in bench/."""
A01 = DATASET / "A01_visit_gather_enclose"


def problems(fn: Any, *args: Any) -> list[str]:
    with pytest.raises(ValidationError) as info:
        fn(*args)
    return [str(p) for p in info.value.problems]


def deps(tasks: Any, edges: Any = None, **extra: Any) -> str:
    body: dict[str, Any] = {"tasks": tasks, **extra}
    if edges is not None:
        body["dependencies"] = edges
    return json.dumps(body)


# ---------------------------------------------------------------- dependency analysis


def test_sound_dependency_replies_are_accepted_with_ids_as_integers() -> None:
    text = deps(
        [{"id": 1, "robots": [0], "description": "a"}, {"id": "2"}, {"id": 3}],
        [{"task": 3, "after": [1, "2"]}, {"task": "2", "after": None}],
    )
    data = parse_dependencies(f"Here it is:\n```json\n{text}\n```")
    assert data["tasks"][0] == {"id": 1, "robots": [0], "description": "a"}
    assert [t["id"] for t in data["tasks"]] == [1, 2, 3]
    assert data["dependencies"] == [{"task": 3, "after": [1, 2]}, {"task": 2, "after": []}]
    assert parse_dependencies(deps([{"id": 1}]))["dependencies"] == []
    assert parse_dependencies(deps([{"id": 1}], dependencies=None))["dependencies"] == []


@pytest.mark.parametrize(
    ("tasks", "edges", "expected"),
    [
        ([{"id": True}], [], "tasks[0].id: each task needs an integer 'id', got true"),
        ([{"id": 1.0}], [], "tasks[0].id: each task needs an integer 'id', got 1.0"),
        ([{"id": None}], [], "tasks[0].id: each task needs an integer 'id', got null"),
        ([{"name": "fly"}], [], "tasks[0]: each task must be an object with an integer 'id' "
                                "(this one has keys 'name')"),
        ([{"id": 1}, "fly"], [], "tasks[1]: each task must be an object with an integer 'id', "
                                 'got "fly"'),
        ([], [], "tasks: must be a non-empty list of tasks, got []"),
        ({"id": 1}, [], 'tasks: must be a non-empty list of tasks, got {"id": 1}'),
        ([{"id": 1}, {"id": 2}], [{"task": 2, "after": 1}],
         "dependencies[0].after: must be a list of task ids, got 1"),
        ([{"id": 1}, {"id": 2}], [{"task": 2, "after": [[1, 2]]}],
         "dependencies[0].after[0]: task ids must be integers, got [1, 2]"),
        ([{"id": 1}], [{"task": {"id": 1}, "after": [{"id": 1}]}],
         'dependencies[0].task: task ids must be integers, got {"id": 1}'),
        ([{"id": 1}], [{"task": 1, "after": [True]}],
         "dependencies[0].after[0]: task ids must be integers, got true"),
        ([{"id": 1}], [{"after": [1]}], "dependencies[0].task: required field is missing"),
        ([{"id": 1}], ["[1] -> [2]"],
         'dependencies[0]: must be an object {"task": id, "after": [id, ...]}, got "[1] -> [2]"'),
        ([{"id": 1}], "none", 'dependencies: must be a list of {task, after} objects, got "none"'),
        ([{"id": 1}, {"id": 1}], [], "tasks[1].id: duplicate task id 1"),
        ([{"id": 1}], [{"task": 2, "after": [7]}],
         "dependencies[0].task: unknown task id 2 (task ids: 1)"),
    ],
)  # fmt: skip
def test_odd_dependency_replies_name_the_field_and_the_value(
    tasks: Any, edges: Any, expected: str
) -> None:
    assert expected in problems(parse_dependencies, deps(tasks, edges))


def test_every_problem_of_a_reply_is_reported_at_once() -> None:
    found = problems(
        parse_dependencies,
        deps([{"id": True}, {"id": 2}], [{"task": 2, "after": 1}, {"task": "x"}]),
    )
    assert len(found) == 3, found


def test_broken_or_missing_json_is_a_problem_not_a_crash() -> None:
    assert "no JSON object" in problems(parse_dependencies, "I would do task 1 first.")[0]
    assert "invalid JSON" in problems(parse_dependencies, '{"tasks": [{"id": 1},]}')[0]
    assert "got a JSON array" in problems(parse_dependencies, '[{"tasks": []}]')[0]


@pytest.mark.parametrize(
    ("edges", "cycle"),
    [
        ([{"task": 1, "after": [2]}, {"task": 2, "after": [1]}], "[1] -> [2] -> [1]"),
        ([{"task": 2, "after": [1]}, {"task": 3, "after": [2]}, {"task": 1, "after": [3]}],
         "[1] -> [2] -> [3] -> [1]"),
        ([{"task": 3, "after": [3]}], "[3] -> [3]"),
    ],
)  # fmt: skip
def test_a_dependency_cycle_is_a_problem_naming_it(edges: list, cycle: str) -> None:
    found = problems(parse_dependencies, deps([{"id": 1}, {"id": 2}, {"id": 3}], edges))
    assert found == [
        f"dependencies: the dependencies form a cycle: {cycle} (each waits for the next to "
        "finish, so none could ever start); remove one of these edges"
    ]


def test_reply_schemas_are_exported() -> None:
    schemas = reply_json_schemas()
    assert set(schemas) == {"dependencies", "ready", "status"}
    task = schemas["dependencies"]["$defs"]["Task"]
    assert task["properties"]["id"]["type"] == "integer" and task["required"] == ["id"]
    edge = schemas["dependencies"]["$defs"]["Dependency"]
    assert edge["properties"]["after"]["items"]["type"] == "integer"
    assert schemas["ready"]["properties"]["ready"]["items"]["type"] == "integer"
    status = schemas["status"]["properties"]["statuses"]["additionalProperties"]
    assert status["enum"] == ["Idle", "Running", "Success", "Failure"]
    assert DependencyReply.model_validate({"tasks": [{"id": 1}]}).dependencies == []


# ---------------------------------------------------------------- faithful bookkeeping


def test_ready_replies() -> None:
    tree = paper_tree()
    assert [n.idx for n in accept_ready(tree, '{"ready": [3, "4", 3]}')] == [3, 4]
    assert accept_ready(tree, '{"ready": []}') == []
    assert problems(accept_ready, tree, '{"ready": [true, 99, 2]}') == [
        "ready[0]: node idx must be integers, got true",
    ]
    assert problems(accept_ready, tree, '{"ready": [99, 2]}') == [
        "ready[0]: 99 is not a node of the tree (its idx: 1, 2, 3, 4, 5)",
        "ready[1]: 2 is a Parallel node, not an action node",
    ]
    done = start(tree, [3])
    done.find(3).status = "Success"
    assert problems(accept_ready, done, '{"ready": [3]}') == [
        "ready[0]: node 3 is already finished (Success)"
    ]
    assert problems(accept_ready, tree, '{"ready": 3}') == [
        "ready: must be a list of node idx, got 3"
    ]
    assert problems(accept_ready, tree, '{"nodes": [3]}') == ["ready: required field is missing"]


def test_status_replies() -> None:
    tree = start(paper_tree(), [3, 4])
    new = accept_statuses(tree, 3, "Success", '{"statuses": {"3": "success"}}')
    assert new.find(3).status == "Success" and new.find(4).status == "Running"
    # the node that finished gets its outcome even when the reply leaves it out
    assert accept_statuses(tree, 3, "Success", '{"statuses": {}}').find(3).status == "Success"
    bad = [
        ('{"statuses": {"99": "Success"}}',
         "statuses.99: 99 is not a node of the tree (its idx: 1, 2, 3, 4, 5)"),
        ('{"statuses": {"abc": "Success"}}', 'statuses: the keys must be node idx (integers), '
                                            'got "abc"'),
        ('{"statuses": {"3": "Done"}}',
         'statuses.3: must be one of Idle, Running, Success, Failure, got "Done"'),
        ('{"statuses": {"3": true}}',
         "statuses.3: must be a status (Idle, Running, Success, Failure), got true"),
        ('{"statuses": {"3": "Failure"}}', "statuses.3: node 3 has just finished: Success"),
        ('{"statuses": {"4": "Success"}}',
         "statuses.4: action 4 has not finished; only node 3 has"),
        ('{"statuses": [["3", "Success"]]}',
         'statuses: must map node idx to a status ({"3": "Success"}), got [["3", "Success"]]'),
    ]  # fmt: skip
    for reply, expected in bad:
        assert problems(accept_statuses, tree, 3, "Success", reply) == [expected], reply


def test_ready_actions_never_drive_one_robot_twice() -> None:
    """Under --faithful the model picks the ready actions: two that drive one robot (or one that
    drives a robot a running action drives) are refused, whatever the structure says."""
    tree = paper_tree()
    assert problems(accept_ready, tree, '{"ready": [3, 5]}') == [
        "ready[1]: node 5 drives robot 0, which node 3 also drives (it is ready): a robot can "
        "follow one action at a time, so name only one of them"
    ]
    running = start(tree, [3])
    assert problems(accept_ready, running, '{"ready": [5]}') == [
        "ready[0]: node 5 drives robot 0, which node 3 also drives (it is running): a robot can "
        "follow one action at a time, so name only one of them"
    ]
    assert [n.idx for n in accept_ready(running, '{"ready": [3, 4]}')] == [3, 4]


def test_statuses_that_break_the_trees_rules_are_refused() -> None:
    """A status update that sets a finished action back to Idle, beside an unfinished one that
    drives the same robot under a Parallel, is refused like a tree that broke the rule."""
    tree = tree_from_data(composite(
        "Parallel", 1, "all",
        action(2, "first", [0]), action(3, "second", [0]), action(4, "other", [1]),
    ))  # fmt: skip
    tree.find(2).status = "Success"
    tree.find(4).status = "Running"
    found = problems(accept_statuses, tree, 4, "Success", '{"statuses": {"2": "Idle"}}')
    assert len(found) == 1 and "robot 0 is also driven by" in found[0], found
    assert accept_statuses(tree, 4, "Success", '{"statuses": {}}').find(4).status == "Success"


@pytest.mark.parametrize("reply", [
    '{"ready": [' + "7" * 5000 + "]}",
    '{"ready": ["' + "7" * 5000 + '"]}',
    '{"ready": [18446744073709551617]}',
    '{"ready": [1000000001]}',
    '{"ready": [-3]}',
    '{"ready": [1e400]}',
    '{"ready": ' + "[" * 5000 + "]" * 5000 + "}",
    '{"ready": [3], "x": ' + "[" * 150 + "]" * 150 + "}",
])  # fmt: skip
def test_numbers_and_depth_beyond_the_limits_are_problems_not_crashes(reply: str) -> None:
    found = problems(accept_ready, paper_tree(), reply)
    assert len(found) == 1 and len(found[0]) < 300, found


# ---------------------------------------------------------------- trees


@pytest.mark.parametrize("field_name", ["robot_ids", "object_ids", "region_ids"])
def test_true_is_not_an_id_in_a_tree(field_name: str) -> None:
    data = paper_tree_data()
    leaf = data["children"][0]["children"][0]
    leaf[field_name] = [True]
    assert problems(tree_from_data, data) == [
        f"children[0].children[0].{field_name}[0]: must be an integer id, got true"
    ]
    leaf[field_name] = ["1"]
    assert getattr(tree_from_data(data).find(3), field_name) == [1]
    leaf[field_name] = [1.5]
    assert problems(tree_from_data, data) == [
        f"children[0].children[0].{field_name}[0]: must be an integer id, got 1.5"
    ]


def test_a_boolean_idx_is_rejected() -> None:
    data = paper_tree_data()
    data["idx"] = True
    assert problems(tree_from_data, data) == ["idx: must be an integer id, got true"]


def big_parallel(n: int, robots: list[int]) -> dict[str, Any]:
    return composite("Parallel", 0, "all", *(action(i + 1, f"a{i}", robots) for i in range(n)))


def test_an_absurd_tree_is_refused_with_one_problem() -> None:
    ok = big_parallel(MAX_NODES - 1, [0])
    assert len(tree_from_data(ok).children) == MAX_NODES - 1
    started = time.perf_counter()
    found = problems(parse_tree, json.dumps(big_parallel(1000, [0])))
    assert time.perf_counter() - started < 1.0 * SLACK  # refused at once, not checked in full
    assert len(found) == 1 and f"more than {MAX_NODES} nodes" in found[0]


def test_a_robot_shared_by_a_thousand_parallel_actions_is_one_problem() -> None:
    leaves = [
        Node(idx=i + 1, node_type="Action", task_name=f"a{i}", action_type="herd", robot_ids=[0, 1])
        for i in range(1000)
    ]
    tree = Node(idx=0, node_type="Parallel", task_name="all", children=leaves)
    started = time.perf_counter()
    found = [str(p) for p in check_tree(tree, six_robot_world())]
    assert time.perf_counter() - started < 2.0 * SLACK  # not a check per pair of actions
    assert len(found) == 2  # one per shared robot, not 499,500 per robot
    assert found[0].startswith(
        "node 2 (task 'a1'): robot 0 is also driven by node 1 (task 'a0'), node 3 (task 'a2')"
    )
    three = composite("Parallel", 0, "p", *(action(i, f"a{i}", [2]) for i in (1, 2, 3)))
    (problem,) = check_tree(tree_from_data(three), six_robot_world())
    assert str(problem) == (
        "node 2 (task 'a2'): robot 2 is also driven by node 1 (task 'a1'), node 3 (task 'a3'), "
        "which can run at the same time (all under Parallel node 0 (task 'p')); a robot can "
        "follow one action at a time: order them with a Sequence or give them different robots"
    )
    assert "and 994 more actions" in found[0]


def test_a_tree_with_nothing_left_to_run() -> None:
    tree = paper_tree()
    assert check_runnable(tree) == []
    for node in tree.iter_nodes():
        node.status = "Success"
    (problem,) = check_runnable(tree)
    assert problem.reason.startswith("every node of the tree is already finished")
    tree.find(1).status = "Idle"
    assert check_runnable(tree)[0].reason.startswith("every action of the tree")


# ---------------------------------------------------------------- bounded repair prompts


def test_problem_lists_are_capped_and_say_how_many_were_left_out() -> None:
    many = [f"node {i}: robot 0 is also driven by node {i + 1}" for i in range(499_500)]
    text = bounded_list(many)
    lines = text.splitlines()
    assert len(lines) == MAX_PROBLEMS + 1
    assert lines[-1] == f"... and {499_500 - MAX_PROBLEMS} more problems"
    long = bounded_list(["x" * 100_000] * 3)
    assert len(long) < 3 * 600 and "more characters" in long and "more problems" not in long


# ---------------------------------------------------------------- dialogues with the LLM


@dataclass
class Recorder:
    """Wraps a provider: records every request; replies of the stages in ``cut`` come back with
    finish_reason "length" (once per listed stage)."""

    inner: ScriptedProvider
    cut: list[str] = field(default_factory=list)
    requests: list[Request] = field(default_factory=list)

    @property
    def model(self) -> str:
        return self.inner.model

    def complete(self, request: Request) -> Response:
        self.requests.append(request)
        response = self.inner.complete(request)
        if request.stage in self.cut:
            self.cut.remove(request.stage)
            return replace(response, finish_reason="length")
        return response

    def last_prompt(self, stage: str) -> str:
        return [r for r in self.requests if r.stage == stage][-1].messages[-1].content


def reference(stage: str) -> str:
    return next(t for s, t in load_script(A01 / "reference.yaml")[1] if s == stage)


def scripted(*responses: tuple[str, str], cut: list[str] | None = None) -> Recorder:
    return Recorder(ScriptedProvider.from_responses(responses), cut=list(cut or []))


def analyst(llm: Recorder, stats: PlannerStats | None = None) -> MissionAnalyst:
    dialogue = Dialogue(llm, PromptBook(), stats or PlannerStats())
    return MissionAnalyst(dialogue, load_mission(A01))


def test_a_bad_dependencies_reply_is_repaired() -> None:
    bad = '{"tasks": [{"id": true}, {"id": 2}], "dependencies": [{"task": 2, "after": 1}]}'
    llm = scripted(("dependencies", bad), ("repair_dependencies", reference("dependencies")))
    stats = PlannerStats()
    data = analyst(llm, stats).dependencies("mission")
    assert [t["id"] for t in data["tasks"]] == [1, 2, 3]
    assert (stats.errors, stats.repairs) == (1, 1)
    prompt = llm.last_prompt("repair_dependencies")
    assert "tasks[0].id: each task needs an integer 'id', got true" in prompt
    assert "dependencies[0].after: must be a list of task ids, got 1" in prompt


def test_a_dependency_cycle_is_repaired() -> None:
    cycle = deps([{"id": 1}, {"id": 2}], [{"task": 1, "after": [2]}, {"task": 2, "after": [1]}])
    llm = scripted(("dependencies", cycle), ("repair_dependencies", reference("dependencies")))
    analyst(llm).dependencies("mission")
    assert "form a cycle: [1] -> [2] -> [1]" in llm.last_prompt("repair_dependencies")


def test_a_truncated_reply_is_repaired_not_accepted() -> None:
    good = reference("dependencies")
    llm = scripted(("dependencies", good), ("repair_dependencies", good), cut=["dependencies"])
    stats = PlannerStats()
    analyst(llm, stats).dependencies("mission")
    assert (stats.errors, stats.repairs) == (1, 1)
    prompt = llm.last_prompt("repair_dependencies")
    assert "cut off at the output limit" in prompt and "shorter, complete answer" in prompt


def test_a_reply_still_truncated_after_the_repairs_gives_up_saying_so() -> None:
    good = reference("dependencies")
    llm = scripted(
        ("dependencies", good), *[("repair_dependencies", good)] * 2,
        cut=["dependencies", "repair_dependencies", "repair_dependencies"],
    )  # fmt: skip
    with pytest.raises(RepairFailed, match="cut off at the output limit"):
        analyst(llm).dependencies("mission")


def test_a_tree_of_finished_nodes_is_repaired() -> None:
    done = paper_tree_data()
    stack = [done]
    while stack:
        node = stack.pop()
        node["status"] = "Success"
        stack.extend(node.get("children", []))
    llm = scripted(("tree", json.dumps(done)), ("repair_tree", reference("tree")))
    tree = analyst(llm).tree("mission", {"tasks": []})
    assert tree == parse_tree(reference("tree"))
    assert "already finished" in llm.last_prompt("repair_tree")


def test_the_repair_prompt_of_a_huge_tree_is_bounded() -> None:
    huge = json.dumps(big_parallel(1000, [0]))
    llm = scripted(("tree", huge), ("repair_tree", reference("tree")))
    analyst(llm).tree("mission", {"tasks": []})
    prompt = llm.last_prompt("repair_tree")
    assert len(prompt) < 1000 and f"more than {MAX_NODES} nodes" in prompt
    # just under the node limit, every action naming unknown robots: 250 problems, 30 listed
    many = json.dumps(big_parallel(250, [0, 99]))
    llm = scripted(("tree", many), ("repair_tree", reference("tree")))
    analyst(llm).tree("mission", {"tasks": []})
    prompt = llm.last_prompt("repair_tree")
    assert len(prompt) < MAX_REPAIR_CHARS + 500
    assert prompt.count("unknown robot id 99") == MAX_PROBLEMS
    # 250 unknown ids, then robots 0 and 99 each shared by the 250 parallel actions
    assert f"... and {252 - MAX_PROBLEMS} more problems" in prompt


def test_a_status_naming_an_unknown_node_is_repaired() -> None:
    tree = start(paper_tree(), [3, 4])
    llm = scripted(
        ("status", '{"statuses": {"99": "Success"}}'),
        ("repair_status", '{"statuses": {"3": "Success"}}'),
        ("ready", '{"ready": [42]}'),
        ("repair_ready", '{"ready": [4]}'),
    )
    keeper = FaithfulBookkeeper(Dialogue(llm, PromptBook(), PlannerStats()))
    assert keeper.apply_finish(tree, 3, True).find(3).status == "Success"
    assert "statuses.99: 99 is not a node of the tree" in llm.last_prompt("repair_status")
    assert [n.idx for n in keeper.select_ready(tree)] == [4]
    assert "ready[0]: 42 is not a node of the tree" in llm.last_prompt("repair_ready")


def test_problem_text_of_a_plain_error() -> None:
    from lan2cb.errors import Lan2cbError

    assert problem_text(Lan2cbError("one\ntwo")) == "one\ntwo"


# ---------------------------------------------------------------- standardise


def test_standardised_missions_need_the_template_sections() -> None:
    text = reference("standardise")
    assert accept_standardised(text) == text.strip()
    for ref in sorted(DATASET.glob("*/reference.yaml")):
        for stage, reply in load_script(ref)[1]:
            if stage == "standardise":
                assert missing_sections(reply) == [], ref.parent.name
    lacking = text.replace("Triggers:", "Events:").replace("Assumptions:", "Notes:")
    assert problems(accept_standardised, lacking) == [
        "the standardised mission lacks the template's section(s) Triggers, Assumptions; write "
        "every section of the template, each under its own heading (write 'none' in a section "
        "that has nothing)"
    ]
    markdown = "## Tasks\n[1] a\n**Dependencies:** none\n### triggers\nnone\n"
    markdown += "Mission finish condition: all\nAssumptions: none\n"
    assert missing_sections(markdown) == []
    assert missing_sections("Tasks:\n[1] go\n    finish condition: there\n") == [
        "Dependencies", "Triggers", "Mission finish condition", "Assumptions"
    ]  # fmt: skip


def test_a_standardise_reply_without_sections_is_repaired() -> None:
    llm = scripted(
        ("standardise", "[1] robots 0-2 visit regions 0-2"),
        ("repair_standardise", reference("standardise")),
    )
    assert analyst(llm).standardise() == reference("standardise").strip()
    assert "lacks the template's section(s) Tasks, Dependencies" in llm.last_prompt(
        "repair_standardise"
    )


# ---------------------------------------------------------------- code generation


class FakeSandbox:
    """Gate and dry run stand-ins: a unit fails its dry run when its source divides by zero."""

    packs = ()  # no behavior packs: the knowledge base is the built-in library's
    limits = RunLimits()

    def __init__(self) -> None:
        self.loaded: set[str] = set()

    def load(self, unit_id: str, kind: str, source: str, robot_ids: Any, **_kw: Any) -> None:
        self.loaded.add(unit_id)
        self.sources = {**getattr(self, "sources", {}), unit_id: source}

    def dry_run(self, unit_id: str, state: dict[str, Any]) -> CallResult:
        if "1 / 0" in self.sources[unit_id]:
            return CallResult(
                unit_id, "error", error="ZeroDivisionError", message="division by zero", line=3,
                traceback='Traceback (most recent call last):\n  File "<unit>", line 3\n'
                "ZeroDivisionError: division by zero",
            )  # fmt: skip
        return CallResult(unit_id, "ok", value=False)

    def unload(self, unit_id: str) -> None:
        self.loaded.discard(unit_id)


BAD_UNIT = "```python\ndef mission_finished(state, memory):\n    x = 1\n    return 1 / 0\n```"
GOOD_UNIT = "```python\ndef mission_finished(state, memory):\n    return False\n```"


def codegen(llm: Recorder, stats: PlannerStats) -> CodeGenerator:
    return CodeGenerator(Dialogue(llm, PromptBook(), stats), "mission", "world", FakeSandbox())  # type: ignore[arg-type]


def test_when_code_repair_gives_up_the_cause_is_kept() -> None:
    llm = scripted(("mission_code", BAD_UNIT), *[("repair_mission_code", BAD_UNIT)] * 2)
    with pytest.raises(RepairFailed) as info:
        codegen(llm, PlannerStats()).mission_unit({"time": 0.0}, paper_tree())
    message = str(info.value)
    assert message == (
        "mission_code: code still failing after 2 repairs: mission_finished: running it on the "
        "current state failed: ZeroDivisionError: division by zero (line 3)"
    )
    assert "Traceback" not in message and "\n" not in message


def test_a_truncated_code_reply_is_repaired() -> None:
    llm = scripted(
        ("mission_code", GOOD_UNIT), ("repair_mission_code", GOOD_UNIT), cut=["mission_code"]
    )
    stats = PlannerStats()
    unit = codegen(llm, stats).mission_unit({"time": 0.0}, paper_tree())
    assert unit.kind == "mission_finished" and (stats.errors, stats.repairs) == (1, 1)
    prompt = llm.last_prompt("repair_mission_code")
    assert "cut off at the output limit" in prompt and "mission_finished" in prompt
