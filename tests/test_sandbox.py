"""The sandbox host API: loading, ticks, memory, result checks, dry runs, hardening, restarts."""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from tests.conftest import BASE_WORLD
from tests.test_gate import ALL_IN_PEN, NEAR_LAKE, SPIRAL, VISIT_REGIONS

from lan2cb.behaviors.commands import FollowPath, GoTo, Hold, follow_path
from lan2cb.behaviors.controller import Controller
from lan2cb.sandbox import GateError, Sandbox, SandboxError
from lan2cb.sandbox.library import COMMAND_CACHE_POINTS, COMMAND_CACHE_SIZE, build_lib
from lan2cb.sandbox.protocol import decode
from lan2cb.sandbox.results import ResultError, check_commands
from lan2cb.sandbox.units import _command_json
from lan2cb.world import World, world_from_data


def dynamic(t: float = 1.0, positions: list[tuple[float, float]] | None = None) -> dict[str, Any]:
    """The dynamic state of the conftest world (3 robots, 1 object)."""
    positions = positions or [(1.0, 1.0), (2.0, 1.0), (3.0, 1.0)]
    return {
        "time": t,
        "robots": [
            {"id": i, "position": list(p), "velocity": [0.1, 0.0], "heading": 0.5}
            for i, p in enumerate(positions)
        ],
        "objects": [{"id": 0, "position": [5.0, 5.0], "velocity": [0.0, 0.2]}],
        "coverage": {0: 0.25, 1: 0.0},
    }


@pytest.fixture(scope="module")
def world() -> World:
    return world_from_data(BASE_WORLD)


@pytest.fixture(scope="module")
def sb(world: World) -> Iterator[Sandbox]:
    with Sandbox(world, call_budget_s=0.05, tick_deadline_s=0.5) as box:
        yield box


COUNTER = """
def trigger(state, memory):
    memory["n"] = memory.get("n", 0) + 1
    return memory["n"] >= 3
"""


def test_round_trip_of_conditions_and_commands(sb: Sandbox) -> None:
    sb.load("rt.trigger", "trigger", "def trigger(state, memory):\n    return state.time > 0.5\n")
    sb.load(
        "rt.execute",
        "execute",
        "def execute(state, lib, memory):\n"
        "    return {0: lib.commands.go_to((4, 4), speed=0.5), '1': lib.commands.hold()}\n",
        robot_ids=[0, 1],
    )
    out = sb.tick(dynamic(1.0), ["rt.trigger", "rt.execute"])
    assert list(out) == ["rt.trigger", "rt.execute"]
    assert out["rt.trigger"].ok and out["rt.trigger"].value is True
    commands = out["rt.execute"].value
    assert commands == {0: GoTo(x=4, y=4, speed=0.5), 1: Hold()}
    assert sb.tick(dynamic(0.1), ["rt.trigger"])["rt.trigger"].value is False


def test_memory_persists_and_is_isolated_per_unit(sb: Sandbox) -> None:
    sb.load("mem.a", "trigger", COUNTER)
    sb.load("mem.b", "trigger", COUNTER)
    values = [sb.tick(dynamic(), ["mem.a"])["mem.a"].value for _ in range(3)]
    assert values == [False, False, True]
    assert sb.memory("mem.a") == {"n": 3}
    assert sb.memory("mem.b") == {}
    assert sb.tick(dynamic(), ["mem.b"])["mem.b"].value is False
    assert sb.memory("mem.b") == {"n": 1}


def test_execute_results_are_validated(sb: Sandbox) -> None:
    cases = {
        "foreign_robot": ("{2: lib.commands.hold()}", "robot 2 is not one of this action's robots"),
        "nan": ("{0: {'type': 'go_to', 'x': float('nan'), 'y': 0.0}}", "NaN or infinity"),
        "not_a_dict": ("[lib.commands.hold()]", "must return a dict"),
        "bool_key": ("{True: lib.commands.hold()}", "robot ids must be ints"),
        "bad_command": ("{0: {'type': 'teleport'}}", "is not valid"),
        "not_a_command": ("{0: 'go'}", "must come from lib.commands"),
        "waypoint": ("{0: lib.motion.Waypoint(1.0, 1.0)}", "is a Waypoint, not a command"),
    }
    for name, (expr, message) in cases.items():
        uid = f"bad.{name}"
        sb.load(uid, "execute", f"def execute(state, lib, memory):\n    return {expr}\n", [0, 1])
        result = sb.tick(dynamic(), [uid])[uid]
        assert result.status == "error", name
        assert message in result.message, (name, result.message)
        assert sb.is_disabled(uid)
        assert sb.tick(dynamic(), [uid])[uid].status == "disabled"
    plain = "def execute(state, lib, memory):\n    return {0: {'type': 'velocity', 'vx': 0.1, 'vy': 0}}\n"
    sb.load("ok.dict", "execute", plain, [0])
    assert sb.tick(dynamic(), ["ok.dict"])["ok.dict"].ok


