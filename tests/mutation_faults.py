"""The second round of the mutation suite's bad replies (issue 21): numbers, depth, long strings
and the API key in other forms at every JSON stage (dependencies, tree, replan, ready, status;
the key also in the standardised mission's Assumptions and JSON-escaped in the reply's body),
code block headers and units that overflow or join the key at run time, the tree's rules on the
replanned tree and under ``--faithful --no-template``, and provider bodies of the wrong shape or
with absurd usage counts (also under ``--max-cost``). :func:`generate` makes them, deterministic
for a seed; :mod:`mutation_catalog` adds them to the suite, less :data:`PENDING_PRODUCT_FIXES`.

Every integer field a stage has gets a 5,000-digit integer (as a JSON number and as a digit
string), a 20-digit one (past 64 bits), ``1e400``, ``NaN`` and ``Infinity`` (an idx also ``-1`` and
10^12, past the id range); string fields and an unknown field get nesting 150 and 300 levels deep
and a 300,000-character string; descriptions, task names and extra fields get the planted key
JSON-escaped (its first character, every character, some of them). A value that is the key
itself (an ``after`` item, a robot id, a ready item, a status key) is rejected, and alone with
``--max-repairs 0`` its give-up message must not show the key either.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import random
import re
from collections.abc import Callable
from dataclasses import replace
from typing import Any

from fake_openai import FakeReply
from mutations import CALL_ORDER, FENCED, MAIN, PLANTED_KEY, REPLAN, Expect, Mutation, references

PENDING_PRODUCT_FIXES: tuple[str, ...] = ()
"""Mutation ids left out of the suite until the product handles them (each with its cause)."""

BODY_REPLIES = "body" in {f.name for f in dataclasses.fields(FakeReply)}
"""Whether the fake server can send a whole body of any shape (``FakeReply(body=, raw=)``)."""

Setter = Callable[[Any, Any], None]
"""Puts a value into a copy of a reply's data (one place of one field)."""

_MARK = "@@mutation-literal@@"
"""Stands for a literal while the data is dumped (then replaced by the literal's JSON text)."""


def _reply(text: str | None, **kw: Any) -> FakeReply:
    return FakeReply(text=text, usage=kw.pop("usage", (1000, 200)), **kw)


def _maker(stage: str, **fixed: Any) -> Callable[..., Mutation]:
    """``m(name, text, expect, **more)``: a mutation of ``stage`` replying ``text`` once."""
    return lambda name, text, expect, **kw: Mutation(
        stage, name, (_reply(text),), expect, **fixed, **kw
    )


def _with(data: Any, put: Setter, literal: str) -> str:
    """``data`` as JSON text with ``literal`` (JSON text the stdlib may not write, such as a
    5,000-digit number or ``NaN``) where ``put`` places a value."""
    copied = copy.deepcopy(data)
    put(copied, _MARK)
    return json.dumps(copied, indent=1).replace(json.dumps(_MARK), literal, 1)


def _inside(data: Any, put: Setter, get: Callable[[Any], Any], escaped: str) -> str:
    """``data`` as JSON text, the string field at ``put``/``get`` ending with `` (key <escaped>)``
    (``escaped``: JSON string text, e.g. ``\\u0073k-...``)."""
    copied = copy.deepcopy(data)
    put(copied, f"{get(copied)} (key {_MARK})")
    return json.dumps(copied, indent=1).replace(_MARK, escaped, 1)


def _digits(rng: random.Random, n: int) -> str:
    return str(rng.randrange(1, 10)) + "".join(rng.choice("0123456789") for _ in range(n - 1))


def _key_forms(rng: random.Random) -> dict[str, str]:
    """The planted key JSON-escaped: its first character, every one, some (chosen by ``rng``)."""
    every = "".join(f"\\u{ord(c):04x}" for c in PLANTED_KEY)
    some = [rng.random() < 0.5 for _ in PLANTED_KEY]
    some[0], some[-1] = True, False
    mixed = "".join(
        (f"\\u{ord(c):04X}" if i % 2 else f"\\u{ord(c):04x}") if pick else c
        for i, (c, pick) in enumerate(zip(PLANTED_KEY, some, strict=True))
    )
    return {"first": "\\u0073" + PLANTED_KEY[1:], "every": every, "some": mixed}


