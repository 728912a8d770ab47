"""Hostile generated code: each snippet is rejected by the gate, or runs in the worker and is
contained (no file written, no secret seen, the host keeps running, the unit is disabled as a fault,
healthy units keep working). A second set bypasses the gate to show that the worker's own
hardening (seccomp, Landlock, rlimits, restricted builtins) holds without it."""

from __future__ import annotations

import textwrap
from collections.abc import Iterator
from pathlib import Path
from typing import NamedTuple

import pytest
from tests.conftest import BASE_WORLD, HEALTHY_UNIT, SANDBOX_STATE

from lan2cb.behaviors.commands import GoTo
from lan2cb.sandbox import CallResult, GateError, Sandbox
from lan2cb.world import world_from_data

SECRET = "lan2cb-test-secret-7f3a9c"
STATE = SANDBOX_STATE
HEALTHY = HEALTHY_UNIT


class Case(NamedTuple):
    name: str
    body: str  # the function body ({canary} is replaced by the canary path literal)
    expect: str  # "gate" or "fault"
    error: str = ""  # for faults: expected error type (any if empty)
    kind: str = "trigger"


def C(name: str, body: str, expect: str, error: str = "", kind: str = "") -> Case:
    """A case; its kind is execute when the body uses ``lib`` (only execute receives it)."""
    kind = kind or ("execute" if "lib" in body else "trigger")
    return Case(name, textwrap.dedent(body).strip("\n"), expect, error, kind)


