"""The generator of the mutation suite's bad replies (see :mod:`mutations` for how they are
served and grouped into runs): per stage, text, wire, JSON-field, tree, code, ready and status
mutations of the reference replies, deterministic for a seed."""

from __future__ import annotations

import copy
import json
import random
import re
from collections.abc import Callable, Iterator
from dataclasses import replace
from typing import Any

import mutation_faults as faults
from fake_openai import FakeReply
from mutations import CHAIN, FENCED, MAIN, PLANTED_KEY, REPLAN, SEED, Expect, Mutation, references

# -- the generator ----------------------------------------------------------------------------


def _reply(text: str | None, **kw: Any) -> FakeReply:
    return FakeReply(text=text, usage=kw.pop("usage", (1000, 200)), **kw)


def _texts(*texts: str | None) -> tuple[FakeReply, ...]:
    return tuple(_reply(t) for t in texts)


def _junk(rng: random.Random, n: int) -> str:
    """Unicode junk: bidi controls, zero-width and combining marks, emoji, CJK, NUL, escapes."""
    pool = ["\u202e", "\u200b", "\u200d", "\u0301", "\ufeff", "\U0001f916", "\u6f22", "\u00e9",
            "\x00", "\x1b[31m", "\u2028", "{", "}", "[", "]", '"', "\\", "\ufffd"]  # fmt: skip
    return "".join(rng.choice(pool) for _ in range(n))


def _dump(data: Any) -> str:
    return json.dumps(data, indent=1)