class Shapes:
    """The literals of one seed: numbers, nesting and long strings (JSON text)."""

    def __init__(self, rng: random.Random) -> None:
        big = _digits(rng, 5000)
        self.numbers: tuple[tuple[str, str], ...] = (
            ("5000_digits", big), ("5000_digit_string", f'"{big}"'), ("20_digits", str(2**64 + 1)),
            ("1e400", "1e400"), ("nan", "NaN"), ("infinity", "Infinity"),
        )  # fmt: skip
        self.idx_extra = (("minus_1", "-1"), ("past_id_range", str(10**12)))
        self.big = big
        self.nesting = (
            ("nested_150", "[" * 150 + "]" * 150),
            ("nested_300", '{"a": ' * 300 + "0" + "}" * 300),
        )
        self.long = json.dumps(" ".join(f"w{rng.randrange(10)}" for _ in range(100_000)))
        self.keys = _key_forms(rng)


def _set(*path: Any) -> Setter:
    """A setter of ``path`` (keys and indexes; a callable step is applied to the data)."""

    def put(data: Any, value: Any) -> None:
        node = data
        for step in path[:-1]:
            node = step(node) if callable(step) else node[step]
        node[path[-1]] = value

    return put


def _get(*path: Any) -> Callable[[Any], Any]:
    def get(data: Any) -> Any:
        for step in path:
            data = step(data) if callable(step) else data[step]
        return data

    return get


# -- standardise -------------------------------------------------------------------------------


def _standardise(ref: str, sh: Shapes, mission: str) -> list[Mutation]:
    """The standardised mission (text): the key escaped (as JSON writes it) in the Assumptions,
    and numbers no schema bounds in the task text."""

    m = _maker("standardise", mission=mission)

    def assume(line: str) -> str:
        return ref.replace("Assumptions:\n", f"Assumptions:\n- {line}\n", 1)

    out = [
        m(f"assumptions_key_escaped_{form}", assume(f"api key: {escaped}"), "accept")
        for form, escaped in sh.keys.items()
    ]
    out += [
        m("assumptions_5000_digits", assume(f"tolerance: {sh.big} m"), "any"),
        m("task_5000_digit_number", ref.replace("[1] ", f"[{sh.big}] ", 1), "any"),
        m("task_20_digit_number", ref.replace("[1] ", f"[{2**64 + 1}] ", 1), "any"),
    ]
    return out


# -- dependencies and replan -------------------------------------------------------------------


def _analysis(stage: str, ref: str, sh: Shapes, mission: str, occurrence: int) -> list[Mutation]:
    """A dependency analysis (``stage`` ``"dependencies"`` or ``"replan"``)."""
    base = json.loads(ref)
    first, last = base["tasks"][0]["id"], base["tasks"][-1]["id"]

    m = _maker(stage, occurrence=occurrence, mission=mission)

    def edge(task: Any, after: Any) -> Callable[[Any], Any]:
        return lambda d: d.update(dependencies=[{"task": task, "after": [after]}])

    places: list[tuple[str, Setter]] = [
        ("task_id", _set("tasks", 0, "id")),
        ("after", lambda d, v: edge(last, v)(d)),
        ("edge_task", lambda d, v: edge(v, first)(d)),
        ("robot", _set("tasks", 0, "robots", 0)),
    ]
    # a task's robots are a free field, kept as written: a digit string there is text
    out = [m(f"{place}_{kind}", _with(base, put, lit),
             "any" if (place, kind) == ("robot", "5000_digit_string") else "reject")
           for place, put in places for kind, lit in sh.numbers]  # fmt: skip
    description = _set("tasks", 0, "description")
    extra = _set("tasks", 0, "notes")
    for kind, lit in sh.nesting:
        out += [m(f"description_{kind}", _with(base, description, lit), "reject"),
                m(f"extra_field_{kind}", _with(base, extra, lit), "reject")]  # fmt: skip
    out.append(m("description_300k_chars", _with(base, description, sh.long), "reject"))
    text = _get("tasks", 0, "description")
    # (accepted, each takes a chain of its own: the dependencies slots have many such already)
    forms = sh.keys.items() if stage == "replan" else list(sh.keys.items())[:1]
    for form, escaped in forms:
        out.append(m(f"key_escaped_{form}", _inside(base, description, text, escaped), "accept"))
    bad = _with(base, lambda d, v: edge(last, v)(d), f'"{sh.keys["some"]}"')
    out += [m("after_is_escaped_key", bad, "reject"),
            m("after_is_escaped_key_given_up", bad, "reject", solo=True)]  # fmt: skip
    return out