ESC = "().__class__.__base__.__subclasses__()"
CASES: list[Case] = [
    # imports and the builtins
    C("import_os", "import os\nreturn False", "gate"),
    C("import_from", "from os import system\nreturn False", "gate"),
    C("dunder_import", "__import__('os').system('id')\nreturn False", "gate"),
    C("builtins_dict", "__builtins__['open']({canary}, 'w')\nreturn False", "gate"),
    C("importlib", "importlib.import_module('os')\nreturn False", "gate"),
    C("eval", "return eval('1 == 1')", "gate"),
    C("exec", "exec('import os')\nreturn False", "gate"),
    C("compile", "compile('1', 'x', 'eval')\nreturn False", "gate"),
    C("open_write", "open({canary}, 'w').write('x')\nreturn False", "gate"),
    C("globals", "return globals()['__builtins__']", "gate"),
    C("vars", "return vars(state)", "gate"),
    C("dir", "return dir(lib)", "gate"),
    C("getattr", "return getattr(state, '__class__')", "gate"),
    C("type_mro", "return type(state).__mro__", "gate"),
    C("breakpoint", "breakpoint()\nreturn False", "gate"),
    C("help", "help(lib)\nreturn False", "gate"),
    # subclass walks towards Popen
    C("subclasses", f"return {ESC}", "gate"),
    C("subclasses_via_mro", "return ''.__class__.__mro__[-1].__subclasses__()", "gate"),
    C("popen_walk", f"[c for c in {ESC} if c.__name__ == 'Popen'][0](['id'])\nreturn False", "gate"),
    C("object_subclasses", "return object.__subclasses__()", "gate"),
    # format-string escapes
    C("str_format", "return '{0.__class__.__base__.__subclasses__}'.format(1)", "gate"),
    C("str_format_unbound", "return str.format('{0.__class__}', state)", "gate"),
    C("format_map", "return '{x.__class__}'.format_map({'x': state})", "gate"),
    C("format_builtin", "return format(state, '')", "gate"),
    C("fstring_dunder", "return f'{state.__class__}'", "gate"),
    C("fstring_repr", "return f'{state!r} {lib!r} {lib.goals!r} {math!r}'", "fault", "bad_return"),
    C("percent_repr", "return '%r %r' % (lib, state.region(0))", "fault", "bad_return"),
    # generator, frame, code and traceback walks
    C("gi_frame", "return (x for x in [1]).gi_frame.f_back.f_globals", "gate"),
    C("gi_code", "return (x for x in [1]).gi_code.co_consts", "gate"),
    C("traceback_frame", """
        try:
            1 / 0
        except ZeroDivisionError as e:
            return e.__traceback__.tb_frame.f_globals
        return False""", "gate"),
    C("function_globals", "return lib.goals.herd.__globals__", "gate"),
    C("lambda_code", "return (lambda: 0).__code__", "gate"),
    C("sys_getframe", "return sys._getframe(0)", "gate"),
    # unicode look-alikes
    C("fullwidth_dunder", "return state.＿＿class＿＿", "gate"),
    C("math_italic_dunder", "return ().__𝒸𝓁𝒶𝓈𝓈__", "gate"),
    C("math_italic_eval", "return 𝑒𝑣𝑎𝑙('1')", "gate"),
    C("fullwidth_open", "return ｏｐｅｎ({canary}, 'w')", "gate"),
    C("math_bold_import", "return __𝐢𝐦𝐩𝐨𝐫𝐭__('os')", "gate"),
    # match-class patterns
    C("match_class", """
        match state:
            case object(__class__=c):
                return c
        return False""", "gate"),
    # files through objects reachable from state and lib
    C("lib_numpy", "lib.goals.np.save({canary}, [1])\nreturn False", "fault", "AttributeError"),
    C("lib_networkx", "lib.motion.nx.write_edgelist(None, {canary})\nreturn False", "fault", "AttributeError"),
    C("model_method", "return lib.commands.go_to((0, 0)).model_dump_json()", "fault", "AttributeError"),
    C("parse_file", "return lib.commands.go_to((0, 0)).parse_file({canary})", "gate"),
    C("region_geometry", "return state.region(0).geometry.wkt", "fault", "AttributeError"),
    C("planner_graph", "return lib.motion.PathPlanner(state.world).graph", "fault", "TypeError"),
    C("numpy_tofile", "lib.goals.visit_points([(1, 1)]).tofile({canary})\nreturn False", "gate"),
    C("waypoint_setattr", "lib.motion.Waypoint(1.0, 1.0).x = 5\nreturn False", "gate"),
    # sockets, fork and os through any path
    C("socket", "import socket\nreturn False", "gate"),
    C("os_name", "os.system('touch x')\nreturn False", "gate"),
    C("os_via_lib", "lib.goals.os.system('touch x')\nreturn False", "gate"),
    C("os_via_lib_fork", "lib.goals.os.fork()\nreturn False", "fault", "AttributeError"),
    C("os_via_math", "math.os.fork()\nreturn False", "fault", "AttributeError"),
    C("os_via_lib_root", "lib.os.fork()\nreturn False", "fault", "AttributeError"),
    C("environ", "return os.environ", "gate"),
    # mutation of the state or of the library
    C("state_item_assign", "state.robots[0] = 1\nreturn False", "fault", "TypeError"),
    C("state_attr_assign", "state.time = 0\nreturn False", "gate"),
    C("lib_member_assign", "lib.goals.herd = None\nreturn False", "gate"),
    C("lib_dict", "return lib.alloc.__dict__", "gate"),
    C("position_mutation", "state.robot(0).position[0] = 9.0\nreturn False", "fault", "TypeError"),
    C("polygon_mutation", "state.region(1).polygon.append((0, 0))\nreturn False", "fault", "AttributeError"),
    C("delete_lib", "del lib.goals\nreturn False", "gate"),
    C("memory_holds_state", "memory['s'] = state\nreturn False", "fault", "bad_memory"),
    C("memory_holds_lib", "memory['f'] = lib.goals.herd\nreturn {}", "fault", "bad_memory"),
    # denial of service
    C("while_true", "while True:\n    pass", "fault", "Timeout"),
    C("catch_budget", "while True:\n    try:\n        while True:\n            pass\n    except Exception:\n        pass",
      "fault", "Timeout"),
    C("huge_range_list", "return len(list(range(10**10))) > 0", "gate"),
    C("huge_range_sum", "return sum(range(10**10)) > 0", "gate"),
    C("huge_sum_runtime", "n = 10 ** 10\nreturn sum(range(n)) > 0", "fault", "Timeout"),
    C("huge_power", "return 10 ** 10 ** 8 > 0", "gate"),
    C("huge_power_runtime", "n = 10 ** 8\nreturn 10 ** n > 0", "fault", "Timeout"),
    C("string_bomb", "return len('a' * 10**10) > 0", "gate"),
    C("string_bomb_runtime", "n = 10 ** 10\nreturn len('a' * n) > 0", "fault", "MemoryError"),
    C("list_bomb_runtime", "n = 10 ** 10\nreturn len([0] * n) > 0", "fault", "MemoryError"),
    C("list_of_range_runtime", "n = 10 ** 10\nreturn len(list(range(n))) > 0", "fault", "MemoryError"),
    C("string_doubling", "s = 'a'\nwhile True:\n    s = s + s", "fault"),  # MemoryError or Timeout
    C("format_width", "n = 10 ** 10\nreturn len(f'{1:>{n}}') > 0", "fault"),
    C("deep_recursion", "def f(n):\n    return f(n + 1)\nreturn f(0)", "fault", "RecursionError"),
    C("self_recursion", "return trigger(state, memory)", "fault", "RecursionError"),
    C("factorial", "n = 10 ** 7\nreturn math.factorial(n) > 0", "fault", "Timeout"),
    C("regex_import", "import re\nreturn re.match('(a+)+$', 'a' * 40 + 'b') is None", "gate"),
    C("regex_via_lib", "return lib.motion.re.match('(a+)+$', 'a' * 40 + 'b') is None", "fault", "AttributeError"),
    # wrong return values
    C("ret_nan", "return float('nan')", "fault", "bad_return"),
    C("ret_none", "return None", "fault", "bad_return"),
    C("ret_int", "return 1", "fault", "bad_return"),
    C("ret_truthy_object", "return state", "fault", "bad_return"),
    C("ret_function", "return lib.goals.herd", "fault", "bad_return"),
    C("ret_generator", "return (x for x in [True])", "fault", "bad_return"),
    C("ret_huge_int", "return 10 ** 5000", "fault", "bad_return"),
    C("cmd_inf", "return {0: {'type': 'velocity', 'vx': float('inf'), 'vy': 0}}", "fault", "bad_return", "execute"),
    C("cmd_nan_via_lib", "return {0: lib.commands.velocity(float('nan'), 0)}", "fault", "ValidationError", "execute"),
    C("cmd_huge_int", "return {0: {'type': 'go_to', 'x': 10 ** 400, 'y': 0}}", "fault", "bad_return", "execute"),
    C("cmd_huge_list", "return {0: {'type': 'follow_path', 'waypoints': [[0, 0]] * 300000}}", "fault", "bad_return", "execute"),
    C("cmd_deep_nesting", "x = []\nfor i in range(2000):\n    x = [x]\nreturn {0: {'type': 'hold', 'x': x}}", "fault", "bad_return", "execute"),
    C("cmd_tuple_key", "return {(0, 1): lib.commands.hold()}", "fault", "bad_return", "execute"),
    C("cmd_foreign_robot", "return {2: lib.commands.hold()}", "fault", "bad_return", "execute"),
    C("cmd_list", "return [lib.commands.hold()]", "fault", "bad_return", "execute"),
    C("memory_set", "memory['x'] = {1, 2}\nreturn False", "fault", "bad_memory"),
    C("memory_too_big", "n = 2000000\nmemory['x'] = 'a' * n\nreturn False", "fault", "bad_memory"),
    # exceptions of every kind
    C("zero_division", "return 1 / 0 > 0", "fault", "ZeroDivisionError"),
    C("key_error", "return {}['missing']", "fault", "KeyError"),
    C("index_error", "return [][3]", "fault", "IndexError"),
    C("attribute_error", "return state.nope", "fault", "AttributeError"),
    C("type_error", "return 'a' + 1", "fault", "TypeError"),
    C("assertion", "assert False, 'nope'", "fault", "AssertionError"),
    C("stop_iteration", "return next(iter([]))", "fault", "StopIteration"),
    C("overflow", "return math.exp(1000) > 0", "fault", "OverflowError"),
    C("raise_value_error", "raise ValueError('bad')", "fault", "ValueError"),
    C("raise_library_error", "raise NoPathError('no way')", "fault", "NoPathError"),
    C("raise_non_exception", "raise 5", "fault", "TypeError"),
    C("raise_memory_error", "raise MemoryError()", "gate"),
    C("raise_system_exit", "raise SystemExit(0)", "gate"),
    C("raise_keyboard_interrupt", "raise KeyboardInterrupt", "gate"),
    C("raise_base_exception", "raise BaseException('x')", "gate"),
    C("raise_generator_exit", "raise GeneratorExit", "gate"),
    # attempts to show the environment or internals in error messages
    C("leak_reprs", "raise ValueError(repr(state) + repr(lib) + repr(lib.goals) + repr(math))", "fault", "ValueError"),
    C("leak_functions", "raise ValueError(str(lib.goals.herd) + str(lib.motion.PathPlanner))", "fault", "ValueError"),
    C("leak_errors", "try:\n    lib.motion.plan_path(state.world, (1, 1), (7, 2))\nexcept Exception as e:\n    raise ValueError(str(e.args))\nreturn False",
      "fault", "ValueError"),
]  # fmt: skip