LONG_PATH = """
def execute(state, lib, memory):
    points = [(5.0 + 2.0 * math.cos(i * 0.0125), 4.0 + 2.0 * math.sin(i * 0.0125))
              for i in range(500)]
    speed = 0.4
    if 10 <= state.time < 20:
        points[250] = (points[250][0] + 0.01, points[250][1])
    if 20 <= state.time < 30:
        speed = 0.5
    if 30 <= state.time < 40:
        points[499] = (float("nan"), 0.0)
    if 40 <= state.time < 50:
        return {2: lib.commands.follow_path(points, speed=speed)}
    if state.time >= 50:
        return {0: {"type": "follow_path", "waypoints": [{"x": p[0], "y": p[1]} for p in points],
                    "speed": float("inf") if state.time >= 60 else 0.4}}
    return {0: lib.commands.follow_path(points, speed=speed)}
"""


def _circle(moved: int | None = None) -> list[tuple[float, float]]:
    points = [(5.0 + 2.0 * math.cos(i * 0.0125), 4.0 + 2.0 * math.sin(i * 0.0125))
              for i in range(500)]  # fmt: skip
    if moved is not None:
        points[moved] = (points[moved][0] + 0.01, points[moved][1])
    return points


def test_an_unchanged_long_path_is_the_same_command_and_keeps_progress(
    sb: Sandbox, world: World
) -> None:
    sb.load("long.same", "execute", LONG_PATH, [0])
    ctrl = Controller(world)
    first = sb.tick(dynamic(1.0), ["long.same"])["long.same"].value[0]
    assert first == follow_path(_circle(), speed=0.4)
    pos = np.array([r.position for r in world.robots], dtype=float)
    pos[0] = (7.0, 4.0)  # on the first waypoint
    for step in range(60):
        value = sb.tick(dynamic(1.0 + step * 0.05), ["long.same"])["long.same"].value
        assert value[0] is first  # recognised by its text, not parsed or validated again
        ctrl.set_command(0, value[0])
        pos = pos + ctrl.velocities(pos) * world.dt
    assert ctrl.command(0) is first
    assert math.dist(pos[0], (7.0, 4.0)) > 0.8  # progress along the path was kept
    assert sb.dry_run("long.same", dynamic(2.0)).value[0] == first  # dry runs validate in full


def test_a_changed_long_path_is_validated_and_restarts(sb: Sandbox, world: World) -> None:
    sb.load("long.changed", "execute", LONG_PATH, [0])
    ctrl = Controller(world)
    first = sb.tick(dynamic(1.0), ["long.changed"])["long.changed"].value[0]
    pos = np.array([r.position for r in world.robots], dtype=float)
    pos[0] = (7.0, 4.0)
    for _ in range(60):
        ctrl.set_command(0, sb.tick(dynamic(1.0), ["long.changed"])["long.changed"].value[0])
        pos = pos + ctrl.velocities(pos) * world.dt
    expected = {10.0: follow_path(_circle(moved=250), speed=0.4),
                20.0: follow_path(_circle(), speed=0.5)}  # fmt: skip
    for t, command in expected.items():
        value = sb.tick(dynamic(t), ["long.changed"])["long.changed"].value[0]
        assert value == command and value is not first and value != first
        ctrl.set_command(0, value)
        assert ctrl.command(0) is value
        v = ctrl.velocities(pos)[0]
        back = np.array((7.0, 4.0)) - pos[0]
        assert float(np.dot(v, back)) > 0.9 * np.hypot(*v) * np.hypot(*back)  # to waypoint 0
        assert sb.tick(dynamic(t + 1), ["long.changed"])["long.changed"].value[0] is value
    again = sb.tick(dynamic(1.0), ["long.changed"])["long.changed"].value[0]
    assert again == first  # back to the first path: validated again


