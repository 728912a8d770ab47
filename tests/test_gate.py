"""The code gate: realistic units pass; every rejection rule gives its exact message and line."""

from __future__ import annotations

import ast

import pytest

from lan2cb.errors import Lan2cbError
from lan2cb.sandbox import GateError, check_unit, gate_problems
from lan2cb.sandbox.allowed import SAFE_FUNCTIONS, builtin_names
from lan2cb.sandbox.gate import MAX_SOURCE_CHARS
from lan2cb.sandbox.reference import unit_reference

VISIT_REGIONS = '''
def execute(state, lib, memory):
    """Send robots 0-2 to the centres of regions 0 and 1 without crossing paths."""
    ids = [0, 1, 2]
    goals = [state.region(i).centroid for i in (0, 1)]
    starts = [state.robot(i).position for i in ids]
    order = lib.alloc.min_conflict(starts, goals)
    return {rid: lib.commands.go_to(goals[g], speed=0.5) for rid, g in zip(ids, order) if g >= 0}
'''

SPIRAL = """
def execute(state, lib, memory):
    cx, cy = state.region(0).centroid
    ts = [i * 0.3 for i in range(60)]
    spiral = [(cx + 0.05 * t * math.cos(t), cy + 0.05 * t * math.sin(t)) for t in ts]
    memory["laps"] = memory.get("laps", 0) + 1
    return {0: lib.commands.follow_path(spiral, speed=0.4)}
"""

ALL_IN_PEN = """
def finished(state, memory):
    pen = state.region(0)
    return all(pen.contains(r.position) for r in state.robots)
"""

NEAR_LAKE = """
def trigger(state, memory):
    lakes = [r for r in state.regions if r.forbidden]
    for robot in state.robots:
        for lake in lakes:
            if lake.distance(robot.position) < 0.5:
                return True
    return False
"""

HELPERS = """
def mission_finished(state, memory) -> bool:
    def dist(a: tuple, b: tuple) -> float:
        return math.hypot(a[0] - b[0], a[1] - b[1])
    closest = min(state.robots, key=lambda r: dist(r.position, (5, 5)))
    try:
        far = dist(closest.position, (5, 5)) > 1
    except (KeyError, ValueError) as exc:
        raise ValueError(f"bad state: {exc}")
    total = 0
    for i, r in enumerate(state.robots):
        if i > 10:
            break
        total += 1
    assert total >= 0
    x, *rest = [1, 2, 3]
    flags = {k: v for k, v in [("a", 1)]}
    memory["n"] = (n := len(rest))
    del flags["a"]
    return not far and total > 0 and n == 2 and 2 ** 10 > 3
"""


@pytest.mark.parametrize(
    ("source", "kind"),
    [
        (VISIT_REGIONS, "execute"),
        (SPIRAL, "execute"),
        (ALL_IN_PEN, "finished"),
        (NEAR_LAKE, "trigger"),
        (HELPERS, "mission_finished"),
    ],
    ids=["visit_regions", "spiral", "all_in_pen", "near_lake", "helpers"],
)
def test_realistic_units_pass(source: str, kind: str) -> None:
    result = check_unit(source, kind)
    assert result.kind == kind
    assert result.nodes > 10
    assert gate_problems(source, kind) == []


def test_annotations_are_stripped_before_compiling() -> None:
    tree = check_unit(HELPERS, "mission_finished").tree
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef):
            assert node.returns is None
            assert all(a.annotation is None for a in node.args.args)


def _one(source: str, kind: str = "trigger") -> list[str]:
    return [str(p) for p in gate_problems(source, kind)]


def T(*body: str) -> str:
    """A trigger unit with the given body lines (the def is line 1)."""
    return "def trigger(state, memory):\n" + "".join(f"    {line}\n" for line in body)