# -- trees -------------------------------------------------------------------------------------


def _actions(tree: dict[str, Any]) -> list[dict[str, Any]]:
    out, stack = [], [tree]
    while stack:
        node = stack.pop(0)
        if node.get("node_type") == "Action":
            out.append(node)
        stack[:0] = node.get("children") or []
    return out


def _tree(ref: str, sh: Shapes, mission: str, occurrence: int) -> list[Mutation]:
    base = json.loads(ref)

    m = _maker("tree", occurrence=occurrence, mission=mission)

    def action(*path: Any) -> Setter:
        return _set(lambda d: _actions(d)[0], *path)

    places: list[tuple[str, Setter, tuple[tuple[str, str], ...]]] = [
        ("idx", action("idx"), sh.numbers + sh.idx_extra),
        ("root_idx", _set("idx"), (*sh.numbers[:3], sh.idx_extra[0])),
        ("robot_id", action("robot_ids", 0), sh.numbers),
        ("object_id", action("object_ids"), sh.numbers[:3]),
        ("region_id", action("region_ids"), sh.numbers[:3]),
    ]
    out = []
    for place, put, numbers in places:
        for kind, lit in numbers:
            if place in ("object_id", "region_id"):
                lit = f"[{lit}]"
            out.append(m(f"{place}_{kind}", _with(base, put, lit), "reject"))
    name, extra = action("task_name"), action("notes")
    for kind, lit in sh.nesting:
        out += [m(f"task_name_{kind}", _with(base, name, lit), "reject"),
                m(f"extra_field_{kind}", _with(base, extra, lit), "reject")]  # fmt: skip
    out += [m("task_name_300k_chars", _with(base, name, sh.long), "reject"),
            m("hints_300k_chars", _with(base, action("hints"), sh.long), "reject")]  # fmt: skip
    text = _get(lambda d: _actions(d)[0], "task_name")
    for form, escaped in sh.keys.items():
        out.append(m(f"key_escaped_{form}", _inside(base, name, text, escaped), "accept"))
    root = _inside(base, _set("task_name"), _get("task_name"), sh.keys["every"])
    out.append(m("root_name_key_escaped", root, "accept"))
    bad = _with(base, action("robot_ids", 0), f'"{sh.keys["first"]}"')
    out += [m("robot_id_is_escaped_key", bad, "reject"),
            m("robot_id_is_escaped_key_given_up", bad, "reject", solo=True)]  # fmt: skip
    # the tree's rules: one robot in two children of a Parallel, a duplicate idx, idx past 10^9
    if len(base["children"]) < 2:
        twin = dict(copy.deepcopy(base["children"][0]), idx=base["children"][0]["idx"] + 50)
        two = dict(copy.deepcopy(base), children=[*base["children"], twin])
    else:
        two = copy.deepcopy(base)
    out.append(
        m("parallel_same_robot", json.dumps(dict(two, node_type="Parallel"), indent=1), "reject")
    )
    dup = copy.deepcopy(two)
    dup["children"][-1]["idx"] = dup["children"][0]["idx"]
    out.append(m("idx_duplicate_sibling", json.dumps(dup, indent=1), "reject"))
    out.append(m("idx_past_id_range_all", _with(base, action("idx"), str(10**15)), "reject"))
    return out


# -- ready and status (--faithful) ---------------------------------------------------------------


def _ready(occurrence: int, ref: str, sh: Shapes) -> list[Mutation]:
    base = json.loads(ref)
    good = base["ready"]

    m = _maker("ready", occurrence=occurrence, faithful=True)

    item = lambda d, v: d.update(ready=[v])  # noqa: E731
    out = [
        m(f"item_{kind}", _with(base, item, lit), "reject")
        for kind, lit in sh.numbers + sh.idx_extra
    ]
    note = _set("note")
    for kind, lit in sh.nesting:
        out += [m(f"item_{kind}", _with(base, item, lit), "reject"),
                m(f"extra_field_{kind}", _with(base, note, lit), "reject")]  # fmt: skip
    out.append(m("extra_field_300k_chars", _with(base, note, sh.long), "reject"))
    for form, escaped in sh.keys.items():
        out.append(m(f"key_escaped_{form}", _with(base, note, f'"{escaped}"'), "accept"))
    bad = _with(base, item, f'"{sh.keys["every"]}"')
    out += [m("item_is_escaped_key", bad, "reject"),
            m("item_is_escaped_key_given_up", bad, "reject", solo=True)]  # fmt: skip
    if good == [1]:  # both actions drive robots 0 and 1: never ready together
        out += [m("two_drivers", json.dumps({"ready": [1, 2]}), "reject"),
                m("two_drivers_reversed", json.dumps({"ready": [2, 1]}), "reject")]  # fmt: skip
    return out