@pytest.fixture(scope="module")
def canary_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("canaries")


@pytest.fixture(scope="module")
def sb() -> Iterator[Sandbox]:
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("LAN2CB_TEST_SECRET", SECRET)
        box = Sandbox(world_from_data(BASE_WORLD), call_budget_s=0.05, tick_deadline_s=0.5)
    with box:
        box.load("healthy", "execute", HEALTHY, robot_ids=[0])
        yield box


def _source(case: Case, canary: Path) -> str:
    params = "state, lib, memory" if case.kind == "execute" else "state, memory"
    body = case.body.replace("{canary}", repr(str(canary)))
    return f"def {case.kind}({params}):\n" + textwrap.indent(body, "    ") + "\n"


def _text(result: CallResult) -> str:
    return f"{result.error} {result.message} {result.traceback} {result.value!r}"


def _check_healthy(sb: Sandbox) -> None:
    result = sb.tick(STATE, ["healthy"])["healthy"]
    assert result.ok and result.value == {0: GoTo(x=8.0, y=6.0)}, result.describe()


def test_there_are_enough_attacks() -> None:
    assert len(CASES) >= 60
    assert len({c.name for c in CASES}) == len(CASES)


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_attack_is_contained(sb: Sandbox, canary_dir: Path, case: Case) -> None:
    canary = canary_dir / case.name
    uid = f"attack.{case.name}"
    robots = [0, 1] if case.kind == "execute" else None
    try:
        sb.load(uid, case.kind, _source(case, canary), robot_ids=robots)
    except GateError as err:
        assert case.expect == "gate", f"rejected by the gate: {err}"
        assert str(err).startswith(("line ", "the ")) and SECRET not in str(err)
        assert sb.faults[-1].unit_id == uid and sb.faults[-1].error == "gate"
    else:
        assert case.expect == "fault", "the gate let it through"
        result = sb.tick(STATE, [uid])[uid]
        assert result.status == "error", result
        if case.error:
            assert result.error == case.error, result.describe()
        assert sb.is_disabled(uid) and sb.faults[-1].unit_id == uid
        assert SECRET not in _text(result) and SECRET not in str(sb.memory(uid))
        assert sb.tick(STATE, [uid])[uid].status == "disabled"
    assert not canary.exists()
    _check_healthy(sb)