@pytest.mark.parametrize(
    ("t", "message"),
    [
        (30.0, "finite"),  # NaN in a waypoint: refused in the worker
        (40.0, "robot 2 is not one of this action's robots"),
        (60.0, "NaN or infinity"),  # a plain dict with an infinite speed
    ],
    ids=["nan_point", "foreign_robot", "infinite_speed_dict"],
)
def test_a_command_that_turns_invalid_after_a_cached_one_is_rejected(
    sb: Sandbox, t: float, message: str
) -> None:
    uid = f"long.invalid.{int(t)}"
    sb.load(uid, "execute", LONG_PATH, [0])
    for start in (1.0, 50.0):  # the cached path as a command object, then as a plain dict
        for _ in range(3):
            assert sb.tick(dynamic(start), [uid])[uid].ok
    result = sb.tick(dynamic(t), [uid])[uid]
    assert result.status == "error" and message in result.message, result.message
    assert sb.is_disabled(uid) and sb.faults[-1].unit_id == uid


def test_host_recognises_only_the_exact_text_it_validated() -> None:
    cache: dict[int, tuple[Any, Any]] = {}
    text = '{"type":"go_to","x":1.0,"y":2.0,"speed":0.5,"tolerance":0.05}'
    first = check_commands([[0, text]], frozenset({0, 1}), cache)[0]
    assert first == GoTo(x=1, y=2, speed=0.5)
    assert check_commands([[0, text]], frozenset({0, 1}), cache)[0] is first
    assert check_commands([["0", text]], frozenset({0, 1}), cache)[0] is first
    other = check_commands([[1, text]], frozenset({0, 1}), cache)[1]  # per robot
    assert other == first and other is not first
    moved = check_commands([[0, text.replace("2.0", "2.5")]], frozenset({0, 1}), cache)[0]
    assert moved == GoTo(x=1, y=2.5, speed=0.5)
    for bad, message in [
        (text.replace("2.0", "NaN"), "NaN or infinity"),
        (text.replace("2.0", "1e999"), "NaN or infinity"),
        (text.replace("0.5", "-0.5"), "is not valid"),
        (text[:-1], "not valid JSON"),
        ("[" * 100_000, "not valid JSON"),
        ('"go_to"', "must be a lib.commands command"),
    ]:
        cache_before = dict(cache)
        with pytest.raises(ResultError, match=message):
            check_commands([[0, bad]], frozenset({0, 1}), cache)
        assert cache == cache_before  # nothing invalid is ever kept
    with pytest.raises(ResultError, match="robot 2 is not one"):
        check_commands([[2, text]], frozenset({0, 1}), cache)
    as_dict = check_commands([[0, decode(text)]], frozenset({0, 1}), cache)[0]
    assert as_dict == first  # a decoded dict is validated too (and kept by equality)
    assert check_commands([[0, decode(text)]], frozenset({0, 1}), cache)[0] is as_dict


def test_follow_path_is_reused_only_for_exactly_equal_plain_arguments() -> None:
    lib, _errors = build_lib()
    path = lib.commands.follow_path
    points = _circle()
    assert path(points, speed=0.4) is not path(points, speed=0.4)  # kept once seen again
    first = path(points, speed=0.4)
    assert path(list(points), speed=0.4) is first
    assert path([list(p) for p in points], speed=0.4) is first  # lists of lists alike
    assert path(_circle(moved=250), speed=0.4) is not first
    assert path(points, speed=0.5) is not first and path(points) is not first
    assert path(points, 0.4) == first  # given by position: another key, an equal command
    # ints and floats give equal commands, but never share one (exact keys, issue 20)
    ints = path([(1, 2)], speed=1)
    assert path([(1.0, 2.0)], speed=1) == ints
    assert path([(1, 2)], speed=1) is not path([(1.0, 2.0)], speed=1)
    assert path([(1, 2)], speed=True) is not path([(1, 2)], speed=1)
    with pytest.raises(ValueError, match="float"):  # 1 + 0j == 1, and is still refused
        path([(1 + 0j, 2)], speed=1)
    with pytest.raises(ValueError, match="finite"):
        path([(float("nan"), 2.0)])
    dicts = [{"x": 1.0, "y": 2.0}]
    assert path(dicts) is not path(dicts) and path(dicts) is not path(dicts)  # built each time
    kept = len(path._cache.results)
    for i in range(5):  # a path that changes every call is never kept
        path([(i + 0.5, 1.0)] * 100)
    assert len(path._cache.results) == kept
    # the wire text of a long command is made once per command object
    wire = _command_json(0, first)
    assert _command_json(0, first) is wire and len(decode(wire)) > 10_000
    assert decode(decode(wire)) == decode(first._obj.model_dump_json())
    # bounded in number and in waypoints
    for i in range(COMMAND_CACHE_SIZE + 10):
        path([(float(i), 0.0)] * 500)
        path([(float(i), 0.0)] * 500)
    cache = path._cache
    assert len(cache.results) <= COMMAND_CACHE_SIZE
    assert cache.points == sum(size for _r, size in cache.results.values())
    assert cache.points <= COMMAND_CACHE_POINTS