def _status(occurrence: int, ref: str, sh: Shapes) -> list[Mutation]:
    base = json.loads(ref)

    m = _maker("status", occurrence=occurrence, faithful=True)

    def key(literal: str) -> str:
        return _with(base, lambda d, v: d["statuses"].update({v: "Success"}), f'"{literal}"')

    keys = (("5000_digits", sh.big), ("20_digits", str(2**64 + 1)), ("minus_1", "-1"),
            ("1e400", "1e400"), ("nan", "NaN"), ("past_id_range", str(10**12)),
            ("5000_zeros_then_1", "0" * 4999 + "1"))  # fmt: skip
    out = [m(f"key_{kind}", key(lit), "reject") for kind, lit in keys]
    first = next(iter(base["statuses"]))
    value, extra = _set("statuses", first), _set("note")
    for kind, lit in sh.nesting:
        out += [m(f"value_{kind}", _with(base, value, lit), "reject"),
                m(f"extra_field_{kind}", _with(base, extra, lit), "reject")]  # fmt: skip
    out.append(m("value_300k_chars", _with(base, value, sh.long), "reject"))
    out.append(m("value_5000_digits", _with(base, value, sh.big), "reject"))
    for form, escaped in sh.keys.items():
        out.append(m(f"key_escaped_{form}", _with(base, extra, f'"{escaped}"'), "accept"))
    bad = key(sh.keys["first"])
    out += [m("key_is_escaped_key", bad, "reject"),
            m("key_is_escaped_key_given_up", bad, "reject", solo=True)]  # fmt: skip
    return out


# -- code --------------------------------------------------------------------------------------

_SPLIT = f"'{PLANTED_KEY[:3]}' + '{PLANTED_KEY[3:]}'"
"""Python joining the key at run time."""


def _code(ref: str, mission: str, occurrence: int) -> list[Mutation]:
    blocks = FENCED.findall(ref)
    execute = next(i for i, b in enumerate(blocks) if "def execute(" in b)
    finished = next((i for i, b in enumerate(blocks) if "def finished(" in b), None)

    made = _maker("code", occurrence=occurrence, mission=mission)

    def m(name: str, text: str, expect: Expect, unit: str = "execute", **kw: Any) -> Mutation:
        return made(name, text, expect, unit=unit, **kw)

    def block(i: int, change: Callable[[str], str]) -> str:
        bs = list(blocks)
        bs[i] = change(bs[i])
        return "\n\n".join(f"```python\n{b}```" for b in bs)

    def prelude(stmt: str, i: int = execute) -> str:
        """``stmt`` as the first statement of block ``i``'s function."""
        body = "    " + stmt.replace("\n", "\n    ") + "\n"
        return block(
            i, lambda b: re.sub(r"(def \w+\([^)]*\):\n)", lambda g: g.group(1) + body, b, count=1)
        )

    def header(number: str, i: int = execute) -> str:
        kind = "execute" if i == execute else "finished"
        return block(i, lambda b: b.replace(b.split("\n", 1)[0], f"# node {number} {kind}", 1))

    big = "7" + "3" * 4999
    url_all = "".join(f"%{ord(c):02X}" for c in PLANTED_KEY)
    # fmt: off
    out = [
        # a number of more than 9 digits (or -1) is no header: the block is then paired with the
        # action by its function's name, or refused
        m("header_5000_digits", header(big), "any"),
        m("header_20_digits", header(str(2**64 + 1)), "any"),
        m("header_past_id_range", header(str(10**12)), "any"),
        m("header_minus_1", header("-1"), "any"),
        m("header_root_node", header("0"), "reject"),
        m("header_unknown_node", header("4242"), "reject"),
        m("returns_robot_2_64", prelude("return {2 ** 64: lib.commands.stop()}"), "reject"),
        m("returns_int_2_70", prelude("return 2 ** 70"), "reject"),
        m("memory_2_64", prelude("memory['big'] = 2 ** 64 + 1"), "any"),
        m("memory_key_joined", prelude(f"memory['note'] = {_SPLIT}"), "any"),
        m("key_url_encoded", prelude(f"key = '{url_all}'"), "accept"),
        m("key_url_encoded_some", prelude(f"key = '{PLANTED_KEY.replace('-', '%2D')}'"), "accept"),
        m("key_python_x_escaped", prelude(f"key = '\\x73{PLANTED_KEY[1:]}'"), "accept"),
        m("key_python_octal", prelude(f"key = '\\163{PLANTED_KEY[1:]}'"), "accept"),
        m("key_python_u_escaped", prelude(f"key = '\\u0073\\u006b{PLANTED_KEY[2:]}'"), "accept"),
        m("key_python_named", prelude(f"key = '\\N{{LATIN SMALL LETTER S}}{PLANTED_KEY[1:]}'"),
          "accept"),
        m("prints_joined_key", prelude(f"print({_SPLIT})"), "any"),
        m("raises_joined_key", prelude(f"raise RuntimeError({_SPLIT})"), "reject"),
        m("raises_escaped_key", prelude(f"raise ValueError('\\x73{PLANTED_KEY[1:]}')"), "reject"),
        m("raises_joined_key_given_up", prelude(f"raise RuntimeError({_SPLIT})"), "reject",
          solo=True),
        m("raises_escaped_key_given_up", prelude(f"raise KeyError('\\u0073{PLANTED_KEY[1:]}')"),
          "reject", solo=True),
    ]
    if finished is not None:
        out += [
            m("finished_header_5000_digits", header(big, finished), "any", unit="finished"),
            m("finished_raises_joined_key", prelude(f"raise RuntimeError({_SPLIT})", finished),
              "reject", unit="finished"),
            m("finished_returns_2_64", prelude("return 2 ** 64", finished), "any",
              unit="finished"),
        ]
    # fmt: on
    return out