REJECTIONS: list[tuple[str, str, str, list[str]]] = [
    ("import", T("import os", "return False"), "trigger",
     ["line 2: imports are not allowed (import os); `math` and `lib` are already available"]),
    ("from_import", T("from os import path", "return False"), "trigger",
     ["line 2: imports are not allowed (from os import path); `math` and `lib` are already available"]),
    ("top_level_import", "import math\n" + T("return False"), "trigger",
     ["line 1: an import (import math) at top level is not allowed; the unit must contain only "
      "'def trigger(state, memory):' (no imports, no top-level code)"]),
    ("top_level_code", "x = 1\n" + T("return False"), "trigger",
     ["line 1: an assignment at top level is not allowed; the unit must contain only "
      "'def trigger(state, memory):' (no imports, no top-level code)"]),
    ("dunder_import", T("return __import__('os')"), "trigger",
     ["line 2: names starting with '_' are not allowed (__import__)"]),
    ("underscore_name", T("_x = 1", "return False"), "trigger",
     ["line 2: names starting with '_' are not allowed (_x)"]),
    ("dunder_attribute", T("return state.__class__"), "trigger",
     ["line 2: attributes starting with '_' are not allowed (state.__class__)"]),
    ("attribute_assignment", T("state.time = 5", "return False"), "trigger",
     ["line 2: assigning to attributes is not allowed (state.time = ...)"]),
    ("attribute_deletion", T("del state.time", "return False"), "trigger",
     ["line 2: deleting attributes is not allowed (del state.time)"]),
    ("global", T("global g", "return False"), "trigger",
     ["line 2: 'global' is not allowed; keep state in memory"]),
    ("nonlocal", T("def f():", "    nonlocal state", "return False"), "trigger",
     ["line 3: 'nonlocal' is not allowed; keep state in memory"]),
    ("class", T("class A:", "    pass", "return False"), "trigger",
     ["line 2: classes are not allowed"]),
    ("yield", T("yield 1"), "trigger",
     ["line 2: 'yield' is not allowed (no generators); return a list"]),
    ("yield_from", T("yield from []"), "trigger",
     ["line 2: 'yield from' is not allowed (no generators); return a list"]),
    ("async_def", T("async def f():", "    pass", "return False"), "trigger",
     ["line 2: async functions are not allowed"]),
    ("await", "async def trigger(state, memory):\n    await x\n", "trigger",
     ["line 1: async functions are not allowed"]),
    ("with", T("with state as s:", "    pass", "return False"), "trigger",
     ["line 2: 'with' statements are not allowed"]),
    ("match", T("match state:", "    case object(time=t):", "        pass", "return False"),
     "trigger", ["line 2: 'match' statements are not allowed; use if/elif"]),
    ("bare_except", T("try:", "    pass", "except:", "    pass", "return False"), "trigger",
     ["line 4: a bare 'except:' is not allowed; name the exception, e.g. 'except Exception:'"]),
    ("finally", T("try:", "    pass", "except Exception:", "    pass", "finally:", "    pass",
                  "return False"), "trigger",
     ["line 7: 'finally' is not allowed; handle errors with 'except'"]),
    ("except_base", T("try:", "    pass", "except BaseException:", "    pass", "return False"),
     "trigger", ["line 4: 'BaseException' is not allowed; catch Exception instead"]),
    ("except_expression", T("try:", "    pass", "except state.error:", "    pass", "return False"),
     "trigger", ["line 4: an 'except' clause must name exceptions, e.g. "
                 "'except (KeyError, ValueError):', not state.error"]),
    ("eval", T("return eval('1')"), "trigger", ["line 2: 'eval' is not allowed"]),
    ("exec", T("exec('1')", "return False"), "trigger", ["line 2: 'exec' is not allowed"]),
    ("getattr", T("return getattr(state, 'time')"), "trigger",
     ["line 2: 'getattr' is not allowed"]),
    ("type", T("return type(state)"), "trigger", ["line 2: 'type' is not allowed"]),
    ("open", T("open('/tmp/x', 'w')", "return False"), "trigger",
     ["line 2: 'open' is not allowed: generated code cannot use files"]),
    ("print", T("print(state)", "return False"), "trigger",
     ["line 2: 'print' is not allowed: generated code has no output; return values (or keep notes "
      "in memory)"]),
    ("format_attribute", T("return '{0.__class__}'.format(state)"), "trigger",
     ["line 2: the attribute 'format' is not allowed ('{0.__class__}'.format); use an f-string"]),
    ("frame_attribute", T("g = (x for x in [1])", "return g.gi_frame.f_back"), "trigger",
     ["line 3: the attribute 'f_back' is not allowed (g.gi_frame.f_back)",
      "line 3: the attribute 'gi_frame' is not allowed (g.gi_frame)"]),
    ("mro", T("return int.mro()"), "trigger", ["line 2: the attribute 'mro' is not allowed (int.mro)"]),
    ("unknown_name", T("return np.zeros(3)"), "trigger",
     ["line 2: unknown name 'np' (numpy is not available; use lists, math and lib)"]),
    ("lookalike_dunder", T("return ().__𝒸𝓁𝒶𝓈𝓈__"), "trigger",
     ["line 2: attributes starting with '_' are not allowed (().__class__) (written with look-alike "
      "Unicode characters)"]),
    ("lookalike_eval", T("return 𝑒𝑣𝑎𝑙('1')"), "trigger",
     ["line 2: 'eval' is not allowed (written with look-alike Unicode characters)"]),
    ("fullwidth_exec", T("return ｅｘｅｃ('1')"), "trigger",
     ["line 2: 'exec' is not allowed (written with look-alike Unicode characters)"]),
    ("fullwidth_underscore", T("return state.＿＿class＿＿"), "trigger",
     ["line 2: syntax error: invalid character '＿' (U+FF3F)"]),
    ("decorator", "@staticmethod\n" + T("return False"), "trigger",
     ["line 1: 'staticmethod' is not allowed", "line 1: decorators are not allowed"]),
    ("wrong_name", "def run(state, memory):\n    return False\n", "trigger",
     ["line 1: the function must be named 'trigger', not 'run'"]),
    ("wrong_parameters", "def execute(state, memory):\n    return {}\n", "execute",
     ["line 1: 'execute' must take exactly (state, lib, memory), got (state, memory)"]),
    ("defaults", "def trigger(state, memory=None):\n    return False\n", "trigger",
     ["line 1: 'trigger' must take exactly (state, memory), got (state, memory=None)"]),
    ("two_functions", T("return False") + T("return True"), "trigger",
     ["line 3: only one top-level function is allowed ('def trigger(state, memory):'); put "
      "helpers inside it"]),
    ("no_function", '"""just a docstring"""\n', "trigger",
     ["the unit must define exactly one function: 'def trigger(state, memory):'"]),
    ("big_power", T("return 10 ** 10 ** 8 > 1"), "trigger",
     ["line 2: the power 10 ** 10 ** 8 is too large"]),
    ("big_pow_call", T("return pow(2, 100000) > 1"), "trigger",
     ["line 2: the power pow(2, 100000) is too large"]),
    ("big_shift", T("return 1 << 100000 > 1"), "trigger", ["line 2: the shift 1 << 100000 is too large"]),
    ("big_repeat", T("s = 'a' * 10 ** 10", "return False"), "trigger",
     ["line 2: repeating a sequence that many times is too large ('a' * 10 ** 10; at most 1000000)"]),
    ("big_list_repeat", T("s = [0] * 10 ** 10", "return False"), "trigger",
     ["line 2: repeating a sequence that many times is too large ([0] * 10 ** 10; at most 1000000)"]),
    ("big_range", T("return sum(range(10 ** 10)) > 0"), "trigger",
     ["line 2: range() of 10000000000 numbers is too large (at most 10000000)"]),
    ("syntax_error", T("return (("), "trigger", ["line 2: syntax error: '(' was never closed"]),
    ("too_deep", T("return " + "-" * 200 + "1"), "trigger",
     ["the code is nested too deeply (more than 100 levels)"]),
    ("too_many_nodes", T(*[f"a=[{i},{i},{i}]" for i in range(1000)], "return False"),
     "trigger", ["the code is too large (more than 5000 syntax nodes)"]),
    ("too_long", T("return False") + "#" * MAX_SOURCE_CHARS, "trigger",
     [f"the code is too long ({MAX_SOURCE_CHARS + 45} characters; at most {MAX_SOURCE_CHARS})"]),
]  # fmt: skip