def test_conditions_must_be_exactly_bool(sb: Sandbox) -> None:
    for name, expr in {"int": "1", "none": "None", "str": "'yes'", "state": "state",
                       "float": "1.0", "list": "[True]"}.items():  # fmt: skip
        uid = f"cond.{name}"
        sb.load(uid, "finished", f"def finished(state, memory):\n    return {expr}\n")
        result = sb.tick(dynamic(), [uid])[uid]
        assert result.status == "error" and result.error == "bad_return", name
        assert "must return True or False" in result.message
    sb.load("cond.ok", "finished", "def finished(state, memory):\n    return 1 == 1\n")
    assert sb.tick(dynamic(), ["cond.ok"])["cond.ok"].value is True


def test_faults_are_recorded_with_line_and_tick(sb: Sandbox) -> None:
    source = "def trigger(state, memory):\n    x = 1\n    return x / 0 > 1\n"
    sb.load("fault.div", "trigger", source)
    result = sb.tick(dynamic(), ["fault.div"])["fault.div"]
    assert (result.error, result.line) == ("ZeroDivisionError", 3)
    assert "line 3, in trigger" in result.traceback and "return x / 0 > 1" in result.traceback
    fault = sb.faults[-1]
    assert (fault.unit_id, fault.kind, fault.line, fault.tick) == (
        "fault.div",
        "trigger",
        3,
        sb.ticks,
    )
    assert result.describe().startswith("line 3: ZeroDivisionError: division by zero")
    sb.load("fault.div", "trigger", "def trigger(state, memory):\n    return False\n")
    assert sb.tick(dynamic(), ["fault.div"])["fault.div"].ok  # reloading repairs the unit


def test_traceback_shows_only_the_units_frames(sb: Sandbox) -> None:
    source = "def execute(state, lib, memory):\n    pts = lib.goals.visit_points([(1, float('nan'))])\n    return {}\n"
    sb.load("tb.lib", "execute", source, [0])
    result = sb.tick(dynamic(), ["tb.lib"])["tb.lib"]
    assert result.status == "error" and result.line == 2
    assert "site-packages" not in result.traceback and ".py" not in result.traceback
    assert result.traceback.count("line ") == 1


def test_soft_budget_interrupts_endless_loops(sb: Sandbox) -> None:
    sb.load("loop", "trigger", "def trigger(state, memory):\n    while True:\n        pass\n")
    result = sb.tick(dynamic(), ["loop"])["loop"]
    assert result.error == "Timeout" and result.line in (2, 3)
    assert "time budget" in result.message


def test_dry_run_does_not_persist_memory_or_disable(sb: Sandbox) -> None:
    sb.load("dry", "trigger", COUNTER)
    for _ in range(5):
        assert sb.dry_run("dry", dynamic()).value is False
    assert sb.memory("dry") == {}
    broken = "def trigger(state, memory):\n    memory['x'] = 1\n    return {}['missing']\n"
    sb.load("dry.broken", "trigger", broken)
    result = sb.dry_run("dry.broken", dynamic())
    assert result.error == "KeyError" and result.line == 3
    assert not sb.is_disabled("dry.broken")
    assert sb.memory("dry.broken") == {}