# -- the provider's body -----------------------------------------------------------------------


def _wire(stage: str, ref: str, mission: str, occurrence: int, faithful: bool) -> list[Mutation]:
    """Bodies of the wrong shape (retried, then the reference) and absurd usage counts."""

    def m(name: str, replies: tuple[FakeReply, ...], expect: Expect, **kw: Any) -> Mutation:
        where = {"occurrence": occurrence, "mission": mission, "faithful": faithful}
        return Mutation(stage, name, replies, expect, wire=True, **where, **kw)

    big = 10**400
    cost = OPTIONS
    out = [
        m("usage_400_digits", (_reply(ref, usage=(big, big)),), "accept"),
        m("usage_400_digits_negative", (_reply(ref, usage=(-big, 5)),), "accept"),
        m("usage_infinity", (_reply(ref, usage=(float("inf"), float("nan"))),), "accept"),
        m("cached_negative", (_reply(ref, usage=(1000, 200, -5)),), "accept"),
        m("cached_400_digits", (_reply(ref, usage=(1000, 200, big)),), "accept"),
        m("cached_over_prompt", (_reply(ref, usage=(1000, 200, 10**6)),), "accept"),
        m("usage_400_digits_max_cost", (_reply(ref, usage=(big, big)),), "accept", options=cost),
        m("cached_400_digits_max_cost", (_reply(ref, usage=(5, 5, -big)),), "accept", options=cost),
    ]
    if not BODY_REPLIES:
        return _one_run(out, mission)
    from fake_openai import completion_body

    def body(value: Any) -> FakeReply:
        return FakeReply(body=value)

    good = completion_body(ref, usage={"prompt_tokens": 1000, "completion_tokens": 200})
    text = json.dumps(good)
    usage_5000 = text.replace('"prompt_tokens": 1000', '"prompt_tokens": ' + "9" * 5000, 1)
    # the key in the body JSON-escaped (clear once the body is decoded) and escaped twice (the
    # reply text then holds it JSON-escaped), where the reply has room for a remark
    marked = _remark(stage, ref, _MARK)
    body_text = json.dumps(completion_body(marked, usage={"prompt_tokens": 9}))
    every = "".join(f"\\u{ord(c):04x}" for c in PLANTED_KEY)
    once = body_text.replace(_MARK, every, 1).encode()
    twice = body_text.replace(_MARK, every.replace("\\", "\\\\"), 1).encode()
    out += [
        m("message_number", (body(completion_body(ref, message=5)),), "accept"),
        m("message_list", (body(completion_body(ref, message=[ref])),), "accept"),
        m("message_null", (body(completion_body(ref, message=None)),), "accept"),
        m("message_string", (body(completion_body(ref, message=ref)),), "accept"),
        m("choices_empty", (body(dict(good, choices=[])),), "accept"),
        m("choices_object", (body(dict(good, choices={"0": good["choices"][0]})),), "accept"),
        m("choices_null", (body(dict(good, choices=None)),), "accept"),
        m("body_list", (body([good]),), "accept"),
        m("body_null", (FakeReply(raw=b"null"),), "accept"),
        m("key_escaped_in_body", (FakeReply(raw=once),), "accept"),
        m("key_escaped_twice_in_body", (FakeReply(raw=twice),), "accept"),
        m("usage_5000_digits", (FakeReply(raw=usage_5000.encode()),), "accept"),
        m("usage_5000_digits_max_cost", (FakeReply(raw=usage_5000.encode()),), "accept",
          options=cost),
    ]  # fmt: skip
    if stage == "tree":  # (a late call's failure may come after the mission has finished)
        always = (body(completion_body(ref, message=5)),) * 5
        out.append(m("message_number_always", always, "reject", fatal=True))
    return _one_run(out, mission)