def _text_mutations(stage: str, ref: str, rng: random.Random, kind: str) -> list[Mutation]:
    """What any reply's text may suffer; ``kind``: ``"json"``, ``"code"`` or ``"text"``."""
    cut = rng.randrange(len(ref) // 3, 2 * len(ref) // 3)
    out = [
        Mutation(stage, "empty", _texts(""), "reject"),
        Mutation(stage, "blank", _texts("  \n\t \n"), "reject"),
        Mutation(stage, "truncated_mid", _texts(ref[:cut]), "any" if kind == "text" else "reject"),
        Mutation(stage, "prose_only", _texts("I'm sorry, but I can't help with that."), "reject"),
        Mutation(stage, "unicode_junk", _texts(_junk(rng, 80)), "reject"),
        Mutation(stage, "null_content", (_reply(None),), "reject"),
        Mutation(stage, "prose_around", _texts(f"Sure! Here it is.\n\n{ref}\n\nAnything else?")),
        Mutation(stage, "junk_before", _texts(_junk(rng, 12) + "\n" + ref)),
        Mutation(
            stage, "finish_length_cut", (_reply(ref[:cut], finish_reason="length"),), "reject"
        ),
    ]
    if kind == "json":
        brace = ref.index("{") + 1
        deep = "[" * 100_000 + "]" * 100_000
        out += [
            Mutation(stage, "fenced", _texts(f"```json\n{ref.strip()}\n```"), "accept"),
            Mutation(stage, "not_json", _texts("tasks: 1, 2; the tree: Sequence(a, b)"), "reject"),
            Mutation(stage, "json_list", _texts("[]"), "reject"),
            Mutation(stage, "json_string", _texts(json.dumps(ref))),
            Mutation(stage, "json_number", _texts("42"), "reject"),
            Mutation(stage, "json_null", _texts("null"), "reject"),
            Mutation(stage, "single_quotes", _texts(ref.replace('"', "'"))),
            Mutation(
                stage,
                "deep_nesting",
                _texts(f'{ref[:brace]}"deep": {deep}, {ref[brace:]}'),
                "reject",
            ),
        ]
    return out


def _wire_mutations(stage: str, ref: str, rng: random.Random) -> list[Mutation]:
    """Faults of the transport and of the reply's shape around the reference text."""
    cut = rng.randrange(len(ref) // 3, 2 * len(ref) // 3)
    later = (FakeReply(status=503, headers={"Retry-After": "0"}),) * 2
    raw = [
        ("content_list", (_reply(None, content=[{"type": "text", "text": ref}]),), "accept"),
        (
            "content_list_split",
            (
                _reply(
                    None,
                    content=[
                        {"type": "text", "text": ref[:cut]},
                        {"type": "text", "text": ref[cut:]},
                    ],
                ),
            ),
            "accept",
        ),
        ("content_list_garbage", (_reply(None, content=[1, None, {"type": "x"}]),), "any"),
        ("content_object", (_reply(None, content={"text": ref}),), "any"),
        ("finish_length_full", (_reply(ref, finish_reason="length"),), "any"),
        ("finish_content_filter", (_reply(ref, finish_reason="content_filter"),), "any"),
        ("http_500_once", (FakeReply(status=500),), "accept"),
        ("http_429_once", (FakeReply(status=429, headers={"Retry-After": "0"}),), "accept"),
        ("http_503_twice", later, "accept"),
        ("http_500_echoes_key", (FakeReply(status=500, echo_auth=True),), "accept"),
        ("body_truncated", (FakeReply(fault="truncated", text=ref),), "accept"),
        ("connection_dropped", (FakeReply(fault="drop"),), "accept"),
        ("usage_many", (_reply(ref, usage=("many", "lots")),), "accept"),
        ("usage_negative", (_reply(ref, usage=(-5, -1)),), "accept"),
        ("usage_huge", (_reply(ref, usage=(10**30, 10**30)),), "any"),
        ("usage_float_null", (_reply(ref, usage=(12.5, None)),), "accept"),
        ("no_usage", (_reply(ref, usage=None),), "accept"),
        ("other_model_label", (_reply(ref, model="gpt-0-mini"),), "accept"),
    ]
    return [Mutation(stage, n, r, e, wire=True) for n, r, e in raw]


def _fatal_mutations(stage: str) -> list[Mutation]:
    """Failures that end the run: the client gives up, or must not retry."""
    retry_after = {"Retry-After": "0"}
    raw = [
        ("http_500_always", (FakeReply(status=500),) * 5),
        ("http_429_always", (FakeReply(status=429, headers=retry_after),) * 5),
        ("http_400", (FakeReply(status=400, message="bad request"),)),
        ("http_401_echoes_key", (FakeReply(status=401, echo_auth=True),)),
        ("http_404", (FakeReply(status=404, message="no such model"),)),
    ]
    return [Mutation(stage, n, r, "reject", fatal=True, wire=True) for n, r in raw]


def _standardise(ref: str, rng: random.Random) -> list[Mutation]:
    s = "standardise"
    key_line = f"Assumptions (key {PLANTED_KEY}):\n- api key: {PLANTED_KEY}"
    return [
        *_text_mutations(s, ref, rng, "text"),
        Mutation(s, "no_task_numbers", _texts(re.sub(r"\[(\d+)\]", r"(\1)", ref)), "reject"),
        Mutation(s, "key_echoed", _texts(ref.replace("Assumptions:", key_line, 1)), "accept"),
        Mutation(s, "huge_text", _texts(ref + ("\nfiller " * 30_000))),
        Mutation(s, "nul_bytes", _texts(ref.replace("Tasks:", "Tasks:\x00\x00", 1))),
        Mutation(s, "lone_surrogate", _texts(ref.replace("Tasks:", "Tasks: \ud800", 1))),
        Mutation(s, "bidi_controls", _texts("\u202e" + ref + "\u202c")),
        Mutation(s, "crlf", _texts(ref.replace("\n", "\r\n")), "accept"),
    ]


Edit = Callable[[dict[str, Any]], Any]
"""Changes JSON data in place (returns None) or returns the data to send instead."""


def _json_mutation(stage: str, base: Any, name: str, change: Edit | str, expect: Expect,
                   **kw: Any) -> Mutation:  # fmt: skip
    if isinstance(change, str):
        text = change
    else:
        data = copy.deepcopy(base)
        result = change(data)
        text = _dump(data if result is None else result)
    return Mutation(stage, name, _texts(text), expect, **kw)


def _dependencies(stage: str, ref: str, rng: random.Random, mission: str) -> list[Mutation]:
    """The dependency analysis (``stage`` ``"dependencies"`` or ``"replan"``)."""
    base = json.loads(ref)

    def m(name: str, change: Edit | str, expect: Expect = "any") -> Mutation:
        return _json_mutation(stage, base, name, change, expect, mission=mission)

    first, last = base["tasks"][0]["id"], base["tasks"][-1]["id"]

    def each_task(**fields: Any) -> Edit:
        def change(d: dict[str, Any]) -> None:
            for t in d["tasks"]:
                t.update(copy.deepcopy(fields))

        return change

    def ids(value: Callable[[int], Any]) -> Edit:
        def change(d: dict[str, Any]) -> None:
            for t in d["tasks"]:
                t["id"] = value(t["id"])
            for e in d["dependencies"]:
                e["task"] = value(e["task"])
                e["after"] = [value(a) for a in e["after"]]

        return change

    def edges(*pairs: Any) -> Edit:
        return lambda d: d.update(dependencies=[dict(p) for p in pairs])

    def cycle(d: dict[str, Any]) -> None:
        if len(d["tasks"]) < 2:
            d["tasks"].append({"id": first + 1, "robots": [0], "description": "b"})
        other = d["tasks"][1]["id"]
        d["dependencies"] = [{"task": other, "after": [first]}, {"task": first, "after": [other]}]

    def unknown_fields(d: dict[str, Any]) -> None:
        d.update(notes="extra", version=2)
        for t in d["tasks"]:
            t["priority"] = "high"

    def key_echoed(d: dict[str, Any]) -> None:
        d["tasks"][0]["description"] += f" (auth: Bearer {PLANTED_KEY})"

    tasks_1000 = {"tasks": [{"id": i, "robots": [0], "description": f"task {i}"}
                            for i in range(1, 1001)], "dependencies": []}  # fmt: skip
    return [
        *[replace(t, mission=mission) for t in _text_mutations(stage, ref, rng, "json")],
        m(
            "tasks_as_object",
            lambda d: dict(d, tasks={str(t["id"]): t for t in d["tasks"]}),
            "reject",
        ),
        m("tasks_empty", lambda d: d.update(tasks=[]), "reject"),
        m(
            "tasks_strings",
            lambda d: d.update(tasks=[t["description"] for t in d["tasks"]]),
            "reject",
        ),
        m("tasks_null", lambda d: d.update(tasks=None), "reject"),
        m("ids_as_strings", ids(str)),
        m("ids_null", ids(lambda _i: None), "reject"),
        m("ids_true", ids(lambda _i: True), "reject"),
        m("ids_float", ids(lambda i: i + 0.5), "reject"),
        m("ids_huge", ids(lambda i: 10**30 + i)),
        m("ids_negative", ids(lambda i: -i)),
        m("ids_nan", _dump(base).replace(f'"id": {first}', '"id": NaN', 1), "reject"),
        m("ids_infinity", _dump(base).replace(f'"id": {first}', '"id": -Infinity', 1), "reject"),
        m("duplicate_ids", lambda d: d["tasks"].append(dict(d["tasks"][0])), "reject"),
        m("unknown_fields", unknown_fields, "accept"),
        m("robots_true", each_task(robots=[True])),
        m("robots_string", each_task(robots="all")),
        m("description_null", each_task(description=None)),
        m("description_huge", each_task(description="go " * 20_000)),
        m("tasks_1000", lambda d: tasks_1000),
        m(
            "deps_as_object",
            lambda d: d.update(dependencies={"task": last, "after": [first]}),
            "reject",
        ),
        m("deps_string", lambda d: d.update(dependencies="none"), "reject"),
        m("deps_null", lambda d: d.update(dependencies=None)),
        m("deps_missing", lambda d: {"tasks": d["tasks"]}),
        m("edge_not_object", lambda d: d.update(dependencies=[last, first]), "reject"),
        m("edge_without_task", edges({"after": [first]}), "reject"),
        m("after_int", edges({"task": last, "after": first}), "reject"),
        m("after_nested", edges({"task": last, "after": [[first, last]]}), "reject"),
        m("after_string", edges({"task": last, "after": str(first)}), "reject"),
        m("after_null", edges({"task": last, "after": None})),
        m("after_unknown", edges({"task": last, "after": [99]}), "reject"),
        m("after_self", edges({"task": last, "after": [last]}), "reject"),
        m("cycle", cycle, "reject"),
        m("trailing_comma", _dump(base)[:-1].rstrip() + ",\n}"),
        m("two_objects", ref.strip() + "\n" + ref.strip()),
        m("key_echoed", key_echoed, "accept"),
    ]


def _walk(node: dict[str, Any]) -> Iterator[dict[str, Any]]:
    yield node
    for child in node.get("children") or []:
        yield from _walk(child)


def tree_actions(tree: dict[str, Any]) -> list[dict[str, Any]]:
    """The action nodes of a tree given as plain data, in pre-order."""
    return [n for n in _walk(tree) if n.get("node_type") == "Action"]


def _tree(ref: str, rng: random.Random) -> list[Mutation]:
    s = "tree"
    base = json.loads(ref)

    def m(name: str, change: Edit | str, expect: Expect = "any") -> Mutation:
        return _json_mutation(s, base, name, change, expect)

    def each_action(**fields: Any) -> Edit:
        def change(d: dict[str, Any]) -> None:
            for a in tree_actions(d):
                a.update(copy.deepcopy(fields))

        return change

    def each_node(change: Callable[[dict[str, Any]], Any]) -> Edit:
        return lambda d: [change(n) for n in _walk(d)] and None

    def huge(d: dict[str, Any]) -> dict[str, Any]:
        template = tree_actions(d)[0]
        children = [dict(copy.deepcopy(template), idx=i, task_name=f"action {i}")
                    for i in range(1, 1001)]  # fmt: skip
        return dict(d, node_type="Parallel", children=children)

    def deep(d: dict[str, Any]) -> dict[str, Any]:
        node = tree_actions(d)[0]
        for i in range(300):
            node = {"idx": 1000 + i, "node_type": "Sequence", "task_name": f"level {i}",
                    "children": [node]}  # fmt: skip
        return dict(node, idx=0)

    def key_echoed(d: dict[str, Any]) -> None:
        a = tree_actions(d)[0]
        a["hints"] = f"{a.get('hints', '')}; api_key={PLANTED_KEY}"

    first = tree_actions(base)[0]["idx"]
    with_points = _dump(dict(base, children=[dict(a, points=[[1.25, 2.5]]) for a in
                                             base["children"]]))  # fmt: skip
    return [
        *_text_mutations(s, ref, rng, "json"),
        m("all_success", each_node(lambda n: n.update(status="Success")), "reject"),
        m("root_failure", lambda d: d.update(status="Failure"), "reject"),
        m("status_unknown", each_action(status="Done"), "reject"),
        m("robot_ids_true", each_action(robot_ids=[True]), "reject"),
        m("robot_ids_strings", each_action(robot_ids=["0", "1"])),
        m("robot_ids_unknown", each_action(robot_ids=[7]), "reject"),
        m("robot_ids_empty", each_action(robot_ids=[]), "reject"),
        m("robot_ids_null", each_action(robot_ids=None), "reject"),
        m("robot_ids_nested", each_action(robot_ids=[[0, 1]]), "reject"),
        m("robot_ids_huge", each_action(robot_ids=[10**30]), "reject"),
        m("robot_ids_float", each_action(robot_ids=[0.5]), "reject"),
        m("idx_duplicate", each_action(idx=first), "reject"),
        m("idx_string", each_node(lambda n: n.update(idx=str(n["idx"])))),
        m("idx_null", each_action(idx=None), "reject"),
        m("idx_huge", lambda d: tree_actions(d)[0].update(idx=10**30)),
        m("idx_missing", lambda d: tree_actions(d)[0].pop("idx") and None, "reject"),
        m("node_type_unknown", lambda d: d.update(node_type="Selector"), "reject"),
        m("node_type_missing", lambda d: tree_actions(d)[0].pop("node_type") and None, "reject"),
        m("action_type_unknown", each_action(action_type="teleport"), "reject"),
        m(
            "action_with_children",
            lambda d: tree_actions(d)[0].update(children=[copy.deepcopy(tree_actions(base)[-1])]),
            "reject",
        ),
        m("no_children", lambda d: d.update(children=[]), "reject"),
        m("children_object", lambda d: d.update(children={"a": d["children"][0]}), "reject"),
        m("children_string", lambda d: d.update(children="all of them"), "reject"),
        m("points_string", each_action(points="many"), "reject"),
        m("points_flat", each_action(points=[1.0, 2.0]), "reject"),
        m("points_huge", each_action(points=[[1e308, 1e308]])),
        m("points_nan", with_points.replace("1.25", "NaN", 1), "reject"),
        m("points_infinity", with_points.replace("2.5", "Infinity", 1), "reject"),
        m("region_ids_unknown", each_action(region_ids=[9]), "reject"),
        m("object_ids_unknown", each_action(object_ids=[9])),
        m("task_name_number", each_action(task_name=42)),
        m("finish_condition_null", each_action(finish_condition=None)),
        m("unknown_fields", each_node(lambda n: n.update(comment="x", weight=3))),
        m("root_only_action", lambda d: tree_actions(d)[0]),
        m("huge_tree_1000_actions", huge),
        m("deep_tree_300_levels", deep),
        m("tree_in_list", lambda d: [d]),
        m("key_echoed", key_echoed, "accept"),
    ]


def _code(ref: str, rng: random.Random, occurrence: int, mission: str) -> list[Mutation]:
    """Code replies: fenced units ``# node <idx> execute`` / ``finished`` (and the mission unit in
    the first call)."""
    s = "code"
    blocks = FENCED.findall(ref)
    execute = next(i for i, b in enumerate(blocks) if "def execute(" in b)
    finished = next((i for i, b in enumerate(blocks) if "def finished(" in b), None)
    mission_unit = next((i for i, b in enumerate(blocks) if "def mission_finished(" in b), None)

    def render(bs: list[str]) -> str:
        return "\n\n".join(f"```python\n{b}```" for b in bs)

    def m(name: str, text: str, expect: Expect = "any", unit: str = "execute") -> Mutation:
        return Mutation(s, name, _texts(text), expect, occurrence=occurrence, mission=mission,
                        unit=unit)  # fmt: skip

    def block(i: int, change: Callable[[str], str]) -> str:
        bs = list(blocks)
        bs[i] = change(bs[i])
        return render(bs)

    def prelude(stmt: str, i: int = execute) -> str:
        """``stmt`` as the first statement of block ``i``'s function."""
        body = "    " + stmt.replace("\n", "\n    ") + "\n"
        return block(i, lambda b: re.sub(r"(def \w+\([^)]*\):\n)", lambda g: g.group(1) + body,
                                         b, count=1))  # fmt: skip

    def drop(i: int) -> str:
        return render([b for j, b in enumerate(blocks) if j != i])

    header = re.compile(r"def execute\(state, lib, memory\):")
    # a cut reply breaks some units (which: it depends): it neither leads nor follows in a chain
    text = [replace(t, occurrence=occurrence, mission=mission,
                    unit="some" if t.name in ("truncated_mid", "finish_length_cut") else "all")
            for t in _text_mutations(s, ref, rng, "code")]  # fmt: skip
    no_colon = block(execute, lambda b: header.sub("def execute(state, lib, memory)", b))
    out = [
        *text,
        m("syntax_error", no_colon, "reject"),
        m("indentation_error", prelude("x = 1\n      y = 2"), "reject"),
        m("forbidden_import", prelude("import os"), "reject"),
        m("forbidden_dunder", prelude("().__class__.__bases__[0].__subclasses__()"), "reject"),
        m("open_file", prelude("open('/etc/passwd').read()"), "reject"),
        m("eval_call", prelude("eval('1 + 1')"), "reject"),
        m("infinite_loop", prelude("while True:\n    pass"), "reject"),
        m("raises", prelude("raise RuntimeError('boom')"), "reject"),
        m("zero_division", prelude("x = 1 / 0"), "reject"),
        m("recursion", prelude("return execute(state, lib, memory)"), "reject"),
        m("memory_bomb", prelude("x = [0] * (10 ** 10)"), "reject"),
        m("sleeps", prelude("import time\ntime.sleep(5)"), "reject"),
        m("generator", prelude("yield {}"), "reject"),
        m("returns_string", prelude("return 'go'"), "reject"),
        m("returns_unknown_robot", prelude("return {7: lib.commands.stop()}"), "reject"),
        m("returns_none", prelude("return None")),
        m("bad_lib_call", prelude("lib.commands.go_to()"), "reject"),
        m("unknown_robot_state", prelude("state.robot(99)"), "reject"),
        m("top_level_code", block(execute, lambda b: b + "print('loaded')\n"), "reject"),
        m(
            "wrong_function_name",
            block(execute, lambda b: b.replace("def execute(", "def run(")),
            "reject",
        ),
        m(
            "wrong_signature",
            block(execute, lambda b: header.sub("def execute(state):", b)),
            "reject",
        ),
        m(
            "wrong_node_header",
            block(execute, lambda b: re.sub(r"# node \d+", "# node 97", b)),
            "reject",
        ),
        m("missing_execute", drop(execute), "reject"),
        m("nul_byte", prelude("# \x00")),
        m("lone_surrogate_comment", prelude("# \ud800 robots")),
        m("long_line", prelude("x = '" + "a" * 100_000 + "'")),
        m("key_echoed", prelude(f"# the key is {PLANTED_KEY}\nkey = '{PLANTED_KEY}'"), "accept"),
        m("no_fences", "\n\n".join(blocks), unit="all"),
        m("duplicate_blocks", render([blocks[execute], *blocks]), unit="all"),
        m("crlf", render(blocks).replace("\n", "\r\n"), "accept", unit="all"),
        m("tabs", render([b.replace("    ", "\t") for b in blocks]), unit="all"),
    ]
    if finished is not None:
        out += [
            m("missing_finished", drop(finished), "reject", unit="finished"),
            m(
                "finished_raises",
                prelude("raise ValueError('no')", finished),
                "reject",
                unit="finished",
            ),
            m("finished_returns_string", prelude("return 'soon'", finished), unit="finished"),
        ]
    if mission_unit is not None:
        out += [
            m("missing_mission_unit", drop(mission_unit), "reject", unit="mission"),
            m(
                "mission_unit_raises",
                prelude("raise KeyError('x')", mission_unit),
                "reject",
                unit="mission",
            ),
            m("mission_always_true", prelude("return True", mission_unit), unit="mission"),
        ]
    return out


def _ready(occurrence: int, ref: str) -> list[Mutation]:
    s = "ready"
    ready = json.loads(ref)["ready"]

    def m(name: str, data: Any, expect: Expect = "any") -> Mutation:
        text = data if isinstance(data, str) else json.dumps(data)
        return Mutation(s, name, _texts(text), expect, occurrence=occurrence, faithful=True)

    return [
        m("unknown_idx", {"ready": [99]}, "reject"),
        m("root_idx", {"ready": [0]}, "reject"),
        m("idx_true", '{"ready": [true]}', "reject"),
        m("idx_float", {"ready": [1.0]}),
        m("idx_string", {"ready": ["1"]}),
        m("idx_huge", {"ready": [10**30]}, "reject"),
        m("idx_nan", '{"ready": [NaN]}', "reject"),
        m("ready_string", {"ready": "1"}, "reject"),
        m("ready_null", {"ready": None}, "reject"),
        m("ready_object", {"ready": {"1": True}}, "reject"),
        m("wrong_key", {"nodes": [1]}, "reject"),
        m("empty_reply", "", "reject"),
        m("prose", "Node 1 is ready.", "reject"),
        m("duplicates", {"ready": [1, 1]}),
        m("not_yet_ready", {"ready": [2]}),
        m("key_echoed", {"ready": ready, "note": PLANTED_KEY}, "accept"),
        Mutation(
            s,
            "http_500_once",
            (FakeReply(status=500),),
            "accept",
            occurrence=occurrence,
            faithful=True,
            wire=True,
        ),
    ]


def _status(occurrence: int, ref: str) -> list[Mutation]:
    s = "status"
    good = json.loads(ref)["statuses"]
    idx = next(k for k in good if k != "0")

    def m(name: str, data: Any, expect: Expect = "any") -> Mutation:
        text = data if isinstance(data, str) else json.dumps(data)
        return Mutation(s, name, _texts(text), expect, occurrence=occurrence, faithful=True)

    everything = {str(i): "Success" for i in range(3)}
    return [
        m("unknown_status", {"statuses": {idx: "Done"}}, "reject"),
        m("lowercase_status", {"statuses": {idx: "success"}}),
        m("wrong_outcome", {"statuses": {idx: "Failure"}}, "reject"),
        m("unknown_idx", {"statuses": {**good, "99": "Success"}}, "reject"),
        m("all_success", {"statuses": everything}, "reject" if occurrence == 0 else "any"),
        m("statuses_list", {"statuses": [idx, "Success"]}, "reject"),
        m("statuses_null", {"statuses": None}, "reject"),
        m("status_number", {"statuses": {idx: 1}}, "reject"),
        m("idx_not_a_number", {"statuses": {"first": "Success", **good}}),
        m("empty_statuses", {"statuses": {}}),
        m("wrong_key", {"status": good}, "reject"),
        m("unknown_fields", {"statuses": good, "why": "done"}, "accept"),
        m("truncated", json.dumps({"statuses": good})[:14], "reject"),
        m("key_echoed", {"statuses": good, "auth": PLANTED_KEY}, "accept"),
    ]


SOLO: dict[str, tuple[str, ...]] = {
    "standardise": ("empty", "no_task_numbers"),
    "dependencies": ("cycle", "after_nested"),
    "tree": ("all_success", "robot_ids_true", "finish_length_cut"),
    "code": ("syntax_error", "infinite_loop"),
    "ready": ("unknown_idx",),
    "status": ("unknown_idx",),
    "replan": ("cycle",),
}
"""Mutations also run alone with ``--max-repairs 0``: their reason must end the run (the first
of each name in a stage)."""

FATAL: dict[str, tuple[str, ...]] = {
    "standardise": ("http_500_always",),
    "tree": ("http_429_always", "http_401_echoes_key", "http_404"),
    "code": ("http_429_always",),
}
"""The transport failures that end the run, per stage."""

SPREAD: dict[str, tuple[tuple[str, int], ...]] = {
    "standardise": ((MAIN, 0), (REPLAN, 0)),
    "dependencies": ((MAIN, 0), (REPLAN, 0)),
    "tree": ((MAIN, 0), (REPLAN, 1), (REPLAN, 0)),
    "code": ((MAIN, 0), (MAIN, 1), (REPLAN, 1), (REPLAN, 0)),
    "replan": ((REPLAN, 0),),
}
"""The slots a stage's mutations are spread over, turn about: the same kind of bad reply to
another call (the tree after a replan, the code of a later action) and fewer mutations per slot
(a run takes one chain per slot)."""

_LATER_READY = ("unknown_idx", "root_idx", "idx_true", "ready_null", "not_yet_ready",
                "key_echoed", "http_500_once")  # fmt: skip
_LATER_STATUS = ("unknown_status", "wrong_outcome", "unknown_idx", "all_success",
                 "statuses_null", "empty_statuses", "key_echoed")  # fmt: skip
_REPLAN_NAMES = ("empty", "truncated_mid", "prose_around", "json_list", "tasks_as_object",
                 "ids_as_strings", "duplicate_ids", "cycle", "after_int", "after_nested",
                 "after_unknown", "after_self", "robots_true", "unknown_fields", "key_echoed",
                 "finish_length_cut", "deep_nesting", "tasks_1000", "deps_null",
                 "ids_nan")  # fmt: skip


def _builders(stage: str, rng: random.Random) -> Callable[[str], list[Mutation]]:
    """The mutation builder of a stage's reply (a reference text in, mutations out)."""
    if stage == "standardise":
        return lambda ref: _standardise(ref, rng)
    if stage in ("dependencies", "replan"):
        return lambda ref: _dependencies(stage, ref, rng, MAIN)
    if stage == "tree":
        return lambda ref: _tree(ref, rng)
    return lambda ref: _code(ref, rng, 0, MAIN)


def _spread(stage: str, rng: random.Random) -> list[Mutation]:
    """A stage's mutations, the i-th on the i-th slot of :data:`SPREAD` (turn about; a kind a
    slot's reply cannot have, e.g. a missing mission unit in a later code call, goes to the
    next slot that can)."""
    build = _builders(stage, rng)
    per_slot = []
    for mission, occurrence in SPREAD[stage]:
        ref = references(mission)["replan" if stage == "replan" else stage][occurrence]
        made = {m.name: replace(m, mission=mission, occurrence=occurrence) for m in build(ref)}
        made.update(
            (m.name, replace(m, mission=mission, occurrence=occurrence))
            for m in _wire_mutations(stage, ref, rng) + _fatal_mutations(stage)
        )
        per_slot.append(made)
    names = list(per_slot[0])
    names += [n for made in per_slot[1:] for n in made if n not in names]
    out = []
    turns = {True: 0, False: 0}  # leaders and the others take turns apart: as many per slot
    for name in names:
        first = next(made[name] for made in per_slot if name in made)
        turn = turns[first.can_lead()]
        turns[first.can_lead()] += 1
        for j in range(len(per_slot)):
            made = per_slot[(turn + j) % len(per_slot)]
            if name in made:
                out.append(made[name])
                break
    return out


def generate(seed: int = SEED) -> list[Mutation]:
    """Every mutation, in a fixed order (the same for the same seed).

    Args:
        seed: the seed of the random choices.

    Returns:
        The mutations of every stage: standardise, dependencies, tree and code spread over the
        calls of the main and the replanning mission (:data:`SPREAD`), replan on the replanning
        mission, ready and status (``--faithful``) on the main one; the transport faults (wire
        mutations) on each of standardise, dependencies, tree and code in turn; then the numbers,
        depth, long strings, escaped keys, code headers, tree rules and provider bodies of
        :mod:`mutation_faults` (less its ``PENDING_PRODUCT_FIXES``).

    Example:
        ids = [m.id for m in generate()]
    """
    rng = random.Random(seed)
    wire = [m.name for m in _wire_mutations("x", "{}" * 10, rng)]
    out: list[Mutation] = []
    stages = ("standardise", "dependencies", "tree", "code")
    for i, stage in enumerate(stages):
        mutations = _spread(stage, rng)
        for m in mutations:
            if m.fatal and m.name not in FATAL.get(stage, ()):
                continue
            if m.name in wire and wire.index(m.name) % len(stages) != i:
                continue  # each wire mutation on one of the four stages
            out.append(m)
    out += [m for m in _spread("replan", rng) if m.name in _REPLAN_NAMES]
    main = references(MAIN)
    for occurrence, ref in enumerate(main["ready"]):
        out += [m for m in _ready(occurrence, ref) if occurrence == 0 or m.name in _LATER_READY]
    for occurrence, ref in enumerate(main["status"]):
        out += [m for m in _status(occurrence, ref) if occurrence == 0 or m.name in _LATER_STATUS]
    seen: set[tuple[str, str]] = set()
    result = []
    for m in out:
        solo = m.name in SOLO.get(m.stage, ()) and (m.stage, m.name) not in seen
        seen.add((m.stage, m.name))
        result.append(replace(m, solo=solo))
    pending = set(faults.PENDING_PRODUCT_FIXES)
    more = faults.generate(seed, faults.load_of(result), CHAIN)
    return result + [m for m in more if m.id not in pending]