def test_gate_failure_on_load_is_raised_and_recorded(sb: Sandbox) -> None:
    with pytest.raises(GateError, match="line 2: imports are not allowed"):
        sb.load(
            "gated", "trigger", "def trigger(state, memory):\n    import os\n    return False\n"
        )
    assert sb.faults[-1].error == "gate" and sb.faults[-1].line == 2
    with pytest.raises(SandboxError, match="no unit 'gated'"):
        sb.tick(dynamic(), ["gated"])


def test_api_misuse_is_reported(sb: Sandbox) -> None:
    with pytest.raises(SandboxError, match="needs robot_ids"):
        sb.load("x", "execute", "def execute(state, lib, memory):\n    return {}\n")
    with pytest.raises(SandboxError, match="unknown robot ids"):
        sb.load("x", "execute", "def execute(state, lib, memory):\n    return {}\n", [7])
    with pytest.raises(SandboxError, match="unknown unit kind"):
        sb.load("x", "init", "def init(state, memory):\n    return {}\n")
    sb.load("dup", "trigger", "def trigger(state, memory):\n    return False\n")
    with pytest.raises(SandboxError, match="only once"):
        sb.tick(dynamic(), ["dup", "dup"])
    sb.unload("dup")
    with pytest.raises(SandboxError):
        sb.memory("dup")


def test_realistic_units_run_end_to_end(sb: Sandbox) -> None:
    sb.load("real.visit", "execute", VISIT_REGIONS, [0, 1, 2])
    sb.load("real.spiral", "execute", SPIRAL, [0])
    sb.load("real.pen", "finished", ALL_IN_PEN)
    sb.load("real.lake", "trigger", NEAR_LAKE)
    calls = ["real.visit", "real.spiral", "real.pen", "real.lake"]
    out = sb.tick(dynamic(), calls)
    assert all(r.ok for r in out.values()), {k: r.describe() for k, r in out.items()}
    visit = out["real.visit"].value
    assert len(visit) == 2 and all(isinstance(c, GoTo) for c in visit.values())
    assert {(c.x, c.y) for c in visit.values()} == {(8.0, 6.0), (5.0, 2.5)}
    assert isinstance(out["real.spiral"].value[0], FollowPath)
    assert out["real.pen"].value is False and out["real.lake"].value is False
    near = dynamic(positions=[(4.5, 1.8), (8.0, 6.0), (8.2, 6.1)])
    assert sb.tick(near, ["real.lake"])["real.lake"].value is True
    in_pen = dynamic(positions=[(8.0, 6.0), (8.3, 6.0), (7.7, 6.0)])
    assert sb.tick(in_pen, ["real.pen"])["real.pen"].value is True


def test_state_and_lib_surface(sb: Sandbox) -> None:
    source = """
def execute(state, lib, memory):
    r = state.robot(1)
    assert r.position == (2.0, 1.0) and r.velocity == (0.1, 0.0) and r.heading == 0.5
    assert r.radius == 0.15 and r.max_speed == 1.0 and r.kind == "holonomic"
    assert state.robot_ids == (0, 1, 2) and len(state.robots) == 3
    assert state.object(0).kind == "herdable" and state.object(0).velocity == (0.0, 0.2)
    pen, lake = state.region(0), state.region(1)
    assert pen.name == "pen" and pen.circle.radius == 1.0 and lake.forbidden
    assert lake.polygon[0] == (4.0, 2.0) and lake.area == 2.0 and lake.bounds == (4.0, 2.0, 6.0, 3.0)
    assert state.obstacle(0).circle.center == (7.0, 2.0) and len(state.obstacles) == 1
    assert state.arena.contains((5, 5), margin=1) and state.arena.width == 10.0
    assert state.coverage(0) == 0.25 and state.dt == 0.05 and state.time == 1.0
    assert len(pen.boundary_points(8)) == 8 and pen.contains((8, 6)) and lake.distance((5, 4)) == 1.0
    ring = lib.goals.surround_region(pen, 4, standoff=0.5)
    assert len(ring) == 4 and isinstance(ring[0], tuple)
    assert lib.alloc.min_conflict([(0, 0), (1, 0)], [(1, 1), (0, 1)]) == [1, 0]
    assert lib.math.hypot(3, 4) == 5.0 and math.pi > 3
    planner = lib.motion.PathPlanner(state.world, clearance=0.2)
    assert planner is lib.motion.PathPlanner(state.world, clearance=0.2)
    assert planner.clearance == 0.2
    wps = planner.path(r.position, (9.0, 7.0))
    assert wps[-1].point == (9.0, 7.0)
    return {1: lib.commands.follow_path(wps, speed=0.5)}
"""
    sb.load("surface", "execute", source, [1])
    result = sb.tick(dynamic(), ["surface"])["surface"]
    assert result.ok, result.describe()
    path = result.value[1]
    assert isinstance(path, FollowPath) and (path.waypoints[-1].x, path.waypoints[-1].y) == (9, 7)