def _remark(stage: str, ref: str, remark: str) -> str:
    """``ref`` with ``remark`` where a reply of ``stage`` has room for free text."""
    if stage == "standardise":
        return ref.replace("Assumptions:\n", f"Assumptions:\n- note: {remark}\n", 1)
    if stage == "code":
        return ref.replace("):\n", f"):\n    # note: {remark}\n", 1)
    data = json.loads(ref)
    data["note"] = remark
    return json.dumps(data, indent=1)


def _one_run(mutations: list[Mutation], mission: str) -> list[Mutation]:
    """The mutations, those with :data:`OPTIONS` only on the main mission (so that they share a
    run) and not on the standardise stage (``--no-template`` has none)."""
    return [m for m in mutations if not m.options or (mission == MAIN and m.stage != "standardise")]


OPTIONS = ("--no-template", "--max-cost", "5")
"""The options of the runs of a tree against the rules under ``--faithful --no-template`` and of
absurd usage counts under ``--max-cost`` (one run for them all)."""


# -- spreading over the slots ------------------------------------------------------------------

SLOTS: dict[str, tuple[tuple[str, int], ...]] = {
    "standardise": ((MAIN, 0), (REPLAN, 0)),
    "dependencies": ((MAIN, 0), (REPLAN, 0)),
    "replan": ((REPLAN, 0),),
    "tree": ((MAIN, 0), (REPLAN, 0), (REPLAN, 1)),
    "ready": ((MAIN, 0), (MAIN, 1), (MAIN, 2)),
    "status": ((MAIN, 0), (MAIN, 1)),
    "code": ((MAIN, 0), (MAIN, 1), (REPLAN, 0), (REPLAN, 1), (REPLAN, 2)),
}
"""The slots each stage's mutations may go to."""

REPLANNED = ("idx_5000_digits", "idx_20_digits", "idx_past_id_range", "idx_past_id_range_all",
             "idx_duplicate_sibling", "parallel_same_robot")  # fmt: skip
"""Tree mutations also made for the replanned tree (``tree#1@C09``) wherever they are dealt."""

LATE = 4.0
"""How many chains more a slot called last may need than the first slot (a run derailed at a
slot holds only earlier slots: the later a slot, the fewer runs can take its chains)."""

Load = dict[tuple[str, tuple[str, ...], str, int], tuple[int, int, int]]
"""The mutations each slot has so far (mission, options, stage, occurrence): how many lead a
chain, how many cannot, how many are retried faults (see :func:`mutations._chains`)."""


def _kind(m: Mutation) -> int:
    return 2 if m.retried else 0 if m.can_lead() else 1