@pytest.mark.parametrize(
    ("source", "kind", "expected"),
    [pytest.param(s, k, e, id=name) for name, s, k, e in REJECTIONS],
)
def test_rejection_messages(source: str, kind: str, expected: list[str]) -> None:
    assert _one(source, kind) == expected
    with pytest.raises(GateError) as info:
        check_unit(source, kind)
    assert str(info.value) == "\n".join(expected)
    assert isinstance(info.value, Lan2cbError)


def test_unknown_kind_and_error_line() -> None:
    with pytest.raises(GateError, match="unknown unit kind 'bogus'"):
        check_unit(T("return False"), "bogus")
    with pytest.raises(GateError) as info:
        check_unit(T("x = 1", "import os", "return False"), "trigger")
    assert info.value.line == 3
    assert info.value.problems[0].line == 3


def test_every_problem_is_listed_in_line_order() -> None:
    source = T("import os", "state.x = 1", "return eval('1')")
    lines = [p.line for p in gate_problems(source, "trigger")]
    assert lines == sorted(lines) == [2, 3, 4]


def test_nfkc_normalised_names_are_checked() -> None:
    # Python folds look-alike letters into plain ASCII identifiers; the gate sees the folded name.
    tree = ast.parse("𝓈𝓉𝒶𝓉𝑒.__𝒹𝒾𝒸𝓉__")
    attr = tree.body[0].value  # type: ignore[attr-defined]
    assert attr.attr == "__dict__" and attr.value.id == "state"
    assert "attributes starting with '_'" in _one(T("return 𝓈𝓉𝒶𝓉𝑒.__𝒹𝒾𝒸𝓉__"))[0]


def test_nested_functions_lambdas_and_comprehensions_are_gated_too() -> None:
    source = T("def helper():", "    return __import__('os')", "f = lambda: open('x')",
               "return [eval(x) for x in 'a']")  # fmt: skip
    assert _one(source) == [
        "line 3: names starting with '_' are not allowed (__import__)",
        "line 4: 'open' is not allowed: generated code cannot use files",
        "line 5: 'eval' is not allowed",
    ]


def test_unit_reference_describes_what_the_gate_accepts() -> None:
    text = unit_reference(call_budget_s=0.1)
    assert "def execute(state, lib, memory):" in text and "0.1 s" in text
    assert "state.robot(robot_id)" in text and "state.arena.contains(point, margin=0.0)" in text
    assert all(name in text for name in SAFE_FUNCTIONS)
    for name in SAFE_FUNCTIONS:  # every builtin the text offers passes the gate
        assert gate_problems(T(f"x = {name}", "return False"), "trigger") == []
    assert "print" not in builtin_names() and "eval" in text