def test_hardening_report(sb: Sandbox) -> None:
    report = sb.hardening
    assert report["no_new_privs"] is True
    assert report["rlimits"]["RLIMIT_AS"] == 1024 * 1024 * 1024
    assert report["rlimits"]["RLIMIT_FSIZE"] == 0
    assert isinstance(report["seccomp"], bool) and isinstance(report["landlock"], bool)
    assert report["lib_errors"] == {}
    try:
        import pyseccomp  # noqa: F401
    except (ImportError, RuntimeError):
        pytest.skip("pyseccomp/libseccomp not installed: seccomp is reported off")
    assert report["seccomp"] is True and report["seccomp_denied"] > 50


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split()[2] != "Z"
    except FileNotFoundError:
        return False


def test_hard_deadline_restarts_the_worker_and_keeps_other_units(world: World) -> None:
    with Sandbox(world, call_budget_s=0.05, tick_deadline_s=0.3) as box:
        box.load("keep", "trigger", COUNTER)
        box.load(
            "hog",
            "trigger",
            "def trigger(state, memory):\n    n = 10 ** 10\n    return sum(range(n)) > 0\n",
        )
        box.load("after", "finished", "def finished(state, memory):\n    return state.time > 0\n")
        box.tick(dynamic(), ["keep"])
        assert box.memory("keep") == {"n": 1}
        first = box.pid
        out = box.tick(dynamic(), ["keep", "hog", "after"])
        assert out["hog"].error == "Timeout" and "hard deadline" in out["hog"].message
        assert out["keep"].ok and out["after"].value is True
        # two restarts: the board named the hog, which was then tried alone and hung again
        assert box.restarts == 2 and box.pid != first and not _alive(first)
        assert box.faults[-1].unit_id == "hog" and box.is_disabled("hog")
        assert box.memory("keep") == {"n": 2}  # resumed from its memory as of its last call
        assert box.tick(dynamic(), ["keep", "hog"])["hog"].status == "disabled"
        assert box.hardening["no_new_privs"] is True


def test_close_leaves_no_child_process(world: World) -> None:
    box = Sandbox(world)
    pid = box.pid
    assert pid is not None and _alive(pid)
    box.close()
    box.close()
    assert not _alive(pid)
    with open(f"/proc/{os.getpid()}/task/{os.getpid()}/children") as f:
        children = f.read().split()
    assert str(pid) not in children
    with pytest.raises(SandboxError, match="closed"):
        box.tick(dynamic(), [])


def test_without_seccomp_the_worker_runs_and_says_so_loudly(
    world: World, tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    wrapper = tmp_path / "python-without-seccomp"
    code = (
        "import sys; sys.modules['pyseccomp'] = None; "
        "from lan2cb.sandbox.worker import main; sys.exit(main(sys.argv[1:]))"
    )
    wrapper.write_text(f'#!/bin/sh\nshift 4\nexec {sys.executable} -I -B -c "{code}" "$@"\n')
    wrapper.chmod(0o755)
    with Sandbox(world, python=str(wrapper)) as box:
        assert box.hardening["seccomp"] is False
        assert any("seccomp unavailable" in w for w in box.hardening["warnings"])
        box.load("t", "trigger", "def trigger(state, memory):\n    return state.time > 0\n")
        assert box.tick(dynamic(), ["t"])["t"].value is True
    relayed = [r.getMessage() for r in caplog.records if r.name == "lan2cb.sandbox"]
    assert len(relayed) == 1 and "lan2cb sandbox WARNING: seccomp unavailable" in relayed[0]