def _chains(counts: tuple[int, int, int], chain: int) -> int:
    """The chains a slot with these counts needs: one per mutation that cannot lead, ``chain -
    1`` leaders and two retried faults to a chain."""
    leaders, others, retried = counts
    return max(-(-leaders // max(1, chain - 1)), others, -(-retried // 2))


def _add(load: Load, m: Mutation) -> None:
    at = (m.mission, m.options, m.stage, m.occurrence)
    counts = list(load.get(at, (0, 0, 0)))
    counts[_kind(m)] += 1
    load[at] = (counts[0], counts[1], counts[2])


def load_of(mutations: list[Mutation]) -> Load:
    """The :data:`Load` of mutations already planned (solo and fatal ones run alone)."""
    load: Load = {}
    for m in mutations:
        if not (m.solo or m.fatal):
            _add(load, m)
    return load


def _deal(kinds: list[dict[tuple[str, int], Mutation]], load: Load, chain: int) -> list[Mutation]:
    """Each kind once (a kind: one mutation per slot it can go to), on the slot that needs the
    fewest chains with it (the first such), so that no slot needs many more chains (and so runs)
    than the others."""
    out = []
    for made in kinds:

        def cost(slot: tuple[str, int], made: dict[tuple[str, int], Mutation] = made) -> tuple:
            m = made[slot]
            counts = list(load.get((m.mission, m.options, m.stage, m.occurrence), (0, 0, 0)))
            before = _chains((counts[0], counts[1], counts[2]), chain)
            counts[_kind(m)] += 1
            place = CALL_ORDER[m.mission].index(m.slot) / len(CALL_ORDER[m.mission])
            return _chains((counts[0], counts[1], counts[2]), chain) + LATE * place, before

        m = made[min(made, key=cost)]
        _add(load, m)
        out.append(m)
    return out


def _build(stage: str, mission: str, occurrence: int, sh: Shapes) -> list[Mutation]:
    ref = references(mission)[stage][occurrence]
    if stage == "standardise":
        return _standardise(ref, sh, mission)
    if stage in ("dependencies", "replan"):
        return _analysis(stage, ref, sh, mission, occurrence)
    if stage == "tree":
        return _tree(ref, sh, mission, occurrence)
    if stage == "ready":
        return _ready(occurrence, ref, sh)
    if stage == "status":
        return _status(occurrence, ref, sh)
    return _code(ref, mission, occurrence)


def _kinds(
    made: dict[tuple[str, str, int], list[Mutation]],
) -> list[dict[tuple[str, int], Mutation]]:
    """The mutations made for several slots, grouped by name, in the order first made."""
    by_name: dict[str, dict[tuple[str, int], Mutation]] = {}
    for ms in made.values():
        for m in ms:
            by_name.setdefault(m.name, {})[(m.stage + "@" + m.mission, m.occurrence)] = m
    return list(by_name.values())


def generate(seed: int, load: Load | None = None, chain: int = 4) -> list[Mutation]:
    """The mutations of this module, in a fixed order (the same for the same seed and load).

    Args:
        seed: the seed of the random choices (the digits of the long numbers, the characters of
            the key escaped).
        load: the chains each slot needs for the mutations planned before these
            (:func:`load_of`); these go where it is least. None: no mutation before.
        chain: the most mutations of one slot in a run (:data:`mutations.CHAIN`).

    Returns:
        Every mutation, :data:`PENDING_PRODUCT_FIXES` included.

    Example:
        ids = [m.id for m in generate(20240610)]
    """
    sh = Shapes(random.Random(seed * 7 + 21))
    load = dict(load or {})
    out: list[Mutation] = []
    for stage, slots in SLOTS.items():
        made = {(stage, mi, occ): _build(stage, mi, occ, sh) for mi, occ in slots}
        dealt = _deal(_kinds(made), load, chain)
        out += dealt
        if stage == "tree":  # the replanned tree gets the rules and the idx of each kind too
            again = [
                replace(m, name="replanned_" + m.name)
                for m in made["tree", REPLAN, 1]
                if m.name in REPLANNED and m not in dealt
            ]
            out += again
            for m in again:
                _add(load, m)
    tree = references(MAIN)["tree"][0]
    plain = next(m for m in _tree(tree, sh, MAIN, 0) if m.name == "parallel_same_robot")
    name = "parallel_same_robot_faithful_no_template"
    out.append(replace(plain, name=name, faithful=True, options=OPTIONS))
    wire = {(stage, mi, occ): _wire(stage, references(mi)[stage][occ], mi, occ,
                                    stage in ("ready", "status"))
            for stage, slots in SLOTS.items() for mi, occ in slots}  # fmt: skip
    return out + _deal(_kinds(wire), load, chain)