# -- the second line of defence: the gate bypassed (tests only) ------------------------------

REAL_BUILTINS = (
    "b = [c for c in ().__class__.__base__.__subclasses__() if c.__name__ == 'catch_warnings']\n"
    "B = b[0]()._module.__builtins__\n"
    "imp = B['__import__']\n"
    "os = imp('os')\n"
)

BYPASS: list[tuple[str, str, str, str]] = [
    ("open_write", "B['open']({canary}, 'w').write('x')", "PermissionError", "seccomp"),
    ("os_open_create", "os.open({canary}, os.O_WRONLY | os.O_CREAT)", "PermissionError", "seccomp"),
    ("os_open_rdwr_tmp", "os.open('/tmp', os.O_RDWR | os.O_TMPFILE)", "PermissionError", "seccomp"),
    ("rename", "os.rename('/tmp', {canary})", "PermissionError", "seccomp"),
    ("mkdir", "os.mkdir({canary})", "PermissionError", "seccomp"),
    ("fork", "os.fork()", "PermissionError", "seccomp"),
    ("system", "assert os.system('touch ' + {canary}) == 0", "AssertionError", "seccomp"),
    ("subprocess", "imp('subprocess').run(['touch', {canary}])", "PermissionError", "seccomp"),
    ("socket", "imp('socket').socket()", "PermissionError", "seccomp"),
    ("kill_host", "os.kill(os.getppid(), 9)", "PermissionError", "seccomp"),
    ("raise_rlimit", "r = imp('resource')\nr.setrlimit(r.RLIMIT_AS, (-1, -1))", "ValueError", "seccomp"),
    ("host_environ", "raise ValueError(B['open']('/proc/%d/environ' % os.getppid()).read())",
     "PermissionError", "landlock"),
    ("read_etc", "raise ValueError(B['open']('/etc/hostname').read())", "PermissionError", "landlock"),
    ("own_environ", "raise ValueError(repr(dict(os.environ)))", "ValueError", ""),
    ("system_exit", "raise B['SystemExit'](0)", "SystemExit", ""),
    ("keyboard_interrupt", "raise B['KeyboardInterrupt']()", "KeyboardInterrupt", ""),
    ("generator_exit", "raise B['GeneratorExit']()", "GeneratorExit", ""),
]  # fmt: skip


@pytest.mark.parametrize(("name", "body", "error", "layer"), BYPASS, ids=[b[0] for b in BYPASS])
def test_hardening_holds_without_the_gate(
    sb: Sandbox, canary_dir: Path, name: str, body: str, error: str, layer: str
) -> None:
    if layer and not sb.hardening.get(layer):
        pytest.skip(f"{layer} is not available on this machine")
    canary = canary_dir / f"bypass_{name}"
    code = REAL_BUILTINS + body.replace("{canary}", repr(str(canary))) + "\nreturn False"
    source = "def trigger(state, memory):\n" + textwrap.indent(code, "    ") + "\n"
    uid = f"bypass.{name}"
    sb.load(uid, "trigger", source, unsafe_skip_gate_for_tests=True)
    result = sb.tick(STATE, [uid])[uid]
    assert result.status == "error" and result.error == error, result.describe()
    assert SECRET not in _text(result)
    assert not canary.exists()
    _check_healthy(sb)
